//! Points, exact geometric predicates and barycentric coordinates.
//!
//! Coordinates are image pixels: x to the right, y down, the centre of the top-left pixel at
//! (0, 0). The *orientation* of three points is the sign of
//! `orient2d(a, b, c) = (b − a) × (c − a) = (b.x − a.x)(c.y − a.y) − (b.y − a.y)(c.x − a.x)`.
//! It is positive when a → b → c turns counter-clockwise in a y-up frame, which is clockwise
//! on screen in y-down image coordinates. Everywhere in morphkit "positively oriented" means
//! `orient2d > 0` on the coordinates as given.
//!
//! [`orient2d`], [`orient3d`] and [`incircle`] are Shewchuk's adaptive-precision predicates (the `robust`
//! crate): their sign is always exact, however close the points are to degenerate, for any
//! finite coordinates whose products do not overflow (|x| ≲ 1e75).
//!
//! Submodules: [`vec3`] (3D vector arithmetic), [`segment`] (exact segment tests),
//! [`convex_hull`] (the exact convex hull of points).

pub mod convex_hull;
pub mod segment;
pub mod vec3;

/// A point (or vector) in the plane, in pixels.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Point2 {
    pub x: f64,
    pub y: f64,
}

impl Point2 {
    /// A point from its coordinates.
    pub const fn new(x: f64, y: f64) -> Self {
        Point2 { x, y }
    }

    /// True when both coordinates are finite (not NaN, not ±∞).
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }

    /// Squared Euclidean distance to `other`.
    pub fn distance_squared(self, other: Point2) -> f64 {
        let (dx, dy) = (self.x - other.x, self.y - other.y);
        dx * dx + dy * dy
    }
}

impl From<[f64; 2]> for Point2 {
    fn from([x, y]: [f64; 2]) -> Self {
        Point2 { x, y }
    }
}

impl From<Point2> for [f64; 2] {
    fn from(p: Point2) -> Self {
        [p.x, p.y]
    }
}

#[inline(always)]
fn coord(p: Point2) -> robust::Coord<f64> {
    robust::Coord { x: p.x, y: p.y }
}

/// Twice the signed area of triangle (a, b, c), with an exact sign: positive when the
/// triangle is positively oriented (see the module docs), zero exactly when the points are
/// collinear.
///
/// ```
/// use morphkit::geom::{orient2d, Point2};
/// let (a, b, c) = (Point2::new(0.0, 0.0), Point2::new(1.0, 0.0), Point2::new(0.0, 1.0));
/// assert!(orient2d(a, b, c) > 0.0);
/// assert!(orient2d(a, c, b) < 0.0);
/// assert_eq!(orient2d(a, b, Point2::new(2.0, 0.0)), 0.0);
/// ```
#[inline(always)]
pub fn orient2d(a: Point2, b: Point2, c: Point2) -> f64 {
    // Shewchuk's stage-A filter, inlined: the floating-point determinant has the right sign
    // whenever it exceeds this bound; otherwise the adaptive exact evaluation decides.
    let left = (a.x - c.x) * (b.y - c.y);
    let right = (a.y - c.y) * (b.x - c.x);
    let det = left - right;
    if det.abs() >= CCW_ERRBOUND_A * (left.abs() + right.abs()) {
        return det;
    }
    robust::orient2d(coord(a), coord(b), coord(c))
}

/// [`orient2d`] for points of any magnitude: when all three are tiny (below 2⁻²⁰⁰ ≈ 6e-61),
/// where products of coordinate differences could underflow, they are first scaled up by
/// the same power of two (exactly, keeping the sign). For one-off queries such as point
/// location; whole point sets are better scaled once.
pub fn orient2d_any_scale(a: Point2, b: Point2, c: Point2) -> f64 {
    let largest = [a.x, a.y, b.x, b.y, c.x, c.y]
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if largest >= TINY || largest == 0.0 {
        return orient2d(a, b, c);
    }
    let s = f64::powi(2.0, -(largest.log2().floor() as i32));
    let up = |p: Point2| Point2::new(p.x * s, p.y * s);
    orient2d(up(a), up(b), up(c))
}

/// Below this magnitude predicates may underflow.
const TINY: f64 = 6.223015277861142e-61; // 2^-200

