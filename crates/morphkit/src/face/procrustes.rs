//! Similarity alignment of point sets with known correspondences.
//!
//! [`similarity_fit`] is Umeyama's closed form ("Least-squares estimation of transformation
//! parameters between two point patterns", IEEE PAMI 1991): the scale s, rotation R (a proper
//! rotation, det R = +1) and translation t minimising Σⱼ ‖s R xⱼ + t − yⱼ‖², from the SVD of
//! the 3×3 cross-covariance, O(n). [`generalized_procrustes`] aligns m shapes to their common
//! mean (Gower 1975): align every shape to the current reference, average, fix the gauge by
//! aligning the mean back onto the first shape (so the units and pose stay those of the
//! first face), repeat until the mean is still — O(iterations · m · n). Degenerate sets (all points equal) get the
//! translation only.

use faer::Mat;
use rayon::prelude::*;

/// x ↦ s R x + t.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Similarity {
    pub scale: f64,
    /// Row-major rotation matrix.
    pub rotation: [[f64; 3]; 3],
    pub translation: [f64; 3],
}

impl Similarity {
    /// The identity map.
    pub const IDENTITY: Similarity = Similarity {
        scale: 1.0,
        rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        translation: [0.0; 3],
    };

    /// s R p + t.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        std::array::from_fn(|i| {
            self.scale * (r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2]) + self.translation[i]
        })
    }

    /// The inverse map, x ↦ Rᵀ(x − t)/s.
    pub fn inverse(&self) -> Similarity {
        let r = &self.rotation;
        let rt: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| r[j][i]));
        let s = 1.0 / self.scale;
        let t = self.translation;
        let translation =
            std::array::from_fn(|i| -s * (rt[i][0] * t[0] + rt[i][1] * t[1] + rt[i][2] * t[2]));
        Similarity {
            scale: s,
            rotation: rt,
            translation,
        }
    }
}

fn centroid(p: &[[f64; 3]]) -> [f64; 3] {
    let n = p.len().max(1) as f64;
    let mut c = [0.0; 3];
    for q in p {
        for k in 0..3 {
            c[k] += q[k] / n;
        }
    }
    c
}

/// The similarity that best maps `from` onto `to` (same length) in least squares.
///
/// # Panics
/// If the lengths differ.
pub fn similarity_fit(from: &[[f64; 3]], to: &[[f64; 3]]) -> Similarity {
    assert_eq!(from.len(), to.len(), "point sets of different sizes");
    let (cx, cy) = (centroid(from), centroid(to));
    let mut cov = [[0.0f64; 3]; 3];
    let mut var = 0.0;
    for (x, y) in from.iter().zip(to) {
        let a = [x[0] - cx[0], x[1] - cx[1], x[2] - cx[2]];
        let b = [y[0] - cy[0], y[1] - cy[1], y[2] - cy[2]];
        for i in 0..3 {
            for j in 0..3 {
                cov[i][j] += b[i] * a[j];
            }
        }
        var += a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
    }
    let translate_only = Similarity {
        translation: [cy[0] - cx[0], cy[1] - cx[1], cy[2] - cx[2]],
        ..Similarity::IDENTITY
    };
    if var == 0.0 || !var.is_finite() {
        return translate_only;
    }
    let m = Mat::<f64>::from_fn(3, 3, |i, j| cov[i][j]);
    let Ok(svd) = m.svd() else {
        return translate_only;
    };
    let (u, s, v) = (svd.U(), svd.S(), svd.V());
    let det = |a: faer::MatRef<'_, f64>| {
        a[(0, 0)] * (a[(1, 1)] * a[(2, 2)] - a[(1, 2)] * a[(2, 1)])
            - a[(0, 1)] * (a[(1, 0)] * a[(2, 2)] - a[(1, 2)] * a[(2, 0)])
            + a[(0, 2)] * (a[(1, 0)] * a[(2, 1)] - a[(1, 1)] * a[(2, 0)])
    };
    let d = [1.0, 1.0, if det(u) * det(v) < 0.0 { -1.0 } else { 1.0 }];
    let rotation: [[f64; 3]; 3] = std::array::from_fn(|i| {
        std::array::from_fn(|j| (0..3).map(|k| u[(i, k)] * d[k] * v[(j, k)]).sum())
    });
    let scale = (0..3).map(|k| s[k] * d[k]).sum::<f64>() / var;
    let rc: [f64; 3] =
        std::array::from_fn(|i| scale * (0..3).map(|j| rotation[i][j] * cx[j]).sum::<f64>());
    Similarity {
        scale,
        rotation,
        translation: std::array::from_fn(|i| cy[i] - rc[i]),
    }
}

/// Aligns `shapes` (all of one length) in place to their common mean by similarities;
/// returns the map applied to each and the reference every shape was fitted to (the mean up
/// to the gauge). The reference keeps the first shape's pose and size. Iterates until it
/// moves by less than 10⁻¹² of its size, at most `iterations` times.
pub fn generalized_procrustes(
    shapes: &mut [Vec<[f64; 3]>],
    iterations: usize,
) -> (Vec<Similarity>, Vec<[f64; 3]>) {
    let Some(first) = shapes.first().cloned() else {
        return (Vec::new(), Vec::new());
    };
    let originals: Vec<Vec<[f64; 3]>> = shapes.to_vec();
    let mut reference = first.clone();
    let mut maps = vec![Similarity::IDENTITY; shapes.len()];
    for _ in 0..iterations.max(1) {
        maps = originals
            .par_iter()
            .map(|s| similarity_fit(s, &reference))
            .collect();
        let n = first.len();
        let mut mean = vec![[0.0; 3]; n];
        for (s, t) in originals.iter().zip(&maps) {
            for (m, p) in mean.iter_mut().zip(s) {
                let q = t.apply(*p);
                for k in 0..3 {
                    m[k] += q[k] / shapes.len() as f64;
                }
            }
        }
        let gauge = similarity_fit(&mean, &first);
        let next: Vec<[f64; 3]> = mean.iter().map(|p| gauge.apply(*p)).collect();
        let change: f64 = next
            .iter()
            .zip(&reference)
            .map(|(a, b)| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>())
            .sum();
        let size: f64 = next
            .iter()
            .map(|a| a.iter().map(|v| v * v).sum::<f64>())
            .sum();
        reference = next;
        if change <= 1e-24 * size {
            break;
        }
    }
    maps = originals
        .par_iter()
        .map(|s| similarity_fit(s, &reference))
        .collect();
    for (s, t) in shapes.iter_mut().zip(&maps) {
        for p in s.iter_mut() {
            *p = t.apply(*p);
        }
    }
    (maps, reference)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_similarity() {
        let from: Vec<[f64; 3]> = (0..20)
            .map(|i| [(i as f64).sin(), (i as f64 * 0.7).cos(), i as f64 * 0.1])
            .collect();
        let (c, s) = (0.6f64.cos(), 0.6f64.sin());
        let truth = Similarity {
            scale: 1.7,
            rotation: [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
            translation: [1.0, -2.0, 3.0],
        };
        let to: Vec<[f64; 3]> = from.iter().map(|p| truth.apply(*p)).collect();
        let fit = similarity_fit(&from, &to);
        assert!((fit.scale - 1.7).abs() < 1e-12);
        for (p, q) in from.iter().zip(&to) {
            let r = fit.apply(*p);
            assert!((0..3).all(|k| (r[k] - q[k]).abs() < 1e-10));
            let back = fit.inverse().apply(*q);
            assert!((0..3).all(|k| (back[k] - p[k]).abs() < 1e-10));
        }
    }
}
