//! Cameras: the pose that takes model coordinates to camera coordinates, and the projection
//! that takes camera coordinates to the image.
//!
//! # Conventions
//! - **Pose** (Blanz & Vetter 1999's rigid transformation with scale): a model point x goes to
//!   camera coordinates x_c = s · R · x + t.
//! - **Camera coordinates** are right-handed: x to the right, y up, and the camera sits at the
//!   origin looking down **−z** (OpenGL's convention). The view depth of a point is
//!   d = −z_c, positive in front of the camera.
//! - **Image coordinates** are pixels, x to the right, **y down**, the centre of the top-left
//!   pixel at (0, 0) (the raster module's convention); the principal point defaults to the
//!   image centre ((w − 1)/2, (h − 1)/2).
//! - **Perspective**: u = c_x + f · x_c / d, v = c_y − f · y_c / d, with the focal length f in
//!   pixels; a vertical field of view φ gives f = (h / 2) / tan(φ / 2).
//! - **Scaled orthographic**: u = c_x + k · x_c, v = c_y − k · y_c, with k pixels per camera
//!   unit (weak perspective when combined with the pose's scale).
//! - **Euler angles** (degrees): R = R_z(roll) · R_x(pitch) · R_y(yaw) — yaw turns the model
//!   about its vertical axis first, then pitch nods it about the horizontal axis, then roll
//!   turns the image about the viewing axis. Positive yaw turns the model's front (+z) towards
//!   +x; positive pitch turns the front up (towards +y); positive roll turns counter-clockwise
//!   as seen by the camera.
//! - A **rotation vector** r is the axis r/|r| and the angle |r| in radians (Rodrigues).

use super::RenderError;

/// A 3 × 3 matrix, row-major: `m[row][column]`.
pub type Mat3 = [[f64; 3]; 3];

const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

pub(crate) fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

#[inline]
pub(crate) fn mat_vec(m: &Mat3, v: [f64; 3]) -> [f64; 3] {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

/// The rigid transformation with scale from model to camera coordinates,
/// x_c = `scale` · `rotation` · x + `translation`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// R, a rotation matrix (row-major). Default: the identity.
    pub rotation: Mat3,
    /// t, in camera units. Default: (0, 0, 0) — note that a perspective camera then sits
    /// inside the model; move the model to negative z (or use [`Camera::framing`]).
    pub translation: [f64; 3],
    /// s > 0, uniform. Default: 1.
    pub scale: f64,
}

impl Default for Pose {
    fn default() -> Self {
        Pose {
            rotation: IDENTITY,
            translation: [0.0; 3],
            scale: 1.0,
        }
    }
}

impl Pose {
    /// The rotation R = R_z(roll) · R_x(pitch) · R_y(yaw) (angles in degrees), no
    /// translation, scale 1.
    ///
    /// ```
    /// use morphkit::render::Pose;
    /// // Yaw 90°: the model's front (+z) turns to +x.
    /// let p = Pose::from_euler_deg(90.0, 0.0, 0.0).rotate([0.0, 0.0, 1.0]);
    /// assert!((p[0] - 1.0).abs() < 1e-12 && p[2].abs() < 1e-12);
    /// ```
    pub fn from_euler_deg(yaw: f64, pitch: f64, roll: f64) -> Pose {
        let (sy, cy) = yaw.to_radians().sin_cos();
        let (sp, cp) = pitch.to_radians().sin_cos();
        let (sr, cr) = roll.to_radians().sin_cos();
        let ry = [[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]];
        // Positive pitch turns +z towards +y.
        let rx = [[1.0, 0.0, 0.0], [0.0, cp, sp], [0.0, -sp, cp]];
        let rz = [[cr, -sr, 0.0], [sr, cr, 0.0], [0.0, 0.0, 1.0]];
        Pose {
            rotation: mat_mul(&rz, &mat_mul(&rx, &ry)),
            ..Pose::default()
        }
    }

    /// The rotation by |r| radians about the axis r (Rodrigues' formula), no translation,
    /// scale 1. The zero vector gives the identity.
    pub fn from_rotation_vector(r: [f64; 3]) -> Pose {
        let angle = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
        if angle == 0.0 {
            return Pose::default();
        }
        let k = r.map(|c| c / angle);
        let (s, c) = angle.sin_cos();
        let t = 1.0 - c;
        let rotation = [
            [
                c + k[0] * k[0] * t,
                k[0] * k[1] * t - k[2] * s,
                k[0] * k[2] * t + k[1] * s,
            ],
            [
                k[1] * k[0] * t + k[2] * s,
                c + k[1] * k[1] * t,
                k[1] * k[2] * t - k[0] * s,
            ],
            [
                k[2] * k[0] * t - k[1] * s,
                k[2] * k[1] * t + k[0] * s,
                c + k[2] * k[2] * t,
            ],
        ];
        Pose {
            rotation,
            ..Pose::default()
        }
    }

