//! Principal component analysis of m sample vectors of dimension d (shapes: d = 3n
//! coordinates; colours: d = 3n channels), by the eigen-decomposition of the m×m Gram matrix.
//!
//! With the centred data X = [x₁ − x̄, …, xₘ − x̄] (d × m), the thin SVD X = U Σ Vᵀ gives the
//! principal directions U. When m ≪ d it is cheaper to decompose G = XᵀX = V Σ² Vᵀ (m × m,
//! O(d m²) to form, O(m³) to decompose) and recover U = X V Σ⁻¹ (O(d m k)), which is what
//! this module does (Turk & Pentland's "snapshot" trick, 1991). The standard deviation of the
//! data along uᵢ is σᵢ = sᵢ / √(m − 1).
//!
//! Guarantees: components are sorted by decreasing variance; at most m − 1 are kept (the
//! centred data has rank ≤ m − 1), and components whose eigenvalue is below 10⁻¹⁰ of the
//! largest are dropped as numerically zero. The Gram matrix squares the condition number, so
//! directions with σᵢ/σ₁ below ~10⁻⁶ lose accuracy; with all kept components every training
//! sample is reproduced to ~10⁻⁷ relative (the basis is stored as f32).
//! Heavy products run in parallel over row blocks of X (rayon), each a faer matrix product.
//!
//! ```
//! use morphkit::face::pca::{pca, ComponentCount};
//! // Three samples of dimension 4.
//! let data = vec![1.0, 0.0, 0.0, 0.0,   -1.0, 0.0, 0.0, 0.0,   0.0, 0.5, 0.0, 0.0];
//! let p = pca(data, 4, ComponentCount::All).unwrap();
//! assert_eq!(p.num_components(), 2);
//! assert!(p.sigma[0] >= p.sigma[1]);
//! ```

use super::FaceError;
use faer::{Mat, MatRef, Side};
use rayon::prelude::*;

/// How many components to keep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ComponentCount {
    /// Every component with a non-zero variance (at most m − 1).
    All,
    /// The first k (an error if fewer exist).
    Fixed(usize),
    /// The fewest components whose variances add up to at least this fraction (0, 1] of the
    /// total variance.
    Variance(f64),
}

/// A principal component model of vectors of dimension `dim`: x = mean + Σᵢ cᵢ σᵢ bᵢ.
#[derive(Clone, Debug, PartialEq)]
pub struct Pca {
    /// The mean, `dim` values.
    pub mean: Vec<f32>,
    /// The orthonormal components, row-major: component i is `basis[i*dim..(i+1)*dim]`.
    pub basis: Vec<f32>,
    /// The standard deviation of the training data along each component, decreasing.
    pub sigma: Vec<f64>,
    /// The total variance of the training data (sum over all components, kept or not).
    pub total_variance: f64,
}

impl Pca {
    /// No components and no mean (dimension 0): the expression part of a model without one.
    pub fn empty() -> Pca {
        Pca {
            mean: Vec::new(),
            basis: Vec::new(),
            sigma: Vec::new(),
            total_variance: 0.0,
        }
    }

    /// The dimension of the vectors.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// The number of components k.
    pub fn num_components(&self) -> usize {
        self.sigma.len()
    }

    /// Component `i` (unit length).
    ///
    /// # Panics
    /// If `i >= self.num_components()`.
    pub fn component(&self, i: usize) -> &[f32] {
        &self.basis[i * self.dim()..(i + 1) * self.dim()]
    }

    /// The fraction of the total variance explained by the first 1, 2, …, k components.
    pub fn variance_explained(&self) -> Vec<f64> {
        let mut sum = 0.0;
        self.sigma
            .iter()
            .map(|s| {
                sum += s * s;
                if self.total_variance > 0.0 {
                    sum / self.total_variance
                } else {
                    1.0
                }
            })
            .collect()
    }

