//! The Gauss–Newton normal equations of the landmark fit (stage 1, [`super::landmark_fit`]):
//! H = JᵀJ and g = Jᵀr over the cameras' pose parameters and the shape coefficients, with J
//! the Jacobian of the residuals (P_v(S_l) − y_l)/σ_v and r the residuals.
//!
//! The shape columns of J at landmark l are D_l·B_l, with B_l the 3 × k block of the
//! columns σᵢbᵢ at the landmark's vertex and D_l = ∂(u, v)/∂x the 2 × 3 projection
//! derivative, so the shape block of H is Σ_l B_lᵀ M_l B_l with M_l = D_lᵀD_l / σ².
//!
//! - **Scaled orthographic camera**: D_l = s·(r₁; −r₂) is the same at every landmark, so
//!   H_ss = Σ_{a,b ∈ xyz} M_ab G_ab with the Gram blocks G_ab = Σ_l B_l[a,:]ᵀ B_l[b,:], built
//!   once per fit ([`Gram`]: six k × k blocks, O(L·k²) by matrix products) and updated by
//!   rank-one terms when a contour landmark changes vertex. A step then costs O(L·k) for g
//!   and the pose rows, plus O(k²) for H_ss — instead of the O(L·k²) of forming JᵀJ
//!   (468 landmarks, 85 columns: about 7.7 M multiply-adds per step, twenty steps a fit).
//! - **Perspective camera**: D_l depends on the landmark's depth; J is formed and JᵀJ taken
//!   by a matrix product ([`dense_normal_equations`]).
//!
//! Both give the same H and g to rounding (tested).

use super::camera::{CameraModel, FitCamera, POSE_PARAMS};
use super::landmark_fit::Basis;
use crate::geom::Point2;
use faer::Mat;

/// The mean and the columns σᵢbᵢ at the landmark vertices of one view, gathered into one
/// block: the basis is 3n × k with n ≫ the landmarks, and reading it at scattered vertices
/// every step is mostly cache misses.
pub(super) struct Gathered {
    /// Coefficients (α, γ).
    cols: usize,
    /// Per landmark: the mean (3), then σᵢbᵢ (3 each).
    data: Vec<f64>,
    /// For a view with an orthographic camera.
    gram: Option<Gram>,
}

impl Gathered {
    /// The landmarks `ids` of one view; with `gram`, also their [`Gram`] blocks.
    pub(super) fn new(basis: &Basis, ids: &[u32], cols: usize, gram: bool) -> Self {
        let mut g = Gathered {
            cols,
            data: vec![0.0; ids.len() * 3 * (cols + 1)],
            gram: None,
        };
        for (l, &id) in ids.iter().enumerate() {
            g.write(basis, l, id);
        }
        if gram {
            g.gram = Some(Gram::of(&g, ids.len()));
        }
        g
    }

    /// Landmark `l` is now vertex `id`.
    pub(super) fn set(&mut self, basis: &Basis, l: usize, id: u32) {
        let cols = self.cols;
        if let Some(gram) = &mut self.gram {
            let at = l * 3 * (cols + 1);
            gram.add(&self.data[at..at + 3 * (cols + 1)], -1.0);
        }
        self.write(basis, l, id);
        if let Some(gram) = &mut self.gram {
            let at = l * 3 * (cols + 1);
            gram.add(&self.data[at..at + 3 * (cols + 1)], 1.0);
        }
    }

    fn write(&mut self, basis: &Basis, l: usize, id: u32) {
        let at = l * 3 * (self.cols + 1);
        let block = &mut self.data[at..at + 3 * (self.cols + 1)];
        block[..3].copy_from_slice(&basis.position(id, &[]));
        for i in 0..self.cols {
            block[3 * (i + 1)..3 * (i + 2)].copy_from_slice(&basis.column(id as usize, i));
        }
    }

    fn block(&self, l: usize) -> &[f64] {
        let at = l * 3 * (self.cols + 1);
        &self.data[at..at + 3 * (self.cols + 1)]
    }

    /// Landmark `l`'s vertex for coefficients `c` (α, γ).
    pub(super) fn position(&self, l: usize, c: &[f64]) -> [f64; 3] {
        let b = self.block(l);
        let mut p = [b[0], b[1], b[2]];
        for (i, &a) in c.iter().enumerate() {
            for d in 0..3 {
                p[d] += a * b[3 * (i + 1) + d];
            }
        }
        p
    }

    /// σᵢbᵢ at landmark `l`.
    fn column(&self, l: usize, i: usize) -> [f64; 3] {
        let b = self.block(l);
        [b[3 * (i + 1)], b[3 * (i + 1) + 1], b[3 * (i + 1) + 2]]
    }
}

