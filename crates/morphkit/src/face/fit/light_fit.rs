//! Light and colour from the photo, with shape and camera fixed: the linear part of
//! analysis-by-synthesis.
//!
//! At the visible vertices (`visibility`) the photo's colour is modelled by Blanz & Vetter's
//! illumination with one directed light and no specular term,
//!
//! I_c = A_c · (a_c + L_c · max(0, ⟨n, l⟩)),   A = T̄ + Σᵢ βᵢρᵢtᵢ,
//!
//! (colour contrast 1, gains 1, offsets 0). Each round solves, by linear least squares:
//! 1. the light: per channel, A_c · (a_c + ⟨n, w_c⟩) for (a_c, w_c), the direction
//!    l = Σ_c w_c / |Σ_c w_c|, then (a_c, L_c) with l fixed and the clamp max(0, ·) in place;
//! 2. the colour coefficients, (JᵀWJ/σ² + W_prior·I) β = JᵀW(I − shade·T̄)/σ² with
//!    J = shade · ρᵢtᵢ — the prior in standard deviations, σ the photometric noise.
//!
//! Vertices seen at a grazing angle (> 73°) are left out. Each vertex counts for the image
//! area it stands for ([`VertexViews::area`], scaled to mean 1), so that the sums run over
//! the face's pixels and not over a mesh that is denser at the eyes and lips; and by a Huber
//! weight of its residual (scale 1.5 × the median absolute residual), so hair, glasses and
//! background over the face move the fit little. At most
//! `max_samples` vertices take part (an even subset): O(samples · k²) per round.

use super::photo::Photo;
use super::visibility::VertexViews;
use crate::face::{FaceError, FaceModel};
use crate::geom::vec3::{dot, normalize};
use crate::render::{DirectedLight, Illumination};
use faer::linalg::solvers::Solve;
use faer::Mat;

/// Vertices seen at more than acos(this) ≈ 73° from their normal take no part.
pub const MIN_COS_VIEW: f64 = 0.3;

/// Options of [`fit_light_and_color`].
#[derive(Clone, Debug, PartialEq)]
pub struct LightFitOptions {
    /// Colour components used (default: all).
    pub components: Option<usize>,
    /// Weight of the prior on β (default 1).
    pub prior: f64,
    /// Photometric noise σ (colour units, default 0.05).
    pub sigma: f64,
    /// Rounds of light-then-colour (default 4).
    pub rounds: usize,
    /// Vertices used at most (default 6000).
    pub max_samples: usize,
}

impl Default for LightFitOptions {
    fn default() -> Self {
        LightFitOptions {
            components: None,
            prior: 1.0,
            sigma: 0.05,
            rounds: 4,
            max_samples: 6000,
        }
    }
}

/// The result of [`fit_light_and_color`].
#[derive(Clone, Debug)]
pub struct LightFit {
    pub illumination: Illumination,
    /// β, in standard deviations.
    pub color: Vec<f64>,
    /// RMS colour difference model − photo over the samples (colour units).
    pub rms: f64,
    pub samples: usize,
}

/// One sample: observed colour, camera-frame normal, vertex id.
struct Sample {
    observed: [f64; 3],
    normal: [f64; 3],
    vertex: usize,
}

