//! The arithmetic the glyph stages share, written once per path so that its order of
//! operations is explicit: GLSL's `mat4 * vec4` is left to the compiler, these are not.
//! The GLSL twin is `src/gpu/shaders/glyph_transform.glsl`, spliced into the control
//! and evaluation stages, every intermediate `precise` there so that nothing is fused
//! into an fma (the Rust side never fuses).

use glam::{Mat4, Vec2, Vec3, Vec4};

/// `m * v` as `((c0 * v.x + c1 * v.y) + c2 * v.z) + c3 * v.w`, component by component.
#[must_use]
#[inline]
pub fn mat_vec(m: &Mat4, v: Vec4) -> Vec4 {
    let r = m.x_axis * v.x;
    let r = r + m.y_axis * v.y;
    let r = r + m.z_axis * v.z;
    r + m.w_axis * v.w
}

/// The upper-left 3x3 of `m` times `v`, in the order of [`mat_vec`]; normals go to eye
/// space through it (the view is rigid, so no inverse transpose is needed).
#[must_use]
#[inline]
pub fn mat3_vec(m: &Mat4, v: Vec3) -> Vec3 {
    let r = m.x_axis.truncate() * v.x;
    let r = r + m.y_axis.truncate() * v.y;
    r + m.z_axis.truncate() * v.z
}

/// Local glyph coordinates to world (section 3.3.2 step 2): the tail scaled by 1/2 in x
/// and z and by the glyph's length in y, everything by the glyph size, rotated in the
/// x-y plane so that local +y points along `dir` (unit), translated to the centre.
///
/// The rotation is built from the normalised direction itself, `x' = x*dir.y + y*dir.x`,
/// `y' = y*dir.y - x*dir.x`, `z' = z` (a proper rotation: local x goes to
/// (dir.y, -dir.x), local z stays up), so no angle and no sin/cos are ever computed and an
/// axis-aligned direction maps +y exactly.
#[must_use]
#[inline]
pub fn to_world(p: Vec3, head: bool, length: f32, size: f32, dir: Vec2, center: Vec3) -> Vec3 {
    let q = if head {
        p
    } else {
        Vec3::new(p.x * 0.5, p.y * length, p.z * 0.5)
    };
    let s = q * size;
    Vec3::new(
        center.x + (s.x * dir.y + s.y * dir.x),
        center.y + (s.y * dir.y - s.x * dir.x),
        center.z + s.z,
    )
}

/// [`to_world`]'s rotation alone, for normals: the tail's anisotropic scale leaves the
/// cylinder's radial and axial normals as they are, and the head is scaled uniformly.
#[must_use]
#[inline]
pub fn rotate(n: Vec3, dir: Vec2) -> Vec3 {
    Vec3::new(n.x * dir.y + n.y * dir.x, n.y * dir.y - n.x * dir.x, n.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mat_vec_matches_glam_on_exact_values() {
        let m = Mat4::from_cols_array(&[
            1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0, 15.0, 16.0,
        ]);
        let v = Vec4::new(1.0, -2.0, 0.5, 1.0);
        assert_eq!(mat_vec(&m, v), m * v);
        assert_eq!(
            mat3_vec(&m, v.truncate()),
            (m * v.truncate().extend(0.0)).truncate()
        );
    }

    #[test]
    fn rotation_maps_plus_y_to_axis_directions_exactly() {
        let y = Vec3::Y;
        for (d, want) in [
            (Vec2::X, Vec3::X),
            (Vec2::Y, Vec3::Y),
            (-Vec2::X, -Vec3::X),
            (-Vec2::Y, -Vec3::Y),
        ] {
            assert_eq!(rotate(y, d), want, "{d}");
            assert_eq!(rotate(Vec3::Z, d), Vec3::Z);
            assert_eq!(to_world(y, true, 0.0, 1.0, d, Vec3::ZERO), want);
        }
    }

    #[test]
    fn rotation_is_proper_for_any_direction() {
        let d = Vec2::new(0.6, 0.8);
        let x = rotate(Vec3::X, d);
        let y = rotate(Vec3::Y, d);
        assert!((x.cross(y) - Vec3::Z).length() < 1e-6);
        assert!((y - Vec3::new(0.6, 0.8, 0.0)).length() < 1e-7);
    }
}
