#version 450 core
// LR surface wireframe, fragment stage: the twin of wire_fragment() in
// src/surface/overlay/stages.rs, run on the surface program's second draw in line
// polygon mode. One colour; the id is the first surface id plus the patch, as the
// shaded surface's.

flat in uint e_patch;

// SURFACE_IDS in src/surface/program.rs.
uniform uint u_first_id;
uniform vec4 u_color;

layout(location = 0) out vec4 frag_color;
layout(location = 1) out uint frag_id;

void main()
{
    frag_color = u_color;
    frag_id = u_first_id + e_patch;
}
