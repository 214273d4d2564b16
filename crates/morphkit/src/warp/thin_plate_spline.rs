//! The thin-plate spline warp (Bookstein 1989): smooth everywhere and exact at the control
//! points, so straight lines are not kinked at triangle edges as in the piecewise affine warp.
//!
//! # Definition
//! The backward map s(p), from an output pixel p to its source position, is
//! s(p) = a₀ + a₁x + a₂y + Σᵢ wᵢ U(|p − x′ᵢ|), with U(r) = r² log r² and x′ᵢ the destination
//! points; the wᵢ and a are the solution of the (n + 3)² system
//! `[K + λI, P; Pᵀ, 0] [w; a] = [s; 0]`, Kᵢⱼ = U(|x′ᵢ − x′ⱼ|), Pᵢ = (1, x′ᵢ, y′ᵢ), solved once
//! per coordinate by LU with partial pivoting (faer). λ = 0 interpolates exactly; λ > 0 gives a
//! smoothing spline. Coordinates are centred and scaled to unit size first, which changes the
//! spline only by an affine term it absorbs, and keeps the system well conditioned.
//!
//! # Evaluation within a tolerance
//! Evaluating s(p) costs O(n) per pixel. Instead the map is evaluated exactly on a grid of
//! cells that is refined until bilinear interpolation inside each cell is within the
//! tolerance of the exact map ([`refined_grid`](crate::raster::refined_grid)).
//!
//! # Complexity
//! O(n³) setup (n = 2,000 control points takes about a second); evaluation O(n) per grid node,
//! O(1) per pixel.

use super::outside_hull::warped_within;
use super::{ControlPoints, WarpError};
use crate::geom::{orient2d, Point2};
use crate::raster::image_warp::{Warp, WarpSettings, Warped};
use crate::raster::refined_grid::warp_by_map;
use crate::raster::{Image, ImageView, Interpolation, Sample};
use faer::linalg::solvers::Solve;
use faer::Mat;

/// U(r) = r² log r², as a function of r² (0 at 0). The logarithm is computed inline without
/// branches or calls — exponent and mantissa split, then ln m = 2 atanh((m − 1)/(m + 1)) by
/// its series to s²⁰ (relative error below 1e-15) — so that the loop over the control points
/// vectorises.
#[inline(always)]
fn kernel(r2: f64) -> f64 {
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    let bits = r2.to_bits();
    let exponent = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000); // [1, 2)
    let big = m > std::f64::consts::SQRT_2;
    let (m, e) = if big {
        (0.5 * m, (exponent + 1) as f64)
    } else {
        (m, exponent as f64)
    };
    let s = (m - 1.0) / (m + 1.0);
    let z = s * s;
    let mut series = 1.0 / 21.0;
    for k in (1..10).rev() {
        series = series * z + 1.0 / (2 * k + 1) as f64;
    }
    let ln_m = 2.0 * s * (series * z + 1.0);
    let ln = e * LN2_HI + (e * LN2_LO + ln_m);
    if r2 > 1e-300 {
        r2 * ln
    } else {
        0.0
    }
}

/// A fitted thin-plate spline backward map.
#[derive(Clone, Debug)]
pub struct ThinPlateSpline {
    /// Destination points, normalised: (p − centre) · scale.
    /// Destination points, normalised, as separate x and y arrays (for vectorisation).
    cx: Vec<f64>,
    cy: Vec<f64>,
    /// Kernel weights for the x and y source coordinate.
    wx: Vec<f64>,
    wy: Vec<f64>,
    /// Affine part: source = a[0] + a[1]·x̂ + a[2]·ŷ per coordinate (normalised x̂, ŷ).
    affine: [[f64; 3]; 2],
    centre: [f64; 2],
    scale: f64,
    /// Anti-alias where the spline shrinks the image (supersampling by the local Jacobian).
    /// Default false.
    pub antialias: bool,
    /// With [`Outside::Transparent`](super::Outside::Transparent): the hull of the user's
    /// destination points, outside which the output is cleared.
    hull: Option<Vec<Point2>>,
}

