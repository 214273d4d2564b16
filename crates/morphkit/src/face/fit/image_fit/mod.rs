//! Stage 2 of a fit: analysis-by-synthesis (Blanz & Vetter 1999, §4) — shape, expression
//! and colour coefficients, the cameras and the lights refined together so that the model,
//! drawn with them, looks like the photo.
//!
//! Minimises, over α, γ, β and per photo the camera ρ and the light,
//!
//! E = Σ_photos (N_pix / n) Σ_samples w_s (‖I_model(s) − I_photo(P(x_s))‖² + ‖d(A_s)‖²) / σ_I²
//!   + λ·Σ_landmarks ‖P(x_l) − y_l‖² / σ_l² + W·(‖α‖² + ‖γ‖²) + W_β·‖β‖²
//!   + Σ_photos ‖ρ − ρ̄‖² / σ_ρ²,
//!
//! where a sample s is a face vertex that the z-buffer of the current fit shows and that faces
//! the camera (more than 17° off grazing); I_model(s) = A(β)·(a + L·max(0, ⟨R n_s, l⟩)) per
//! channel, the model's albedo at the vertex under ambient a and one directed light (L, l)
//! (the illumination of [`super::light_fit`]), with n_s the vertex's area-weighted normal;
//! I_photo is the photo sampled bilinearly. The samples are drawn at random each iteration,
//! n of them per photo, each vertex with probability in proportion to the image area it
//! stands for (a third of its visible triangles'), and stand for the N_pix pixels the face
//! covers, as the random triangles of Blanz & Vetter's stochastic descent, drawn by area,
//! do (a model with no more than n visible vertices uses them all, weighted by area). Drawn
//! uniformly, a mesh that is dense at the eyes and lips (MediaPipe's) would fit the colour and
//! light to the eyes, brows and glasses and leave the cheeks too dark. Hair, glasses or
//! background over the face get no weight: Tukey's biweight w_s at 4.685 robust standard deviations (1.4826 × the
//! median residual). The
//! landmarks of stage 1 stay in E (contour landmarks at their last vertices) and hold the
//! fit where the image says little. ρ are the ambient and directed intensities (per channel)
//! and ρ̄ the light fit's. Albedo and light share a scale and a colour cast that the photo
//! alone does not tell apart, and a photo the model cannot explain drives the light dim and
//! the albedo past 1 (a grey or white face under any other light): d(A_s), the distance of
//! the sample's albedo outside [0, 1] per channel, costs as much as a colour residual of the
//! same size, with the same weight, so the light cannot dim below what the brightest skin
//! needs. (The prior on ρ alone, Σ 1/σ_ρ², is far too weak against N_pix / σ_I².)
//!
//! **Gradients are analytic**: the chain rule through the illumination (∂/∂a, ∂/∂L, the light
//! direction in its tangent plane, ∂/∂β through the albedo), through the normal (∂n/∂α, ∂n/∂γ
//! from the vertex's ring of triangles; ∂(R n)/∂ω for the rotation) and through the projection
//! into the photo's gradient (∂I_photo/∂(u, v) of the bilinear interpolant times
//! ∂(u, v)/∂(ρ, α, γ), [`FitCamera::project_with_jacobian`]). They are checked against finite
//! differences in the tests.
//!
//! **Steps**: Levenberg–Marquardt on the residual vector (Gauss–Newton normal equations
//! JᵀJ + W, damping adapted, a step taken only when E on the iteration's samples falls),
//! **coarse to fine**: the iterations are split over image pyramid levels (2 × 2 means, the
//! coarsest with the face at least 40 px across) and the shape and expression components used
//! grow with the level (a third, two thirds, all of them for three levels).
//!
//! Cost per iteration: one z-buffer of the face at the photo's size, O(k·V) for the shape,
//! O(n·(k + p)²) for the normal equations (n samples, k coefficients, p camera and light
//! parameters). Failure modes: a stage-1 fit far off (the image term has a small basin:
//! a few pixels at the finest level); E counts only the vertices the fit itself shows, so a
//! fit whose outline slides over the face pays nothing for the face's pixels it no longer
//! covers and can end in a minimum that is lower by E yet farther from the face (2 of the 50
//! benchmark faces; BENCHMARKS.md); a photo whose lighting is far from one directed light
//! and ambient (strong specularities, several lights) leaves a residual the shape may try to
//! explain — the prior and the landmarks limit how far.

