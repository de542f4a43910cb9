//! The matrix products every program's stages compute, written once per path so that
//! their order of operations is explicit: GLSL's `mat4 * vec4` is left to the compiler,
//! these are not. The GLSL twin is `src/gpu/shaders/transform.glsl`, spliced into every
//! stage that transforms a point, every intermediate `precise` there so that nothing is
//! fused into an fma (the Rust side never fuses).

use glam::{Mat4, Vec3, Vec4};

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
}