    /// The vector with coefficients `c` (standard deviations): mean + Σᵢ cᵢ σᵢ bᵢ. Missing
    /// trailing coefficients count as 0.
    ///
    /// # Panics
    /// If `c` has more than k coefficients.
    pub fn reconstruct(&self, c: &[f64]) -> Vec<f64> {
        assert!(
            c.len() <= self.num_components(),
            "more coefficients than components"
        );
        let d = self.dim();
        let w: Vec<f64> = c.iter().zip(&self.sigma).map(|(c, s)| c * s).collect();
        let mut out: Vec<f64> = self.mean.iter().map(|&v| v as f64).collect();
        const CHUNK: usize = 8192;
        out.par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(b, chunk)| {
                let start = b * CHUNK;
                for (i, &wi) in w.iter().enumerate() {
                    if wi == 0.0 {
                        continue;
                    }
                    let row = &self.basis[i * d + start..i * d + start + chunk.len()];
                    for (o, &r) in chunk.iter_mut().zip(row) {
                        *o += wi * r as f64;
                    }
                }
            });
        out
    }

    /// The coefficients of `x` under the prior p(c) ∝ exp(−½‖c‖²) with weight `prior` (λ):
    /// the minimiser of ‖Σᵢ cᵢσᵢbᵢ − (x − mean)‖² + λ‖c‖², which for an orthonormal basis is
    /// cᵢ = σᵢ bᵢ·(x − mean) / (σᵢ² + λ). λ = 0 is the orthogonal projection; λ is in the units
    /// of σ² (cm² for shapes). Components with σᵢ = 0 get 0.
    ///
    /// # Panics
    /// If `x.len() != self.dim()`.
    pub fn project(&self, x: &[f64], prior: f64) -> Vec<f64> {
        assert_eq!(x.len(), self.dim(), "vector of the wrong dimension");
        let r: Vec<f64> = x
            .iter()
            .zip(&self.mean)
            .map(|(x, &m)| x - m as f64)
            .collect();
        (0..self.num_components())
            .into_par_iter()
            .map(|i| {
                let s = self.sigma[i];
                let dot: f64 = self
                    .component(i)
                    .iter()
                    .zip(&r)
                    .map(|(&b, r)| b as f64 * r)
                    .sum();
                if s * s + prior > 0.0 {
                    s * dot / (s * s + prior)
                } else {
                    0.0
                }
            })
            .collect()
    }
}

/// Rows per block of the parallel products.
const BLOCK: usize = 4096;

