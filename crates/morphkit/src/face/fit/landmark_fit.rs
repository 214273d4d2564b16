//! Stage 1 of a fit: camera and shape from 2D landmarks.
//!
//! Minimises, over one camera per view and shared shape (and expression) coefficients,
//!
//! E = Σ_views Σ_l ‖P_v(S_l(α, γ)) − y_l‖² / σ_v² + W·(‖α‖² + ‖γ‖²),
//!
//! the negative log-posterior of Gaussian landmark noise σ_v (pixels) under the model's prior
//! (coefficients are in standard deviations; W = 1 is the Bayesian weight). S_l is the model
//! vertex of landmark l; contour landmarks are re-assigned to the fitted silhouette every
//! round ([`super::contour`]).
//!
//! 1. **Camera from 2D–3D correspondences**: the affine camera by linear least squares
//!    (Hartley & Zisserman's Gold Standard algorithm 7.2, on centred points), its nearest
//!    scaled rotation, then — for a perspective camera — the distance that gives the same
//!    scale at the focal length.
//! 2. **Alternation**, the first half of the rounds: the camera alone by Gauss–Newton, then
//!    the shape alone — for a scaled orthographic camera the regularised *linear* least squares
//!    (AᵀA/σ² + W·I) α = Aᵀ(y − P S̄)/σ², one Gauss–Newton step being exact.
//! 3. **Joint Levenberg–Marquardt** over cameras and coefficients, the second half of the
//!    rounds, so that scale and shape size, which trade off, converge together.
//!
//! Cost: each Gauss–Newton step solves the normal equations over 6 pose parameters per view
//! and k coefficients, O((6V + k)³), after forming them
//! (`landmark_system`): for a scaled orthographic camera in
//! O(L·k + k²) per step from Gram blocks of the landmarks' basis rows built once in
//! O(L·k²); for a perspective camera in O(L·(6V + k)²) per step. Contour landmarks add
//! O(k·n) per round for the silhouette. Noise-free landmarks of a model face under a scaled
//! orthographic camera are fitted to rounding error with W → 0.
//!
//! Failure modes: fewer than 6 landmarks, points that are not finite or lie outside the
//! image, landmarks on one line (no camera) — errors; a poor initial camera (landmarks of a
//! face seen from far off the side) can converge to a local minimum, which shows as a large
//! final reprojection error ([`LandmarkFit::errors`]).

use super::camera::{rotation_from_rows, CameraModel, FitCamera, POSE_PARAMS};
use super::contour::{nearest, Outline};
use super::landmark_map::Correspondence;
use super::landmark_system::{normal_equations, Gathered, ViewTerms};
use crate::face::{FaceError, FaceModel};
use crate::geom::Point2;
use faer::linalg::solvers::Solve;
use faer::Mat;

/// The landmarks of one photo.
#[derive(Clone, Copy, Debug)]
pub struct LandmarkView<'a> {
    /// Pixels, x right, y down, pixel centres at integers.
    pub points: &'a [Point2],
    pub correspondences: &'a [Correspondence],
    pub width: usize,
    pub height: usize,
}

/// Which camera to fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CameraKind {
    /// Scaled orthographic (weak perspective), the usual choice for landmark fitting.
    Orthographic,
    /// Perspective with a fixed focal length in pixels (`None`: 1.2 × the longer image side,
    /// a 45° field of view across it); the principal point at the image centre.
    Perspective { focal_px: Option<f64> },
}

/// Options of [`fit_landmarks`].
#[derive(Clone, Debug, PartialEq)]
pub struct LandmarkFitOptions {
    pub camera: CameraKind,
    /// Rounds (≥ 1): half alternation, half joint. Default 10.
    pub rounds: usize,
    /// Use at most this many shape (and expression) components. Default: all.
    pub components: Option<usize>,
    /// W, the weight of the prior (≥ 0). Default 1.
    pub prior: f64,
    /// σ, the landmark noise in pixels. Default (`None`): 1 % of the diagonal of the view's
    /// landmarks' bounding box.
    pub landmark_sigma_px: Option<f64>,
}

