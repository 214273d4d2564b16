//! The camera of a fit: a rotation, a translation and either a scaled orthographic or a
//! perspective projection, straight to the photo's pixels (x right, y down, pixel centres at
//! integers — the point files' convention), with the derivatives the fits need.
//!
//! - **Scaled orthographic**: u = t_x + s·(R x)₀, v = t_y − s·(R x)₁, with s in pixels per
//!   model unit and t in pixels.
//! - **Perspective**: c = R x + t (camera units = model units, the camera looks down −z),
//!   d = −c₂, u = c_x + f·c₀/d, v = c_y − f·c₁/d, with the focal length f in pixels and the
//!   principal point (c_x, c_y).
//!
//! Both are the 3×4 matrix [`FitCamera::matrix`] P with (u, v, 1) ∝ P·(x, 1), and both convert
//! to a [`render::Camera`](crate::render::Camera) that draws the model over the photo
//! ([`FitCamera::render_camera`]). Rotation updates are left-multiplied, R ← exp([δω]×)·R, so
//! ∂(R x)/∂δω = −[R x]×.

use crate::render::camera::Mat3;
use crate::render::{Camera, Pose, Projection};

/// How model points reach the photo (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CameraModel {
    /// s pixels per model unit; the translation is in pixels (t₂ unused).
    Orthographic { scale: f64 },
    /// f pixels, principal point (c_x, c_y) in pixels; the translation in model units.
    Perspective { focal_px: f64, principal: [f64; 2] },
}

/// A fitted camera: rotation, translation and projection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitCamera {
    pub rotation: Mat3,
    pub translation: [f64; 3],
    pub model: CameraModel,
}

/// The parameters a step may change, in this order in Jacobians: δω (3), then the
/// translation's free parts and the scale (orthographic: s, t_x, t_y; perspective: t_x, t_y,
/// t_z — the focal length stays fixed).
pub const POSE_PARAMS: usize = 6;

impl FitCamera {
    /// (u, v) of model point `x`; NaN behind a perspective camera.
    pub fn project(&self, x: [f64; 3]) -> [f64; 2] {
        let y = mat_vec(&self.rotation, x);
        match self.model {
            CameraModel::Orthographic { scale } => [
                self.translation[0] + scale * y[0],
                self.translation[1] - scale * y[1],
            ],
            CameraModel::Perspective {
                focal_px,
                principal,
            } => {
                let c = add(y, self.translation);
                let d = -c[2];
                if d <= 0.0 {
                    return [f64::NAN; 2];
                }
                [
                    principal[0] + focal_px * c[0] / d,
                    principal[1] - focal_px * c[1] / d,
                ]
            }
        }
    }

    /// (u, v) of `x` and ∂(u, v)/∂(pose parameters) (2 × [`POSE_PARAMS`]), plus the 2 × 3
    /// matrix that maps a change of the model point (model units, model frame) to a change
    /// of (u, v): what the shape coefficients' columns are multiplied by.
    pub fn project_with_jacobian(&self, x: [f64; 3]) -> ([f64; 2], [[f64; 6]; 2], [[f64; 3]; 2]) {
        let r = &self.rotation;
        let y = mat_vec(r, x);
        // ∂(u, v)/∂c for the camera-frame point c (c = y for the orthographic camera).
        let (uv, dc, extra): ([f64; 2], [[f64; 3]; 2], [[f64; 3]; 2]) = match self.model {
            CameraModel::Orthographic { scale: s } => (
                [
                    self.translation[0] + s * y[0],
                    self.translation[1] - s * y[1],
                ],
                [[s, 0.0, 0.0], [0.0, -s, 0.0]],
                // ∂/∂(s, t_x, t_y)
                [[y[0], 1.0, 0.0], [-y[1], 0.0, 1.0]],
            ),
            CameraModel::Perspective {
                focal_px: f,
                principal,
            } => {
                let c = add(y, self.translation);
                let d = -c[2];
                let dc = [
                    [f / d, 0.0, f * c[0] / (d * d)],
                    [0.0, -f / d, -f * c[1] / (d * d)],
                ];
                (
                    [principal[0] + f * c[0] / d, principal[1] - f * c[1] / d],
                    dc,
                    // ∂/∂t = ∂/∂c
                    dc,
                )
            }
        };
        // ∂c/∂δω = −[y]×.
        let skew = [[0.0, y[2], -y[1]], [-y[2], 0.0, y[0]], [y[1], -y[0], 0.0]];
        let mut j = [[0.0; 6]; 2];
        for row in 0..2 {
            for k in 0..3 {
                j[row][k] = (0..3).map(|m| dc[row][m] * skew[m][k]).sum();
                j[row][3 + k] = extra[row][k];
            }
        }
        // A model-frame change δx moves c by R δx.
        let mut dx = [[0.0; 3]; 2];
        for row in 0..2 {
            for k in 0..3 {
                dx[row][k] = (0..3).map(|m| dc[row][m] * r[m][k]).sum();
            }
        }
        (uv, j, dx)
    }

