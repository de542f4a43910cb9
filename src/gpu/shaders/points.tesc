#version 450 core
// Points layer, tessellation control stage: the twin of control() in
// src/surface/points/stages.rs. Isolines levels [1, 1] (one line of one segment) for a
// point with |error| >= threshold, [0, 0] (culled) for the others; NaN is culled too.

layout(vertices = 1) out;

uniform float u_threshold;

in vec3 v_position[];
in float v_error[];
in float v_color_t[];
in float v_index[];

out vec3 c_position[];
out float c_color_t[];
out float c_index[];

void main()
{
    c_position[gl_InvocationID] = v_position[gl_InvocationID];
    c_color_t[gl_InvocationID] = v_color_t[gl_InvocationID];
    c_index[gl_InvocationID] = v_index[gl_InvocationID];
    precise float magnitude = abs(v_error[0]);
    float level = magnitude >= u_threshold ? 1.0 : 0.0;
    gl_TessLevelOuter[0] = level;
    gl_TessLevelOuter[1] = level;
}