impl ThinPlateSpline {
    /// Fits the spline through the control points (destination → source) with smoothing
    /// `regularization` (λ ≥ 0, 0 = exact interpolation, in units of the normalised kernel).
    pub fn new(points: &ControlPoints, regularization: f64) -> Result<Self, WarpError> {
        let (dst, src) = (&points.dst, &points.src);
        let n = dst.len();
        if n < 3 {
            return Err(WarpError::TooFewPoints {
                count: n,
                needed: 3,
            });
        }
        if dst.iter().all(|&p| orient2d(dst[0], dst[1], p) == 0.0) {
            return Err(WarpError::Degenerate("all destination points are collinear; a thin-plate spline needs three that are not"));
        }
        let (lo, hi) = crate::geom::bounding_box(dst).expect("non-empty");
        let centre = [(lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0];
        let scale = 1.0 / (hi.x - lo.x).max(hi.y - lo.y).max(f64::MIN_POSITIVE);
        let centres: Vec<[f64; 2]> = dst
            .iter()
            .map(|p| [(p.x - centre[0]) * scale, (p.y - centre[1]) * scale])
            .collect();
        let m = n + 3;
        let a = Mat::<f64>::from_fn(m, m, |i, j| match (i < n, j < n) {
            (true, true) => {
                let (p, q) = (centres[i], centres[j]);
                kernel((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2))
                    + if i == j { regularization } else { 0.0 }
            }
            (true, false) => [1.0, centres[i][0], centres[i][1]][j - n],
            (false, true) => [1.0, centres[j][0], centres[j][1]][i - n],
            (false, false) => 0.0,
        });
        let b = Mat::<f64>::from_fn(m, 2, |i, k| {
            if i < n {
                if k == 0 {
                    src[i].x
                } else {
                    src[i].y
                }
            } else {
                0.0
            }
        });
        let x = a.partial_piv_lu().solve(&b);
        if (0..m).any(|i| !x[(i, 0)].is_finite() || !x[(i, 1)].is_finite()) {
            return Err(WarpError::Degenerate(
                "the thin-plate spline system is singular for these points",
            ));
        }
        let (wx, wy) = (
            (0..n).map(|i| x[(i, 0)]).collect(),
            (0..n).map(|i| x[(i, 1)]).collect(),
        );
        let (cx, cy) = (
            centres.iter().map(|c| c[0]).collect(),
            centres.iter().map(|c| c[1]).collect(),
        );
        let affine = [
            [x[(n, 0)], x[(n + 1, 0)], x[(n + 2, 0)]],
            [x[(n, 1)], x[(n + 1, 1)], x[(n + 2, 1)]],
        ];
        Ok(ThinPlateSpline {
            cx,
            cy,
            wx,
            wy,
            affine,
            centre,
            scale,
            antialias: false,
            hull: points.transparent_hull(),
        })
    }

    #[inline]
    fn normalise(&self, x: f64, y: f64) -> [f64; 2] {
        [
            (x - self.centre[0]) * self.scale,
            (y - self.centre[1]) * self.scale,
        ]
    }

    /// The exact source position of output point (x, y): O(n).
    pub fn source_at(&self, x: f64, y: f64) -> [f64; 2] {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has AVX2 and FMA (checked just above).
            return unsafe { self.source_at_avx2(x, y) };
        }
        self.source_at_portable(x, y)
    }

