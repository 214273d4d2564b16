//! The Bernstein basis of Sederberg & Parry's free-form deformation, and degree elevation.
//!
//! The degree-d Bernstein polynomials on [0, 1] are
//! Bᵢᵈ(t) = C(d, i) (1 − t)^(d−i) tⁱ, i = 0 … d. They are non-negative on [0, 1], sum to one
//! (partition of unity), and reproduce linear functions: Σ (i/d) Bᵢᵈ(t) = t, which is why a
//! lattice at rest is the identity map. Their derivatives are
//! d/dt Bᵢᵈ = d (Bᵢ₋₁ᵈ⁻¹ − Bᵢᵈ⁻¹).
//!
//! Evaluation here is by powers of t and 1 − t, O(d) per parameter, exact to a few ulps for
//! the degrees a lattice uses (the binomial coefficients are exact in f64 up to d = 56;
//! beyond that they are rounded but the basis still sums to one within rounding).
//!
//! **Degree elevation** (Farin, *Curves and Surfaces for CAGD*, §6.1): the same polynomial of
//! degree d written in degree d + 1 has control values
//! Qᵢ = (i/(d+1)) Pᵢ₋₁ + (1 − i/(d+1)) Pᵢ, i = 0 … d + 1, so an elevated lattice deforms
//! space exactly as before.
//!
//! ```
//! use morphkit::ffd::bernstein::bernstein;
//! let mut b = [0.0; 4];
//! bernstein(3, 0.5, &mut b);
//! assert_eq!(b, [0.125, 0.375, 0.375, 0.125]);
//! ```

/// The binomial coefficient C(n, k) as f64.
pub fn binomial(n: usize, k: usize) -> f64 {
    let k = k.min(n - k);
    (0..k).fold(1.0, |c, i| c * (n - i) as f64 / (i + 1) as f64)
}

/// Writes Bᵢᵈ(t), i = 0 … d, into `out[..=d]`.
///
/// # Panics
/// When `out` is shorter than d + 1.
pub fn bernstein(degree: usize, t: f64, out: &mut [f64]) {
    let out = &mut out[..=degree];
    // out[i] = C(d,i) tⁱ first, then multiplied by (1 − t)^(d−i) from the right.
    let mut p = 1.0;
    for (i, o) in out.iter_mut().enumerate() {
        *o = binomial(degree, i) * p;
        p *= t;
    }
    let mut q = 1.0;
    for o in out.iter_mut().rev() {
        *o *= q;
        q *= 1.0 - t;
    }
}

/// Writes the basis values into `value[..=d]` and their derivatives d/dt into
/// `derivative[..=d]`.
pub fn bernstein_with_derivative(degree: usize, t: f64, value: &mut [f64], derivative: &mut [f64]) {
    bernstein(degree, t, value);
    let derivative = &mut derivative[..=degree];
    if degree == 0 {
        derivative[0] = 0.0;
        return;
    }
    // d/dt Bᵢᵈ = d (Bᵢ₋₁ᵈ⁻¹ − Bᵢᵈ⁻¹), with the degree d − 1 basis in the derivative slots.
    bernstein(degree - 1, t, derivative);
    let d = degree as f64;
    let mut previous = 0.0;
    for i in 0..=degree {
        let current = if i < degree { derivative[i] } else { 0.0 };
        derivative[i] = d * (previous - current);
        previous = current;
    }
}

/// Degree elevation of a sequence of control values P₀ … P_d (any vector type given as
/// `[f64; 3]`): returns the d + 2 values of the same polynomial in degree d + 1.
pub fn elevate(values: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let d1 = values.len() as f64; // d + 1
    (0..=values.len())
        .map(|i| {
            let a = i as f64 / d1;
            let prev = if i > 0 { values[i - 1] } else { [0.0; 3] };
            let cur = values.get(i).copied().unwrap_or([0.0; 3]);
            std::array::from_fn(|c| a * prev[c] + (1.0 - a) * cur[c])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partition_of_unity_and_linear_precision() {
        let mut b = [0.0; 12];
        for d in 1..=11 {
            for step in 0..=20 {
                let t = step as f64 / 20.0;
                bernstein(d, t, &mut b);
                let sum: f64 = b[..=d].iter().sum();
                let lin: f64 = (0..=d).map(|i| i as f64 / d as f64 * b[i]).sum();
                assert!((sum - 1.0).abs() < 1e-14, "d={d} t={t}");
                assert!((lin - t).abs() < 1e-14, "d={d} t={t}");
            }
        }
    }

    #[test]
    fn derivative_matches_finite_difference() {
        let (mut v, mut d, mut vp, mut vm) = ([0.0; 8], [0.0; 8], [0.0; 8], [0.0; 8]);
        for degree in 1..=7 {
            for t in [0.0, 0.13, 0.5, 0.77, 1.0] {
                bernstein_with_derivative(degree, t, &mut v, &mut d);
                let h = 1e-6;
                bernstein(degree, t + h, &mut vp);
                bernstein(degree, t - h, &mut vm);
                for i in 0..=degree {
                    let fd = (vp[i] - vm[i]) / (2.0 * h);
                    assert!((fd - d[i]).abs() < 1e-7, "degree {degree} i {i} t {t}");
                }
            }
        }
    }

    #[test]
    fn elevation_keeps_the_polynomial() {
        let p = [[0.0, 1.0, 2.0], [3.0, -1.0, 0.5], [1.0, 1.0, 1.0]];
        let q = elevate(&p);
        assert_eq!(q.len(), 4);
        let (mut bp, mut bq) = ([0.0; 3], [0.0; 4]);
        for t in [0.0, 0.3, 0.6, 1.0] {
            bernstein(2, t, &mut bp);
            bernstein(3, t, &mut bq);
            for c in 0..3 {
                let a: f64 = (0..3).map(|i| bp[i] * p[i][c]).sum();
                let b: f64 = (0..4).map(|i| bq[i] * q[i][c]).sum();
                assert!((a - b).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn binomials() {
        assert_eq!(binomial(5, 2), 10.0);
        assert_eq!(binomial(10, 0), 1.0);
        assert_eq!(binomial(10, 10), 1.0);
        assert_eq!(binomial(20, 10), 184756.0);
        // Over the smaller of k and n − k: exact where the long product would round
        // (58 factors of C(60, i) pass 2⁵³).
        assert_eq!(binomial(60, 58), 1770.0);
        assert_eq!(binomial(60, 58), binomial(60, 2));
    }
}