use super::camera::{mat_vec, FitCamera, POSE_PARAMS};
use super::landmark_fit::Basis;
use super::light_fit::{albedo, Light, MIN_COS_VIEW};
use super::photo::Photo;
use super::visibility::vertex_views;
use crate::face::{FaceError, FaceModel};
use crate::geom::vec3::{cross, dot, normalize, sub};
use crate::geom::Point2;
use crate::progress::Progress;
use crate::random::Rng;
use faer::linalg::solvers::Solve;
use faer::Mat;

/// Tukey's constant, in robust standard deviations (1.4826 × the median residual).
const TUKEY_C: f64 = 4.685;

/// Parameters of one photo's light in Jacobians: ambient (3), directed intensity (3), the
/// direction's two tangent components.
pub const LIGHT_PARAMS: usize = 8;

/// Options of [`fit_image`].
#[derive(Clone, Debug, PartialEq)]
pub struct ImageFitOptions {
    /// Levenberg–Marquardt iterations in all (split over the pyramid levels). Default 24.
    pub iterations: usize,
    /// Vertex samples per photo and iteration. Default 3000.
    pub samples: usize,
    /// σ_I, the photometric noise (colour units, 0–1). Default (`None`): per photo, the RMS
    /// residual at the start (at least 0.01) — what the model cannot explain in this photo
    /// (about 0.02 for a face drawn from the model, 0.1–0.15 for a real photo and a small
    /// model), so that a real photo does not outweigh its landmarks.
    pub sigma: Option<f64>,
    /// λ, the weight of the landmark term. Default 1.
    pub landmark_weight: f64,
    /// W, the prior weight on α and γ. Default 1.
    pub prior: f64,
    /// W_β, the prior weight on β. Default 1.
    pub color_prior: f64,
    /// σ_ρ of the prior that keeps each photo's ambient and directed intensities (per
    /// channel) near the light fit's: albedo and light share a scale and a colour cast that
    /// the photo alone does not tell apart. Default 0.1.
    pub light_sigma: f64,
    /// Pyramid levels at most. Default 3.
    pub levels: usize,
    /// Seed of the sample draws.
    pub seed: u64,
}

impl Default for ImageFitOptions {
    fn default() -> Self {
        ImageFitOptions {
            iterations: 24,
            samples: 3000,
            sigma: None,
            landmark_weight: 1.0,
            prior: 1.0,
            color_prior: 1.0,
            light_sigma: 0.1,
            levels: 3,
            seed: 1,
        }
    }
}

/// One photo of the face with its landmarks (`points[l]` is the image of model vertex
/// `landmark_vertices[l]`) and their noise σ in pixels.
#[derive(Clone, Copy, Debug)]
pub struct LandmarkedPhoto<'a> {
    pub photo: &'a Photo,
    pub points: &'a [Point2],
    pub landmark_vertices: &'a [u32],
    pub sigma_px: f64,
}

/// What a fit determines: coefficients (in standard deviations) and, per photo, the camera and
/// the light.
#[derive(Clone, Debug, PartialEq)]
pub struct FitState {
    pub shape: Vec<f64>,
    pub expression: Vec<f64>,
    pub color: Vec<f64>,
    pub cameras: Vec<FitCamera>,
    pub lights: Vec<Light>,
}

/// The result of [`fit_image`].
#[derive(Clone, Debug)]
pub struct ImageFit {
    pub state: FitState,
    /// E on each iteration's samples after its step.
    pub losses: Vec<f64>,
    /// Iterations whose step lowered E.
    pub accepted: usize,
}

