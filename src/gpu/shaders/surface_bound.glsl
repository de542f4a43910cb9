// The level-of-detail criterion of the LR surface program: the twin of
// src/surface/bound.rs (see there for why it is a bound), written once and spliced
// after the #version line of the edge pass (surface_edges.comp) and the control stage
// (surface.tesc), after transform.glsl and clip.glsl, whose mat_vec and outside_mask it
// uses.
//
// Same f32 arithmetic in the same order as the Rust twin, every intermediate `precise`
// so that nothing is contracted into an fma (the Rust side never fuses). Division and
// sqrt are single operations the Rust twin also rounds once (libm's sqrtf is correctly
// rounded); GLSL allows an implementation more, the stage check measures what it does.

uniform mat4 u_view_proj;
// The row of u_view_proj that gives clip w.
uniform vec4 u_w_row;
// The least clip w of anything visible (the near plane's; 1 for orthographic).
uniform float u_w_near;
// The tolerance in pixels over the view's gain k_px.
uniform float u_tol_over_k;

const float MAX_LEVEL = 64.0;

// The least clip-space w over the box lo-hi, never below u_w_near.
float w_min(vec3 lo, vec3 hi)
{
    precise float m = uintBitsToFloat(0x7f800000u);
    for (uint k = 0u; k < 8u; k++) {
        float x = (k & 1u) == 0u ? lo.x : hi.x;
        float y = (k & 2u) == 0u ? lo.y : hi.y;
        float z = (k & 4u) == 0u ? lo.z : hi.z;
        precise float w = ((u_w_row.x * x + u_w_row.y * y) + u_w_row.z * z) + u_w_row.w;
        m = min(m, w);
    }
    precise float r = max(m, u_w_near);
    return r;
}

// The world-space error the box lo-hi may have for the tolerance on screen.
float allowance(vec3 lo, vec3 hi)
{
    precise float a = w_min(lo, hi) * u_tol_over_k;
    return a;
}

// Chords an edge of parameter length len whose |S_tt| is at most m needs, unrounded.
float edge_chords(float m, float len, vec3 lo, vec3 hi)
{
    precise float a = allowance(lo, hi);
    precise float q = m / (8.0 * a);
    precise float n = len * sqrt(q);
    return n;
}

// Rows of triangles a patch of parameter size wu x wv needs in u and in v, unrounded,
// from its bounds second = (M_uu, M_uv, M_vv).
vec2 inner_rows(vec3 second, float wu, float wv, vec3 lo, vec3 hi)
{
    precise float a = allowance(lo, hi);
    precise float s = 1.5 / a;
    precise float nu = wu * sqrt(second.x * s);
    precise float nv = wv * sqrt(second.z * s);
    nu = max(nu, 1.0);
    nv = max(nv, 1.0);
    precise float c = ((3.0 * second.y) * (wu * wv)) / a;
    precise float uv = nu * nv;
    if (uv < c) {
        precise float f = sqrt(c / uv);
        nu = nu * f;
        nv = nv * f;
    }
    return vec2(nu, nv);
}

// A level as the generator gets it: rounded up, clamped to [1, 64]; NaN takes 64 (the
// test sits in a precise expression so that it is not folded away as "cannot be NaN").
float level(float n)
{
    precise float l = isnan(n) ? MAX_LEVEL : min(max(ceil(n), 1.0), MAX_LEVEL);
    return l;
}

// Whether the box lo-hi lies wholly outside one clip plane.
bool box_culled(vec3 lo, vec3 hi)
{
    uint all_out = 63u;
    for (uint k = 0u; k < 8u; k++) {
        float x = (k & 1u) == 0u ? lo.x : hi.x;
        float y = (k & 2u) == 0u ? lo.y : hi.y;
        float z = (k & 4u) == 0u ? lo.z : hi.z;
        precise vec4 c = mat_vec(u_view_proj, vec4(x, y, z, 1.0));
        all_out &= outside_mask(c);
    }
    return all_out != 0u;
}