    /// This pose with translation `t`.
    pub fn with_translation(self, t: [f64; 3]) -> Pose {
        Pose {
            translation: t,
            ..self
        }
    }

    /// This pose with scale `s`.
    pub fn with_scale(self, s: f64) -> Pose {
        Pose { scale: s, ..self }
    }

    /// R · v (a direction: no scale, no translation).
    pub fn rotate(&self, v: [f64; 3]) -> [f64; 3] {
        mat_vec(&self.rotation, v)
    }

    /// s · R · x + t.
    #[inline]
    pub fn transform_point(&self, x: [f64; 3]) -> [f64; 3] {
        let r = mat_vec(&self.rotation, x);
        [
            self.scale * r[0] + self.translation[0],
            self.scale * r[1] + self.translation[1],
            self.scale * r[2] + self.translation[2],
        ]
    }

    fn validate(&self) -> Result<(), RenderError> {
        let bad = |m: &str| Err(RenderError::Camera(m.to_string()));
        if !(self.scale.is_finite() && self.scale > 0.0) {
            return bad(&format!("pose scale {} must be finite and > 0", self.scale));
        }
        if self.translation.iter().any(|v| !v.is_finite()) {
            return bad(&format!(
                "pose translation {:?} is not finite",
                self.translation
            ));
        }
        // Orthonormal with determinant +1, to within rounding of user-built matrices.
        let r = &self.rotation;
        let mut worst: f64 = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                let dot: f64 = (0..3).map(|k| r[i][k] * r[j][k]).sum();
                worst = worst.max((dot - f64::from(u8::from(i == j))).abs());
            }
        }
        let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
            - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
            + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
        if worst.is_nan() || worst > 1e-6 || det < 0.0 {
            return bad("pose rotation is not a rotation matrix (orthonormal, det +1)");
        }
        Ok(())
    }
}

/// How camera coordinates map to the image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Pinhole camera with focal length f in pixels.
    Perspective { focal_px: f64 },
    /// Pinhole camera with a vertical field of view in degrees (0 < φ < 180); f =
    /// (h / 2) / tan(φ / 2) for an image h pixels high.
    PerspectiveFov { fov_y_deg: f64 },
    /// Scaled orthographic: k pixels per camera unit.
    Orthographic { pixels_per_unit: f64 },
}

/// A projection and a pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub projection: Projection,
    pub pose: Pose,
    /// (c_x, c_y) in pixels. Default (`None`): the image centre ((w − 1)/2, (h − 1)/2).
    pub principal_point: Option<[f64; 2]>,
    /// Perspective only: points with view depth d below this (camera units) are behind the
    /// near plane; a triangle with such a vertex is dropped (not clipped). Default: 1e-6.
    pub near: f64,
}

impl Camera {
    /// A camera with this projection and pose, principal point at the image centre.
    pub fn new(projection: Projection, pose: Pose) -> Camera {
        Camera {
            projection,
            pose,
            principal_point: None,
            near: 1e-6,
        }
    }

