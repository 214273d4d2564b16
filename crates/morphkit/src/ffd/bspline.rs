//! The uniform cubic B-spline basis of a B-spline lattice: local control with any number of
//! control points per axis (the answer to "uniform Bernstein grids are restrictive"; as in
//! Rueckert et al. 1999 and Lee, Wolberg & Shin 1997).
//!
//! K ≥ 2 control points sit at the uniform parameters 0, h, 2h, …, 1 with h = 1/(K − 1). The
//! parameter t ∈ [0, 1] falls in span s = ⌊t/h⌋ (the last span is closed) with local
//! coordinate u = t/h − s, and the value is the uniform cubic B-spline over the four points
//! s − 1 … s + 2:
//!
//! b₀ = (1 − u)³/6, b₁ = (3u³ − 6u² + 4)/6, b₂ = (−3u³ + 3u² + 3u + 1)/6, b₃ = u³/6.
//!
//! The two points beyond the ends are *phantoms* on the line through the end points,
//! c₋₁ = 2c₀ − c₁ and c_K = 2c_{K−1} − c_{K−2}, folded into the weights of the real points.
//! This gives, in one construction:
//! - **linear precision**: a lattice at rest is the identity map;
//! - **end interpolation**: at t = 0 the value is exactly c₀ (b₀c₋₁ + b₁c₀ + b₂c₁ with
//!   u = 0 is (2c₀ − c₁ + 4c₀ + c₁)/6), so a lattice whose boundary points are unmoved leaves
//!   its boundary unmoved, and the deformation is continuous with the identity outside;
//! - **local control**: a control point influences at most four spans; C² inside.
//!
//! Each weight evaluation is O(1); at most four weights are non-zero.
//!
//! ```
//! use morphkit::ffd::bspline::bspline_weights;
//! let (start, w) = bspline_weights(5, 0.0);
//! assert_eq!(start, 0);
//! assert!((w[0] - 1.0).abs() < 1e-15 && w[1].abs() < 1e-15);
//! ```

/// The first control point index and the (up to) four weights of points start … start + 3
/// (weights of indices ≥ K are zero) at parameter t, for K = `count` ≥ 2 control points.
pub fn bspline_weights(count: usize, t: f64) -> (usize, [f64; 4]) {
    let (start, w, _) = weights_impl(count, t, false);
    (start, w)
}

/// [`bspline_weights`] and the derivatives of the weights with respect to t.
pub fn bspline_weights_with_derivative(count: usize, t: f64) -> (usize, [f64; 4], [f64; 4]) {
    weights_impl(count, t, true)
}

fn weights_impl(count: usize, t: f64, derivative: bool) -> (usize, [f64; 4], [f64; 4]) {
    debug_assert!(count >= 2);
    let spans = (count - 1) as f64;
    let x = t * spans;
    let span = (x.floor().max(0.0) as usize).min(count - 2);
    let u = x - span as f64;
    let (u2, u3) = (u * u, u * u * u);
    let raw = [
        (1.0 - u) * (1.0 - u) * (1.0 - u) / 6.0,
        (3.0 * u3 - 6.0 * u2 + 4.0) / 6.0,
        (-3.0 * u3 + 3.0 * u2 + 3.0 * u + 1.0) / 6.0,
        u3 / 6.0,
    ];
    let raw_d = if derivative {
        [
            -(1.0 - u) * (1.0 - u) / 2.0 * spans,
            (9.0 * u2 - 12.0 * u) / 6.0 * spans,
            (-9.0 * u2 + 6.0 * u + 3.0) / 6.0 * spans,
            u2 / 2.0 * spans,
        ]
    } else {
        [0.0; 4]
    };
    let start = (span as isize - 1).clamp(0, count.saturating_sub(4) as isize) as usize;
    let (mut w, mut wd) = ([0.0; 4], [0.0; 4]);
    // Raw index r is control point span − 1 + r; phantoms −1 and K fold into the end points.
    let mut add = |index: isize, a: f64, ad: f64| {
        let mut put = |i: usize, f: f64| {
            w[i - start] += f * a;
            wd[i - start] += f * ad;
        };
        if index < 0 {
            put(0, 2.0);
            put(1, -1.0);
        } else if index as usize >= count {
            put(count - 1, 2.0);
            put(count - 2, -1.0);
        } else {
            put(index as usize, 1.0);
        }
    };
    for r in 0..4 {
        add(span as isize - 1 + r as isize, raw[r], raw_d[r]);
    }
    (start, w, wd)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partition_of_unity_linear_precision_end_interpolation() {
        for count in 2..=9 {
            for step in 0..=40 {
                let t = step as f64 / 40.0;
                let (start, w) = bspline_weights(count, t);
                let sum: f64 = w.iter().sum();
                let h = 1.0 / (count - 1) as f64;
                let lin: f64 = (0..4).map(|r| w[r] * (start + r) as f64 * h).sum();
                assert!((sum - 1.0).abs() < 1e-14, "K={count} t={t}");
                assert!((lin - t).abs() < 1e-14, "K={count} t={t}: {lin}");
                for (r, &wr) in w.iter().enumerate() {
                    if start + r >= count {
                        assert_eq!(wr, 0.0);
                    }
                }
            }
            let (s0, w0) = bspline_weights(count, 0.0);
            assert_eq!(s0, 0);
            assert!((w0[0] - 1.0).abs() < 1e-15);
            let (s1, w1) = bspline_weights(count, 1.0);
            assert!((w1[count - 1 - s1] - 1.0).abs() < 1e-15, "K={count}");
        }
    }

    #[test]
    fn derivative_matches_finite_difference() {
        let dense = |count: usize, t: f64| {
            let (s, w) = bspline_weights(count, t);
            let mut out = vec![0.0; count];
            for r in 0..4 {
                if s + r < count {
                    out[s + r] = w[r];
                }
            }
            out
        };
        for count in [2, 3, 4, 7] {
            for t in [0.05, 0.31, 0.5, 0.62, 0.97] {
                let (s, _, d) = bspline_weights_with_derivative(count, t);
                let (p, m) = (dense(count, t + 1e-6), dense(count, t - 1e-6));
                for r in 0..4 {
                    if s + r < count {
                        let fd = (p[s + r] - m[s + r]) / 2e-6;
                        assert!((fd - d[r]).abs() < 1e-6, "K={count} t={t} r={r}");
                    }
                }
            }
        }
    }
}
