// The glyph's own placement arithmetic, which its control and evaluation stages share:
// the twin of src/glyph/transform.rs, spliced after transform.glsl (the matrix products
// every program shares). Every intermediate `precise` so that nothing is contracted into
// an fma (the Rust side never fuses).

// to_world's rotation alone, for normals: local x to (dir.y, -dir.x, 0), local y to
// (c dir.x, c dir.y, s), local z to (-s dir.x, -s dir.y, c), with tilt = (c, s) the
// cosine and sine of the elevation. A flat glyph's tilt is (1, 0) exactly.
vec3 rotate(vec3 n, vec2 dir, vec2 tilt)
{
    // A flat glyph takes the planar rotation alone, as the Rust twin does.
    if (tilt.y == 0.0) {
        precise vec3 p = vec3(n.x * dir.y + n.y * dir.x, n.y * dir.y - n.x * dir.x, n.z);
        return p;
    }
    precise float c = tilt.x;
    precise float s = tilt.y;
    precise float yx = dir.x * c;
    precise float yy = dir.y * c;
    precise float zx = -(dir.x * s);
    precise float zy = -(dir.y * s);
    precise vec3 r = vec3((n.x * dir.y + n.y * yx) + n.z * zx,
                          (n.y * yy - n.x * dir.x) + n.z * zy,
                          n.z * c + n.y * s);
    return r;
}

// Local glyph coordinates to world: the tail scaled by 1/2 in x and z and by its length
// in y, everything by the glyph size, rotated so that local +y points along the glyph's
// vector, translated to the centre.
vec3 to_world(vec3 p, bool head, float len, float size, vec2 dir, vec2 tilt, vec3 center)
{
    precise vec3 q = head ? p : vec3(p.x * 0.5, p.y * len, p.z * 0.5);
    precise vec3 s = q * size;
    precise vec3 w = center + rotate(s, dir, tilt);
    return w;
}

// The glyph's two ends in the world: the tail's end and the head's tip.
void glyph_ends(float len, float size, vec2 dir, vec2 tilt, vec3 center, out vec3 tail, out vec3 tip)
{
    tail = to_world(vec3(0.0, -1.0, 0.0), false, len, size, dir, tilt, center);
    tip = to_world(vec3(0.0, 1.0, 0.0), true, len, size, dir, tilt, center);
}