impl Default for LandmarkFitOptions {
    fn default() -> Self {
        LandmarkFitOptions {
            camera: CameraKind::Orthographic,
            rounds: 10,
            components: None,
            prior: 1.0,
            landmark_sigma_px: None,
        }
    }
}

/// Reprojection error of the landmarks of one view, pixels.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReprojectionError {
    pub rms_px: f64,
    pub mean_px: f64,
    pub max_px: f64,
}

/// The result of [`fit_landmarks`].
#[derive(Clone, Debug)]
pub struct LandmarkFit {
    /// α, in standard deviations (as many as components were used).
    pub shape: Vec<f64>,
    /// γ (empty for a model without expressions).
    pub expression: Vec<f64>,
    /// One camera per view.
    pub cameras: Vec<FitCamera>,
    /// Per view, the model vertex of each landmark at the end (contour ones re-assigned).
    pub vertices: Vec<Vec<u32>>,
    pub errors: Vec<ReprojectionError>,
    /// σ used per view, pixels.
    pub sigma_px: Vec<f64>,
    /// E after each round.
    pub losses: Vec<f64>,
}

/// Fits cameras and shape to the landmarks of one or more photos of one face (see the module
/// docs).
pub fn fit_landmarks(
    model: &FaceModel,
    views: &[LandmarkView],
    options: &LandmarkFitOptions,
) -> Result<LandmarkFit, FaceError> {
    if views.is_empty() {
        return Err(FaceError::Invalid("no landmarks to fit".into()));
    }
    if !(options.prior.is_finite() && options.prior >= 0.0) {
        return Err(FaceError::Invalid(format!(
            "prior weight {} must be finite and ≥ 0",
            options.prior
        )));
    }
    let cap = options.components.unwrap_or(usize::MAX);
    let k = model.shape.num_components().min(cap);
    let ke = model.expression.num_components().min(cap);
    let basis = Basis { model, k };
    let mut sigma_px = Vec::with_capacity(views.len());
    for (i, v) in views.iter().enumerate() {
        sigma_px.push(check_view(v, i, options)?);
    }
    let mut fit = Fit {
        basis,
        views,
        sigma: sigma_px.clone(),
        prior: options.prior,
        cameras: Vec::new(),
        vertices: views
            .iter()
            .map(|v| v.correspondences.iter().map(|c| c.vertex).collect())
            .collect(),
        coefficients: vec![0.0; k + ke],
        gathered: Vec::new(),
    };
    fit.gathered = fit
        .vertices
        .iter()
        .map(|ids| {
            let ortho = options.camera == CameraKind::Orthographic;
            Gathered::new(&fit.basis, ids, k + ke, ortho)
        })
        .collect();
    fit.cameras = (0..views.len())
        .map(|i| fit.initial_camera(i, options.camera))
        .collect::<Result<_, _>>()?;
    let has_contour = views
        .iter()
        .any(|v| v.correspondences.iter().any(|c| c.contour));
    let outline = has_contour.then(|| Outline::new(&model.triangles));
    let rounds = options.rounds.max(1);
    let mut losses = Vec::with_capacity(rounds);
    let mut damping = 1e-6;
    for round in 0..rounds {
        if let Some(outline) = &outline {
            if round > 0 {
                fit.reassign_contours(outline);
            }
        }
        if round < rounds / 2 {
            fit.step(true, false, &mut damping);
            fit.step(true, false, &mut damping);
            fit.step(false, true, &mut damping);
        } else {
            fit.step(true, true, &mut damping);
        }
        losses.push(fit.loss());
    }
    let errors = (0..views.len()).map(|i| fit.reprojection(i)).collect();
    Ok(LandmarkFit {
        shape: fit.coefficients[..k].to_vec(),
        expression: fit.coefficients[k..].to_vec(),
        cameras: fit.cameras,
        vertices: fit.vertices,
        errors,
        sigma_px,
        losses,
    })
}

