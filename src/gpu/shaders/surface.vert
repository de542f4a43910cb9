#version 450 core
// LR surface, vertex stage: the twin of `vertex` in src/surface/program.rs. Vertex
// gl_VertexID is corner gl_VertexID % 4 (GL's quad order) of patch gl_VertexID / 4; the
// corner's parameter comes from the grid lines. No attribute: gl_VertexID counts from
// the draw's first vertex, so batched draws need nothing more.

// knots_u, knots_v, coefs, gu, gv, one after the other (offsets in the uniforms below).
layout(std430, binding = 0) readonly buffer SurfaceFloats { float sf[]; };

uniform uvec2 u_grid;
// Offsets of the grid lines in u and in v in sf.
uniform uint u_gu;
uniform uint u_gv;

out vec2 v_uv;

void main()
{
    uint vertex = uint(gl_VertexID);
    uint k = vertex / 4u;
    uint c = vertex % 4u;
    uint i = k % u_grid.x;
    uint j = k / u_grid.x;
    uint di = (c == 1u || c == 2u) ? 1u : 0u;
    uint dj = c >= 2u ? 1u : 0u;
    v_uv = vec2(sf[u_gu + i + di], sf[u_gv + j + dj]);
    gl_Position = vec4(0.0, 0.0, 0.0, 1.0);
}
