//! The glyph's own placement arithmetic, which its control and evaluation stages share:
//! local glyph coordinates to the world and the rotation of normals. The GLSL twin is
//! `src/gpu/shaders/glyph_transform.glsl`, spliced into both stages after
//! `transform.glsl` (the matrix products every program shares, [`crate::stage_math`]),
//! every intermediate `precise` there so that nothing is fused into an fma (the Rust
//! side never fuses).

use glam::{Vec2, Vec3};

/// Local glyph coordinates to world (section 3.3.2 step 2): the tail scaled by 1/2 in x
/// and z and by the glyph's length in y, everything by the glyph size, rotated so that
/// local +y points along the glyph's vector, translated to the centre.
///
/// The rotation is built from the normalised vector itself, so no angle and no sin/cos
/// are ever computed: with `dir` the unit direction of the vector's horizontal part and
/// `tilt = (c, s)` the cosine and sine of its elevation, local x goes to the horizontal
/// `(dir.y, -dir.x, 0)`, local y to `(c·dir.x, c·dir.y, s)` and local z to
/// `(-s·dir.x, -s·dir.y, c)`, a proper rotation. A flat glyph has `tilt = (1, 0)`
/// exactly, which leaves `x' = x·dir.y + y·dir.x`, `y' = y·dir.y - x·dir.x`, `z' = z`
/// bit for bit (the tilt's terms add or subtract a zero), and an axis-aligned direction
/// maps +y exactly.
#[must_use]
#[inline]
pub fn to_world(
    p: Vec3,
    head: bool,
    length: f32,
    size: f32,
    dir: Vec2,
    tilt: Vec2,
    center: Vec3,
) -> Vec3 {
    let q = if head {
        p
    } else {
        Vec3::new(p.x * 0.5, p.y * length, p.z * 0.5)
    };
    center + rotate(q * size, dir, tilt)
}

/// [`to_world`]'s rotation alone, for normals: the tail's anisotropic scale leaves the
/// cylinder's radial and axial normals as they are, and the head is scaled uniformly.
#[must_use]
#[inline]
pub fn rotate(n: Vec3, dir: Vec2, tilt: Vec2) -> Vec3 {
    // A flat glyph (every glyph without a dz channel) takes the planar rotation alone:
    // the same values as the general one, and its arithmetic is a third of it.
    if tilt.y == 0.0 {
        return Vec3::new(n.x * dir.y + n.y * dir.x, n.y * dir.y - n.x * dir.x, n.z);
    }
    tilted(n, dir, tilt)
}

/// [`rotate`] for any tilt.
#[inline]
fn tilted(n: Vec3, dir: Vec2, tilt: Vec2) -> Vec3 {
    let (c, s) = (tilt.x, tilt.y);
    let (yx, yy, yz) = (dir.x * c, dir.y * c, s);
    let (zx, zy, zz) = (-(dir.x * s), -(dir.y * s), c);
    Vec3::new(
        (n.x * dir.y + n.y * yx) + n.z * zx,
        (n.y * yy - n.x * dir.x) + n.z * zy,
        n.z * zz + n.y * yz,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_maps_plus_y_to_axis_directions_exactly() {
        let y = Vec3::Y;
        for (d, want) in [
            (Vec2::X, Vec3::X),
            (Vec2::Y, Vec3::Y),
            (-Vec2::X, -Vec3::X),
            (-Vec2::Y, -Vec3::Y),
        ] {
            assert_eq!(rotate(y, d, FLAT), want, "{d}");
            assert_eq!(rotate(Vec3::Z, d, FLAT), Vec3::Z);
            assert_eq!(to_world(y, true, 0.0, 1.0, d, FLAT, Vec3::ZERO), want);
        }
    }

    const FLAT: Vec2 = Vec2::new(1.0, 0.0);

    #[test]
    fn rotation_is_proper_for_any_direction() {
        let d = Vec2::new(0.6, 0.8);
        let x = rotate(Vec3::X, d, FLAT);
        let y = rotate(Vec3::Y, d, FLAT);
        assert!((x.cross(y) - Vec3::Z).length() < 1e-6);
        assert!((y - Vec3::new(0.6, 0.8, 0.0)).length() < 1e-7);
    }

    #[test]
    fn tilted_rotation_is_proper_and_points_along_the_vector() {
        let v = Vec3::new(3.0, -1.0, 2.0).normalize();
        let h = libm::sqrtf(v.x * v.x + v.y * v.y);
        let (d, t) = (Vec2::new(v.x / h, v.y / h), Vec2::new(h, v.z));
        let [x, y, z] = [Vec3::X, Vec3::Y, Vec3::Z].map(|a| rotate(a, d, t));
        assert!((y - v).length() < 1e-6, "{y} {v}");
        assert!((x.cross(y) - z).length() < 1e-6);
        assert!(x.z == 0.0, "local x stays horizontal");
        for a in [x, y, z] {
            assert!((a.length() - 1.0).abs() < 1e-6);
        }
        // Straight up: +y to +z, local x along world x.
        let up = Vec2::new(0.0, 1.0);
        assert_eq!(rotate(Vec3::Y, Vec2::Y, up), Vec3::Z);
        assert_eq!(rotate(Vec3::X, Vec2::Y, up), Vec3::X);
    }

    #[test]
    fn flat_tilt_gives_the_planar_rotation_bit_for_bit() {
        let mut seed = 0x9e37_79b9_u32;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            (seed as f32 / u32::MAX as f32) * 4.0 - 2.0
        };
        for _ in 0..10_000 {
            let (a, b) = (next(), next());
            let n = libm::sqrtf(a * a + b * b);
            let d = Vec2::new(a / n, b / n);
            let p = Vec3::new(next(), next(), next());
            let planar = Vec3::new(p.x * d.y + p.y * d.x, p.y * d.y - p.x * d.x, p.z);
            assert_eq!(rotate(p, d, FLAT), planar, "{p} {d}");
            // The general rotation gives the same values: the shortcut changes nothing.
            assert_eq!(tilted(p, d, FLAT), planar, "{p} {d}");
        }
    }
}
