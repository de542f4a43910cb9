//! What a node's match says of its own precision: the error ellipse of its 2 x 2
//! covariance, and the component of the displacement along the ellipse's minor axis,
//! the direction the window's texture pins.
//!
//! Why the component: straight dune crests pin a match across them and leave it free
//! along them. The full vector of such a node is mostly noise along the crests, but its
//! projection on the across-crest direction is measured as well as anywhere, and it is
//! the migration a geologist reads; so such a node keeps that component instead of
//! being thrown away.

/// The error ellipse of a covariance `[xx, xy, yy]` (px^2, x along columns, y down the
/// rows).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Ellipse {
    /// Standard deviation along the major axis, px.
    pub major: f64,
    /// Standard deviation along the minor axis, px.
    pub minor: f64,
    /// The minor axis as a unit vector in pixel axes, pointing to the right half plane
    /// (x > 0, or straight down the rows when vertical), so that the sign of a
    /// component along it is the same from node to node.
    pub normal: [f64; 2],
}

/// The eigen-decomposition of a symmetric 2 x 2 matrix `[xx, xy, yy]`: the larger
/// eigenvalue, the smaller, and the angle of the larger one's eigenvector from the x
/// axis (the smaller one's is a right angle further).
pub(crate) fn eigen(m: [f64; 3]) -> (f64, f64, f64) {
    let [a, b, c] = m;
    let mean = 0.5 * (a + c);
    let half = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    (mean + half, mean - half, 0.5 * libm::atan2(2.0 * b, a - c))
}

/// The symmetric 2 x 2 matrix `[xx, xy, yy]` with eigenvalue `l1` along the angle
/// `theta` from the x axis and `l2` across it.
pub(crate) fn compose(l1: f64, l2: f64, theta: f64) -> [f64; 3] {
    let (c, s) = (libm::cos(theta), libm::sin(theta));
    [
        l1 * c * c + l2 * s * s,
        (l1 - l2) * c * s,
        l1 * s * s + l2 * c * c,
    ]
}

impl Ellipse {
    /// The ellipse of `cov`.
    pub fn of(cov: [f64; 3]) -> Ellipse {
        let (l1, l2, major) = eigen(cov);
        let l2 = l2.max(0.0);
        // The minor axis: the eigenvector of the smaller eigenvalue.
        let theta = major + std::f64::consts::FRAC_PI_2;
        let (mut nx, mut ny) = (libm::cos(theta), libm::sin(theta));
        if nx < 0.0 || (nx == 0.0 && ny < 0.0) {
            (nx, ny) = (-nx, -ny);
        }
        Ellipse {
            major: l1.sqrt(),
            minor: l2.sqrt(),
            normal: [nx, ny],
        }
    }

    /// The component of `d` (px) along the minor axis.
    pub fn across(&self, d: [f64; 2]) -> f64 {
        d[0] * self.normal[0] + d[1] * self.normal[1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ellipse_of_a_rotated_covariance_has_its_axes_and_its_minor_direction() {
        // Standard deviations 2 and 0.5 px, the major axis at 30 degrees from the x
        // axis.
        let t = 30f64.to_radians();
        let (c, s) = (t.cos(), t.sin());
        let (l1, l2) = (4.0, 0.25);
        let cov = [
            l1 * c * c + l2 * s * s,
            (l1 - l2) * c * s,
            l1 * s * s + l2 * c * c,
        ];
        let e = Ellipse::of(cov);
        assert!((e.major - 2.0).abs() < 1e-12 && (e.minor - 0.5).abs() < 1e-12);
        // The minor axis is perpendicular to (c, s) and points right.
        let [nx, ny] = e.normal;
        assert!((nx * c + ny * s).abs() < 1e-12 && nx > 0.0);
        assert!((e.across([c, s])).abs() < 1e-12);
        assert!((e.across([nx, ny]) - 1.0).abs() < 1e-12);
        // A diagonal covariance: the minor axis is the axis of the smaller variance.
        let right = Ellipse::of([0.01, 0.0, 1.0]).normal;
        assert!((right[0] - 1.0).abs() < 1e-12 && right[1].abs() < 1e-12);
        let down = Ellipse::of([1.0, 0.0, 0.01]).normal;
        assert!(down[0].abs() < 1e-12 && (down[1].abs() - 1.0).abs() < 1e-12);
    }
}