/// Checks one view; returns its σ.
fn check_view(v: &LandmarkView, i: usize, options: &LandmarkFitOptions) -> Result<f64, FaceError> {
    let bad = |m: String| Err(FaceError::Invalid(format!("image {}: {m}", i + 1)));
    if v.correspondences.len() < 6 {
        return bad(format!(
            "{} landmarks; a fit needs at least 6",
            v.correspondences.len()
        ));
    }
    let (w, h) = (v.width as f64, v.height as f64);
    for c in v.correspondences {
        let Some(p) = v.points.get(c.point) else {
            return bad(format!("landmark {} is missing", c.point));
        };
        if !(p.x.is_finite() && p.y.is_finite()) {
            return bad(format!(
                "landmark {} ({}, {}) is not finite",
                c.point, p.x, p.y
            ));
        }
        if p.x < -0.5 || p.y < -0.5 || p.x > w - 0.5 || p.y > h - 0.5 {
            return bad(format!(
                "landmark {} ({:.1}, {:.1}) lies outside the {}×{} image",
                c.point, p.x, p.y, v.width, v.height
            ));
        }
    }
    let diagonal = landmark_diagonal(v.points, v.correspondences);
    if diagonal < 2.0 {
        return bad(format!(
            "the landmarks span {diagonal:.1} px; a face needs more than that"
        ));
    }
    match options.landmark_sigma_px {
        None => Ok(0.01 * diagonal),
        Some(s) if s.is_finite() && s > 0.0 => Ok(s),
        Some(s) => bad(format!("landmark noise {s} px must be finite and > 0")),
    }
}

/// The diagonal of the bounding box of the landmarks `points` that `correspondences` use,
/// pixels: the size of the face in the photo (σ defaults to 1 % of it; a fit is judged
/// against it).
pub fn landmark_diagonal(points: &[Point2], correspondences: &[Correspondence]) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for c in correspondences {
        let p = points[c.point];
        lo = [lo[0].min(p.x), lo[1].min(p.y)];
        hi = [hi[0].max(p.x), hi[1].max(p.y)];
    }
    ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2)).sqrt()
}

/// The model's shape and expression columns used by a fit.
pub(crate) struct Basis<'m> {
    pub(crate) model: &'m FaceModel,
    /// Shape components used; the expression components follow them.
    pub(crate) k: usize,
}

impl Basis<'_> {
    /// Vertex `v` of the face with coefficients `c` = (α, γ).
    pub(crate) fn position(&self, v: u32, c: &[f64]) -> [f64; 3] {
        let (m, v) = (self.model, v as usize);
        let mut p = [0, 1, 2].map(|d| m.shape.mean[3 * v + d] as f64);
        for (i, &a) in c.iter().enumerate() {
            if a != 0.0 {
                let col = self.column(v, i);
                for d in 0..3 {
                    p[d] += a * col[d];
                }
            }
        }
        p
    }

    /// σᵢbᵢ at vertex `v` for coefficient i of (α, γ).
    pub(crate) fn column(&self, v: usize, i: usize) -> [f64; 3] {
        let (pca, i) = if i < self.k {
            (&self.model.shape, i)
        } else {
            (&self.model.expression, i - self.k)
        };
        let d = pca.dim();
        let s = pca.sigma[i];
        [0, 1, 2].map(|c| s * pca.basis[i * d + 3 * v + c] as f64)
    }
}

struct Fit<'a, 'm> {
    basis: Basis<'m>,
    /// Per view, the basis at its landmark vertices.
    gathered: Vec<Gathered>,
    views: &'a [LandmarkView<'a>],
    sigma: Vec<f64>,
    prior: f64,
    cameras: Vec<FitCamera>,
    vertices: Vec<Vec<u32>>,
    coefficients: Vec<f64>,
}

impl Fit<'_, '_> {
    fn point(&self, view: usize, l: usize) -> Point2 {
        let v = &self.views[view];
        v.points[v.correspondences[l].point]
    }