/// The pairs (a, b) of coordinates of the Gram blocks, in storage order.
const PAIRS: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];

/// G_aa for a ∈ xyz and G_ab + G_abᵀ for a < b (the shape-block terms M_ab G_ab + M_ba G_ba
/// of a symmetric M), each k × k, row-major.
struct Gram {
    cols: usize,
    blocks: [Vec<f64>; 6],
}

impl Gram {
    /// The blocks of `n` gathered landmarks, by six matrix products.
    fn of(g: &Gathered, n: usize) -> Gram {
        let k = g.cols;
        let x: [Mat<f64>; 3] =
            [0, 1, 2].map(|a| Mat::from_fn(n, k, |l, i| g.block(l)[3 * (i + 1) + a]));
        let blocks = PAIRS.map(|(a, b)| {
            let p: Mat<f64> = x[a].transpose() * &x[b];
            let mut out = vec![0.0; k * k];
            for i in 0..k {
                for j in 0..k {
                    out[i * k + j] = if a == b {
                        p[(i, j)]
                    } else {
                        p[(i, j)] + p[(j, i)]
                    };
                }
            }
            out
        });
        Gram { cols: k, blocks }
    }

    /// Adds `sign` × one landmark's terms (its gathered block).
    fn add(&mut self, block: &[f64], sign: f64) {
        let k = self.cols;
        let col = |i: usize, a: usize| block[3 * (i + 1) + a];
        for (out, &(a, b)) in self.blocks.iter_mut().zip(&PAIRS) {
            for i in 0..k {
                for j in 0..k {
                    let t = if a == b {
                        col(i, a) * col(j, a)
                    } else {
                        col(i, a) * col(j, b) + col(j, a) * col(i, b)
                    };
                    out[i * k + j] += sign * t;
                }
            }
        }
    }

    /// Adds Σ_ab M_ab G_ab to `h` at rows and columns `at..at + k`.
    fn add_weighted(&self, m: [[f64; 3]; 3], h: &mut Mat<f64>, at: usize) {
        let k = self.cols;
        let w = PAIRS.map(|(a, b)| m[a][b]);
        for i in 0..k {
            for j in 0..k {
                let s: f64 = (0..6).map(|p| w[p] * self.blocks[p][i * k + j]).sum();
                h[(at + i, at + j)] += s;
            }
        }
    }
}

/// One view of the fit: its camera, σ, gathered basis and observed points.
pub(super) struct ViewTerms<'a> {
    pub camera: &'a FitCamera,
    pub sigma: f64,
    pub gathered: &'a Gathered,
    /// The observed point of each landmark.
    pub points: Vec<Point2>,
}

/// H and g over the free blocks: the pose parameters of every view (if `free_pose`, view v
/// at columns `POSE_PARAMS·v..`), then the coefficients (if `free_shape`). Views with an
/// orthographic camera and [`Gram`] blocks take the structured path; others add JᵀJ.
pub(super) fn normal_equations(
    views: &[ViewTerms],
    coefficients: &[f64],
    free_pose: bool,
    free_shape: bool,
) -> (Mat<f64>, Mat<f64>) {
    assemble(views, coefficients, (free_pose, free_shape), true)
}

/// H and g by forming J (every view dense): the reference for [`normal_equations`].
#[cfg(test)]
pub(super) fn dense_normal_equations(
    views: &[ViewTerms],
    coefficients: &[f64],
    free_pose: bool,
    free_shape: bool,
) -> (Mat<f64>, Mat<f64>) {
    assemble(views, coefficients, (free_pose, free_shape), false)
}

/// H and g view by view; with `structured`, from the Gram blocks where a view has them.
fn assemble(
    views: &[ViewTerms],
    coefficients: &[f64],
    free: (bool, bool),
    structured: bool,
) -> (Mat<f64>, Mat<f64>) {
    let (pose_cols, cols) = columns(views.len(), coefficients.len(), free.0, free.1);
    let mut h = Mat::<f64>::zeros(cols, cols);
    let mut g = Mat::<f64>::zeros(cols, 1);
    for (v, view) in views.iter().enumerate() {
        let ortho = matches!(view.camera.model, CameraModel::Orthographic { .. });
        match &view.gathered.gram {
            Some(gram) if ortho && structured => {
                structured_view(view, v, gram, coefficients, free, pose_cols, &mut h, &mut g)
            }
            _ => dense_view(view, v, coefficients, free, pose_cols, &mut h, &mut g),
        }
    }
    (h, g)
}

