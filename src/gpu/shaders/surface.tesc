#version 450 core
// LR surface, tessellation control stage: the twin of `control` in
// src/surface/program.rs. The patch is culled by the box of its control points; its
// outer levels are read from the edge buffer the edge pass wrote (one entry per grid
// edge, shared with the neighbour), its inner levels come from its own bound and are at
// least its parallel edges' levels. The loader splices transform.glsl, clip.glsl and
// surface_bound.glsl in after the #version line.

layout(vertices = 4) out;

// Per patch, as grid::PatchData holds it: second.xyz, lo.xyz, hi.xyz.
layout(std430, binding = 2) readonly buffer PatchBounds { float patch_data[]; };
layout(std430, binding = 4) readonly buffer EdgeLevels { float edge_levels[]; };

#ifdef CAPTURE_STAGES
// What this stage hands the primitive generator, per patch: outer[0..4], inner[0..2].
// Written only by the stage check.
layout(std430, binding = 5) writeonly buffer Levels { float levels[]; };
#endif

uniform uvec2 u_grid;
// gl_PrimitiveID restarts at 0 in every draw; the batch's first patch.
uniform uint u_patch_base;

in vec2 v_uv[];
out vec2 c_uv[];

// The four edges patch (i, j) reads, in GL's outer-level order: u=0, v=0, u=1, v=1
// (PatchGrid::patch_edges).
uvec4 patch_edges(uint i, uint j)
{
    uint along_u = u_grid.x * (u_grid.y + 1u);
    return uvec4(along_u + i + (u_grid.x + 1u) * j,
                 i + u_grid.x * j,
                 along_u + (i + 1u) + (u_grid.x + 1u) * j,
                 i + u_grid.x * (j + 1u));
}

void emit(uint p, vec4 outer, vec2 inner)
{
    gl_TessLevelOuter[0] = outer.x;
    gl_TessLevelOuter[1] = outer.y;
    gl_TessLevelOuter[2] = outer.z;
    gl_TessLevelOuter[3] = outer.w;
    gl_TessLevelInner[0] = inner.x;
    gl_TessLevelInner[1] = inner.y;
#ifdef CAPTURE_STAGES
    uint base = p * 6u;
    levels[base + 0u] = outer.x;
    levels[base + 1u] = outer.y;
    levels[base + 2u] = outer.z;
    levels[base + 3u] = outer.w;
    levels[base + 4u] = inner.x;
    levels[base + 5u] = inner.y;
#endif
}

void main()
{
    c_uv[gl_InvocationID] = v_uv[gl_InvocationID];
    gl_out[gl_InvocationID].gl_Position = gl_in[gl_InvocationID].gl_Position;
    if (gl_InvocationID != 0) {
        return;
    }
    uint p = u_patch_base + uint(gl_PrimitiveID);
    uint b = p * 9u;
    vec3 second = vec3(patch_data[b], patch_data[b + 1u], patch_data[b + 2u]);
    vec3 lo = vec3(patch_data[b + 3u], patch_data[b + 4u], patch_data[b + 5u]);
    vec3 hi = vec3(patch_data[b + 6u], patch_data[b + 7u], patch_data[b + 8u]);
    if (box_culled(lo, hi)) {
        emit(p, vec4(0.0), vec2(0.0));
        return;
    }
    uvec4 e = patch_edges(p % u_grid.x, p / u_grid.x);
    vec4 outer = vec4(edge_levels[e.x], edge_levels[e.y], edge_levels[e.z], edge_levels[e.w]);
    precise float wu = v_uv[1].x - v_uv[0].x;
    precise float wv = v_uv[3].y - v_uv[0].y;
    vec2 n = inner_rows(second, wu, wv, lo, hi);
    float iu = max(max(level(n.x), outer.y), outer.w);
    float iv = max(max(level(n.y), outer.x), outer.z);
    emit(p, outer, vec2(iu, iv));
}
