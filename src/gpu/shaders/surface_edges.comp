#version 450 core
// The LR surface program's edge pass: the twin of src/surface/edge_pass.rs. One
// invocation per edge of the patch grid writes that edge's level, from the edge's
// bounds and the camera alone, into the buffer the control stage reads; the two patches
// sharing an edge read the same entry, so their levels agree by construction. The
// loader splices glyph_transform.glsl and surface_bound.glsl in after the #version line.

layout(local_size_x = 64) in;

// Per edge, as grid::EdgeData holds it: m, parameter length, lo.xyz, hi.xyz.
layout(std430, binding = 3) readonly buffer EdgeBounds { float edge_data[]; };
layout(std430, binding = 4) writeonly buffer EdgeLevels { float edge_levels[]; };

uniform uint u_edges;

void main()
{
    // Two-dimensional dispatch: one dimension holds at most 65535 groups.
    uint e = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * (gl_NumWorkGroups.x * 64u);
    if (e >= u_edges) {
        return;
    }
    uint b = e * 8u;
    float m = edge_data[b];
    float len = edge_data[b + 1u];
    vec3 lo = vec3(edge_data[b + 2u], edge_data[b + 3u], edge_data[b + 4u]);
    vec3 hi = vec3(edge_data[b + 5u], edge_data[b + 6u], edge_data[b + 7u]);
    edge_levels[e] = level(edge_chords(m, len, lo, hi));
}