/// Refines `start` (stage 1 and the light fit) against the photos (see the module docs);
/// `progress` hears of each iteration.
pub fn fit_image(
    model: &FaceModel,
    views: &[LandmarkedPhoto],
    start: &FitState,
    options: &ImageFitOptions,
    progress: &Progress,
) -> Result<ImageFit, FaceError> {
    if views.len() != start.cameras.len() || views.len() != start.lights.len() {
        return Err(FaceError::Invalid(format!(
            "{} photos but {} cameras and {} lights",
            views.len(),
            start.cameras.len(),
            start.lights.len()
        )));
    }
    if let Some(s) = options.sigma {
        if !(s.is_finite() && s > 0.0) {
            return Err(FaceError::Invalid(format!(
                "photometric noise {s} must be finite and > 0"
            )));
        }
    }
    for (name, v) in [
        ("landmark weight", options.landmark_weight),
        ("prior weight", options.prior),
        ("colour prior weight", options.color_prior),
        ("light prior σ", options.light_sigma),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(FaceError::Invalid(format!(
                "{name} {v} must be finite and ≥ 0"
            )));
        }
    }
    let mut problem = Problem::new(model, views, start, options);
    problem.sigma = match options.sigma {
        Some(s) => vec![s; views.len()],
        None => problem.start_sigma(start),
    };
    let mut state = start.clone();
    let mut rng = Rng::new(options.seed);
    let mut losses = Vec::with_capacity(options.iterations);
    let mut accepted = 0;
    let mut damping = 1e-3;
    let levels = problem.levels();
    let per_level = options.iterations.div_ceil(levels.max(1)).max(1);
    for it in 0..options.iterations {
        let li = (it / per_level).min(levels - 1);
        let level = levels - 1 - li;
        let active = Active {
            shape: start.shape.len() * (li + 1) / levels,
            expression: start.expression.len() * (li + 1) / levels,
            color: start.color.len(),
            views: views.len(),
        };
        let samples = problem.draw_samples(&state, level, &mut rng);
        let (loss, took) = problem.step(&mut state, &samples, level, &active, &mut damping);
        accepted += usize::from(took);
        losses.push(loss);
        progress(1);
    }
    Ok(ImageFit {
        state,
        losses,
        accepted,
    })
}

/// The columns of the parameters that move in an iteration.
#[derive(Clone, Copy, Debug)]
struct Active {
    shape: usize,
    expression: usize,
    color: usize,
    views: usize,
}

impl Active {
    fn expression_col(&self) -> usize {
        self.shape
    }
    fn color_col(&self) -> usize {
        self.shape + self.expression
    }
    fn pose_col(&self, view: usize) -> usize {
        self.shape + self.expression + self.color + view * (POSE_PARAMS + LIGHT_PARAMS)
    }
    fn light_col(&self, view: usize) -> usize {
        self.pose_col(view) + POSE_PARAMS
    }
    fn cols(&self) -> usize {
        self.pose_col(self.views)
    }
}

/// What a photo shows of the face: visible, facing vertices, their areas, pixels covered.
struct Candidates {
    ids: Vec<u32>,
    area: Vec<f64>,
    covered: usize,
}

/// One sample: a vertex of one photo, with its weight (Tukey weight × the pixels it stands
/// for / σ_I²).
#[derive(Clone, Copy, Debug)]
struct Sample {
    view: usize,
    vertex: u32,
    weight: f64,
}

/// Positions, unit area-weighted normals and the lengths of the unnormalised normals
/// m = Σ (x₁ − x₀) × (x₂ − x₀) over the vertex's triangles.
struct Geometry {
    positions: Vec<[f64; 3]>,
    normals: Vec<[f64; 3]>,
    lengths: Vec<f64>,
}

struct Problem<'a, 'm> {
    model: &'m FaceModel,
    views: &'a [LandmarkedPhoto<'a>],
    options: &'a ImageFitOptions,
    /// Per photo, its pyramid (level 0 = the photo).
    pyramids: Vec<Vec<Photo>>,
    /// The triangles around each vertex (CSR).
    ring_start: Vec<usize>,
    ring: Vec<u32>,
    /// σ_I per photo.
    sigma: Vec<f64>,
    /// The lights the fit starts from (ρ̄ of the light prior).
    light_start: Vec<Light>,
}

