#version 450 core
// Surface overlay lines, tessellation evaluation stage: the twin of evaluate() in
// src/surface/overlay/stages.rs. The segment's end at u = 0 or u = 1, selected rather
// than interpolated so that it keeps its bits, through the view and the depth-biased
// projection. The loader splices transform.glsl in after the #version line.

layout(isolines, equal_spacing) in;

uniform mat4 u_view;
uniform mat4 u_proj;

in vec3 c_position[];
in float c_patch[];

flat out float e_patch;

void main()
{
    uint k = gl_TessCoord.x < 0.5 ? 0u : 1u;
    e_patch = c_patch[k];
    precise vec4 eye = mat_vec(u_view, vec4(c_position[k], 1.0));
    gl_Position = mat_vec(u_proj, eye);
}
