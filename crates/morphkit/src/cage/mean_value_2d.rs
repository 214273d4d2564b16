//! 2D mean value coordinates of a simple polygon, inside and outside it.
//!
//! # Definition
//! Floater (2003, "Mean value coordinates", CAGD 20) for star-shaped polygons, extended by
//! Hormann & Floater (2006, "Mean value coordinates for arbitrary planar polygons", ACM TOG
//! 25(4)) to any simple polygon, convex or not, and to every point of the plane off its
//! boundary, with *signed* angles. For a point x and vertices vᵢ, let sᵢ = vᵢ − x,
//! rᵢ = ‖sᵢ‖, Aᵢ = det(sᵢ, sᵢ₊₁)/2 and Dᵢ = sᵢ·sᵢ₊₁; αᵢ is the signed angle from sᵢ to sᵢ₊₁.
//! Then
//!
//! wᵢ = (tan(αᵢ₋₁/2) + tan(αᵢ/2)) / rᵢ,   λᵢ = wᵢ / Σⱼ wⱼ,
//!
//! with tan(αᵢ/2) = 2Aᵢ / (rᵢrᵢ₊₁ + Dᵢ) = (rᵢrᵢ₊₁ − Dᵢ) / (2Aᵢ), taken from cross and dot
//! products without trigonometry: the first form where Dᵢ ≥ 0 (its denominator is then at
//! least rᵢrᵢ₊₁), the second where Dᵢ < 0 (its numerator is), so neither divides by a
//! vanishing quantity except on the edge itself.
//!
//! # Guarantees
//! Σλᵢ = 1 and Σλᵢvᵢ = x (linear precision) everywhere; the λᵢ are smooth off the boundary
//! and continuous across it (they are positive only inside a convex polygon). On the boundary
//! they are the limits: at vertex i, λ = δᵢ; on edge i, linear interpolation between vᵢ and
//! vᵢ₊₁, λᵢ = rᵢ₊₁/(rᵢ + rᵢ₊₁). Near the boundary the formulas above converge to these
//! limits without cancellation (a point 10⁻⁹ from an edge or vertex gets weights within
//! about 10⁻⁹ of the limit). For a triangle the λᵢ are the barycentric coordinates.
//!
//! # Complexity
//! O(n) per point for n vertices, no allocation; construction O(n²) (the simple-polygon check).
//!
//! ```
//! use morphkit::cage::{Cage2, MeanValue2};
//! use morphkit::geom::Point2;
//! let square = [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)].map(|(x, y)| Point2::new(x, y));
//! let mvc = MeanValue2::new(&Cage2 { vertices: square.to_vec() }).unwrap();
//! let mut w = [0.0; 4];
//! mvc.weights(Point2::new(1.0, 1.0), &mut w);
//! assert!(w.iter().all(|&wi| (wi - 0.25).abs() < 1e-15));
//! ```

use super::polygon::validate_polygon;
use super::{Cage2, CageError, Coordinates2};
use crate::geom::Point2;

/// Mean value coordinates of a rest polygon cage (module docs).
#[derive(Clone, Debug)]
pub struct MeanValue2 {
    vertices: Vec<Point2>,
}

impl MeanValue2 {
    /// Checks the cage: at least 3 finite vertices, none repeated, no two edges
    /// intersecting (see [`validate_polygon`]; errors name the vertex or edges).
    pub fn new(cage: &Cage2) -> Result<Self, CageError> {
        validate_polygon(&cage.vertices)?;
        Ok(MeanValue2 {
            vertices: cage.vertices.clone(),
        })
    }

    /// The rest cage's vertices.
    pub fn vertices(&self) -> &[Point2] {
        &self.vertices
    }

    /// The number of weights: one per cage vertex.
    pub fn len(&self) -> usize {
        self.vertices.len()
    }

    /// Never true: a cage has at least three vertices.
    pub fn is_empty(&self) -> bool {
        self.vertices.is_empty()
    }