impl<'a, 'm> Problem<'a, 'm> {
    fn new(
        model: &'m FaceModel,
        views: &'a [LandmarkedPhoto<'a>],
        start: &FitState,
        options: &'a ImageFitOptions,
    ) -> Self {
        let n = model.num_vertices();
        let mut count = vec![0usize; n + 1];
        for t in &model.triangles {
            for &v in t {
                count[v as usize + 1] += 1;
            }
        }
        for i in 0..n {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut ring = vec![0u32; count[n]];
        for (f, t) in model.triangles.iter().enumerate() {
            for &v in t {
                ring[fill[v as usize]] = f as u32;
                fill[v as usize] += 1;
            }
        }
        // Levels: while the face stays at least 40 px across.
        let pyramids = views
            .iter()
            .zip(&start.cameras)
            .map(|(v, cam)| {
                let span = landmark_span(v.points).max(face_span(model, cam));
                let mut levels = vec![v.photo.clone()];
                while levels.len() < options.levels.max(1)
                    && span / (1 << levels.len()) as f64 >= 40.0
                    && levels.last().is_some_and(|p| p.width >= 4 && p.height >= 4)
                {
                    let next = levels.last().map(Photo::halved);
                    levels.extend(next);
                }
                levels
            })
            .collect();
        Problem {
            model,
            views,
            options,
            pyramids,
            ring_start: count,
            ring,
            sigma: vec![1.0; views.len()],
            light_start: start.lights.clone(),
        }
    }

    /// Per photo, the RMS residual (per channel, over the face's pixels: each visible vertex
    /// weighted by its area) at `state`, ≥ 0.01.
    fn start_sigma(&self, state: &FitState) -> Vec<f64> {
        let geo = self.geometry(state);
        (0..self.views.len())
            .map(|view| {
                let seen = self.candidates(state, &geo, view);
                let (sum, total) = seen
                    .ids
                    .iter()
                    .zip(&seen.area)
                    .map(|(&v, &a)| {
                        let r = self.residual(state, &geo, view, v, 0);
                        (a * dot(r, r), 3.0 * a)
                    })
                    .fold((0.0, 0.0), |(s, n), (r, a)| (s + r, n + a));
                if total > 0.0 {
                    (sum / total).sqrt().max(0.01)
                } else {
                    0.01
                }
            })
            .collect()
    }

    /// The vertices of photo `view` that its z-buffer shows, facing the camera, with the
    /// image area each stands for (> 0), and the pixels the face covers.
    fn candidates(&self, state: &FitState, geo: &Geometry, view: usize) -> Candidates {
        let photo = self.views[view].photo;
        let seen = vertex_views(
            &geo.positions,
            &geo.normals,
            &self.model.triangles,
            &state.cameras[view],
            photo.width,
            photo.height,
        );
        let ids: Vec<u32> = (0..seen.visible.len())
            .filter(|&i| seen.visible[i] && seen.cos_view[i] > MIN_COS_VIEW && seen.area[i] > 0.0)
            .map(|i| i as u32)
            .collect();
        let area = ids.iter().map(|&i| seen.area[i as usize]).collect();
        Candidates {
            ids,
            area,
            covered: seen.covered,
        }
    }

    /// The number of pyramid levels every photo has.
    fn levels(&self) -> usize {
        self.pyramids.iter().map(Vec::len).min().unwrap_or(1)
    }

    fn basis(&self, state: &FitState) -> Basis<'m> {
        Basis {
            model: self.model,
            k: state.shape.len(),
        }
    }

    fn geometry(&self, state: &FitState) -> Geometry {
        let s = self.model.shape_vector(&state.shape, &state.expression);
        let positions: Vec<[f64; 3]> = s.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
        let mut sums = vec![[0.0; 3]; positions.len()];
        for t in &self.model.triangles {
            let [a, b, c] = t.map(|v| positions[v as usize]);
            let m = cross(sub(b, a), sub(c, a));
            for &v in t {
                for k in 0..3 {
                    sums[v as usize][k] += m[k];
                }
            }
        }
        let lengths: Vec<f64> = sums.iter().map(|m| dot(*m, *m).sqrt()).collect();
        let normals = sums
            .iter()
            .zip(&lengths)
            .map(|(m, &l)| if l > 0.0 { m.map(|x| x / l) } else { [0.0; 3] })
            .collect();
        Geometry {
            positions,
            normals,
            lengths,
        }
    }

    /// n samples per photo of its visible, facing vertices, each drawn with probability in
    /// proportion to its area (all of them, weighted by area, when there are no more than n),
    /// so that the samples stand for the face's pixels; with Tukey weights of their residuals.
    fn draw_samples(&self, state: &FitState, level: usize, rng: &mut Rng) -> Vec<Sample> {
        let geo = self.geometry(state);
        let mut out = Vec::new();
        for view in 0..self.views.len() {
            let seen = self.candidates(state, &geo, view);
            let total_area: f64 = seen.area.iter().sum();
            if seen.ids.is_empty() || total_area <= 0.0 {
                continue;
            }
            let pixels = seen.covered as f64 / (1u64 << (2 * level)) as f64;
            let scale = pixels / self.sigma[view].powi(2);
            let n = self.options.samples.max(1);
            // (vertex, its share of the pixels).
            let drawn: Vec<(u32, f64)> = if seen.ids.len() <= n {
                seen.ids
                    .iter()
                    .zip(&seen.area)
                    .map(|(&v, &a)| (v, a / total_area))
                    .collect()
            } else {
                let mut cumulative = seen.area.clone();
                for i in 1..cumulative.len() {
                    cumulative[i] += cumulative[i - 1];
                }
                (0..n)
                    .map(|_| {
                        let t = rng.uniform() * total_area;
                        let i = cumulative.partition_point(|&c| c <= t);
                        (seen.ids[i.min(seen.ids.len() - 1)], 1.0 / n as f64)
                    })
                    .collect()
            };
            let residuals: Vec<f64> = drawn
                .iter()
                .map(|&(vertex, _)| {
                    let r = self.residual(state, &geo, view, vertex, level);
                    dot(r, r).sqrt()
                })
                .collect();
            let mut sorted = residuals.clone();
            sorted.sort_by(f64::total_cmp);
            // Tukey's biweight at TUKEY_C robust standard deviations (1.4826 × the median).
            let c = (TUKEY_C * 1.4826 * sorted[sorted.len() / 2]).max(1e-3);
            out.extend(
                drawn
                    .iter()
                    .zip(&residuals)
                    .map(|(&(vertex, share), &r)| Sample {
                        view,
                        vertex,
                        weight: scale * share * (1.0 - (r / c).powi(2)).max(0.0).powi(2),
                    }),
            );
        }
        out
    }

    /// Where a full-resolution pixel position lies on pyramid `level`.
    fn on_level(uv: [f64; 2], level: usize) -> [f64; 2] {
        let f = (1u64 << level) as f64;
        let o = 0.5 * (f - 1.0);
        [(uv[0] - o) / f, (uv[1] - o) / f]
    }

    /// I_model − I_photo at `vertex` of photo `view` (unweighted).
    fn residual(
        &self,
        state: &FitState,
        geo: &Geometry,
        view: usize,
        vertex: u32,
        level: usize,
    ) -> [f64; 3] {
        let v = vertex as usize;
        let cam = &state.cameras[view];
        let [x, y] = Self::on_level(cam.project(geo.positions[v]), level);
        let (observed, _) = self.pyramids[view][level].sample_with_gradient(x, y);
        let (a, intensity, l) = state.lights[view];
        let nl = dot(mat_vec(&cam.rotation, geo.normals[v]), l).max(0.0);
        let albedo = albedo(self.model, v, &state.color);
        [0, 1, 2].map(|c| albedo[c] * (a[c] + intensity[c] * nl) - observed[c])
    }

    /// E on `samples` (see the module docs).
    fn loss(&self, state: &FitState, samples: &[Sample], level: usize) -> f64 {
        let geo = self.geometry(state);
        let mut e: f64 = samples
            .iter()
            .map(|s| {
                let r = self.residual(state, &geo, s.view, s.vertex, level);
                let x = albedo(self.model, s.vertex as usize, &state.color).map(out_of_range);
                s.weight * (dot(r, r) + dot(x, x))
            })
            .sum();
        let basis = self.basis(state);
        let coefficients = [state.shape.as_slice(), &state.expression].concat();
        for (view, v) in self.views.iter().enumerate() {
            let w = self.options.landmark_weight / v.sigma_px.powi(2);
            for (p, &id) in v.points.iter().zip(v.landmark_vertices) {
                let [u, vv] = state.cameras[view].project(basis.position(id, &coefficients));
                e += w * ((u - p.x).powi(2) + (vv - p.y).powi(2));
            }
        }
        let sq = |x: &[f64]| x.iter().map(|a| a * a).sum::<f64>();
        e + self.options.prior * (sq(&state.shape) + sq(&state.expression))
            + self.options.color_prior * sq(&state.color)
            + self.light_prior(state)
    }

    /// Σ (ρ − ρ̄)²/σ_ρ² over the ambient and directed intensities of every photo.
    fn light_prior(&self, state: &FitState) -> f64 {
        let w = self.light_weight();
        state
            .lights
            .iter()
            .zip(&self.light_start)
            .map(|((a, l, _), (a0, l0, _))| {
                (0..3)
                    .map(|c| (a[c] - a0[c]).powi(2) + (l[c] - l0[c]).powi(2))
                    .sum::<f64>()
            })
            .sum::<f64>()
            * w
    }

    fn light_weight(&self) -> f64 {
        if self.options.light_sigma > 0.0 {
            1.0 / self.options.light_sigma.powi(2)
        } else {
            0.0
        }
    }

    /// The residual vector's rows and Jacobian (weights applied) at `state`.
    fn linearise(
        &self,
        state: &FitState,
        samples: &[Sample],
        level: usize,
        active: &Active,
    ) -> (Mat<f64>, Mat<f64>) {
        let geo = self.geometry(state);
        let basis = self.basis(state);
        let coefficients = [state.shape.as_slice(), &state.expression].concat();
        let k = state.shape.len();
        // Coefficient index (into α‖γ) of each active shape/expression column.
        let coef_cols: Vec<usize> = (0..active.shape)
            .chain((0..active.expression).map(|i| k + i))
            .collect();
        let landmark_rows: usize = self.views.iter().map(|v| 2 * v.points.len()).sum();
        // Per sample: three colour rows, then (below them) three rows of the albedo's
        // distance outside [0, 1]; then the landmarks.
        let rows = 6 * samples.len() + landmark_rows;
        let cols = active.cols();
        let mut j = Mat::<f64>::zeros(rows, cols);
        let mut r = Mat::<f64>::zeros(rows, 1);
        let tangents: Vec<[[f64; 3]; 2]> = state.lights.iter().map(|l| tangents(l.2)).collect();
        let color = &self.model.color;
        let cd = color.dim();
        let f = (1u64 << level) as f64;
        let mut ring_weights: Vec<(u32, [f64; 3])> = Vec::new();
        let mut columns: Vec<([f64; 3], f64)> = Vec::with_capacity(coef_cols.len());
        for (si, s) in samples.iter().enumerate() {
            let (v, view) = (s.vertex as usize, s.view);
            let cam = &state.cameras[view];
            let (ambient, intensity, l) = state.lights[view];
            let n = geo.normals[v];
            let nc = mat_vec(&cam.rotation, n);
            let nl = dot(nc, l);
            let lit = nl > 0.0;
            let pos = nl.max(0.0);
            let alb = albedo(self.model, v, &state.color);
            let (uv, jp, dx) = cam.project_with_jacobian(geo.positions[v]);
            let [x, y] = Self::on_level(uv, level);
            let (observed, grad) = self.pyramids[view][level].sample_with_gradient(x, y);
            let w = s.weight.sqrt();
            // ∂(l · R n)/∂(vertex positions of the ring), as weights g_u with Σ g_u · δx_u.
            ring_weights.clear();
            if lit && geo.lengths[v] > 0.0 {
                let lm = mat_t_vec(&cam.rotation, l);
                let q = sub(lm, n.map(|c| c * dot(n, lm)));
                for &t in &self.ring[self.ring_start[v]..self.ring_start[v + 1]] {
                    let [i0, i1, i2] = self.model.triangles[t as usize];
                    let [p0, p1, p2] = [i0, i1, i2].map(|i| geo.positions[i as usize]);
                    let u1 = cross(sub(p2, p0), q);
                    let u2 = cross(q, sub(p1, p0));
                    let inv = 1.0 / geo.lengths[v];
                    ring_weights.push((i0, [0, 1, 2].map(|c| -(u1[c] + u2[c]) * inv)));
                    ring_weights.push((i1, u1.map(|c| c * inv)));
                    ring_weights.push((i2, u2.map(|c| c * inv)));
                }
            }
            // Merge the ring's entries per vertex (each vertex is in about three triangles).
            ring_weights.sort_unstable_by_key(|e| e.0);
            ring_weights.dedup_by(|later, first| {
                let same = later.0 == first.0;
                if same {
                    for c in 0..3 {
                        first.1[c] += later.1[c];
                    }
                }
                same
            });
            // Per coefficient: its column at the vertex and ∂(l · R n)/∂coefficient.
            columns.clear();
            columns.extend(coef_cols.iter().map(|&i| {
                let dn: f64 = ring_weights
                    .iter()
                    .map(|(u, gu)| dot(*gu, basis.column(*u as usize, i)))
                    .sum();
                (basis.column(v, i), dn)
            }));
            let n_cross_l = cross(nc, l);
            for c in 0..3 {
                let row = 3 * si + c;
                let shade = ambient[c] + intensity[c] * pos;
                r[(row, 0)] = w * (alb[c] * shade - observed[c]);
                // ∂I_photo/∂(u, v) in full-resolution pixels.
                let g = [grad[0][c] / f, grad[1][c] / f];
                let k_light = if lit { alb[c] * intensity[c] } else { 0.0 };
                let pc = active.pose_col(view);
                for p in 0..POSE_PARAMS {
                    let mut d = -(g[0] * jp[0][p] + g[1] * jp[1][p]);
                    if p < 3 {
                        d += k_light * n_cross_l[p];
                    }
                    j[(row, pc + p)] = w * d;
                }
                let lc = active.light_col(view);
                j[(row, lc + c)] = w * alb[c];
                j[(row, lc + 3 + c)] = w * alb[c] * pos;
                for (t, tangent) in tangents[view].iter().enumerate() {
                    j[(row, lc + 6 + t)] = w * k_light * dot(nc, *tangent);
                }
                let cc = active.color_col();
                for i in 0..active.color {
                    j[(row, cc + i)] =
                        w * shade * color.sigma[i] * color.basis[i * cd + 3 * v + c] as f64;
                }
                let gx = [0, 1, 2].map(|m| g[0] * dx[0][m] + g[1] * dx[1][m]);
                for (col, (b, dn)) in columns.iter().enumerate() {
                    j[(row, col)] = w * (k_light * dn - dot(gx, *b));
                }
                let bound = 3 * samples.len() + row;
                let x = out_of_range(alb[c]);
                r[(bound, 0)] = w * x;
                if x != 0.0 {
                    for i in 0..active.color {
                        j[(bound, cc + i)] =
                            w * color.sigma[i] * color.basis[i * cd + 3 * v + c] as f64;
                    }
                }
            }
        }
        let mut row = 6 * samples.len();
        for (view, v) in self.views.iter().enumerate() {
            let cam = &state.cameras[view];
            let w = self.options.landmark_weight.sqrt() / v.sigma_px;
            let pc = active.pose_col(view);
            for (p, &id) in v.points.iter().zip(v.landmark_vertices) {
                let (uv, jp, dx) = cam.project_with_jacobian(basis.position(id, &coefficients));
                let res = [uv[0] - p.x, uv[1] - p.y];
                for d in 0..2 {
                    r[(row + d, 0)] = w * res[d];
                    for q in 0..POSE_PARAMS {
                        j[(row + d, pc + q)] = w * jp[d][q];
                    }
                    for (col, &i) in coef_cols.iter().enumerate() {
                        j[(row + d, col)] = w * dot(dx[d], basis.column(id as usize, i));
                    }
                }
                row += 2;
            }
        }
        (j, r)
    }

    /// One Levenberg–Marquardt step; returns E after it and whether it was taken.
    fn step(
        &self,
        state: &mut FitState,
        samples: &[Sample],
        level: usize,
        active: &Active,
        damping: &mut f64,
    ) -> (f64, bool) {
        let before = self.loss(state, samples, level);
        let (j, r) = self.linearise(state, samples, level, active);
        let mut h: Mat<f64> = j.transpose() * &j;
        let mut g: Mat<f64> = j.transpose() * &r;
        let coef = |i: usize| {
            if i < active.shape {
                state.shape[i]
            } else {
                state.expression[i - active.shape]
            }
        };
        for i in 0..active.shape + active.expression {
            h[(i, i)] += self.options.prior;
            g[(i, 0)] += self.options.prior * coef(i);
        }
        let cc = active.color_col();
        for i in 0..active.color {
            h[(cc + i, cc + i)] += self.options.color_prior;
            g[(cc + i, 0)] += self.options.color_prior * state.color[i];
        }
        let wl = self.light_weight();
        for (view, ((a, l, _), (a0, l0, _))) in
            state.lights.iter().zip(&self.light_start).enumerate()
        {
            let lc = active.light_col(view);
            for c in 0..3 {
                h[(lc + c, lc + c)] += wl;
                g[(lc + c, 0)] += wl * (a[c] - a0[c]);
                h[(lc + 3 + c, lc + 3 + c)] += wl;
                g[(lc + 3 + c, 0)] += wl * (l[c] - l0[c]);
            }
        }
        let cols = active.cols();
        for _ in 0..6 {
            let mut hd = h.clone();
            for i in 0..cols {
                hd[(i, i)] += *damping * h[(i, i)].max(1e-9) + 1e-12;
            }
            let delta = hd.partial_piv_lu().solve(&g);
            if !(0..cols).all(|i| delta[(i, 0)].is_finite()) {
                *damping *= 10.0;
                continue;
            }
            let d: Vec<f64> = (0..cols).map(|i| delta[(i, 0)]).collect();
            let next = stepped(state, &d, active);
            let after = self.loss(&next, samples, level);
            if after < before {
                *state = next;
                *damping = (*damping * 0.3).max(1e-9);
                return (after, true);
            }
            *damping *= 10.0;
        }
        (before, false)
    }
}

