#version 450 core
// Arrow glyph, vertex stage: the twin of src/glyph/vertex.rs (paper section 3.3.2,
// "Vertex Shader"). Derives the glyph's horizontal direction, tilt and clamped tail
// length from dir_and_scale and normalises the colour value and the certainty; the cube vertex passes through
// untransformed because the later stages work in local coordinates.
// Every intermediate is `precise`: the Rust twin never fuses a multiply-add.

layout(location = 0) in vec3 a_local;
layout(location = 1) in vec3 a_center;
layout(location = 2) in vec3 a_dir_and_scale;
layout(location = 3) in float a_color_value;
// The instance's index in the whole layer: gl_InstanceID restarts at 0 in each batched
// draw, an attribute with divisor 1 honours the draw's base instance.
layout(location = 4) in uint a_instance;
// The glyph's size (world units per glyph unit): placement gives each region its own.
layout(location = 5) in float a_size;
layout(location = 6) in float a_certainty_value;

uniform float u_max_length;
uniform vec2 u_range;
// 0: no uncertainty mapping, 1: opacity, 2: saturation.
uniform int u_uncertainty_mode;
uniform vec2 u_uncertainty_range;

out vec3 v_local;
out vec3 v_center;
out vec2 v_dir;
out vec2 v_tilt;
out float v_length;
out float v_color_t;
out float v_certainty;
out float v_size;
out float v_id;

void main()
{
    vec3 d = a_dir_and_scale;
    precise float m = max(max(abs(d.x), abs(d.y)), abs(d.z));
    precise vec2 dir = vec2(0.0, 1.0);
    precise vec2 tilt = vec2(1.0, 0.0);
    precise float len = 0.0;
    // Zero (or NaN) vector: +y, flat, length 0; the control stage culls the tail. The
    // sum is NaN when a component is, whatever max() did with it.
    precise float any = (abs(d.x) + abs(d.y)) + abs(d.z);
    if (any > 0.0 && m > 0.0) {
        precise float ex = d.x / m;
        precise float ey = d.y / m;
        precise float ez = d.z / m;
        precise float h2 = ex * ex + ey * ey;
        precise float h = sqrt(h2);
        precise float n = sqrt(h2 + ez * ez);
        // A vertical vector keeps +y: its local x then lies along world x.
        if (h > 0.0) {
            dir = vec2(ex / h, ey / h);
        }
        tilt = vec2(h / n, ez / n);
        len = min(m * n, u_max_length);
    }
    // Range::normalize (range_normalize, spliced in from colormap.glsl).
    precise float t = range_normalize(a_color_value, u_range.x, u_range.y);
    // The certainty: its range's normalisation clamped to [0, 1]; 1 without a mapping.
    precise float c = 1.0;
    if (u_uncertainty_mode != 0) {
        c = range_normalize(a_certainty_value, u_uncertainty_range.x, u_uncertainty_range.y);
        c = min(max(c, 0.0), 1.0);
    }
    v_local = a_local;
    v_center = a_center;
    v_dir = dir;
    v_tilt = tilt;
    v_length = len;
    v_color_t = t;
    v_certainty = c;
    v_size = a_size;
    v_id = float(a_instance + 1u);
    gl_Position = vec4(a_local, 1.0);
}