    /// A camera whose pose turns the model by `rotation` about the centre of its bounding box
    /// and places it so that its bounding sphere fills `fill` (e.g. 0.9) of the smaller image
    /// side, centred. `projection` gives the kind of camera: for perspective ones the focal
    /// length or field of view is kept and the model moved away from the camera; for
    /// orthographic ones the model is put at distance 2·radius and `pixels_per_unit` is set.
    /// With no finite position, the model is taken as a unit sphere at the origin.
    ///
    /// ```
    /// use morphkit::render::{Camera, Pose, Projection};
    /// let square = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]];
    /// let cam = Camera::framing(&square, Pose::default(), Projection::PerspectiveFov { fov_y_deg: 30.0 }, 256, 256, 0.9);
    /// assert!(cam.pose.translation[2] < 0.0); // the model is in front of the camera
    /// ```
    pub fn framing(
        positions: &[[f64; 3]],
        rotation: Pose,
        projection: Projection,
        width: usize,
        height: usize,
        fill: f64,
    ) -> Camera {
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in positions.iter().filter(|p| p.iter().all(|c| c.is_finite())) {
            for c in 0..3 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
        let (centre, radius) = if lo[0] <= hi[0] {
            let centre = [0, 1, 2].map(|c| 0.5 * (lo[c] + hi[c]));
            let r = positions
                .iter()
                .filter(|p| p.iter().all(|c| c.is_finite()))
                .map(|p| (0..3).map(|c| (p[c] - centre[c]).powi(2)).sum::<f64>())
                .fold(0.0, f64::max)
                .sqrt();
            (centre, if r > 0.0 { r } else { 1.0 })
        } else {
            ([0.0; 3], 1.0)
        };
        let s = rotation.scale;
        let radius = radius * s;
        let rc = rotation.rotate(centre).map(|v| v * s);
        let half = 0.5 * width.min(height).max(1) as f64 * fill.clamp(1e-3, 1.0);
        let (projection, distance) = match projection {
            Projection::Orthographic { .. } => (
                Projection::Orthographic {
                    pixels_per_unit: half / radius,
                },
                2.0 * radius,
            ),
            p => {
                let f = match p {
                    Projection::Perspective { focal_px } => focal_px,
                    Projection::PerspectiveFov { fov_y_deg } => {
                        0.5 * height as f64 / (0.5 * fov_y_deg.to_radians()).tan()
                    }
                    Projection::Orthographic { .. } => unreachable!(),
                };
                // The sphere's silhouette has half-angle asin(r / d); it must subtend ≤ half px.
                let tan = half / f;
                let sin = tan / (1.0 + tan * tan).sqrt();
                (p, radius / sin)
            }
        };
        let pose = Pose {
            translation: [-rc[0], -rc[1], -rc[2] - distance],
            ..rotation
        };
        Camera::new(projection, pose)
    }

    /// The focal length in pixels for an image `height` pixels high (`None` for orthographic
    /// cameras).
    pub fn focal_px(&self, height: usize) -> Option<f64> {
        match self.projection {
            Projection::Perspective { focal_px } => Some(focal_px),
            Projection::PerspectiveFov { fov_y_deg } => {
                Some(0.5 * height as f64 / (0.5 * fov_y_deg.to_radians()).tan())
            }
            Projection::Orthographic { .. } => None,
        }
    }

    /// Where model point `x` lands in a `width` × `height` image: pixel coordinates and the
    /// depth in front of the camera; `None` behind the near plane (or for an invalid
    /// camera). For drawing overlays (points, lines) over a rendered image.
    pub fn project(&self, x: [f64; 3], width: usize, height: usize) -> Option<[f64; 3]> {
        let p = self
            .projector(width, height, 1)
            .ok()?
            .project(self.pose.transform_point(x));
        p[0].is_finite().then_some(p)
    }

    /// The projection for a `width` × `height` image rendered with `supersample`² samples per
    /// pixel: image coordinates of the supersampled grid, u_ss = (u + ½)·n − ½.
    pub(crate) fn projector(
        &self,
        width: usize,
        height: usize,
        supersample: usize,
    ) -> Result<Projector, RenderError> {
        self.pose.validate()?;
        let bad = |m: String| Err(RenderError::Camera(m));
        let (orthographic, f) = match self.projection {
            Projection::Orthographic { pixels_per_unit } => (true, pixels_per_unit),
            Projection::PerspectiveFov { fov_y_deg } => {
                if !(fov_y_deg > 0.0 && fov_y_deg < 180.0) {
                    return bad(format!(
                        "field of view {fov_y_deg}° must be between 0 and 180"
                    ));
                }
                (false, self.focal_px(height).unwrap())
            }
            Projection::Perspective { focal_px } => (false, focal_px),
        };
        if !(f.is_finite() && f > 0.0) {
            return bad(format!(
                "{} {f} must be finite and > 0",
                if orthographic {
                    "pixels per unit"
                } else {
                    "focal length (px)"
                }
            ));
        }
        let [cx, cy] = self
            .principal_point
            .unwrap_or([0.5 * (width as f64 - 1.0), 0.5 * (height as f64 - 1.0)]);
        if !(cx.is_finite() && cy.is_finite()) {
            return bad(format!("principal point ({cx}, {cy}) is not finite"));
        }
        let near_ok = self.near.is_finite() && self.near > 0.0;
        if !orthographic && !near_ok {
            return bad(format!("near plane {} must be finite and > 0", self.near));
        }
        let n = supersample as f64;
        Ok(Projector {
            orthographic,
            f: f * n,
            cx: (cx + 0.5) * n - 0.5,
            cy: (cy + 0.5) * n - 0.5,
            near: self.near,
        })
    }
}

/// A resolved projection (camera coordinates → pixel coordinates of one grid).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Projector {
    pub orthographic: bool,
    pub f: f64,
    pub cx: f64,
    pub cy: f64,
    pub near: f64,
}