/// `state` moved by −`delta` (the Gauss–Newton step's sign).
fn stepped(state: &FitState, delta: &[f64], active: &Active) -> FitState {
    let mut next = state.clone();
    for i in 0..active.shape {
        next.shape[i] -= delta[i];
    }
    for i in 0..active.expression {
        next.expression[i] -= delta[active.expression_col() + i];
    }
    for i in 0..active.color {
        next.color[i] -= delta[active.color_col() + i];
    }
    for view in 0..active.views {
        let pc = active.pose_col(view);
        let d: Vec<f64> = delta[pc..pc + POSE_PARAMS].iter().map(|x| -x).collect();
        next.cameras[view] = state.cameras[view].stepped(&d);
        let lc = active.light_col(view);
        let (mut a, mut intensity, l) = state.lights[view];
        for c in 0..3 {
            a[c] -= delta[lc + c];
            intensity[c] -= delta[lc + 3 + c];
        }
        let [t1, t2] = tangents(l);
        let moved = [0, 1, 2].map(|c| l[c] - delta[lc + 6] * t1[c] - delta[lc + 7] * t2[c]);
        next.lights[view] = (a, intensity, normalize(moved));
    }
    next
}

/// How far an albedo lies outside [0, 1] (signed; 0 inside).
fn out_of_range(a: f64) -> f64 {
    if a > 1.0 {
        a - 1.0
    } else {
        a.min(0.0)
    }
}