    fn initial_camera(&self, view: usize, kind: CameraKind) -> Result<FitCamera, FaceError> {
        let v = &self.views[view];
        let xs: Vec<[f64; 3]> = self.vertices[view]
            .iter()
            .map(|&id| self.basis.position(id, &[]))
            .collect();
        let ys: Vec<Point2> = (0..xs.len()).map(|l| self.point(view, l)).collect();
        let n = xs.len() as f64;
        let xm = [0, 1, 2].map(|d| xs.iter().map(|x| x[d]).sum::<f64>() / n);
        let (um, vm) = (
            ys.iter().map(|p| p.x).sum::<f64>() / n,
            ys.iter().map(|p| p.y).sum::<f64>() / n,
        );
        // Affine camera rows by least squares on centred points: (XᵀX) p = Xᵀu.
        let mut a = Mat::<f64>::zeros(3, 3);
        let mut b = Mat::<f64>::zeros(3, 2);
        for (x, y) in xs.iter().zip(&ys) {
            let c = [x[0] - xm[0], x[1] - xm[1], x[2] - xm[2]];
            for i in 0..3 {
                for j in 0..3 {
                    a[(i, j)] += c[i] * c[j];
                }
                b[(i, 0)] += c[i] * (y.x - um);
                b[(i, 1)] += c[i] * (y.y - vm);
            }
        }
        let p = a.partial_piv_lu().solve(&b);
        let q1 = [p[(0, 0)], p[(1, 0)], p[(2, 0)]];
        let q2 = [-p[(0, 1)], -p[(1, 1)], -p[(2, 1)]];
        let norm = |q: [f64; 3]| (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
        let scale = 0.5 * (norm(q1) + norm(q2));
        let parallel = {
            let c = crate::geom::vec3::cross(q1, q2);
            norm(c) <= 1e-9 * norm(q1) * norm(q2)
        };
        if !(scale.is_finite() && scale > 0.0) || parallel {
            return Err(FaceError::Invalid(format!(
                "image {}: the landmarks do not determine a camera (are they on one line?)",
                view + 1
            )));
        }
        let rotation = rotation_from_rows(q1, q2);
        let rx = super::camera::mat_vec(&rotation, xm);
        let ortho = FitCamera {
            rotation,
            translation: [um - scale * rx[0], vm + scale * rx[1], 0.0],
            model: CameraModel::Orthographic { scale },
        };
        Ok(match kind {
            CameraKind::Orthographic => ortho,
            CameraKind::Perspective { focal_px } => {
                let f = focal_px.unwrap_or(1.2 * v.width.max(v.height) as f64);
                let principal = [0.5 * (v.width as f64 - 1.0), 0.5 * (v.height as f64 - 1.0)];
                let d = f / scale;
                FitCamera {
                    rotation,
                    translation: [
                        (um - principal[0]) / f * d - rx[0],
                        -(vm - principal[1]) / f * d - rx[1],
                        -d - rx[2],
                    ],
                    model: CameraModel::Perspective {
                        focal_px: f,
                        principal,
                    },
                }
            }
        })
    }

    /// The views as the normal equations take them.
    fn view_terms(&self) -> Vec<ViewTerms<'_>> {
        (0..self.views.len())
            .map(|v| ViewTerms {
                camera: &self.cameras[v],
                sigma: self.sigma[v],
                gathered: &self.gathered[v],
                points: (0..self.vertices[v].len())
                    .map(|l| self.point(v, l))
                    .collect(),
            })
            .collect()
    }

    fn loss(&self) -> f64 {
        self.loss_of(&self.cameras, &self.coefficients)
    }

    fn loss_of(&self, cameras: &[FitCamera], c: &[f64]) -> f64 {
        let mut e = self.prior * c.iter().map(|a| a * a).sum::<f64>();
        for (view, cam) in cameras.iter().enumerate() {
            let s2 = self.sigma[view] * self.sigma[view];
            for l in 0..self.vertices[view].len() {
                let [u, v] = cam.project(self.gathered[view].position(l, c));
                let y = self.point(view, l);
                let d = (u - y.x).powi(2) + (v - y.y).powi(2);
                e += if d.is_finite() { d / s2 } else { f64::INFINITY };
            }
        }
        e
    }