/// Half an ulp of 1.0: the unit roundoff of Shewchuk's error analysis.
const EPS: f64 = f64::EPSILON * 0.5;
/// Shewchuk's `ccwerrboundA`.
const CCW_ERRBOUND_A: f64 = (3.0 + 16.0 * EPS) * EPS;
/// Shewchuk's `iccerrboundA`.
const ICC_ERRBOUND_A: f64 = (10.0 + 96.0 * EPS) * EPS;

/// Positive when `d` lies strictly inside the circle through the positively oriented
/// triangle (a, b, c), negative when outside, zero when the four points are co-circular.
/// The sign is exact.
#[inline(always)]
pub fn incircle(a: Point2, b: Point2, c: Point2, d: Point2) -> f64 {
    // Stage-A filter inlined (as in orient2d); the adaptive stages run only when it fails.
    let (adx, ady) = (a.x - d.x, a.y - d.y);
    let (bdx, bdy) = (b.x - d.x, b.y - d.y);
    let (cdx, cdy) = (c.x - d.x, c.y - d.y);
    let (bc, cb) = (bdx * cdy, cdx * bdy);
    let (ca, ac) = (cdx * ady, adx * cdy);
    let (ab, ba) = (adx * bdy, bdx * ady);
    let alift = adx * adx + ady * ady;
    let blift = bdx * bdx + bdy * bdy;
    let clift = cdx * cdx + cdy * cdy;
    let det = alift * (bc - cb) + blift * (ca - ac) + clift * (ab - ba);
    let permanent = (bc.abs() + cb.abs()) * alift
        + (ca.abs() + ac.abs()) * blift
        + (ab.abs() + ba.abs()) * clift;
    if det.abs() > ICC_ERRBOUND_A * permanent {
        return det;
    }
    robust::incircle(coord(a), coord(b), coord(c), coord(d))
}

/// The orientation of four points in space, with an exact sign (Shewchuk's adaptive
/// `orient3d` from `robust`, which filters the easy cases itself):
/// `orient3d(a, b, c, d) = (a − d) · ((b − d) × (c − d))`, positive when `d` lies on the side
/// of the plane through a, b, c *opposite* to its normal (b − a) × (c − a) — "below" a
/// triangle that is counter-clockwise seen from above — negative on the normal's side, zero
/// exactly when the four points are coplanar.
///
/// ```
/// use morphkit::geom::orient3d;
/// let (a, b, c) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
/// assert!(orient3d(a, b, c, [0.2, 0.2, -1.0]) > 0.0);
/// assert!(orient3d(a, b, c, [0.2, 0.2, 1.0]) < 0.0);
/// assert_eq!(orient3d(a, b, c, [5.0, -3.0, 0.0]), 0.0);
/// ```
#[inline(always)]
pub fn orient3d(a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]) -> f64 {
    let p = |q: [f64; 3]| robust::Coord3D {
        x: q[0],
        y: q[1],
        z: q[2],
    };
    robust::orient3d(p(a), p(b), p(c), p(d))
}

/// Barycentric coordinates `[γ, α, β]` of `p` in triangle (x₁, x₂, x₃), so that
/// `p = γ·x₁ + α·x₂ + β·x₃` with `γ + α + β = 1` (the lecture's notation). All three are in
/// [0, 1] exactly when `p` is in the closed triangle. Returns `None` for a degenerate
/// (zero-area) triangle.
///
/// ```
/// use morphkit::geom::{barycentric, Point2};
/// let t = [Point2::new(0.0, 0.0), Point2::new(4.0, 0.0), Point2::new(0.0, 4.0)];
/// let [g, a, b] = barycentric(Point2::new(1.0, 2.0), t).unwrap();
/// assert!((g - 0.25).abs() < 1e-12 && (a - 0.25).abs() < 1e-12 && (b - 0.5).abs() < 1e-12);
/// ```
pub fn barycentric(p: Point2, [x1, x2, x3]: [Point2; 3]) -> Option<[f64; 3]> {
    // Work relative to x1, with the edge vectors scaled by a power of two to about unit
    // size, so that tiny or huge triangles neither underflow nor overflow.
    let (mut ux, mut uy, mut vx, mut vy) = (x2.x - x1.x, x2.y - x1.y, x3.x - x1.x, x3.y - x1.y);
    let size = ux.abs().max(uy.abs()).max(vx.abs()).max(vy.abs());
    if size == 0.0 || !size.is_finite() {
        return None;
    }
    let s = f64::powi(2.0, -(size.log2().floor() as i32));
    let (px, py) = ((p.x - x1.x) * s, (p.y - x1.y) * s);
    (ux, uy, vx, vy) = (ux * s, uy * s, vx * s, vy * s);
    let det = ux * vy - uy * vx;
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let alpha = (px * vy - py * vx) / det;
    let beta = (ux * py - uy * px) / det;
    Some([1.0 - alpha - beta, alpha, beta])
}