/// Two unit vectors that span the plane orthogonal to the unit vector `l`.
fn tangents(l: [f64; 3]) -> [[f64; 3]; 2] {
    let axis = if l[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let t1 = normalize(cross(l, axis));
    [t1, cross(l, t1)]
}

/// Rᵀ v.
fn mat_t_vec(r: &crate::render::camera::Mat3, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|k| r[0][k] * v[0] + r[1][k] * v[1] + r[2][k] * v[2])
}

/// The diagonal of the landmarks' bounding box, pixels.
fn landmark_span(points: &[Point2]) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in points {
        lo = [lo[0].min(p.x), lo[1].min(p.y)];
        hi = [hi[0].max(p.x), hi[1].max(p.y)];
    }
    let d = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2)).sqrt();
    if d.is_finite() {
        d
    } else {
        0.0
    }
}

/// The mean face's projected width, pixels (a lower bound when there are few landmarks).
fn face_span(model: &FaceModel, camera: &FitCamera) -> f64 {
    let mean = &model.shape.mean;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in mean.chunks_exact(3).step_by(16) {
        let [u, _] = camera.project([p[0], p[1], p[2]].map(f64::from));
        if u.is_finite() {
            lo = lo.min(u);
            hi = hi.max(u);
        }
    }
    if hi > lo {
        hi - lo
    } else {
        0.0
    }
}

#[cfg(test)]
pub(crate) mod check;