impl Projector {
    /// (u, v, d) of camera-space point `p`; u = NaN when the point is behind the near plane
    /// of a perspective camera.
    #[inline]
    pub fn project(&self, p: [f64; 3]) -> [f64; 3] {
        let d = -p[2];
        if self.orthographic {
            [self.cx + self.f * p[0], self.cy - self.f * p[1], d]
        } else if d >= self.near {
            let k = self.f / d;
            [self.cx + k * p[0], self.cy - k * p[1], d]
        } else {
            [f64::NAN, f64::NAN, d]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12)
    }

    #[test]
    fn euler_angles_turn_the_stated_ways() {
        let front = [0.0, 0.0, 1.0];
        assert!(close(
            Pose::from_euler_deg(0.0, 90.0, 0.0).rotate(front),
            [0.0, 1.0, 0.0]
        ));
        assert!(close(
            Pose::from_euler_deg(0.0, 0.0, 90.0).rotate([1.0, 0.0, 0.0]),
            [0.0, 1.0, 0.0]
        ));
        // Yaw first, then pitch: the front goes to +x and stays there under pitch.
        assert!(close(
            Pose::from_euler_deg(90.0, 45.0, 0.0).rotate(front),
            [1.0, 0.0, 0.0]
        ));
    }

    #[test]
    fn rotation_vector_matches_euler_angles() {
        let a = Pose::from_rotation_vector([0.0, 0.3_f64.to_radians() * 100.0, 0.0]);
        let b = Pose::from_euler_deg(30.0, 0.0, 0.0);
        for i in 0..3 {
            assert!(close(a.rotation[i], b.rotation[i]));
        }
        assert_eq!(Pose::from_rotation_vector([0.0; 3]), Pose::default());
    }

    #[test]
    fn perspective_projection_of_a_known_point() {
        let cam = Camera::new(
            Projection::PerspectiveFov { fov_y_deg: 90.0 },
            Pose::default(),
        );
        let p = cam.projector(101, 101, 1).unwrap();
        // f = 50.5 / tan 45° = 50.5; a point at 45° up lands on the top border (y = −0.5).
        let [u, v, d] = p.project([0.0, 2.0, -2.0]);
        assert!((u - 50.0).abs() < 1e-12 && (v + 0.5).abs() < 1e-12 && d == 2.0);
        assert!(p.project([0.0, 0.0, 1.0])[0].is_nan());
    }

    #[test]
    fn bad_cameras_are_errors() {
        let mk = |projection| Camera::new(projection, Pose::default());
        for c in [
            mk(Projection::Perspective { focal_px: 0.0 }),
            mk(Projection::PerspectiveFov { fov_y_deg: 180.0 }),
            mk(Projection::Orthographic {
                pixels_per_unit: f64::NAN,
            }),
            Camera::new(
                Projection::Orthographic {
                    pixels_per_unit: 1.0,
                },
                Pose::default().with_scale(-1.0),
            ),
        ] {
            assert!(matches!(c.projector(8, 8, 1), Err(RenderError::Camera(_))));
        }
    }

    #[test]
    fn framing_centres_the_model() {
        let pts = [[10.0, 0.0, 0.0], [12.0, 2.0, 0.0], [10.0, 2.0, 1.0]];
        for proj in [
            Projection::PerspectiveFov { fov_y_deg: 40.0 },
            Projection::Orthographic {
                pixels_per_unit: 1.0,
            },
        ] {
            let cam = Camera::framing(&pts, Pose::default(), proj, 64, 32, 0.9);
            let p = cam.projector(64, 32, 1).unwrap();
            let c = p.project(cam.pose.transform_point([11.0, 1.0, 0.5]));
            assert!((c[0] - 31.5).abs() < 1e-9 && (c[1] - 15.5).abs() < 1e-9);
            assert!(c[2] > 0.0);
        }
    }
}
