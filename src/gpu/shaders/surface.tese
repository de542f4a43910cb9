#version 450 core
// LR surface, tessellation evaluation stage: the twin of src/surface/evaluate.rs. The
// vertex's parameter between the patch's corners, the element holding it (a binary
// search per direction over the distinct knots, then the cell table), the Bernstein
// basis by the triangular scheme, the surface's position and normal from the element's
// Bezier coefficients, projected. The loader splices transform.glsl in after the
// #version line.
//
// Same f32 arithmetic in the same order as the Rust twin, every intermediate `precise`
// (the Rust side never fuses a multiply-add).

layout(quads, equal_spacing, ccw) in;

// knots_u, knots_v, coefs, gu, gv, one after the other (offsets in the uniforms below).
layout(std430, binding = 0) readonly buffer SurfaceFloats { float sf[]; };
// The element of each knot cell, u fastest.
layout(std430, binding = 1) readonly buffer SurfaceCells { uint cells[]; };
// Per element (u0, v0, 1 / (u1 - u0), 1 / (v1 - v0)).
layout(std430, binding = 6) readonly buffer SurfaceFrames { vec4 frames[]; };

uniform mat4 u_view;
uniform mat4 u_proj;
uniform uvec2 u_order;
uniform uint u_dim;
// Offset and count of the distinct knots in u and in v in sf; offset of the coefficients.
uniform uvec2 u_knots_u;
uniform uvec2 u_knots_v;
uniform uint u_coefs;
uniform bool u_color_by_slope;
uniform vec2 u_range;
uniform uint u_patch_base;

in vec2 c_uv[];

out vec3 e_eye;
out vec3 e_normal;
out float e_color_t;
out vec2 e_uv;
// The patch in the whole layer: the fragment stage's id. A flat varying rather than the
// fragment stage's gl_PrimitiveID, which GL numbers per rasterized primitive where no
// geometry stage runs.
flat out uint e_patch;

#ifdef CAPTURE_STAGES
// For the stage check: where the primitive generator put this vertex.
out vec2 e_tess_coord;
#endif

// buffers::locate: the i with knots[i] <= x < knots[i + 1], clamped to the cells.
uint locate(uint off, uint n, float x)
{
    uint lo = 0u;
    uint hi = n - 1u;
    while (hi - lo > 1u) {
        uint mid = (lo + hi) / 2u;
        if (sf[off + mid] <= x) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return lo;
}

// The Bernstein basis of degree order - 1 at s (b) and its derivative (db).
void bernstein(uint order, float s, out vec4 b, out vec4 db)
{
    precise float t = 1.0 - s;
    precise vec4 bb = vec4(1.0, 0.0, 0.0, 0.0);
    precise vec4 prev = bb;
    for (uint k = 1u; k < order; k++) {
        prev = bb;
        for (uint j = k; j >= 1u; j--) {
            bb[j] = t * bb[j] + s * bb[j - 1u];
        }
        bb[0] = t * bb[0];
    }
    precise float d = float(order - 1u);
    precise vec4 dd = vec4(0.0);
    for (uint j = 0u; j < order; j++) {
        precise float lo = j >= 1u ? prev[max(j, 1u) - 1u] : 0.0;
        precise float hi = j + 1u < order ? prev[j] : 0.0;
        dd[j] = d * (lo - hi);
    }
    b = bb;
    db = dd;
}

void main()
{
    precise float x = gl_TessCoord.x;
    precise float y = gl_TessCoord.y;
    // evaluate::parameter: exact at both ends, so shared sides agree bit for bit.
    precise float u = (1.0 - x) * c_uv[0].x + x * c_uv[1].x;
    precise float v = (1.0 - y) * c_uv[0].y + y * c_uv[3].y;

    // evaluate::surface_point.
    uint i = locate(u_knots_u.x, u_knots_u.y, u);
    uint j = locate(u_knots_v.x, u_knots_v.y, v);
    uint e = cells[i + (u_knots_u.y - 1u) * j];
    vec4 fr = frames[e];
    precise float s = clamp((u - fr.x) * fr.z, 0.0, 1.0);
    precise float r = clamp((v - fr.y) * fr.w, 0.0, 1.0);
    uint p = u_order.x;
    uint q = u_order.y;
    vec4 bu, dbu, bv, dbv;
    bernstein(p, s, bu, dbu);
    bernstein(q, r, bv, dbv);
    uint base = u_coefs + e * p * q * u_dim;
    precise vec3 val = vec3(0.0);
    precise vec3 ds = vec3(0.0);
    precise vec3 dr = vec3(0.0);
    for (uint d = 0u; d < u_dim; d++) {
        for (uint jj = 0u; jj < q; jj++) {
            precise float row = 0.0;
            precise float drow = 0.0;
            for (uint ii = 0u; ii < p; ii++) {
                float c = sf[base + (ii + p * jj) * u_dim + d];
                row = row + bu[ii] * c;
                drow = drow + dbu[ii] * c;
            }
            val[d] = val[d] + bv[jj] * row;
            ds[d] = ds[d] + bv[jj] * drow;
            dr[d] = dr[d] + dbv[jj] * row;
        }
    }
    precise vec3 world;
    precise vec3 n;
    precise vec2 grad;
    if (u_dim == 1u) {
        precise float hu = ds.x * fr.z;
        precise float hv = dr.x * fr.w;
        world = vec3(u, v, val.x);
        n = vec3(-hu, -hv, 1.0);
        grad = vec2(hu, hv);
    } else {
        precise vec3 su = vec3(ds.x * fr.z, ds.y * fr.z, ds.z * fr.z);
        precise vec3 sv = vec3(dr.x * fr.w, dr.y * fr.w, dr.z * fr.w);
        n = vec3(su.y * sv.z - su.z * sv.y,
                 su.z * sv.x - su.x * sv.z,
                 su.x * sv.y - su.y * sv.x);
        world = val;
        grad = vec2(0.0);
    }

    // evaluate::evaluate.
    precise vec4 eye = mat_vec(u_view, vec4(world, 1.0));
    precise vec4 clip = mat_vec(u_proj, eye);
    precise vec3 ne = mat3_vec(u_view, n);
    precise float value = u_color_by_slope ? sqrt(grad.x * grad.x + grad.y * grad.y) : world.z;
    // Range::normalize: (v - min) / (max - min), 0.5 for a degenerate range.
    precise float t = 0.5;
    if (u_range.y != u_range.x) {
        t = (value - u_range.x) / (u_range.y - u_range.x);
    }
    e_eye = eye.xyz;
    e_normal = ne;
    e_color_t = t;
    e_uv = vec2(u, v);
    e_patch = u_patch_base + uint(gl_PrimitiveID);
#ifdef CAPTURE_STAGES
    e_tess_coord = vec2(x, y);
#endif
    gl_Position = clip;
}