    /// This camera after the step `delta` (in the order of [`POSE_PARAMS`]).
    pub fn stepped(&self, delta: &[f64]) -> FitCamera {
        let turn = Pose::from_rotation_vector([delta[0], delta[1], delta[2]]).rotation;
        let rotation = orthonormalized(mat_mul(&turn, &self.rotation));
        let mut t = self.translation;
        let model = match self.model {
            CameraModel::Orthographic { scale } => {
                t[0] += delta[4];
                t[1] += delta[5];
                CameraModel::Orthographic {
                    scale: (scale + delta[3]).max(scale * 0.5),
                }
            }
            m @ CameraModel::Perspective { .. } => {
                for k in 0..3 {
                    t[k] += delta[3 + k];
                }
                m
            }
        };
        FitCamera {
            rotation,
            translation: t,
            model,
        }
    }

    /// P, the 3 × 4 matrix with (u, v, 1) ∝ P · (x, y, z, 1).
    pub fn matrix(&self) -> [[f64; 4]; 3] {
        let r = &self.rotation;
        let t = self.translation;
        match self.model {
            CameraModel::Orthographic { scale: s } => [
                [s * r[0][0], s * r[0][1], s * r[0][2], t[0]],
                [-s * r[1][0], -s * r[1][1], -s * r[1][2], t[1]],
                [0.0, 0.0, 0.0, 1.0],
            ],
            CameraModel::Perspective {
                focal_px: f,
                principal: [cx, cy],
            } => {
                // Rows: f·c₀ − c_x·c₂, −f·c₁ − c_y·c₂, −c₂ (d = −c₂).
                let mut p = [[0.0; 4]; 3];
                for k in 0..4 {
                    let c = |row: usize| if k < 3 { r[row][k] } else { t[row] };
                    p[0][k] = f * c(0) - cx * c(2);
                    p[1][k] = -f * c(1) - cy * c(2);
                    p[2][k] = -c(2);
                }
                p
            }
        }
    }

    /// (yaw, pitch, roll) in degrees with R = R_z(roll)·R_x(pitch)·R_y(yaw), the renderer's
    /// convention ([`Pose::from_euler_deg`]).
    pub fn euler_deg(&self) -> [f64; 3] {
        euler_deg(&self.rotation)
    }

    /// The renderer's camera that draws the model exactly where this camera projects it in a
    /// `width` × `height` image; `depth` is the model's size (for the orthographic camera's
    /// distance, which only orders depths).
    pub fn render_camera(&self, width: usize, height: usize, depth: f64) -> Camera {
        let centre = [0.5 * (width as f64 - 1.0), 0.5 * (height as f64 - 1.0)];
        let pose = Pose {
            rotation: self.rotation,
            ..Pose::default()
        };
        match self.model {
            CameraModel::Orthographic { scale } => {
                let t = [
                    (self.translation[0] - centre[0]) / scale,
                    -(self.translation[1] - centre[1]) / scale,
                    -4.0 * depth.max(1e-9),
                ];
                Camera::new(
                    Projection::Orthographic {
                        pixels_per_unit: scale,
                    },
                    pose.with_translation(t),
                )
            }
            CameraModel::Perspective {
                focal_px,
                principal,
            } => {
                let mut c = Camera::new(
                    Projection::Perspective { focal_px },
                    pose.with_translation(self.translation),
                );
                c.principal_point = Some(principal);
                c
            }
        }
    }

    /// The viewing direction towards the camera at model point `x`, in camera coordinates
    /// (unit; (0, 0, 1) for the orthographic camera).
    pub fn towards_viewer(&self, x: [f64; 3]) -> [f64; 3] {
        match self.model {
            CameraModel::Orthographic { .. } => [0.0, 0.0, 1.0],
            CameraModel::Perspective { .. } => {
                let c = add(mat_vec(&self.rotation, x), self.translation);
                let n = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
                [-c[0] / n, -c[1] / n, -c[2] / n]
            }
        }
    }
}

