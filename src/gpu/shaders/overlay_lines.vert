#version 450 core
// Surface overlay lines, vertex stage: the twin of vertex() in
// src/surface/overlay/stages.rs. Two vertices per segment, one segment per patch; the
// end passes through with the patch it lies on as a float (exact below 2^24).

layout(location = 0) in vec3 a_position;
layout(location = 1) in uint a_patch;

out vec3 v_position;
out float v_patch;

void main()
{
    v_position = a_position;
    v_patch = float(a_patch);
    gl_Position = vec4(a_position, 1.0);
}