    /// The normalised weights λ of `x` into `out` (module docs), for any point of the plane.
    ///
    /// # Panics
    /// When `out.len() != self.len()`.
    pub fn weights(&self, x: Point2, out: &mut [f64]) {
        let v = &self.vertices;
        let n = v.len();
        assert_eq!(out.len(), n, "one weight per cage vertex");
        let s = |i: usize| Point2::new(v[i].x - x.x, v[i].y - x.y);
        // tan(αᵢ/2) into out[i], handling the boundary on the way.
        for i in 0..n {
            let j = (i + 1) % n;
            let (si, sj) = (s(i), s(j));
            let (ri, rj) = (si.x.hypot(si.y), sj.x.hypot(sj.y));
            if ri == 0.0 {
                return vertex(out, i);
            }
            let area2 = si.x * sj.y - si.y * sj.x;
            let dot = si.x * sj.x + si.y * sj.y;
            out[i] = if dot >= 0.0 {
                area2 / (ri * rj + dot)
            } else if area2 == 0.0 {
                return edge(out, i, j, ri, rj);
            } else {
                (ri * rj - dot) / area2
            };
        }
        let mut prev = out[n - 1];
        let mut sum = 0.0;
        for (i, o) in out.iter_mut().enumerate() {
            let si = s(i);
            let t = *o;
            *o = (prev + t) / si.x.hypot(si.y);
            sum += *o;
            prev = t;
        }
        if sum.is_finite() && sum != 0.0 {
            out.iter_mut().for_each(|w| *w /= sum);
        } else {
            // Only within a few ulps of an edge: the limit there.
            self.nearest_edge(x, out);
        }
    }

    /// The boundary limit on the edge nearest to `x` (by the sine of the angle it subtends).
    fn nearest_edge(&self, x: Point2, out: &mut [f64]) {
        let v = &self.vertices;
        let n = v.len();
        let r = |i: usize| (v[i].x - x.x).hypot(v[i].y - x.y);
        let i = (0..n)
            .min_by(|&a, &b| {
                let sine = |i: usize| {
                    let j = (i + 1) % n;
                    let (p, q) = (v[i], v[j]);
                    ((p.x - x.x) * (q.y - x.y) - (p.y - x.y) * (q.x - x.x)).abs() / (r(i) * r(j))
                };
                sine(a).total_cmp(&sine(b))
            })
            .expect("a cage has vertices");
        let j = (i + 1) % n;
        edge(out, i, j, r(i), r(j));
    }
}

/// λ = δᵢ.
fn vertex(out: &mut [f64], i: usize) {
    out.fill(0.0);
    out[i] = 1.0;
}

/// Linear interpolation on edge (i, j) at distances rᵢ, rⱼ from its ends.
fn edge(out: &mut [f64], i: usize, j: usize, ri: f64, rj: f64) {
    out.fill(0.0);
    out[i] = rj / (ri + rj);
    out[j] = ri / (ri + rj);
}

impl Coordinates2 for MeanValue2 {
    fn rest_vertices(&self) -> &[Point2] {
        &self.vertices
    }
    fn len(&self) -> usize {
        self.vertices.len()
    }
    fn weights(&self, x: Point2, out: &mut [f64]) {
        MeanValue2::weights(self, x, out);
    }
    /// The deformed vertices themselves.
    fn basis(&self, deformed: &[Point2]) -> Vec<Point2> {
        deformed.to_vec()
    }
    fn defined_at(&self, _x: Point2) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::barycentric;
    use proptest::prelude::*;

    fn cage(v: &[(f64, f64)]) -> MeanValue2 {
        MeanValue2::new(&Cage2::from_xy(v)).unwrap()
    }

    /// A non-convex arrow-like polygon (two reflex vertices), positively oriented.
    fn arrow() -> MeanValue2 {
        cage(&crate::cage::TEST_ARROW)
    }

    fn weights(c: &MeanValue2, x: (f64, f64)) -> Vec<f64> {
        let mut w = vec![0.0; c.len()];
        c.weights(Point2::new(x.0, x.1), &mut w);
        w
    }

