//! Which clip planes a clip-space point lies outside of: the test every program's culling
//! is built from (a patch, an edge or a box is culled when all its corners share a bit).
//! The GLSL twin is `src/gpu/shaders/clip.glsl`, spliced into every stage that culls.

use glam::Vec4;

/// Bits of the clip planes `c` lies outside of: 1 and 2 for x below -w and above w, 4
/// and 8 for y, 16 and 32 for z.
#[must_use]
#[inline]
pub fn outside_mask(c: Vec4) -> u32 {
    let mut m = 0;
    if c.x < -c.w {
        m |= 1;
    }
    if c.x > c.w {
        m |= 2;
    }
    if c.y < -c.w {
        m |= 4;
    }
    if c.y > c.w {
        m |= 8;
    }
    if c.z < -c.w {
        m |= 16;
    }
    if c.z > c.w {
        m |= 32;
    }
    m
}
