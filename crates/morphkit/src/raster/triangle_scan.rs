//! Which pixel centres a triangle covers, exactly, with a top-left fill rule.
//!
//! # Algorithm
//! Vertices are snapped to a fixed-point grid of 1/256 px ([`SUBPIXEL_BITS`]) as GPUs do,
//! and coverage is decided by integer edge functions E(x, y) = A·x + B·y + C, evaluated
//! exactly in 64-bit arithmetic (Pineda 1988). A pixel centre on an edge (E = 0) belongs to
//! the triangle for which that edge is a *left* edge (interior towards +x, A > 0) or a *top*
//! edge (horizontal with the interior towards +y, i.e. below on screen) — the top-left rule
//! of Direct3D. The two triangles sharing an edge see E and −E, so exactly one owns each
//! pixel on it.
//!
//! # Guarantees
//! For any set of triangles that tile a region without overlap (a triangulation), every pixel
//! centre in the region of the *snapped* triangles is covered exactly once: no seams, no
//! double writes. Snapping moves vertices by at most 1/512 px; a sliver thinner than that may
//! vanish (its pixels, if any, then belong to its neighbours). Rows are visited top to
//! bottom, each covered span as one half-open column range, so a caller's inner loop runs
//! without per-pixel tests. Coordinates must stay within ±2²² px (so products fit in 64 bits).
//!
//! ```
//! use morphkit::geom::Point2;
//! use morphkit::raster::triangle_scan::ScanTriangle;
//! let t = ScanTriangle::new([Point2::new(0.0, 0.0), Point2::new(4.0, 0.0), Point2::new(0.0, 4.0)]).unwrap();
//! let (r0, r1) = t.rows();
//! let covered: usize = (r0..r1).map(|y| { let (a, b) = t.span(y); (b - a).max(0) as usize }).sum();
//! assert_eq!(covered, 4 + 3 + 2 + 1); // rows 0..4: left and top edges inclusive
//! ```

use crate::geom::Point2;

/// Fractional bits of the snapped vertex coordinates.
pub const SUBPIXEL_BITS: u32 = 8;
/// One pixel in snapped coordinates.
pub(crate) const ONE: i64 = 1 << SUBPIXEL_BITS;
/// Largest coordinate magnitude (pixels) the scan accepts.
pub const MAX_COORDINATE: f64 = (1u64 << 22) as f64;

#[derive(Clone, Copy, Debug)]
struct Edge {
    /// E(X, Y) = a·X + b·Y + c on fixed-point X, Y.
    a: i64,
    b: i64,
    c: i64,
    /// E must be ≥ this: 0 for an edge the triangle owns (top-left), 1 otherwise.
    threshold: i64,
}

/// A triangle prepared for scan conversion.
#[derive(Clone, Copy, Debug)]
pub struct ScanTriangle {
    edges: [Edge; 3],
    rows: (i64, i64),
}

#[inline]
fn floor_div(a: i64, b: i64) -> i64 {
    let q = a / b;
    if a % b != 0 && ((a < 0) != (b < 0)) {
        q - 1
    } else {
        q
    }
}

/// A triangle snapped to the fixed-point grid and positively oriented, with its edge
/// functions E(X, Y) = a·X + b·Y + c (X, Y snapped) and whether it owns each edge under the
/// top-left rule: the one definition of coverage, shared by [`ScanTriangle`] and the
/// renderer.
pub(crate) struct Snapped {
    pub corners: [(i64, i64); 3],
    /// (a, b, c, owns) of the edges corner 0→1, 1→2, 2→0.
    pub edges: [(i64, i64, i64, bool); 3],
}