/// The point with barycentric coordinates `[γ, α, β]` in triangle (x₁, x₂, x₃):
/// γ·x₁ + α·x₂ + β·x₃ (the inverse of [`barycentric`]).
pub fn from_barycentric([g, a, b]: [f64; 3], [x1, x2, x3]: [Point2; 3]) -> Point2 {
    Point2::new(
        g * x1.x + a * x2.x + b * x3.x,
        g * x1.y + a * x2.y + b * x3.y,
    )
}

/// Axis-aligned bounding box of a non-empty point set: `(min, max)`.
pub fn bounding_box(points: &[Point2]) -> Option<(Point2, Point2)> {
    let first = *points.first()?;
    Some(points.iter().fold((first, first), |(lo, hi), p| {
        (
            Point2::new(lo.x.min(p.x), lo.y.min(p.y)),
            Point2::new(hi.x.max(p.x), hi.y.max(p.y)),
        )
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orientation_is_exact_near_degenerate() {
        // Points on the line y = x, perturbed by one ulp: naive evaluation gets signs wrong.
        let a = Point2::new(0.5, 0.5);
        let b = Point2::new(12.0, 12.0);
        let c = Point2::new(24.0, 24.0);
        assert_eq!(orient2d(a, b, c), 0.0);
        let c_up = Point2::new(24.0, f64::from_bits(24.0f64.to_bits() + 1));
        assert!(orient2d(a, b, c_up) > 0.0);
    }

    #[test]
    fn incircle_is_exact_near_cocircular() {
        // Four points on the unit circle's lattice square, one nudged by an ulp.
        let (a, b, c) = (
            Point2::new(1.0, 0.0),
            Point2::new(0.0, 1.0),
            Point2::new(-1.0, 0.0),
        );
        assert_eq!(incircle(a, b, c, Point2::new(0.0, -1.0)), 0.0);
        let inside = Point2::new(0.0, -1.0 + f64::EPSILON);
        let outside = Point2::new(0.0, -1.0 - f64::EPSILON);
        assert!(incircle(a, b, c, inside) > 0.0);
        assert!(incircle(a, b, c, outside) < 0.0);
        // Large offsets: the same configuration translated to 1e9.
        let o = Point2::new(1e9, 1e9);
        let t = |p: Point2| Point2::new(p.x + o.x, p.y + o.y);
        assert_eq!(incircle(t(a), t(b), t(c), t(Point2::new(0.0, -1.0))), 0.0);
    }

    #[test]
    fn incircle_signs() {
        let (a, b, c) = (
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(0.0, 1.0),
        );
        assert!(incircle(a, b, c, Point2::new(0.5, 0.5)) > 0.0);
        assert!(incircle(a, b, c, Point2::new(2.0, 2.0)) < 0.0);
        assert_eq!(incircle(a, b, c, Point2::new(1.0, 1.0)), 0.0);
    }

    #[test]
    fn barycentric_reproduces_vertices_and_rejects_degenerate() {
        let t = [
            Point2::new(1.0, 1.0),
            Point2::new(5.0, 2.0),
            Point2::new(2.0, 7.0),
        ];
        for (i, &v) in t.iter().enumerate() {
            let w = barycentric(v, t).unwrap();
            for (j, wj) in w.iter().enumerate() {
                assert!((wj - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
        let flat = [
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 1.0),
            Point2::new(2.0, 2.0),
        ];
        assert!(barycentric(Point2::new(0.5, 0.5), flat).is_none());
    }
}
