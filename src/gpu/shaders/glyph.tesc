#version 450 core
// Arrow glyph, tessellation control stage: the twin of src/glyph/control.rs (paper
// section 3.3.2, "Tessellation Control Shader", step 3, Fig. 8). Head or tail and cap
// or side from gl_PrimitiveID % 10; frustum culling by level 0; per-edge levels by
// Cantlay's sphere projection over the LOD factor; a glyph shorter on screen than
// u_point_below px is a point (part 0 alone, made a square by the evaluation stage).
// See control.rs for the reasons.

layout(vertices = 4) out;

uniform mat4 u_view;
uniform mat4 u_proj;
uniform vec2 u_viewport;
uniform float u_lod_factor;
uniform float u_point_below;

in vec3 v_local[];
in vec3 v_center[];
in vec2 v_dir[];
in vec2 v_tilt[];
in float v_length[];
in float v_color_t[];
in float v_certainty[];
in float v_size[];
in float v_id[];

out vec3 c_local[];
out vec3 c_center[];
out vec2 c_dir[];
out vec2 c_tilt[];
out float c_length[];
out float c_color_t[];
out float c_certainty[];
out float c_size[];
out float c_id[];
// For a glyph drawn as a point, the half-diagonal of its diamond in NDC; (0, 0) otherwise.
patch out vec2 p_point;

#ifdef CAPTURE_STAGES
// What this stage hands the primitive generator, per patch (instance * 10 + part):
// outer[0..4], inner[0..2]. Written only by the stage check (dunetess check).
layout(std430, binding = 0) writeonly buffer Levels { float levels[]; };
#endif

const float MAX_LEVEL = 64.0;

// The screen diameter in pixels of the sphere on the segment a-b; false where its centre
// is on or behind the eye plane.
bool screen_px(vec3 a, vec3 b, out float px)
{
    px = 0.0;
    precise vec3 mid = (a + b) * 0.5;
    precise vec3 e = b - a;
    precise float diameter = sqrt((e.x * e.x + e.y * e.y) + e.z * e.z);
    precise vec4 v0 = mat_vec(u_view, vec4(mid, 1.0));
    precise vec4 v1 = vec4(v0.x + diameter, v0.y, v0.z, v0.w);
    precise vec4 c0 = mat_vec(u_proj, v0);
    precise vec4 c1 = mat_vec(u_proj, v1);
    if (!(c0.w > 0.0 && c1.w > 0.0)) {
        return false;
    }
    precise float sx = (c1.x / c1.w - c0.x / c0.w) * (u_viewport.x * 0.5);
    precise float sy = (c1.y / c1.w - c0.y / c0.w) * (u_viewport.y * 0.5);
    precise float d = sqrt(sx * sx + sy * sy);
    px = d;
    return true;
}

float cantlay(vec3 a, vec3 b)
{
    float px;
    if (!screen_px(a, b, px)) {
        return MAX_LEVEL;
    }
    precise float level = px / u_lod_factor;
    return min(max(level, 1.0), MAX_LEVEL);
}

// Sets the levels the primitive generator receives (and records them for the check).
void emit(vec4 outer, vec2 inner)
{
    gl_TessLevelOuter[0] = outer.x;
    gl_TessLevelOuter[1] = outer.y;
    gl_TessLevelOuter[2] = outer.z;
    gl_TessLevelOuter[3] = outer.w;
    gl_TessLevelInner[0] = inner.x;
    gl_TessLevelInner[1] = inner.y;
#ifdef CAPTURE_STAGES
    uint base = ((uint(v_id[0]) - 1u) * 10u + uint(gl_PrimitiveID % 10)) * 6u;
    levels[base + 0u] = outer.x;
    levels[base + 1u] = outer.y;
    levels[base + 2u] = outer.z;
    levels[base + 3u] = outer.w;
    levels[base + 4u] = inner.x;
    levels[base + 5u] = inner.y;
#endif
}

void main()
{
    c_local[gl_InvocationID] = v_local[gl_InvocationID];
    c_center[gl_InvocationID] = v_center[gl_InvocationID];
    c_dir[gl_InvocationID] = v_dir[gl_InvocationID];
    c_tilt[gl_InvocationID] = v_tilt[gl_InvocationID];
    c_length[gl_InvocationID] = v_length[gl_InvocationID];
    c_color_t[gl_InvocationID] = v_color_t[gl_InvocationID];
    c_certainty[gl_InvocationID] = v_certainty[gl_InvocationID];
    c_size[gl_InvocationID] = v_size[gl_InvocationID];
    c_id[gl_InvocationID] = v_id[gl_InvocationID];
    gl_out[gl_InvocationID].gl_Position = gl_in[gl_InvocationID].gl_Position;
    if (gl_InvocationID != 0) {
        return;
    }
    p_point = vec2(0.0);

    int part = gl_PrimitiveID % 10;
    bool head = part < 5;
    bool cap = part == 0 || part == 5;
    float len = v_length[0];
    vec2 dir = v_dir[0];
    vec2 tilt = v_tilt[0];
    vec3 center = v_center[0];
    float size = v_size[0];

    if (u_point_below > 0.0) {
        vec3 tail;
        vec3 tip;
        glyph_ends(len, size, dir, tilt, center, tail, tip);
        float px;
        if (screen_px(tail, tip, px) && px < u_point_below) {
            precise float r = max(px * 0.4, 1.0);
            precise vec3 mid = (tail + tip) * 0.5;
            if (part != 0 || outside_mask(mat_vec(u_proj, mat_vec(u_view, vec4(mid, 1.0)))) != 0u) {
                emit(vec4(0.0), vec2(0.0));
                return;
            }
            p_point = vec2(r * 2.0 / u_viewport.x, r * 2.0 / u_viewport.y);
            emit(vec4(1.0), vec2(1.0));
            return;
        }
    }

    bool culled = !head && !(len > 0.0);
    uint inside = 63u;
    vec3 e[4];
    for (int k = 0; k < 4; k++) {
        vec3 p = v_local[k];
        vec3 w = to_world(p, head, len, size, dir, tilt, center);
        e[k] = to_world(vec3(p.x * 2.0, p.y, p.z * 2.0), head, len, size, dir, tilt, center);
        inside &= outside_mask(mat_vec(u_proj, mat_vec(u_view, vec4(w, 1.0))));
        inside &= outside_mask(mat_vec(u_proj, mat_vec(u_view, vec4(e[k], 1.0))));
    }
    if (culled || inside != 0u) {
        emit(vec4(0.0), vec2(0.0));
        return;
    }
    // GL's quad edges: outer[0] u=0 (p0-p3), outer[1] v=0 (p0-p1), outer[2] u=1 (p1-p2),
    // outer[3] v=1 (p3-p2).
    float l1 = cantlay(e[0], e[1]);
    float l3 = cantlay(e[3], e[2]);
    if (cap) {
        float l0 = cantlay(e[0], e[3]);
        float l2 = cantlay(e[1], e[2]);
        emit(vec4(l0, l1, l2, l3), vec2(max(l1, l3), max(l0, l2)));
    } else {
        // The head's side faces meet at the apex: their v=1 edge collapses to a point
        // once tapered, so subdividing it only makes zero-area triangles.
        float top = head ? 1.0 : l3;
        emit(vec4(1.0, l1, 1.0, top), vec2(max(l1, top), 1.0));
    }
}
