#version 450 core
// Arrow glyph, tessellation evaluation stage: the twin of src/glyph/evaluate.rs (paper
// section 3.3.2, "Tessellation Evaluation Shader", steps 4-5). Bilinear interpolation,
// projection onto the unit circle in x-z, cap blend with alpha = max(|2u-1|, |2v-1|),
// head taper by (1 - y), exact cone normal (x/r, 1, z/r)/sqrt(2); then the instance
// transform and the camera. A glyph the control stage made a point is a diamond facing
// the camera at the glyph's midpoint instead.

layout(quads, equal_spacing, ccw) in;

uniform mat4 u_view;
uniform mat4 u_proj;

in vec3 c_local[];
in vec3 c_center[];
in vec2 c_dir[];
in vec2 c_tilt[];
in float c_length[];
in float c_color_t[];
in float c_certainty[];
in float c_size[];
in float c_id[];
patch in vec2 p_point;

out vec3 e_eye;
out vec3 e_normal;
out float e_color_t;
out float e_certainty;
out float e_id;

#ifdef CAPTURE_STAGES
// For the stage check: where the primitive generator put this vertex, and its patch
// (instance * 10 + part), so that the CPU twin can be evaluated at the same point.
out vec2 e_tess_coord;
flat out uint e_patch;
#endif

const float CONE_NORMAL = 0.70710677;

void main()
{
    int part = gl_PrimitiveID % 10;
    bool head = part < 5;
    bool cap = part == 0 || part == 5;
    float u = gl_TessCoord.x;
    float v = gl_TessCoord.y;

    if (p_point.x > 0.0) {
        vec3 tail;
        vec3 tip;
        glyph_ends(c_length[0], c_size[0], c_dir[0], c_tilt[0], c_center[0], tail, tip);
        precise vec3 mid = (tail + tip) * 0.5;
        precise vec4 peye = mat_vec(u_view, vec4(mid, 1.0));
        precise vec4 c = mat_vec(u_proj, peye);
        precise float x = c.x + ((u - v) * p_point.x) * c.w;
        precise float y = c.y + (((u + v) - 1.0) * p_point.y) * c.w;
        e_eye = peye.xyz;
        precise vec3 top = rotate(vec3(0.0, 0.0, 1.0), c_dir[0], c_tilt[0]);
        e_normal = mat3_vec(u_view, top);
        e_color_t = c_color_t[0];
        e_certainty = c_certainty[0];
        e_id = c_id[0];
#ifdef CAPTURE_STAGES
        e_tess_coord = vec2(u, v);
        e_patch = (uint(c_id[0]) - 1u) * 10u + uint(part);
#endif
        gl_Position = vec4(x, y, c.z, c.w);
        return;
    }

    precise vec3 a = c_local[0] + (c_local[1] - c_local[0]) * u;
    precise vec3 b = c_local[3] + (c_local[2] - c_local[3]) * u;
    precise vec3 p = a + (b - a) * v;

    precise float r = sqrt(p.x * p.x + p.z * p.z);
    // Only a cap's centre has r = 0, and there alpha = 0 takes the interpolated point.
    precise vec3 proj = p;
    if (r > 0.0) {
        proj = vec3(p.x / r, p.y, p.z / r);
    }
    precise vec3 local;
    precise vec3 n;
    if (cap) {
        precise float alpha = max(abs(2.0 * u - 1.0), abs(2.0 * v - 1.0));
        precise float beta = 1.0 - alpha;
        local = vec3(p.x * beta + proj.x * alpha, p.y, p.z * beta + proj.z * alpha);
        n = vec3(0.0, -1.0, 0.0);
    } else if (head) {
        precise float taper = 1.0 - p.y;
        local = vec3(proj.x * taper, p.y, proj.z * taper);
        n = vec3(proj.x * CONE_NORMAL, CONE_NORMAL, proj.z * CONE_NORMAL);
    } else {
        local = proj;
        n = vec3(proj.x, 0.0, proj.z);
    }

    precise vec3 world = to_world(local, head, c_length[0], c_size[0], c_dir[0], c_tilt[0], c_center[0]);
    precise vec3 nw = rotate(n, c_dir[0], c_tilt[0]);
    precise vec4 eye = mat_vec(u_view, vec4(world, 1.0));
    precise vec3 ne = mat3_vec(u_view, nw);
    e_eye = eye.xyz;
    e_normal = ne;
    e_color_t = c_color_t[0];
    e_certainty = c_certainty[0];
    e_id = c_id[0];
#ifdef CAPTURE_STAGES
    e_tess_coord = vec2(u, v);
    e_patch = (uint(c_id[0]) - 1u) * 10u + uint(part);
#endif
    gl_Position = mat_vec(u_proj, eye);
}
