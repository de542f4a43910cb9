#version 450 core
// Surface overlay lines, fragment stage: the twin of fragment() in
// src/surface/overlay/stages.rs. The overlay's colour; the id of the surface patch the
// segment lies on (flat here, so the rounding of the CPU twin changes nothing).

flat in float e_patch;

// SURFACE_IDS in src/surface/program.rs.
uniform uint u_first_id;
uniform vec4 u_color;

layout(location = 0) out vec4 frag_color;
layout(location = 1) out uint frag_id;

void main()
{
    frag_color = u_color;
    frag_id = u_first_id + uint(round(e_patch));
}
