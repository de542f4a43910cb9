#version 450 core
// Arrow glyph, vertex stage: the twin of src/glyph/vertex.rs (paper section 3.3.2,
// "Vertex Shader"). Derives the glyph's unit direction and clamped tail length from
// dir_and_scale and normalises the colour value; the cube vertex passes through
// untransformed because the later stages work in local coordinates.
// Every intermediate is `precise`: the Rust twin never fuses a multiply-add.

layout(location = 0) in vec3 a_local;
layout(location = 1) in vec3 a_center;
layout(location = 2) in vec2 a_dir_and_scale;
layout(location = 3) in float a_color_value;
// The instance's index in the whole layer: gl_InstanceID restarts at 0 in each batched
// draw, an attribute with divisor 1 honours the draw's base instance.
layout(location = 4) in uint a_instance;
// The glyph's size (world units per glyph unit): placement gives each region its own.
layout(location = 5) in float a_size;

uniform float u_max_length;
uniform vec2 u_range;

out vec3 v_local;
out vec3 v_center;
out vec2 v_dir;
out float v_length;
out float v_color_t;
out float v_size;
out float v_id;

void main()
{
    vec2 d = a_dir_and_scale;
    precise float m = max(abs(d.x), abs(d.y));
    precise vec2 dir = vec2(0.0, 1.0);
    precise float len = 0.0;
    // Zero (or NaN) vector: +y and length 0; the control stage culls the tail. The sum
    // is NaN when a component is, whatever max() did with it.
    precise float any = abs(d.x) + abs(d.y);
    if (any > 0.0 && m > 0.0) {
        precise float ex = d.x / m;
        precise float ey = d.y / m;
        precise float n = sqrt(ex * ex + ey * ey);
        dir = vec2(ex / n, ey / n);
        len = min(m * n, u_max_length);
    }
    // Range::normalize: (v - min) / (max - min), 0.5 for a degenerate range.
    precise float t = 0.5;
    if (u_range.y != u_range.x) {
        t = (a_color_value - u_range.x) / (u_range.y - u_range.x);
    }
    v_local = a_local;
    v_center = a_center;
    v_dir = dir;
    v_length = len;
    v_color_t = t;
    v_size = a_size;
    v_id = float(a_instance + 1u);
    gl_Position = vec4(a_local, 1.0);
}
