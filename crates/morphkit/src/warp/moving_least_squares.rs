//! Moving least squares warps (Schaefer, McPhail & Warren, "Image Deformation Using Moving
//! Least Squares", SIGGRAPH 2006): affine, similarity and rigid.
//!
//! # Definition
//! For a point v, each control point gets the weight wᵢ = 1 / |pᵢ − v|^{2α} (α = 1), and the
//! best transformation l_v of the given kind taking the pᵢ to the qᵢ in the weighted least
//! squares sense is applied: f(v) = l_v(v). With the weighted centroids p*, q* and
//! p̂ᵢ = pᵢ − p*, q̂ᵢ = qᵢ − q*:
//! - affine: f(v) = (v − p*) (Σ wᵢ p̂ᵢᵀ p̂ᵢ)⁻¹ Σ wⱼ p̂ⱼᵀ q̂ⱼ + q*;
//! - similarity: in complex numbers, f(v) = q* + (v − p*) · c with c = Σ wᵢ p̂ᵢ̄ q̂ᵢ / Σ wᵢ |p̂ᵢ|²;
//! - rigid: the same with c normalised to |c| = 1 (the paper's rigid solution in 2D).
//!
//! f interpolates (f(pᵢ) = qᵢ) and is smooth away from the control points. morphkit maps
//! backwards, so the MLS is set up from the destination points (pᵢ) to the source points (qᵢ)
//! and evaluated at each output pixel — the "inverse MLS" of image warping. The map is
//! evaluated within a tolerance on a refined grid ([`refined_grid`](crate::raster::refined_grid)).
//!
//! # Failure modes
//! The affine variant needs the weighted p̂ᵢ not all collinear (at least three non-collinear
//! destination points); similarity and rigid need two distinct points. Far from all control
//! points the weights become nearly equal and f tends to the global least-squares
//! transformation.

use super::outside_hull::warped_within;
use super::{ControlPoints, WarpError};
use crate::geom::{orient2d, Point2};
use crate::raster::image_warp::{Warp, WarpSettings, Warped};
use crate::raster::{Image, ImageView, Interpolation, Sample};

/// The kind of transformation fitted around each point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MlsKind {
    Affine,
    Similarity,
    /// As-rigid-as-possible (the default: the paper's most natural-looking result).
    #[default]
    Rigid,
}

/// A moving least squares backward map, ready to evaluate or warp with.
#[derive(Clone, Debug)]
pub struct MovingLeastSquares {
    /// Destination points (where the weights are measured).
    p: Vec<Point2>,
    /// Source points.
    q: Vec<Point2>,
    kind: MlsKind,
    /// Anti-alias where the map shrinks the image (supersampling by the local Jacobian).
    /// Default false.
    pub antialias: bool,
    /// With [`Outside::Transparent`](super::Outside::Transparent): the hull of the user's
    /// destination points, outside which the output is cleared.
    hull: Option<Vec<Point2>>,
}

impl MovingLeastSquares {
    /// Prepares the map for the control points (destination → source).
    pub fn new(points: &ControlPoints, kind: MlsKind) -> Result<Self, WarpError> {
        let (p, q) = (points.dst.clone(), points.src.clone());
        let needed = if kind == MlsKind::Affine { 3 } else { 2 };
        if p.len() < needed {
            return Err(WarpError::TooFewPoints {
                count: p.len(),
                needed,
            });
        }
        if kind == MlsKind::Affine && p.iter().all(|&v| orient2d(p[0], p[1], v) == 0.0) {
            return Err(WarpError::Degenerate(
                "all destination points are collinear; the affine MLS needs three that are not",
            ));
        }
        Ok(MovingLeastSquares {
            p,
            q,
            kind,
            antialias: false,
            hull: points.transparent_hull(),
        })
    }

