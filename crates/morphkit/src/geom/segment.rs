//! Exact tests on plane segments, built on [`super::orient2d`]: whether a point lies inside a
//! segment and whether two segments cross. Used by the naive triangulation (keep a segment
//! that crosses no earlier one) and by the polygon-cage checks (crossing edges).
//!
//! Both are exact for any finite coordinates (the predicate's sign is exact); they compare
//! signs, never products of orientations, which could underflow to zero.
//!
//! ```
//! use morphkit::geom::{segment::segments_cross, Point2};
//! let p = |x, y| Point2::new(x, y);
//! assert!(segments_cross(p(0.0, 0.0), p(2.0, 2.0), p(0.0, 2.0), p(2.0, 0.0)));
//! assert!(!segments_cross(p(0.0, 0.0), p(1.0, 1.0), p(1.0, 1.0), p(2.0, 0.0)));
//! ```

use super::{orient2d, Point2};

/// True when `k` lies on the open segment (a, b). Exact.
pub fn on_open_segment(a: Point2, b: Point2, k: Point2) -> bool {
    orient2d(a, b, k) == 0.0 && {
        let (lo_x, hi_x) = (a.x.min(b.x), a.x.max(b.x));
        let (lo_y, hi_y) = (a.y.min(b.y), a.y.max(b.y));
        k != a && k != b && (lo_x..=hi_x).contains(&k.x) && (lo_y..=hi_y).contains(&k.y)
    }
}

/// True when the segments (a, b) and (c, d) cross at a point interior to both. Segments that
/// share an endpoint do not cross (callers rule out segments through a third site, so such
/// segments cannot overlap).
pub fn segments_cross(a: Point2, b: Point2, c: Point2, d: Point2) -> bool {
    if a == c || a == d || b == c || b == d {
        return false;
    }
    // Compare signs, not products: a product of two tiny orientations can underflow to 0.
    let opposite = |u: f64, v: f64| (u > 0.0 && v < 0.0) || (u < 0.0 && v > 0.0);
    opposite(orient2d(a, b, c), orient2d(a, b, d)) && opposite(orient2d(c, d, a), orient2d(c, d, b))
}
