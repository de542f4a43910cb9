#version 450 core
// Points layer, fragment stage: the twin of fragment() in src/surface/points/stages.rs.
// The colour map (colormap_sample, spliced in from colormap.glsl) at the normalised
// error, alpha = opacity, and the id POINT_ID_BASE + index + 1 (point ids sit above the
// glyphs', which stay below 2^24).

const uint POINT_ID_BASE = 16777216u;

uniform float u_opacity;

flat in float e_color_t;
flat in float e_index;

layout(location = 0) out vec4 frag_color;
layout(location = 1) out uint frag_id;

void main()
{
    vec3 c = colormap_sample(e_color_t);
    frag_color = vec4(c, u_opacity);
    frag_id = POINT_ID_BASE + uint(e_index) + 1u;
}