    /// One Levenberg–Marquardt step over the free blocks; `damping` adapts.
    fn step(&mut self, free_pose: bool, free_shape: bool, damping: &mut f64) {
        let nv = self.views.len();
        let kc = self.coefficients.len();
        let pose_cols = if free_pose { POSE_PARAMS * nv } else { 0 };
        let cols = pose_cols + if free_shape { kc } else { 0 };
        if cols == 0 {
            return;
        }
        let (mut h, mut g) = normal_equations(
            &self.view_terms(),
            &self.coefficients,
            free_pose,
            free_shape,
        );
        if free_shape {
            for i in 0..kc {
                h[(pose_cols + i, pose_cols + i)] += self.prior;
                g[(pose_cols + i, 0)] += self.prior * self.coefficients[i];
            }
        }
        let before = self.loss();
        for _ in 0..8 {
            let mut hd = h.clone();
            for i in 0..cols {
                hd[(i, i)] += *damping * h[(i, i)].max(1e-12);
            }
            let delta = hd.partial_piv_lu().solve(&g);
            if !(0..cols).all(|i| delta[(i, 0)].is_finite()) {
                *damping *= 10.0;
                continue;
            }
            let cameras: Vec<FitCamera> = if free_pose {
                (0..nv)
                    .map(|v| {
                        let d: Vec<f64> = (0..POSE_PARAMS)
                            .map(|p| -delta[(POSE_PARAMS * v + p, 0)])
                            .collect();
                        self.cameras[v].stepped(&d)
                    })
                    .collect()
            } else {
                self.cameras.clone()
            };
            let mut c = self.coefficients.clone();
            if free_shape {
                for (i, c) in c.iter_mut().enumerate() {
                    *c -= delta[(pose_cols + i, 0)];
                }
            }
            let after = self.loss_of(&cameras, &c);
            if after <= before {
                self.cameras = cameras;
                self.coefficients = c;
                *damping = (*damping * 0.1).max(1e-12);
                return;
            }
            *damping *= 10.0;
        }
    }

    fn reassign_contours(&mut self, outline: &Outline) {
        let m = self.basis.model;
        let shape = m.shape_vector(
            &self.coefficients[..self.basis.k],
            &self.coefficients[self.basis.k..],
        );
        let positions: Vec<[f64; 3]> = shape.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
        for view in 0..self.views.len() {
            let cam = self.cameras[view];
            let candidates = outline.silhouette(&positions, &m.triangles, &cam);
            if candidates.is_empty() {
                continue;
            }
            let projected: Vec<[f64; 2]> = candidates
                .iter()
                .map(|&v| cam.project(positions[v as usize]))
                .collect();
            for (l, c) in self.views[view].correspondences.iter().enumerate() {
                if c.contour {
                    if let Some(v) = nearest(&candidates, &projected, self.point(view, l)) {
                        if self.vertices[view][l] != v {
                            self.vertices[view][l] = v;
                            self.gathered[view].set(&self.basis, l, v);
                        }
                    }
                }
            }
        }
    }

    fn reprojection(&self, view: usize) -> ReprojectionError {
        let cam = &self.cameras[view];
        let d: Vec<f64> = (0..self.vertices[view].len())
            .map(|l| {
                let [u, v] = cam.project(self.gathered[view].position(l, &self.coefficients));
                let y = self.point(view, l);
                ((u - y.x).powi(2) + (v - y.y).powi(2)).sqrt()
            })
            .collect();
        ReprojectionError::of(&d)
    }
}

impl ReprojectionError {
    /// The statistics of per-landmark distances `d` (pixels).
    pub fn of(d: &[f64]) -> Self {
        let n = d.len().max(1) as f64;
        ReprojectionError {
            rms_px: (d.iter().map(|x| x * x).sum::<f64>() / n).sqrt(),
            mean_px: d.iter().sum::<f64>() / n,
            max_px: d.iter().copied().fold(0.0, f64::max),
        }
    }
}
