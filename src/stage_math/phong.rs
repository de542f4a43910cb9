//! The head-light Phong term every program shades with. With the light at the eye, the
//! view vector equals the light vector, so the reflection term is `R·V = 2 (N·L)² - 1`
//! and the specular power is taken by repeated squaring: no `pow`, hence no
//! transcendental on either path. The GLSL twin is `src/gpu/shaders/phong.glsl`, spliced
//! into every fragment stage that shades.

/// Light reaching every surface.
pub const AMBIENT: f32 = 0.3;
/// Weight of the Lambert term.
pub const DIFFUSE: f32 = 0.7;
/// Weight of the white highlight.
pub const SPECULAR: f32 = 0.25;
/// The Phong exponent, 16 = four squarings.
pub const SHININESS: u32 = 16;

/// The head-light Phong term shared by every program (`phong.glsl`'s `phong`): `eye` is
/// the fragment's eye-space position, `normal` its interpolated eye-space normal (any
/// length), `base` the diffuse colour. Returns RGB clamped to [0, 1].
#[must_use]
pub fn phong(eye: [f32; 3], normal: [f32; 3], base: [f32; 3]) -> [f32; 3] {
    let [ex, ey, ez] = eye;
    let [nx, ny, nz] = normal;
    let nn = libm::sqrtf((nx * nx + ny * ny) + nz * nz);
    let ll = libm::sqrtf((ex * ex + ey * ey) + ez * ez);
    let nl = if nn > 0.0 && ll > 0.0 {
        let (nx, ny, nz) = (nx / nn, ny / nn, nz / nn);
        let (lx, ly, lz) = (-ex / ll, -ey / ll, -ez / ll);
        ((nx * lx + ny * ly) + nz * lz).max(0.0)
    } else {
        0.0
    };
    let rv = ((2.0 * nl) * nl - 1.0).max(0.0);
    let s2 = rv * rv;
    let s4 = s2 * s2;
    let s8 = s4 * s4;
    let s16 = s8 * s8;
    let light = AMBIENT + DIFFUSE * nl;
    let spec = SPECULAR * s16;
    base.map(|b| (b * light + spec).clamp(0.0, 1.0))
}