    /// [`source_at`](Self::source_at) compiled for AVX2 and FMA (4-wide vectorised kernel).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn source_at_avx2(&self, x: f64, y: f64) -> [f64; 2] {
        self.source_at_portable(x, y)
    }

    #[inline(always)]
    fn source_at_portable(&self, x: f64, y: f64) -> [f64; 2] {
        let [u, v] = self.normalise(x, y);
        let (mut sx, mut sy) = (
            self.affine[0][0] + self.affine[0][1] * u + self.affine[0][2] * v,
            self.affine[1][0] + self.affine[1][1] * u + self.affine[1][2] * v,
        );
        // Kernel values a block at a time (a loop without a reduction, which vectorises), then
        // the weighted sums.
        const BLOCK: usize = 64;
        let mut k = [0.0f64; BLOCK];
        for start in (0..self.cx.len()).step_by(BLOCK) {
            let end = (start + BLOCK).min(self.cx.len());
            let k = &mut k[..end - start];
            for ((kk, cx), cy) in k
                .iter_mut()
                .zip(&self.cx[start..end])
                .zip(&self.cy[start..end])
            {
                *kk = kernel((u - cx) * (u - cx) + (v - cy) * (v - cy));
            }
            // Four partial sums per coordinate, so the additions do not wait on each other.
            let (mut ax, mut ay) = ([0.0f64; 4], [0.0f64; 4]);
            let (wx, wy) = (&self.wx[start..end], &self.wy[start..end]);
            let whole = k.len() / 4 * 4;
            for i in (0..whole).step_by(4) {
                for j in 0..4 {
                    ax[j] += wx[i + j] * k[i + j];
                    ay[j] += wy[i + j] * k[i + j];
                }
            }
            for i in whole..k.len() {
                ax[0] += wx[i] * k[i];
                ay[0] += wy[i] * k[i];
            }
            sx += (ax[0] + ax[1]) + (ax[2] + ax[3]);
            sy += (ay[0] + ay[1]) + (ay[2] + ay[3]);
        }
        [sx, sy]
    }

    /// The exact source position of output point `p`.
    pub fn source_of(&self, p: Point2) -> Point2 {
        let [x, y] = self.source_at(p.x, p.y);
        Point2::new(x, y)
    }

    /// Warps `img` into an image of the same size, interpolating the map within `tolerance`
    /// pixels of the exact spline. Returns the image and the largest deviation measured at
    /// the check points (see [`refined_grid`](crate::raster::refined_grid)).
    pub fn warp<'v, T: Sample>(
        &self,
        img: impl Into<ImageView<'v, T>>,
        interpolation: Interpolation,
        tolerance: f64,
    ) -> (Image<T>, f64) {
        let img = img.into();
        let settings = WarpSettings {
            interpolation,
            antialias: self.antialias,
            tolerance,
            ..WarpSettings::default()
        };
        let w = self.warp_image(img, &settings);
        (w.image, w.max_deviation)
    }

    /// [`warp`](Self::warp) into a given output image (any size; the input's channels or one
    /// more, an opaque alpha). Every output pixel is written. Returns the largest measured
    /// deviation.
    pub fn warp_into<'v, T: Sample>(
        &self,
        img: impl Into<ImageView<'v, T>>,
        out: &mut Image<T>,
        interpolation: Interpolation,
        tolerance: f64,
    ) -> f64 {
        let img = img.into();
        warp_by_map(
            &|x, y| self.source_at(x, y),
            img,
            out,
            interpolation,
            tolerance,
            self.antialias,
        )
    }
}