/// (yaw, pitch, roll) in degrees of R = R_z(roll)·R_x(pitch)·R_y(yaw).
pub fn euler_deg(r: &Mat3) -> [f64; 3] {
    // Row 2 of R is (−cos p · sin y, −sin p, cos p · cos y); column 1 of rows 0, 1 is
    // (−sin r · cos p, cos r · cos p).
    let pitch = (-r[2][1]).clamp(-1.0, 1.0).asin();
    let yaw = (-r[2][0]).atan2(r[2][2]);
    let roll = (-r[0][1]).atan2(r[1][1]);
    [yaw.to_degrees(), pitch.to_degrees(), roll.to_degrees()]
}

pub(crate) fn mat_vec(m: &Mat3, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// The rotation closest to two rows `a`, `b` (any lengths, not parallel): the symmetric
/// orthonormalisation of their directions, and their cross product as the third row.
pub(crate) fn rotation_from_rows(a: [f64; 3], b: [f64; 3]) -> Mat3 {
    use crate::geom::vec3::{cross, normalize};
    let (a, b) = (normalize(a), normalize(b));
    let c = normalize([a[0] + b[0], a[1] + b[1], a[2] + b[2]]);
    let d = normalize([a[0] - b[0], a[1] - b[1], a[2] - b[2]]);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let r0 = [0, 1, 2].map(|k| h * (c[k] + d[k]));
    let r1 = [0, 1, 2].map(|k| h * (c[k] - d[k]));
    [r0, r1, cross(r0, r1)]
}

fn orthonormalized(m: Mat3) -> Mat3 {
    rotation_from_rows(m[0], m[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cameras() -> [FitCamera; 2] {
        let rotation = Pose::from_euler_deg(25.0, -10.0, 5.0).rotation;
        [
            FitCamera {
                rotation,
                translation: [200.0, 150.0, 0.0],
                model: CameraModel::Orthographic { scale: 12.0 },
            },
            FitCamera {
                rotation,
                translation: [1.0, -2.0, -60.0],
                model: CameraModel::Perspective {
                    focal_px: 800.0,
                    principal: [255.5, 200.0],
                },
            },
        ]
    }

    #[test]
    fn euler_angles_round_trip() {
        let r = Pose::from_euler_deg(31.0, -12.0, 4.0).rotation;
        let [y, p, ro] = euler_deg(&r);
        assert!((y - 31.0).abs() < 1e-9 && (p + 12.0).abs() < 1e-9 && (ro - 4.0).abs() < 1e-9);
    }

    #[test]
    fn matrix_agrees_with_projection() {
        let x = [1.5, -2.0, 3.0];
        for cam in cameras() {
            let p = cam.matrix();
            let h: Vec<f64> = (0..3)
                .map(|i| p[i][0] * x[0] + p[i][1] * x[1] + p[i][2] * x[2] + p[i][3])
                .collect();
            let uv = cam.project(x);
            assert!((h[0] / h[2] - uv[0]).abs() < 1e-9 && (h[1] / h[2] - uv[1]).abs() < 1e-9);
        }
    }

    #[test]
    fn render_camera_projects_to_the_same_pixels() {
        let x = [1.5, -2.0, 3.0];
        for cam in cameras() {
            let rc = cam.render_camera(512, 400, 10.0);
            let p = rc.project(x, 512, 400).unwrap();
            let uv = cam.project(x);
            assert!(
                (p[0] - uv[0]).abs() < 1e-9 && (p[1] - uv[1]).abs() < 1e-9,
                "{p:?} {uv:?}"
            );
        }
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let x = [1.5, -2.0, 3.0];
        for cam in cameras() {
            let (uv, j, dx) = cam.project_with_jacobian(x);
            assert_eq!(uv, cam.project(x));
            let h = 1e-6;
            for k in 0..6 {
                let mut d = [0.0; 6];
                d[k] = h;
                let mut e = [0.0; 6];
                e[k] = -h;
                let (a, b) = (cam.stepped(&d).project(x), cam.stepped(&e).project(x));
                for row in 0..2 {
                    let fd = (a[row] - b[row]) / (2.0 * h);
                    assert!(
                        (fd - j[row][k]).abs() < 1e-4 * (1.0 + fd.abs()),
                        "param {k}"
                    );
                }
            }
            for k in 0..3 {
                let (mut a, mut b) = (x, x);
                a[k] += h;
                b[k] -= h;
                let (pa, pb) = (cam.project(a), cam.project(b));
                for row in 0..2 {
                    let fd = (pa[row] - pb[row]) / (2.0 * h);
                    assert!((fd - dx[row][k]).abs() < 1e-5 * (1.0 + fd.abs()));
                }
            }
        }
    }
}
