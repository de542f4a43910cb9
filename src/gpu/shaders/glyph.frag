#version 450 core
// Arrow glyph, fragment stage: the twin of src/glyph/shading.rs (paper section 3.3.2,
// step 6). The head-light Phong of phong.glsl on the colour map's diffuse colour; the
// loader splices colormap.glsl and phong.glsl in after the #version line.

in vec3 e_eye;
in vec3 e_normal;
in float e_color_t;
in float e_id;

layout(location = 0) out vec4 frag_color;
layout(location = 1) out uint frag_id;

void main()
{
    vec3 base = colormap_sample(e_color_t);
    frag_color = vec4(phong(e_eye, e_normal, base), 1.0);
    // The id is constant over the glyph; interpolation may leave it an ulp off.
    frag_id = uint(floor(e_id + 0.5));
}
