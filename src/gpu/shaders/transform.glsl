// The matrix products every program's stages compute: the twin of
// src/stage_math/transform.rs, spliced after the #version line of every stage that
// transforms a point. `mat4 * vec4` is left to no compiler: each product is spelled out
// in the Rust twin's order, every intermediate `precise` so that nothing is contracted
// into an fma (the Rust side never fuses).

// m * v as ((c0 * v.x + c1 * v.y) + c2 * v.z) + c3 * v.w.
vec4 mat_vec(mat4 m, vec4 v)
{
    precise vec4 r = m[0] * v.x;
    r = r + m[1] * v.y;
    r = r + m[2] * v.z;
    r = r + m[3] * v.w;
    return r;
}

// The upper-left 3x3 of m times v, in mat_vec's order (normals to eye space).
vec3 mat3_vec(mat4 m, vec3 v)
{
    precise vec3 r = m[0].xyz * v.x;
    r = r + m[1].xyz * v.y;
    r = r + m[2].xyz * v.z;
    return r;
}