impl Warp for ThinPlateSpline {
    /// The spline within `settings.tolerance` pixels (anti-aliasing from `settings`). Every
    /// output pixel is defined, except outside the hull with
    /// [`Outside::Transparent`](super::Outside::Transparent) (there 0, with an alpha channel
    /// added if `settings.add_alpha`).
    fn warp_view<T: Sample>(&self, img: ImageView<'_, T>, settings: &WarpSettings) -> Warped<T> {
        warped_within(
            &|x, y| self.source_at(x, y),
            img,
            settings,
            self.hull.as_deref(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::warp::{ControlPoints, Outside};

    /// 12 random destination points in a 200 × 150 image, with sources moved by a map that
    /// is not affine (so the spline bends).
    fn bent_points() -> ControlPoints {
        let mut r = crate::random::Rng::new(5);
        let dst: Vec<Point2> = (0..12)
            .map(|_| Point2::new(10.0 + 180.0 * r.uniform(), 10.0 + 130.0 * r.uniform()))
            .collect();
        let src: Vec<Point2> = dst
            .iter()
            .map(|p| Point2::new(p.x + 6.0 * (p.y / 40.0).sin(), p.y + 0.002 * p.x * p.x))
            .collect();
        ControlPoints::new(&src, &dst, 200, 150, Outside::Transparent, 3).unwrap()
    }

    /// Control point i's source minus where the spline maps its destination.
    fn residuals(t: &ThinPlateSpline, cp: &ControlPoints) -> Vec<[f64; 2]> {
        cp.dst
            .iter()
            .zip(&cp.src)
            .map(|(&d, s)| {
                let m = t.source_of(d);
                [s.x - m.x, s.y - m.y]
            })
            .collect()
    }

    /// The bending energy wᵀKw, summed over both coordinates.
    fn bending(t: &ThinPlateSpline) -> f64 {
        let n = t.cx.len();
        let mut e = 0.0;
        for i in 0..n {
            for j in 0..n {
                let k = kernel((t.cx[i] - t.cx[j]).powi(2) + (t.cy[i] - t.cy[j]).powi(2));
                e += k * (t.wx[i] * t.wx[j] + t.wy[i] * t.wy[j]);
            }
        }
        e
    }

    /// The least-squares affine map of the destination points onto the source points (3 × 3
    /// normal equations by Cramer's rule), per coordinate [a₀, a₁, a₂] of a₀ + a₁x + a₂y.
    fn least_squares_affine(cp: &ControlPoints) -> [[f64; 3]; 2] {
        let mut m = [[0.0f64; 3]; 3];
        let mut rhs = [[0.0f64; 3]; 2];
        for (d, s) in cp.dst.iter().zip(&cp.src) {
            let row = [1.0, d.x, d.y];
            for i in 0..3 {
                for j in 0..3 {
                    m[i][j] += row[i] * row[j];
                }
                rhs[0][i] += row[i] * s.x;
                rhs[1][i] += row[i] * s.y;
            }
        }
        let det = |m: &[[f64; 3]; 3]| {
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        };
        let d = det(&m);
        rhs.map(|b| {
            [0, 1, 2].map(|col| {
                let mut mc = m;
                (0..3).for_each(|row| mc[row][col] = b[row]);
                det(&mc) / d
            })
        })
    }

    #[test]
    fn regularization_is_the_smoothing_spline() {
        let cp = bent_points();
        let exact = ThinPlateSpline::new(&cp, 0.0).unwrap();
        let r0 = residuals(&exact, &cp);
        assert!(r0.iter().flatten().all(|r| r.abs() < 1e-9), "{r0:?}");
        let (mut fit, mut energy) = (0.0, bending(&exact));
        for lambda in [1e-4, 1e-3, 1e-2, 0.1, 1.0] {
            let t = ThinPlateSpline::new(&cp, lambda).unwrap();
            let r = residuals(&t, &cp);
            // The system's first block row, (K + λI)w + Pa = s, says s(x′ᵢ) = sᵢ − λwᵢ: the
            // spline misses each point by exactly λ times its weight.
            for (i, ri) in r.iter().enumerate() {
                assert!(
                    (ri[0] - lambda * t.wx[i]).abs() < 1e-9
                        && (ri[1] - lambda * t.wy[i]).abs() < 1e-9,
                    "λ {lambda}, point {i}: {ri:?} vs λw = {}, {}",
                    lambda * t.wx[i],
                    lambda * t.wy[i]
                );
            }
            // The side conditions Pᵀw = 0: no affine part in the weights.
            for w in [&t.wx, &t.wy] {
                let sums = [
                    w.iter().sum::<f64>(),
                    w.iter().zip(&t.cx).map(|(w, x)| w * x).sum(),
                    w.iter().zip(&t.cy).map(|(w, y)| w * y).sum(),
                ];
                assert!(sums.iter().all(|s| s.abs() < 1e-6), "{sums:?}");
            }
            // The minimiser of Σ misfit² + λ·wᵀKw: a larger λ fits worse and bends less.
            let f: f64 = r.iter().flatten().map(|x| x * x).sum();
            let e = bending(&t);
            assert!(
                f > fit && e < energy,
                "λ {lambda}: fit {f} (was {fit}), bending {e} (was {energy})"
            );
            (fit, energy) = (f, e);
        }
        assert!(fit.sqrt() > 1.0, "λ = 1 no longer interpolates: {fit}");
    }

    #[test]
    fn infinite_regularization_tends_to_the_least_squares_affine_map() {
        let cp = bent_points();
        let a = least_squares_affine(&cp);
        let worst = |t: &ThinPlateSpline| {
            let mut worst = 0.0f64;
            for y in (0..150).step_by(7) {
                for x in (0..200).step_by(7) {
                    let (x, y) = (x as f64, y as f64);
                    let m = t.source_at(x, y);
                    let want = a.map(|c| c[0] + c[1] * x + c[2] * y);
                    worst = worst.max((m[0] - want[0]).hypot(m[1] - want[1]));
                }
            }
            worst
        };
        let mut last = worst(&ThinPlateSpline::new(&cp, 0.0).unwrap());
        assert!(last > 1.0, "the interpolating spline is not affine: {last}");
        for lambda in [1.0, 1e2, 1e4, 1e6] {
            let d = worst(&ThinPlateSpline::new(&cp, lambda).unwrap());
            assert!(
                d < last,
                "λ {lambda}: {d} px from the affine fit (was {last})"
            );
            last = d;
        }
        assert!(last < 1e-3, "{last} px");
    }

    #[test]
    fn inline_logarithm_is_accurate() {
        let mut r = crate::random::Rng::new(3);
        for _ in 0..200_000 {
            let x = 10f64.powf(r.uniform() * 40.0 - 20.0);
            let exact = x * x.ln();
            let err = (kernel(x) - exact).abs();
            assert!(
                err <= 4e-16 * exact.abs().max(x),
                "r² = {x}: {} vs {exact}",
                kernel(x)
            );
        }
        assert_eq!(kernel(0.0), 0.0);
        assert_eq!(kernel(1.0), 0.0);
        assert!((kernel(std::f64::consts::E) - std::f64::consts::E).abs() < 1e-15);
    }
}
