#version 450 core
// Surface overlay lines, tessellation control stage: the twin of control() in
// src/surface/overlay/stages.rs. Isolines levels [1, 1]: one line of one segment.

layout(vertices = 2) out;

in vec3 v_position[];
in float v_patch[];

out vec3 c_position[];
out float c_patch[];

void main()
{
    c_position[gl_InvocationID] = v_position[gl_InvocationID];
    c_patch[gl_InvocationID] = v_patch[gl_InvocationID];
    gl_TessLevelOuter[0] = 1.0;
    gl_TessLevelOuter[1] = 1.0;
}
