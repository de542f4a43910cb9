#version 450 core
// Points layer, tessellation evaluation stage: the twin of evaluate() in
// src/surface/points/stages.rs. Isolines in point mode with levels [1, 1] emit u = 0 and
// u = 1: the first is the point, through the camera, unless its centre is outside the
// view volume; the second goes beyond the far plane (z = 2w), where clipping drops it. gl_PointSize is the layer's size_px, the CPU
// pipeline's State::point_size (GL_PROGRAM_POINT_SIZE is on for this draw).

layout(isolines, equal_spacing, point_mode) in;

uniform mat4 u_view;
uniform mat4 u_proj;
uniform float u_size_px;

in vec3 c_position[];
in float c_color_t[];
in float c_index[];

flat out float e_color_t;
flat out float e_index;

// mat_vec: transform.glsl, and outside_mask: clip.glsl, spliced after the #version line.

void main()
{
    e_color_t = c_color_t[0];
    e_index = c_index[0];
    gl_PointSize = u_size_px;
    if (gl_TessCoord.x < 0.5) {
        precise vec4 eye = mat_vec(u_view, vec4(c_position[0], 1.0));
        precise vec4 clip = mat_vec(u_proj, eye);
        // GL discards a point whose centre lies outside the view volume even when its
        // square would reach into the viewport; implementations layered on Vulkan
        // (zink) draw such wide points, so the stage drops them itself.
        gl_Position = outside_mask(clip) == 0u ? clip : vec4(0.0, 0.0, 2.0, 1.0);
    } else {
        gl_Position = vec4(0.0, 0.0, 2.0, 1.0);
    }
}