impl Snapped {
    /// `None` when degenerate after snapping, or a coordinate is not finite or beyond
    /// [`MAX_COORDINATE`].
    #[inline]
    pub fn new(v: [(f64, f64); 3]) -> Option<Snapped> {
        if v.iter()
            .any(|p| !(p.0.abs() <= MAX_COORDINATE && p.1.abs() <= MAX_COORDINATE))
        {
            return None;
        }
        let snap = |p: (f64, f64)| (round(p.0 * ONE as f64), round(p.1 * ONE as f64));
        let mut s = v.map(snap);
        let area = (s[1].0 - s[0].0) * (s[2].1 - s[0].1) - (s[1].1 - s[0].1) * (s[2].0 - s[0].0);
        if area == 0 {
            return None;
        }
        if area < 0 {
            s.swap(1, 2);
        }
        let edge = |p: (i64, i64), q: (i64, i64)| {
            // orient(p, q, X) = (q.x − p.x)(Y − p.y) − (q.y − p.y)(X − p.x)
            let a = p.1 - q.1;
            let b = q.0 - p.0;
            (a, b, -a * p.0 - b * p.1, a > 0 || (a == 0 && b > 0))
        };
        Some(Snapped {
            corners: s,
            edges: [edge(s[0], s[1]), edge(s[1], s[2]), edge(s[2], s[0])],
        })
    }
}

/// `v.round() as i64` (half away from zero) without the libm call that `f64::round`
/// becomes on baseline x86-64; exact for |v| < 2⁵².
#[inline(always)]
pub(crate) fn round(v: f64) -> i64 {
    let t = v as i64;
    let frac = v - t as f64;
    t + i64::from(frac >= 0.5) - i64::from(frac <= -0.5)
}

#[inline]
fn ceil_div(a: i64, b: i64) -> i64 {
    -floor_div(-a, b)
}

impl ScanTriangle {
    /// Prepares triangle `v` (either orientation). `None` when it is degenerate after
    /// snapping, or a coordinate is not finite or beyond [`MAX_COORDINATE`].
    pub fn new(v: [Point2; 3]) -> Option<Self> {
        let Snapped { corners: s, edges } = Snapped::new(v.map(|p| (p.x, p.y)))?;
        let edges = edges.map(|(a, b, c, owns)| Edge {
            a,
            b,
            c,
            threshold: if owns { 0 } else { 1 },
        });
        let (lo, hi) = (
            s.iter().map(|p| p.1).min().unwrap(),
            s.iter().map(|p| p.1).max().unwrap(),
        );
        Some(ScanTriangle {
            edges,
            rows: (ceil_div(lo, ONE), floor_div(hi, ONE) + 1),
        })
    }

    /// The rows `[first, end)` that may hold covered pixels (before clipping to an image).
    pub fn rows(&self) -> (i64, i64) {
        self.rows
    }

    /// The covered columns `[x0, x1)` of pixel row `y` (empty when x0 ≥ x1).
    #[inline]
    pub fn span(&self, y: i64) -> (i64, i64) {
        let (mut lo, mut hi) = (i64::MIN, i64::MAX);
        let yy = y * ONE;
        for e in &self.edges {
            // a·ONE·x + (b·Y + c) ≥ threshold
            let k = e.threshold - (e.b * yy + e.c);
            let a = e.a * ONE;
            if a > 0 {
                lo = lo.max(ceil_div(k, a));
            } else if a < 0 {
                hi = hi.min(floor_div(k, a) + 1);
            } else if k > 0 {
                return (0, 0);
            }
        }
        (lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_matches_f64_round() {
        for v in [
            0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.4999999,
            -2.5000001,
            1e9 + 0.5,
            -7.49,
            3.0,
        ] {
            assert_eq!(round(v), v.round() as i64, "{v}");
        }
    }

    #[test]
    fn division_rounds_correctly() {
        assert_eq!(
            (
                floor_div(7, 2),
                floor_div(-7, 2),
                floor_div(7, -2),
                floor_div(-7, -2)
            ),
            (3, -4, -4, 3)
        );
        assert_eq!(
            (ceil_div(7, 2), ceil_div(-7, 2), ceil_div(6, 3)),
            (4, -3, 2)
        );
    }

    #[test]
    fn degenerate_and_far_triangles_are_rejected() {
        let p = |x, y| Point2::new(x, y);
        assert!(ScanTriangle::new([p(0.0, 0.0), p(1.0, 1.0), p(2.0, 2.0)]).is_none());
        assert!(ScanTriangle::new([p(0.0, 0.0), p(1e-4, 0.0), p(0.0, 1e-4)]).is_none());
        assert!(ScanTriangle::new([p(0.0, 0.0), p(1e8, 0.0), p(0.0, 1.0)]).is_none());
        assert!(ScanTriangle::new([p(0.0, 0.0), p(f64::NAN, 0.0), p(0.0, 1.0)]).is_none());
    }
}
