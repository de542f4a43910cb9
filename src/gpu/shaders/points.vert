#version 450 core
// Points layer, vertex stage: the twin of vertex() in src/surface/points/stages.rs. One
// point per patch: the point passes through, its error is normalised for the colour map
// (range_normalize, spliced in from colormap.glsl) and gl_VertexID, the point's index
// in the layer (glDrawArrays counts it from `first`, so batches keep it), becomes a
// float, exact below 2^24.

layout(location = 0) in vec3 a_position;
layout(location = 1) in float a_error;

uniform vec2 u_range;

out vec3 v_position;
out float v_error;
out float v_color_t;
out float v_index;

void main()
{
    v_position = a_position;
    v_error = a_error;
    v_color_t = range_normalize(a_error, u_range.x, u_range.y);
    v_index = float(gl_VertexID);
    gl_Position = vec4(a_position, 1.0);
}