/// (pose columns, all columns).
fn columns(views: usize, coefficients: usize, free_pose: bool, free_shape: bool) -> (usize, usize) {
    let pose_cols = if free_pose { POSE_PARAMS * views } else { 0 };
    (
        pose_cols,
        pose_cols + if free_shape { coefficients } else { 0 },
    )
}

/// The scaled residual, pose Jacobian and projection derivative of landmark `l`.
fn linearised(view: &ViewTerms, l: usize, c: &[f64]) -> ([f64; 2], [[f64; 6]; 2], [[f64; 3]; 2]) {
    let x = view.gathered.position(l, c);
    let (uv, mut jp, mut dx) = view.camera.project_with_jacobian(x);
    let inv = 1.0 / view.sigma;
    let y = view.points[l];
    let r = [(uv[0] - y.x) * inv, (uv[1] - y.y) * inv];
    for d in 0..2 {
        jp[d].iter_mut().for_each(|e| *e *= inv);
        dx[d].iter_mut().for_each(|e| *e *= inv);
    }
    (r, jp, dx)
}

#[allow(clippy::too_many_arguments)]
fn structured_view(
    view: &ViewTerms,
    v: usize,
    gram: &Gram,
    c: &[f64],
    (free_pose, free_shape): (bool, bool),
    pose_cols: usize,
    h: &mut Mat<f64>,
    g: &mut Mat<f64>,
) {
    let k = c.len();
    let p0 = POSE_PARAMS * v;
    let mut dx_any = [[0.0; 3]; 2];
    for l in 0..view.points.len() {
        let (r, jp, dx) = linearised(view, l, c);
        dx_any = dx;
        if free_pose {
            for p in 0..POSE_PARAMS {
                g[(p0 + p, 0)] += jp[0][p] * r[0] + jp[1][p] * r[1];
                for q in 0..POSE_PARAMS {
                    h[(p0 + p, p0 + q)] += jp[0][p] * jp[0][q] + jp[1][p] * jp[1][q];
                }
            }
        }
        if free_shape {
            // g_s += B_lᵀ Dᵀ r; H_ps += J_pᵀ D B_l.
            let w = [0, 1, 2].map(|a| dx[0][a] * r[0] + dx[1][a] * r[1]);
            let q: [[f64; 3]; POSE_PARAMS] = std::array::from_fn(|p| {
                [0, 1, 2].map(|a| jp[0][p] * dx[0][a] + jp[1][p] * dx[1][a])
            });
            for i in 0..k {
                let b = view.gathered.column(l, i);
                g[(pose_cols + i, 0)] += w[0] * b[0] + w[1] * b[1] + w[2] * b[2];
                if free_pose {
                    for (p, q) in q.iter().enumerate() {
                        h[(p0 + p, pose_cols + i)] += q[0] * b[0] + q[1] * b[1] + q[2] * b[2];
                    }
                }
            }
        }
    }
    if free_shape {
        if free_pose {
            for p in 0..POSE_PARAMS {
                for i in 0..k {
                    h[(pose_cols + i, p0 + p)] = h[(p0 + p, pose_cols + i)];
                }
            }
        }
        // M = DᵀD, the same at every landmark.
        let m = std::array::from_fn(|a| {
            std::array::from_fn(|b| dx_any[0][a] * dx_any[0][b] + dx_any[1][a] * dx_any[1][b])
        });
        gram.add_weighted(m, h, pose_cols);
    }
}

fn dense_view(
    view: &ViewTerms,
    v: usize,
    c: &[f64],
    (free_pose, free_shape): (bool, bool),
    pose_cols: usize,
    h: &mut Mat<f64>,
    g: &mut Mat<f64>,
) {
    let cols = h.ncols();
    let rows = 2 * view.points.len();
    let mut j = Mat::<f64>::zeros(rows, cols);
    let mut res = Mat::<f64>::zeros(rows, 1);
    for l in 0..view.points.len() {
        let (r, jp, dx) = linearised(view, l, c);
        for d in 0..2 {
            let row = 2 * l + d;
            res[(row, 0)] = r[d];
            if free_pose {
                for p in 0..POSE_PARAMS {
                    j[(row, POSE_PARAMS * v + p)] = jp[d][p];
                }
            }
            if free_shape {
                for i in 0..c.len() {
                    let b = view.gathered.column(l, i);
                    j[(row, pose_cols + i)] = dx[d][0] * b[0] + dx[d][1] * b[1] + dx[d][2] * b[2];
                }
            }
        }
    }
    let hv: Mat<f64> = j.transpose() * &j;
    let gv: Mat<f64> = j.transpose() * &res;
    *h += hv;
    *g += gv;
}
