#version 450 core
// Arrow glyph, fragment stage: the twin of src/glyph/shading.rs (paper section 3.3.2,
// step 6). Phong with a head light (light at the eye, so R.V = 2 (N.L)^2 - 1 and the
// power 16 is four squarings: no pow). The diffuse colour is colormap_sample, which the
// loader splices in from colormap.glsl after the #version line.

const float AMBIENT = 0.3;
const float DIFFUSE = 0.7;
const float SPECULAR = 0.25;

in vec3 e_eye;
in vec3 e_normal;
in float e_color_t;
in float e_id;

layout(location = 0) out vec4 frag_color;
layout(location = 1) out uint frag_id;

void main()
{
    precise float nn = sqrt((e_normal.x * e_normal.x + e_normal.y * e_normal.y)
                            + e_normal.z * e_normal.z);
    precise float ll = sqrt((e_eye.x * e_eye.x + e_eye.y * e_eye.y) + e_eye.z * e_eye.z);
    precise float nl = 0.0;
    if (nn > 0.0 && ll > 0.0) {
        precise vec3 n = vec3(e_normal.x / nn, e_normal.y / nn, e_normal.z / nn);
        precise vec3 l = vec3(-e_eye.x / ll, -e_eye.y / ll, -e_eye.z / ll);
        nl = max((n.x * l.x + n.y * l.y) + n.z * l.z, 0.0);
    }
    precise float rv = max((2.0 * nl) * nl - 1.0, 0.0);
    precise float s2 = rv * rv;
    precise float s4 = s2 * s2;
    precise float s8 = s4 * s4;
    precise float s16 = s8 * s8;
    vec3 base = colormap_sample(e_color_t);
    precise float light = AMBIENT + DIFFUSE * nl;
    precise float spec = SPECULAR * s16;
    precise vec3 c = vec3(base.x * light + spec, base.y * light + spec, base.z * light + spec);
    frag_color = vec4(clamp(c, 0.0, 1.0), 1.0);
    // The id is constant over the glyph; interpolation may leave it an ulp off.
    frag_id = uint(floor(e_id + 0.5));
}
