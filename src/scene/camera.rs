//! The camera: a look-at view and a perspective or orthographic projection, as the
//! matrices both paths use (the CPU computes them once; the GPU path uploads the same
//! values as uniforms, so no matrix arithmetic needs a twin).

use glam::{Mat4, Vec3};
use serde::Deserialize;

/// How the camera projects.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Projection {
    /// A pinhole camera: `fov_y` sets the view, things shrink with distance.
    Perspective,
    /// Parallel rays: `height` sets the view, sizes keep with distance.
    Orthographic,
}

/// `[camera]` of a scene file. Right-handed world, z up by default.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Camera {
    /// Default perspective.
    pub projection: Projection,
    /// Where the camera is (world units).
    pub eye: [f32; 3],
    /// The point it looks at.
    pub target: [f32; 3],
    /// Which way is up on screen.
    pub up: [f32; 3],
    /// Vertical field of view in degrees (perspective).
    pub fov_y: f32,
    /// Height of the view in world units (orthographic).
    pub height: f32,
    /// Near clip distance, > 0.
    pub near: f32,
    /// Far clip distance, > near and finite.
    pub far: f32,
}

impl Default for Camera {
    fn default() -> Camera {
        Camera {
            projection: Projection::Perspective,
            eye: [0.0, -12.0, 14.0],
            target: [0.0, 0.0, 0.0],
            up: [0.0, 0.0, 1.0],
            fov_y: 45.0,
            height: 20.0,
            near: 0.1,
            far: 1000.0,
        }
    }
}

/// What is wrong with a camera; each names the `[camera]` key and the value found.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum CameraError {
    /// `eye` or `target` has a NaN or an infinity.
    #[error("camera.{field}: expected three finite numbers, got {value:?}")]
    NotFinite {
        /// `eye` or `target`.
        field: &'static str,
        /// The point given.
        value: [f32; 3],
    },
    /// The camera looks at its own position: no view direction.
    #[error("camera.target: must differ from eye, both are {eye:?}")]
    TargetAtEye {
        /// The common point.
        eye: [f32; 3],
    },
    /// `up` is not finite, or parallel to the view direction (no roll is defined).
    #[error(
        "camera.up: expected a finite direction not parallel to the view direction, got {up:?}"
    )]
    Up {
        /// The direction given.
        up: [f32; 3],
    },
    /// The clip distances are not `0 < near < far`, both finite.
    #[error("camera.near: expected 0 < near < far, both finite, got near {near}, far {far}")]
    NearFar {
        /// `near` given.
        near: f32,
        /// `far` given.
        far: f32,
    },
    /// A perspective field of view outside (0, 180) degrees.
    #[error("camera.fov_y: expected degrees in (0, 180), got {fov_y}")]
    FovY {
        /// The angle given.
        fov_y: f32,
    },
    /// An orthographic view height that is not positive and finite.
    #[error("camera.height: expected a positive view height, got {height}")]
    Height {
        /// The height given.
        height: f32,
    },
}

impl Camera {
    /// Checks every key's domain, in the order the keys are documented: the first
    /// problem is the one reported.
    pub fn validate(&self) -> Result<(), CameraError> {
        let all_finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
        if !all_finite(&self.eye) {
            return Err(CameraError::NotFinite {
                field: "eye",
                value: self.eye,
            });
        }
        if !all_finite(&self.target) {
            return Err(CameraError::NotFinite {
                field: "target",
                value: self.target,
            });
        }
        if Vec3::from(self.eye) == Vec3::from(self.target) {
            return Err(CameraError::TargetAtEye { eye: self.eye });
        }
        let forward = Vec3::from(self.target) - Vec3::from(self.eye);
        if !all_finite(&self.up) || forward.cross(Vec3::from(self.up)).length_squared() == 0.0 {
            return Err(CameraError::Up { up: self.up });
        }
        if !(self.near > 0.0 && self.near < self.far && self.far.is_finite()) {
            return Err(CameraError::NearFar {
                near: self.near,
                far: self.far,
            });
        }
        match self.projection {
            Projection::Perspective if !(self.fov_y > 0.0 && self.fov_y < 180.0) => {
                Err(CameraError::FovY { fov_y: self.fov_y })
            }
            Projection::Orthographic if !(self.height > 0.0 && self.height.is_finite()) => {
                Err(CameraError::Height {
                    height: self.height,
                })
            }
            _ => Ok(()),
        }
    }

    /// World to eye space: a right-handed look-at from `eye` to `target`.
    pub fn view(&self) -> Mat4 {
        Mat4::look_at_rh(
            Vec3::from(self.eye),
            Vec3::from(self.target),
            Vec3::from(self.up),
        )
    }

    /// GL clip space (NDC z in [-1, 1]).
    pub fn projection(&self, aspect: f32) -> Mat4 {
        match self.projection {
            Projection::Perspective => {
                Mat4::perspective_rh_gl(self.fov_y.to_radians(), aspect, self.near, self.far)
            }
            Projection::Orthographic => {
                let h = self.height * 0.5;
                let w = h * aspect;
                Mat4::orthographic_rh_gl(-w, w, -h, h, self.near, self.far)
            }
        }
    }
}