    /// Σλ − 1 and |Σλv − x|.
    fn defects(c: &MeanValue2, x: (f64, f64)) -> (f64, f64) {
        let w = weights(c, x);
        let sum: f64 = w.iter().sum();
        let (px, py) = c
            .vertices()
            .iter()
            .zip(&w)
            .fold((0.0, 0.0), |(a, b), (v, w)| (a + w * v.x, b + w * v.y));
        ((sum - 1.0).abs(), (px - x.0).hypot(py - x.1))
    }

    /// tan(α/2) evaluated from the angles themselves (atan2, then tan): a different
    /// evaluation of the same definition, the reference for the cross/dot forms.
    fn reference(c: &MeanValue2, x: (f64, f64)) -> Vec<f64> {
        let v = c.vertices();
        let n = v.len();
        let s: Vec<(f64, f64)> = v.iter().map(|p| (p.x - x.0, p.y - x.1)).collect();
        let alpha: Vec<f64> = (0..n)
            .map(|i| {
                let (a, b) = (s[i], s[(i + 1) % n]);
                (a.0 * b.1 - a.1 * b.0).atan2(a.0 * b.0 + a.1 * b.1)
            })
            .collect();
        let w: Vec<f64> = (0..n)
            .map(|i| {
                ((alpha[(i + n - 1) % n] / 2.0).tan() + (alpha[i] / 2.0).tan())
                    / s[i].0.hypot(s[i].1)
            })
            .collect();
        let sum: f64 = w.iter().sum();
        w.iter().map(|w| w / sum).collect()
    }

    #[test]
    fn partition_of_unity_and_linear_precision_inside_and_outside() {
        let square = cage(&[(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)]);
        let arrow = arrow();
        let reversed = cage(&[
            (0.0, 6.0),
            (4.0, 6.0),
            (1.0, 4.0),
            (3.0, 1.5),
            (6.0, 3.0),
            (6.0, 0.0),
            (0.0, 0.0),
        ]);
        for c in [&square, &arrow, &reversed] {
            for x in [
                (1.0, 1.0),
                (2.0, 3.5),
                (3.0, 3.0), // the notch of the arrow: outside it
                (5.0, 5.0),
                (-3.0, 2.0),
                (40.0, -25.0),
                (0.5, 5.5),
            ] {
                let (unity, linear) = defects(c, x);
                assert!(
                    unity < 1e-12 && linear < 1e-9,
                    "{x:?}: {unity:e} {linear:e}"
                );
            }
        }
    }

    #[test]
    fn matches_the_trigonometric_evaluation_and_barycentric_coordinates() {
        let arrow = arrow();
        for x in [
            (1.0, 1.0),
            (2.0, 3.5),
            (3.0, 3.0),
            (5.0, 5.0),
            (-3.0, 2.0),
            (0.2, 5.0),
        ] {
            let (w, r) = (weights(&arrow, x), reference(&arrow, x));
            for (a, b) in w.iter().zip(&r) {
                assert!(
                    (a - b).abs() < 1e-12 * (1.0 + b.abs()),
                    "{x:?}: {w:?} vs {r:?}"
                );
            }
        }
        // For a triangle the coordinates are the barycentric ones, inside and out.
        let t = [(1.0, 1.0), (7.0, 2.0), (3.0, 6.0)];
        let tri = cage(&t);
        for x in [(3.0, 3.0), (10.0, -4.0), (-2.0, 8.0)] {
            let [g, a, b] =
                barycentric(Point2::new(x.0, x.1), tri.vertices().try_into().unwrap()).unwrap();
            let w = weights(&tri, x);
            for (wi, bi) in w.iter().zip([g, a, b]) {
                assert!((wi - bi).abs() < 1e-13, "{x:?}: {w:?}");
            }
        }
    }

