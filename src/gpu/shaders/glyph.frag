#version 450 core
// Arrow glyph, fragment stage: the twin of src/glyph/shading.rs (paper section 3.3.2,
// step 6). The head-light Phong of phong.glsl on the colour map's diffuse colour; the
// loader splices colormap.glsl and phong.glsl in after the #version line.

in vec3 e_eye;
in vec3 e_normal;
in float e_color_t;
in float e_id;
in float e_certainty;

// 0: no uncertainty mapping, 1: opacity, 2: saturation (the twin of shading.rs).
uniform int u_uncertainty_mode;

const float OPACITY_FLOOR = 0.15;
const float OPACITY_SPAN = 0.85;

layout(location = 0) out vec4 frag_color;
layout(location = 1) out uint frag_id;

void main()
{
    precise vec3 base = colormap_sample(e_color_t);
    precise float alpha = 1.0;
    if (u_uncertainty_mode == 2) {
        // Towards grey of the same Rec. 709 luma as the certainty falls; weighted so that
        // both ends are exact.
        precise float l = (0.2126 * base.r + 0.7152 * base.g) + 0.0722 * base.b;
        precise float g = 1.0 - e_certainty;
        base = base * e_certainty + l * g;
    } else if (u_uncertainty_mode == 1) {
        alpha = OPACITY_FLOOR + OPACITY_SPAN * e_certainty;
    }
    frag_color = vec4(phong(e_eye, e_normal, base), alpha);
    // The id is constant over the glyph; interpolation may leave it an ulp off.
    frag_id = uint(floor(e_id + 0.5));
}
