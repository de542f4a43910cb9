#version 450 core
// Arrow glyph, tessellation control stage: the twin of src/glyph/control.rs (paper
// section 3.3.2, "Tessellation Control Shader", step 3, Fig. 8). Head or tail and cap
// or side from gl_PrimitiveID % 10; frustum culling by level 0; per-edge levels by
// Cantlay's sphere projection over the LOD factor. See control.rs for the reasons.

layout(vertices = 4) out;

uniform mat4 u_view;
uniform mat4 u_proj;
uniform vec2 u_viewport;
uniform float u_lod_factor;
uniform float u_size;

in vec3 v_local[];
in vec3 v_center[];
in vec2 v_dir[];
in float v_length[];
in float v_color_t[];

out vec3 c_local[];
out vec3 c_center[];
out vec2 c_dir[];
out float c_length[];
out float c_color_t[];

const float MAX_LEVEL = 64.0;

int outside_mask(vec4 c)
{
    int m = 0;
    if (c.x < -c.w) m |= 1;
    if (c.x > c.w) m |= 2;
    if (c.y < -c.w) m |= 4;
    if (c.y > c.w) m |= 8;
    if (c.z < -c.w) m |= 16;
    if (c.z > c.w) m |= 32;
    return m;
}

float cantlay(vec3 a, vec3 b)
{
    precise vec3 mid = (a + b) * 0.5;
    precise vec3 e = b - a;
    precise float diameter = sqrt((e.x * e.x + e.y * e.y) + e.z * e.z);
    precise vec4 v0 = mat_vec(u_view, vec4(mid, 1.0));
    precise vec4 v1 = vec4(v0.x + diameter, v0.y, v0.z, v0.w);
    precise vec4 c0 = mat_vec(u_proj, v0);
    precise vec4 c1 = mat_vec(u_proj, v1);
    if (!(c0.w > 0.0 && c1.w > 0.0)) {
        return MAX_LEVEL;
    }
    precise float sx = (c1.x / c1.w - c0.x / c0.w) * (u_viewport.x * 0.5);
    precise float sy = (c1.y / c1.w - c0.y / c0.w) * (u_viewport.y * 0.5);
    precise float px = sqrt(sx * sx + sy * sy);
    precise float level = px / u_lod_factor;
    return min(max(level, 1.0), MAX_LEVEL);
}

void main()
{
    c_local[gl_InvocationID] = v_local[gl_InvocationID];
    c_center[gl_InvocationID] = v_center[gl_InvocationID];
    c_dir[gl_InvocationID] = v_dir[gl_InvocationID];
    c_length[gl_InvocationID] = v_length[gl_InvocationID];
    c_color_t[gl_InvocationID] = v_color_t[gl_InvocationID];
    gl_out[gl_InvocationID].gl_Position = gl_in[gl_InvocationID].gl_Position;
    if (gl_InvocationID != 0) {
        return;
    }

    int part = gl_PrimitiveID % 10;
    bool head = part < 5;
    bool cap = part == 0 || part == 5;
    float len = v_length[0];
    vec2 dir = v_dir[0];
    vec3 center = v_center[0];

    bool culled = !head && !(len > 0.0);
    int inside = 63;
    vec3 e[4];
    for (int k = 0; k < 4; k++) {
        vec3 p = v_local[k];
        vec3 w = to_world(p, head, len, u_size, dir, center);
        e[k] = to_world(vec3(p.x * 2.0, p.y, p.z * 2.0), head, len, u_size, dir, center);
        inside &= outside_mask(mat_vec(u_proj, mat_vec(u_view, vec4(w, 1.0))));
        inside &= outside_mask(mat_vec(u_proj, mat_vec(u_view, vec4(e[k], 1.0))));
    }
    if (culled || inside != 0) {
        gl_TessLevelOuter[0] = 0.0;
        gl_TessLevelOuter[1] = 0.0;
        gl_TessLevelOuter[2] = 0.0;
        gl_TessLevelOuter[3] = 0.0;
        gl_TessLevelInner[0] = 0.0;
        gl_TessLevelInner[1] = 0.0;
        return;
    }
    // GL's quad edges: outer[0] u=0 (p0-p3), outer[1] v=0 (p0-p1), outer[2] u=1 (p1-p2),
    // outer[3] v=1 (p3-p2).
    float l1 = cantlay(e[0], e[1]);
    float l3 = cantlay(e[3], e[2]);
    if (cap) {
        float l0 = cantlay(e[0], e[3]);
        float l2 = cantlay(e[1], e[2]);
        gl_TessLevelOuter[0] = l0;
        gl_TessLevelOuter[1] = l1;
        gl_TessLevelOuter[2] = l2;
        gl_TessLevelOuter[3] = l3;
        gl_TessLevelInner[0] = max(l1, l3);
        gl_TessLevelInner[1] = max(l0, l2);
    } else {
        // The head's side faces meet at the apex: their v=1 edge collapses to a point
        // once tapered, so subdividing it only makes zero-area triangles.
        float top = head ? 1.0 : l3;
        gl_TessLevelOuter[0] = 1.0;
        gl_TessLevelOuter[1] = l1;
        gl_TessLevelOuter[2] = 1.0;
        gl_TessLevelOuter[3] = top;
        gl_TessLevelInner[0] = max(l1, top);
        gl_TessLevelInner[1] = 1.0;
    }
}
