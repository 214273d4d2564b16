//! Control point pairs: checked once, shared by every warp method.
//!
//! With [`Outside::Anchor`] the four corners of the image frame and the midpoints of its
//! edges — (−0.5, −0.5) … (w − 0.5, h − 0.5), the outer boundary of the pixel squares — are
//! added as fixed points (source = destination), so the warp covers the whole image and
//! leaves its frame in place. An anchor that coincides with a user's destination point is
//! left out. [`Outside::Extend`] and [`Outside::Transparent`] add nothing: the smooth warps
//! are then the plain spline (or moving least squares map) through the given points, as
//! scikit-image's and OpenCV's thin-plate splines are.

use super::{WarpError, WarpWarning};
use crate::geom::Point2;

/// What happens outside the destination points' convex hull. Default value: anchor (the
/// default of the piecewise affine warp; [`Method::default_outside`](super::Method) gives
/// each method's).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Outside {
    /// Fixed anchor points on the image frame (its corners and edge midpoints) are added:
    /// the whole image warps continuously and the frame stays in place.
    #[default]
    Anchor,
    /// Nothing is added: the smooth warps (thin-plate spline, moving least squares) extend
    /// their map, through the given points only, over the whole image. The piecewise affine
    /// warp has no map outside the hull: there the output is 0 (as with `Transparent`,
    /// without an added alpha channel).
    Extend,
    /// Nothing is added, and every pixel whose centre is outside the hull of the user's
    /// destination points is transparent (0 in every channel), whatever the method.
    Transparent,
}

/// Validated control points: `src[i]` moves to `dst[i]`. The first `user` pairs are the
/// caller's, any further ones are anchors.
#[derive(Clone, Debug, PartialEq)]
pub struct ControlPoints {
    pub src: Vec<Point2>,
    pub dst: Vec<Point2>,
    pub user: usize,
    pub warnings: Vec<WarpWarning>,
    /// What the warps do outside the destination hull (anchors, if any, are already in
    /// `src` and `dst`).
    pub outside: Outside,
}

impl ControlPoints {
    /// Checks the pairs for an image of `width` × `height` and adds anchors if asked.
    /// `needed` is the method's minimum number of user points.
    pub fn new(
        src: &[Point2],
        dst: &[Point2],
        width: usize,
        height: usize,
        outside: Outside,
        needed: usize,
    ) -> Result<Self, WarpError> {
        if src.len() != dst.len() {
            return Err(WarpError::CountMismatch {
                src: src.len(),
                dst: dst.len(),
            });
        }
        if width == 0 || height == 0 {
            return Err(WarpError::EmptyImage { width, height });
        }
        let mut warnings = Vec::new();
        let (w, h) = (width as f64, height as f64);
        for (what, set) in [("source", src), ("destination", dst)] {
            for (index, p) in set.iter().enumerate() {
                if !p.is_finite() {
                    return Err(WarpError::NonFinite {
                        what,
                        index,
                        x: p.x,
                        y: p.y,
                    });
                }
                if p.x < -0.5 || p.y < -0.5 || p.x > w - 0.5 || p.y > h - 0.5 {
                    warnings.push(WarpWarning::OutsideImage {
                        what,
                        index,
                        x: p.x,
                        y: p.y,
                    });
                }
            }
        }
        let mut order: Vec<usize> = (0..dst.len()).collect();
        order.sort_by(|&i, &j| {
            (dst[i].x, dst[i].y, i)
                .partial_cmp(&(dst[j].x, dst[j].y, j))
                .expect("finite")
        });
        for pair in order.windows(2) {
            let (first, index) = (pair[0].min(pair[1]), pair[0].max(pair[1]));
            if dst[first] == dst[index] {
                let p = dst[index];
                return Err(WarpError::DuplicateDestination {
                    index,
                    first,
                    x: p.x,
                    y: p.y,
                });
            }
        }
        if src.len() < needed {
            return Err(WarpError::TooFewPoints {
                count: src.len(),
                needed,
            });
        }
        let (mut src_all, mut dst_all) = (src.to_vec(), dst.to_vec());
        if outside == Outside::Anchor {
            for a in frame_anchors(width, height) {
                if !dst.contains(&a) {
                    src_all.push(a);
                    dst_all.push(a);
                }
            }
        }
        Ok(ControlPoints {
            src: src_all,
            dst: dst_all,
            user: src.len(),
            warnings,
            outside,
        })
    }

    /// The convex hull of the user's destination points, when pixels outside it are to be
    /// transparent ([`Outside::Transparent`]); `None` otherwise.
    pub fn transparent_hull(&self) -> Option<Vec<Point2>> {
        (self.outside == Outside::Transparent)
            .then(|| crate::geom::convex_hull::convex_hull(&self.dst[..self.user]))
    }
}

/// The corners and edge midpoints of the image frame, clockwise on screen from top-left.
pub fn frame_anchors(width: usize, height: usize) -> [Point2; 8] {
    let (x1, y1) = (width as f64 - 0.5, height as f64 - 0.5);
    let (xm, ym) = ((x1 - 0.5) / 2.0, (y1 - 0.5) / 2.0);
    [
        (-0.5, -0.5),
        (xm, -0.5),
        (x1, -0.5),
        (x1, ym),
        (x1, y1),
        (xm, y1),
        (-0.5, y1),
        (-0.5, ym),
    ]
    .map(|(x, y)| Point2::new(x, y))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(v: &[(f64, f64)]) -> Vec<Point2> {
        v.iter().map(|&(x, y)| Point2::new(x, y)).collect()
    }

    #[test]
    fn checks_and_anchors() {
        let src = p(&[(1.0, 1.0), (5.0, 2.0), (3.0, 20.0)]);
        let dst = p(&[(1.0, 2.0), (-0.5, -0.5), (3.0, 4.0)]);
        let cp = ControlPoints::new(&src, &dst, 10, 10, Outside::Anchor, 3).unwrap();
        assert_eq!(
            cp.src.len(),
            3 + 7,
            "the anchor at a user destination is left out"
        );
        assert_eq!(
            cp.warnings,
            vec![WarpWarning::OutsideImage {
                what: "source",
                index: 2,
                x: 3.0,
                y: 20.0
            }]
        );
        let err = ControlPoints::new(&src, &dst[..2], 10, 10, Outside::Anchor, 3).unwrap_err();
        assert_eq!(err, WarpError::CountMismatch { src: 3, dst: 2 });
        let dup = p(&[(1.0, 2.0), (7.0, 7.0), (1.0, 2.0)]);
        let err = ControlPoints::new(&src, &dup, 10, 10, Outside::Anchor, 3).unwrap_err();
        assert!(matches!(
            err,
            WarpError::DuplicateDestination {
                index: 2,
                first: 0,
                ..
            }
        ));
        let nan = p(&[(1.0, f64::NAN), (7.0, 7.0), (1.0, 3.0)]);
        assert!(matches!(
            ControlPoints::new(&nan, &dst, 10, 10, Outside::Anchor, 3),
            Err(WarpError::NonFinite { .. })
        ));
        assert!(matches!(
            ControlPoints::new(&src[..2], &dst[..2], 10, 10, Outside::Transparent, 3),
            Err(WarpError::TooFewPoints {
                count: 2,
                needed: 3
            })
        ));
    }
}
