// Which clip planes a clip-space point lies outside of: the twin of
// src/stage_math/clip.rs, spliced into every stage that culls (the glyph control stage,
// the surface's edge pass and control stage through surface_bound.glsl).

// Bits of the clip planes c lies outside of: 1 and 2 for x below -w and above w, 4 and
// 8 for y, 16 and 32 for z.
uint outside_mask(vec4 c)
{
    uint m = 0u;
    if (c.x < -c.w) m |= 1u;
    if (c.x > c.w) m |= 2u;
    if (c.y < -c.w) m |= 4u;
    if (c.y > c.w) m |= 8u;
    if (c.z < -c.w) m |= 16u;
    if (c.z > c.w) m |= 32u;
    return m;
}
