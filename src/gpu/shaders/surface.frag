#version 450 core
// LR surface, fragment stage: the twin of src/surface/shading.rs. The head-light Phong
// of phong.glsl on the colour-mapped height or slope; the id is the first surface id
// plus the patch. The loader splices colormap.glsl and phong.glsl in after the #version
// line.

in vec3 e_eye;
in vec3 e_normal;
in float e_color_t;
flat in uint e_patch;

// SURFACE_IDS in src/surface/program.rs.
uniform uint u_first_id;

layout(location = 0) out vec4 frag_color;
layout(location = 1) out uint frag_id;

void main()
{
    vec3 base = colormap_sample(e_color_t);
    frag_color = vec4(phong(e_eye, e_normal, base), 1.0);
    frag_id = u_first_id + e_patch;
}