    /// The source position of output point (x, y): O(n).
    pub fn source_at(&self, x: f64, y: f64) -> [f64; 2] {
        let (mut sw, mut px, mut py, mut qx, mut qy) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (p, q) in self.p.iter().zip(&self.q) {
            let d2 = (p.x - x).powi(2) + (p.y - y).powi(2);
            if d2 < 1e-20 {
                return [q.x, q.y]; // at a control point the weight is infinite
            }
            let w = 1.0 / d2;
            sw += w;
            px += w * p.x;
            py += w * p.y;
            qx += w * q.x;
            qy += w * q.y;
        }
        let (px, py, qx, qy) = (px / sw, py / sw, qx / sw, qy / sw);
        let (dx, dy) = (x - px, y - py);
        // Weighted sums over the centred points.
        let (mut a11, mut a12, mut a22) = (0.0, 0.0, 0.0); // Σ w p̂ᵀp̂
        let (mut b11, mut b12, mut b21, mut b22) = (0.0, 0.0, 0.0, 0.0); // Σ w p̂ᵀq̂
        for (p, q) in self.p.iter().zip(&self.q) {
            let w = 1.0 / ((p.x - x).powi(2) + (p.y - y).powi(2));
            let (hx, hy, kx, ky) = (p.x - px, p.y - py, q.x - qx, q.y - qy);
            a11 += w * hx * hx;
            a12 += w * hx * hy;
            a22 += w * hy * hy;
            b11 += w * hx * kx;
            b12 += w * hx * ky;
            b21 += w * hy * kx;
            b22 += w * hy * ky;
        }
        match self.kind {
            MlsKind::Affine => {
                let det = a11 * a22 - a12 * a12;
                if det.abs() < 1e-300 {
                    return [qx + dx, qy + dy];
                }
                // (dx, dy) · A⁻¹ · B, row vector times matrices.
                let (ix, iy) = ((dx * a22 - dy * a12) / det, (dy * a11 - dx * a12) / det);
                [qx + ix * b11 + iy * b21, qy + ix * b12 + iy * b22]
            }
            MlsKind::Similarity | MlsKind::Rigid => {
                // c = Σ w conj(p̂) q̂ = a + i b; μ = Σ w |p̂|².
                let (a, b) = (b11 + b22, b12 - b21);
                let norm = if self.kind == MlsKind::Rigid {
                    a.hypot(b)
                } else {
                    a11 + a22
                };
                if norm < 1e-300 {
                    return [qx + dx, qy + dy];
                }
                [qx + (dx * a - dy * b) / norm, qy + (dx * b + dy * a) / norm]
            }
        }
    }

    /// The source position of output point `p`.
    pub fn source_of(&self, p: Point2) -> Point2 {
        let [x, y] = self.source_at(p.x, p.y);
        Point2::new(x, y)
    }

    /// Warps `img` into an image of the same size, within `tolerance` pixels of the exact map.
    /// Returns the image and the largest deviation measured at the check points.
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
}

impl Warp for MovingLeastSquares {
    /// The map within `settings.tolerance` pixels (anti-aliasing from `settings`). Every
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
    use crate::warp::Outside;

    fn pts(v: &[(f64, f64)]) -> Vec<Point2> {
        v.iter().map(|&(x, y)| Point2::new(x, y)).collect()
    }

    #[test]
    fn interpolates_and_reproduces_its_class() {
        let p = pts(&[(10.0, 10.0), (50.0, 12.0), (30.0, 40.0), (20.0, 30.0)]);
        // A rotation by 30° about (30, 25), plus a shift: every kind reproduces it exactly.
        let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        let rot = |v: &Point2| {
            Point2::new(
                30.0 + c * (v.x - 30.0) - s * (v.y - 25.0) + 3.0,
                25.0 + s * (v.x - 30.0) + c * (v.y - 25.0) - 2.0,
            )
        };
        let q: Vec<Point2> = p.iter().map(rot).collect();
        // ControlPoints(src = q, dst = p): the backward map takes p to q.
        let cp = ControlPoints::new(&q, &p, 64, 64, Outside::Transparent, 3).unwrap();
        for kind in [MlsKind::Affine, MlsKind::Similarity, MlsKind::Rigid] {
            let mls = MovingLeastSquares::new(&cp, kind).unwrap();
            for (a, b) in p.iter().zip(&q) {
                let m = mls.source_of(*a);
                assert!(m.distance_squared(*b) < 1e-18, "{kind:?} interpolates");
            }
            let v = Point2::new(41.3, 17.9);
            assert!(
                mls.source_of(v).distance_squared(rot(&v)) < 1e-16,
                "{kind:?} reproduces a rigid motion"
            );
        }
        // A shear is affine but not similar: only the affine kind reproduces it.
        let shear = |v: &Point2| Point2::new(v.x + 0.4 * v.y, v.y);
        let q: Vec<Point2> = p.iter().map(shear).collect();
        let cp = ControlPoints::new(&q, &p, 64, 64, Outside::Transparent, 3).unwrap();
        let v = Point2::new(41.3, 17.9);
        let affine = MovingLeastSquares::new(&cp, MlsKind::Affine).unwrap();
        assert!(affine.source_of(v).distance_squared(shear(&v)) < 1e-16);
        let rigid = MovingLeastSquares::new(&cp, MlsKind::Rigid).unwrap();
        assert!(rigid.source_of(v).distance_squared(shear(&v)) > 1e-6);
    }
}