/// Fits the light and the colour coefficients to `photo` (see the module docs).
pub fn fit_light_and_color(
    model: &FaceModel,
    views: &VertexViews,
    photo: &Photo,
    options: &LightFitOptions,
) -> Result<LightFit, FaceError> {
    // Grazing views are left out: there a pixel mixes face and background.
    let candidates: Vec<usize> = (0..views.visible.len())
        .filter(|&i| views.visible[i] && views.cos_view[i] > MIN_COS_VIEW)
        .collect();
    let step = candidates.len().div_ceil(options.max_samples.max(1)).max(1);
    let samples: Vec<Sample> = candidates
        .iter()
        .step_by(step)
        .filter_map(|&i| {
            let [x, y] = views.pixel[i];
            photo.sample(x, y).map(|c| Sample {
                observed: c.map(f64::from),
                normal: views.normal[i],
                vertex: i,
            })
        })
        .collect();
    if samples.len() < 20 {
        return Err(FaceError::Invalid(format!(
            "only {} visible face vertices lie in the photo; the light cannot be fitted",
            samples.len()
        )));
    }
    let kc = model
        .color
        .num_components()
        .min(options.components.unwrap_or(usize::MAX));
    let mut beta = vec![0.0; kc];
    // Each vertex counts for the pixels it stands for (mean 1): MediaPipe's mesh, dense at
    // the eyes and lips, would otherwise fit the light and colour to the eyes and lips.
    let area = relative_areas(
        &samples
            .iter()
            .map(|s| views.area[s.vertex])
            .collect::<Vec<_>>(),
    );
    let mut robust = vec![1.0; samples.len()];
    let mut weights = area.clone();
    let mut light = ([0.3; 3], [0.7; 3], [0.0, 0.0, 1.0]);
    for _ in 0..options.rounds.max(1) {
        let albedos: Vec<[f64; 3]> = samples
            .iter()
            .map(|s| albedo(model, s.vertex, &beta))
            .collect();
        light = fit_light(&samples, &albedos, &weights);
        if kc > 0 {
            beta = fit_color(model, &samples, &weights, light, kc, options);
        }
        // Huber weights from the new residuals.
        let res: Vec<f64> = samples
            .iter()
            .map(|s| {
                let a = albedo(model, s.vertex, &beta);
                let m = shaded(a, s.normal, light);
                (0..3)
                    .map(|c| (m[c] - s.observed[c]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect();
        let mut sorted = res.clone();
        sorted.sort_by(f64::total_cmp);
        let scale = (1.5 * sorted[sorted.len() / 2]).max(1e-4);
        for (w, r) in robust.iter_mut().zip(&res) {
            *w = if *r <= scale { 1.0 } else { scale / r };
        }
        for ((w, a), h) in weights.iter_mut().zip(&area).zip(&robust) {
            *w = a * h;
        }
    }
    let rms = (samples
        .iter()
        .zip(&area)
        .map(|(s, a)| {
            let m = shaded(albedo(model, s.vertex, &beta), s.normal, light);
            a * (0..3).map(|c| (m[c] - s.observed[c]).powi(2)).sum::<f64>()
        })
        .sum::<f64>()
        / (3 * samples.len()) as f64)
        .sqrt();
    Ok(LightFit {
        illumination: illumination_of(light),
        color: beta,
        rms,
        samples: samples.len(),
    })
}

/// The renderer's illumination of `light`.
pub fn illumination_of((ambient, intensity, direction): Light) -> Illumination {
    Illumination {
        ambient: ambient.map(|v| v as f32),
        lights: vec![DirectedLight {
            direction,
            intensity: intensity.map(|v| v as f32),
        }],
        ..Illumination::default()
    }
}

/// `areas` scaled to mean 1 (all 1 when they sum to 0).
pub(crate) fn relative_areas(areas: &[f64]) -> Vec<f64> {
    let sum: f64 = areas.iter().sum();
    if sum > 0.0 && sum.is_finite() {
        let f = areas.len() as f64 / sum;
        areas.iter().map(|a| a * f).collect()
    } else {
        vec![1.0; areas.len()]
    }
}

/// The RMS colour difference model − photo (colour units) over the pixels of the vertices
/// the photo shows at less than a grazing angle (each vertex weighted by its area), with
/// colour coefficients `beta` under `light`.
pub fn photometric_rms(
    model: &FaceModel,
    views: &VertexViews,
    photo: &Photo,
    beta: &[f64],
    light: Light,
) -> f64 {
    let (mut sum, mut total) = (0.0, 0.0);
    for i in 0..views.visible.len() {
        if !(views.visible[i] && views.cos_view[i] > MIN_COS_VIEW) {
            continue;
        }
        let [x, y] = views.pixel[i];
        if let Some(o) = photo.sample(x, y) {
            let m = shaded(albedo(model, i, beta), views.normal[i], light);
            let a = views.area[i];
            sum += a * (0..3).map(|c| (m[c] - o[c] as f64).powi(2)).sum::<f64>();
            total += 3.0 * a;
        }
    }
    if total > 0.0 {
        (sum / total).sqrt()
    } else {
        0.0
    }
}

/// A = T̄ + Σ βᵢρᵢtᵢ at vertex `v`.
pub(crate) fn albedo(model: &FaceModel, v: usize, beta: &[f64]) -> [f64; 3] {
    let p = &model.color;
    let d = p.dim();
    std::array::from_fn(|c| {
        let mut a = p.mean[3 * v + c] as f64;
        for (i, &b) in beta.iter().enumerate() {
            a += b * p.sigma[i] * p.basis[i * d + 3 * v + c] as f64;
        }
        a
    })
}

/// (a, L, l): ambient, light intensity, light direction.
pub type Light = ([f64; 3], [f64; 3], [f64; 3]);

/// a_c + L_c max(0, ⟨n, l⟩) per channel.
pub(crate) fn shading(n: [f64; 3], (a, l_int, l): Light) -> [f64; 3] {
    let nl = dot(n, l).max(0.0);
    [0, 1, 2].map(|c| a[c] + l_int[c] * nl)
}

fn shaded(albedo: [f64; 3], n: [f64; 3], light: Light) -> [f64; 3] {
    let s = shading(n, light);
    [0, 1, 2].map(|c| albedo[c] * s[c])
}

/// Weighted least squares of `rows` (features) against `targets`.
fn solve(rows: &[Vec<f64>], targets: &[f64], weights: &[f64], ridge: f64) -> Vec<f64> {
    let m = rows[0].len();
    let mut a = Mat::<f64>::zeros(m, m);
    let mut b = Mat::<f64>::zeros(m, 1);
    for ((r, &t), &w) in rows.iter().zip(targets).zip(weights) {
        for i in 0..m {
            b[(i, 0)] += w * r[i] * t;
            for j in 0..m {
                a[(i, j)] += w * r[i] * r[j];
            }
        }
    }
    solved(a, &b, ridge)
}

/// The solution of (h + ridge·I) x = g (non-finite entries as 0).
fn solved(mut h: Mat<f64>, g: &Mat<f64>, ridge: f64) -> Vec<f64> {
    for i in 0..h.nrows() {
        h[(i, i)] += ridge;
    }
    let x = h.partial_piv_lu().solve(g);
    (0..h.nrows())
        .map(|i| {
            if x[(i, 0)].is_finite() {
                x[(i, 0)]
            } else {
                0.0
            }
        })
        .collect()
}

fn fit_light(samples: &[Sample], albedo: &[[f64; 3]], weights: &[f64]) -> Light {
    // 1. Unclamped: per channel (a_c, w_c).
    let mut w_sum = [0.0; 3];
    for c in 0..3 {
        let rows: Vec<Vec<f64>> = samples
            .iter()
            .zip(albedo)
            .map(|(s, a)| {
                let n = s.normal;
                vec![a[c], a[c] * n[0], a[c] * n[1], a[c] * n[2]]
            })
            .collect();
        let t: Vec<f64> = samples.iter().map(|s| s.observed[c]).collect();
        let x = solve(&rows, &t, weights, 1e-9);
        for k in 0..3 {
            w_sum[k] += x[1 + k];
        }
    }
    let direction = if w_sum.iter().map(|v| v * v).sum::<f64>() > 1e-12 {
        normalize(w_sum)
    } else {
        [0.0, 0.0, 1.0]
    };
    // 2. With the direction fixed and the clamp.
    let (mut ambient, mut intensity) = ([0.0; 3], [0.0; 3]);
    for c in 0..3 {
        let rows: Vec<Vec<f64>> = samples
            .iter()
            .zip(albedo)
            .map(|(s, a)| vec![a[c], a[c] * dot(s.normal, direction).max(0.0)])
            .collect();
        let t: Vec<f64> = samples.iter().map(|s| s.observed[c]).collect();
        let x = solve(&rows, &t, weights, 1e-9);
        ambient[c] = x[0];
        intensity[c] = x[1];
    }
    (ambient, intensity, direction)
}

fn fit_color(
    model: &FaceModel,
    samples: &[Sample],
    weights: &[f64],
    light: Light,
    kc: usize,
    options: &LightFitOptions,
) -> Vec<f64> {
    let p = &model.color;
    let d = p.dim();
    let rows_n = 3 * samples.len();
    let inv = 1.0 / options.sigma.max(1e-9);
    let mut j = Mat::<f64>::zeros(rows_n, kc);
    let mut r = Mat::<f64>::zeros(rows_n, 1);
    for (si, s) in samples.iter().enumerate() {
        let shade = shading(s.normal, light);
        let w = weights[si].sqrt() * inv;
        for c in 0..3 {
            let row = 3 * si + c;
            let at = 3 * s.vertex + c;
            r[(row, 0)] = w * (s.observed[c] - shade[c] * p.mean[at] as f64);
            for i in 0..kc {
                j[(row, i)] = w * shade[c] * p.sigma[i] * p.basis[i * d + at] as f64;
            }
        }
    }
    let h: Mat<f64> = j.transpose() * &j;
    let g: Mat<f64> = j.transpose() * &r;
    solved(h, &g, options.prior)
}