/// The principal components of m samples of dimension `dim`, stored one after another in
/// `data` (sample j is `data[j*dim..(j+1)*dim]`; the buffer is centred in place and dropped).
///
/// Errors: fewer than 2 samples, `data.len()` not a multiple of `dim`, non-finite values, or a
/// [`ComponentCount`] that cannot be met.
pub fn pca(mut data: Vec<f64>, dim: usize, count: ComponentCount) -> Result<Pca, FaceError> {
    if dim == 0 || !data.len().is_multiple_of(dim) {
        return Err(FaceError::Invalid(format!(
            "PCA: {} values are not a whole number of samples of dimension {dim}",
            data.len()
        )));
    }
    let m = data.len() / dim;
    if m < 2 {
        return Err(FaceError::Invalid(format!(
            "PCA needs at least 2 samples, got {m}"
        )));
    }
    if let Some(i) = data.iter().position(|v| !v.is_finite()) {
        return Err(FaceError::Invalid(format!(
            "PCA: sample {}, value {} is not finite",
            i / dim,
            i % dim
        )));
    }
    let mut mean = vec![0.0f64; dim];
    for sample in data.chunks_exact(dim) {
        for (a, v) in mean.iter_mut().zip(sample) {
            *a += v;
        }
    }
    mean.iter_mut().for_each(|a| *a /= m as f64);
    data.par_chunks_mut(dim).for_each(|s| {
        for (v, a) in s.iter_mut().zip(&mean) {
            *v -= a;
        }
    });
    let x = MatRef::from_column_major_slice(&data, dim, m);
    let blocks: Vec<(usize, usize)> = (0..dim)
        .step_by(BLOCK)
        .map(|r| (r, BLOCK.min(dim - r)))
        .collect();
    let gram = blocks
        .par_iter()
        .map(|&(r, len)| {
            let b = x.subrows(r, len);
            b.transpose() * b
        })
        .reduce(|| Mat::<f64>::zeros(m, m), |a, b| a + b);
    let total: f64 = (0..m).map(|i| gram[(i, i)]).sum::<f64>() / (m - 1) as f64;
    let evd = gram
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| FaceError::Invalid("PCA: the eigen-decomposition did not converge".into()))?;
    let (values, vectors) = (evd.S(), evd.U());
    // Descending order.
    let lambda: Vec<f64> = (0..m).rev().map(|i| values[i].max(0.0)).collect();
    let largest = lambda[0];
    let rank = lambda
        .iter()
        .take(m - 1)
        .take_while(|&&l| l > largest * 1e-10 && l > 0.0)
        .count();
    let k = match count {
        ComponentCount::All => rank,
        ComponentCount::Fixed(k) => {
            if k == 0 || k > rank {
                return Err(FaceError::Invalid(format!(
                    "{k} components requested; the {m} samples have {rank} (at most m − 1 = {})",
                    m - 1
                )));
            }
            k
        }
        ComponentCount::Variance(f) => {
            if !(f > 0.0 && f <= 1.0) {
                return Err(FaceError::Invalid(format!(
                    "variance fraction {f} is not in (0, 1]"
                )));
            }
            let all: f64 = lambda.iter().sum();
            let mut sum = 0.0;
            let mut k = 0;
            while k < rank && sum < f * all * (1.0 - 1e-12) {
                sum += lambda[k];
                k += 1;
            }
            k.max(1).min(rank)
        }
    };
    // W = V_k Σ_k⁻¹, so that U = X W.
    let w = Mat::<f64>::from_fn(m, k, |i, j| vectors[(i, m - 1 - j)] / lambda[j].sqrt());
    let mut parts: Vec<Mat<f64>> = blocks
        .par_iter()
        .map(|&(r, len)| x.subrows(r, len) * &w)
        .collect();
    // The Gram route squares the condition number: small components come out slightly
    // non-orthogonal. Löwdin's symmetric orthonormalisation U ← U (UᵀU)^(−½) restores
    // orthonormality (and so exact reconstruction) while staying closest to U.
    let c = parts
        .par_iter()
        .map(|p| p.transpose() * p)
        .reduce(|| Mat::<f64>::zeros(k, k), |a, b| a + b);
    let off = (0..k)
        .flat_map(|i| (0..k).map(move |j| (i, j)))
        .map(|(i, j)| (c[(i, j)] - if i == j { 1.0 } else { 0.0 }).abs())
        .fold(0.0, f64::max);
    if off > 1e-12 {
        let e = c.self_adjoint_eigen(Side::Lower).map_err(|_| {
            FaceError::Invalid("PCA: the orthonormalisation did not converge".into())
        })?;
        let (q, dv) = (e.U(), e.S());
        let inv_sqrt = Mat::<f64>::from_fn(k, k, |i, j| {
            (0..k)
                .map(|t| q[(i, t)] * q[(j, t)] / dv[t].max(1e-300).sqrt())
                .sum()
        });
        parts = parts.par_iter().map(|p| p * &inv_sqrt).collect();
    }
    let mut basis = vec![0.0f32; k * dim];
    basis.par_chunks_mut(dim).enumerate().for_each(|(j, row)| {
        for (&(r, len), part) in blocks.iter().zip(&parts) {
            for i in 0..len {
                row[r + i] = part[(i, j)] as f32;
            }
        }
    });
    let sigma = lambda[..k]
        .iter()
        .map(|l| (l / (m - 1) as f64).sqrt())
        .collect();
    Ok(Pca {
        mean: mean.iter().map(|&v| v as f32).collect(),
        basis,
        sigma,
        total_variance: total,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::Rng;

    fn random(m: usize, d: usize, seed: u64) -> Vec<f64> {
        let mut rng = Rng::new(seed);
        // Anisotropic: sample j = Σ_t z_t · scale_t · e_t on a few random directions.
        let dirs: Vec<Vec<f64>> = (0..m + 2)
            .map(|_| (0..d).map(|_| rng.normal()).collect())
            .collect();
        (0..m)
            .flat_map(|_| {
                let z: Vec<f64> = (0..dirs.len())
                    .map(|t| rng.normal() / (1.0 + t as f64))
                    .collect();
                (0..d)
                    .map(|i| 3.0 + dirs.iter().zip(&z).map(|(e, z)| e[i] * z).sum::<f64>())
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    #[test]
    fn orthonormal_descending_and_reconstructs_every_sample() {
        let (m, d) = (12, 9000);
        let data = random(m, d, 4);
        let p = pca(data.clone(), d, ComponentCount::All).unwrap();
        assert_eq!(p.num_components(), m - 1);
        for i in 0..p.num_components() {
            for j in 0..=i {
                let dot: f64 = p
                    .component(i)
                    .iter()
                    .zip(p.component(j))
                    .map(|(&a, &b)| a as f64 * b as f64)
                    .sum();
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((dot - want).abs() < 1e-5, "{i} {j} {dot}");
            }
        }
        assert!(p.sigma.windows(2).all(|w| w[0] >= w[1]));
        for s in data.chunks_exact(d) {
            let c = p.project(s, 0.0);
            let r = p.reconstruct(&c);
            let err: f64 = r
                .iter()
                .zip(s)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt();
            let norm: f64 = s.iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!(err / norm < 1e-5, "{}", err / norm);
        }
        let ve = p.variance_explained();
        assert!((ve.last().unwrap() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn component_counts() {
        let d = 50;
        let data = random(8, d, 1);
        assert_eq!(
            pca(data.clone(), d, ComponentCount::Fixed(3))
                .unwrap()
                .num_components(),
            3
        );
        assert!(pca(data.clone(), d, ComponentCount::Fixed(8)).is_err());
        let p = pca(data.clone(), d, ComponentCount::Variance(0.9)).unwrap();
        let ve = p.variance_explained();
        assert!(*ve.last().unwrap() >= 0.9 - 1e-12);
        if ve.len() > 1 {
            assert!(ve[ve.len() - 2] < 0.9);
        }
        assert!(pca(data[..d].to_vec(), d, ComponentCount::All).is_err());
    }
}
