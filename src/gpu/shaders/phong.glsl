// The head-light Phong term every program shades with: the twin of
// `crate::stage_math::phong::phong` (src/stage_math/phong.rs), spliced after the #version line
// of the fragment stages that use it (glyph.frag, surface.frag).
//
// The light sits at the eye, so R.V = 2 (N.L)^2 - 1 and the power 16 is four squarings:
// no pow. Same f32 arithmetic in the same order as the Rust twin; every intermediate is
// `precise` so that nothing is contracted into an fma, which the Rust side never does.

const float PHONG_AMBIENT = 0.3;
const float PHONG_DIFFUSE = 0.7;
const float PHONG_SPECULAR = 0.25;

// `eye`: the fragment's eye-space position; `normal`: its eye-space normal, any length;
// `base`: the diffuse colour. RGB clamped to [0, 1].
vec3 phong(vec3 eye, vec3 normal, vec3 base)
{
    precise float nn = sqrt((normal.x * normal.x + normal.y * normal.y)
                            + normal.z * normal.z);
    precise float ll = sqrt((eye.x * eye.x + eye.y * eye.y) + eye.z * eye.z);
    precise float nl = 0.0;
    if (nn > 0.0 && ll > 0.0) {
        precise vec3 n = vec3(normal.x / nn, normal.y / nn, normal.z / nn);
        precise vec3 l = vec3(-eye.x / ll, -eye.y / ll, -eye.z / ll);
        nl = max((n.x * l.x + n.y * l.y) + n.z * l.z, 0.0);
    }
    precise float rv = max((2.0 * nl) * nl - 1.0, 0.0);
    precise float s2 = rv * rv;
    precise float s4 = s2 * s2;
    precise float s8 = s4 * s4;
    precise float s16 = s8 * s8;
    precise float light = PHONG_AMBIENT + PHONG_DIFFUSE * nl;
    precise float spec = PHONG_SPECULAR * s16;
    precise vec3 c = vec3(base.x * light + spec, base.y * light + spec, base.z * light + spec);
    return clamp(c, 0.0, 1.0);
}