    #[test]
    fn weights_near_and_on_the_boundary_are_finite_and_continuous() {
        let arrow = arrow();
        // On edge 0 at (2, 0): linear interpolation between vertices 0 and 1.
        let on = weights(&arrow, (2.0, 0.0));
        assert_eq!(on[0], 4.0 / 6.0);
        assert_eq!(on[1], 2.0 / 6.0);
        for d in [1e-9, -1e-9, 1e-12, -1e-15] {
            let near = weights(&arrow, (2.0, d));
            for (a, b) in near.iter().zip(&on) {
                assert!(
                    a.is_finite() && (a - b).abs() < 1e-8,
                    "offset {d}: {near:?}"
                );
            }
        }
        // At the reflex vertex 3 and just off it, in several directions.
        let at = weights(&arrow, (3.0, 1.5));
        assert_eq!(at[3], 1.0);
        for (dx, dy) in [(1e-9, 0.0), (0.0, 1e-9), (-7e-10, -7e-10), (1e-12, 3e-12)] {
            let near = weights(&arrow, (3.0 + dx, 1.5 + dy));
            for (a, b) in near.iter().zip(&at) {
                assert!(
                    a.is_finite() && (a - b).abs() < 1e-7,
                    "({dx}, {dy}): {near:?}"
                );
            }
        }
        // On an edge between two reflex-side vertices (edge 3–4), from both sides.
        let mid = (2.0, 2.75);
        let on = weights(&arrow, mid);
        for d in [1e-9, -1e-9] {
            let near = weights(&arrow, (mid.0 + d, mid.1 + d));
            for (a, b) in near.iter().zip(&on) {
                assert!((a - b).abs() < 1e-8, "{near:?} vs {on:?}");
            }
        }
    }

    #[test]
    fn an_affine_motion_of_the_cage_moves_every_point_by_it() {
        let arrow = arrow();
        let f = |p: Point2| Point2::new(1.5 * p.x - 0.4 * p.y + 7.0, 0.3 * p.x + 0.8 * p.y - 2.0);
        let deformed: Vec<Point2> = arrow.vertices().iter().map(|&p| f(p)).collect();
        let basis = Coordinates2::basis(&arrow, &deformed);
        let mut scratch = vec![0.0; arrow.len()];
        for x in [(1.0, 1.0), (3.0, 3.0), (-5.0, 9.0), (2.0, 0.0), (3.0, 1.5)] {
            let x = Point2::new(x.0, x.1);
            let moved = arrow.map(&basis, x, &mut scratch);
            let expected = f(x);
            assert!(moved.distance_squared(expected).sqrt() < 1e-9, "{x:?}");
            let same = arrow.map(arrow.vertices(), x, &mut scratch);
            assert!(same.distance_squared(x).sqrt() < 1e-12, "identity at {x:?}");
        }
    }

    /// A random star-shaped (hence simple) polygon around the origin: sorted angles with
    /// random radii.
    fn star() -> impl Strategy<Value = Vec<Point2>> {
        prop::collection::vec((0.0f64..1.0, 0.3f64..3.0), 3..12).prop_map(|mut v| {
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            let n = v.len() as f64;
            v.iter()
                .enumerate()
                .map(|(k, &(jitter, r))| {
                    let angle = (k as f64 + 0.8 * jitter) / n * std::f64::consts::TAU;
                    Point2::new(r * angle.cos(), r * angle.sin())
                })
                .collect()
        })
    }

    proptest! {
        #[test]
        fn invariants_hold_for_random_polygons_and_points(
            vertices in star(),
            x in (-6.0f64..6.0, -6.0f64..6.0),
        ) {
            // star() makes strictly increasing angles below 2π and radii ≥ 0.3: always a
            // simple polygon, so construction never fails (and the test never skips).
            let c = MeanValue2::new(&Cage2 { vertices }).unwrap();
            let (unity, linear) = defects(&c, x);
            prop_assert!(unity < 1e-9 && linear < 1e-9, "{:e} {:e}", unity, linear);
            let (w, r) = (weights(&c, x), reference(&c, x));
            for (a, b) in w.iter().zip(&r) {
                prop_assert!((a - b).abs() < 1e-8 * (1.0 + b.abs()));
            }
        }
    }
}
