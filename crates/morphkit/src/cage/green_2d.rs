//! 2D Green coordinates of a simple polygon, inside it.
//!
//! # Definition
//! Lipman, Levin & Cohen-Or (2008, "Green coordinates", ACM TOG 27(3)), from Green's third
//! identity: a point η inside the cage is written with vertex terms φᵢ and edge-normal terms
//! ψⱼ, and the deformed point is
//!
//! η′ = Σᵢ φᵢ(η) vᵢ′ + Σⱼ ψⱼ(η) sⱼ n(tⱼ′),   sⱼ = ‖tⱼ′‖ / ‖tⱼ‖,
//!
//! where tⱼ = vⱼ₊₁ − vⱼ is edge j, n(·) its outward unit normal, and the scaling sⱼ makes the
//! map conformal: a similarity of the cage moves every inside point by that similarity, and
//! general cage edits give shape-preserving (conformal) deformations. The coordinates are the
//! paper's closed form (its appendix, "2D Green coordinates"): per edge, with a = tⱼ,
//! b = vⱼ − η, c = vⱼ₊₁ − η, Q = a·a, S = b·b, R = 2a·b, the subtended angle
//! θ = atan2(|a × b|, b·c) and SRT = √(4SQ − R²) = 2|a × b|,
//!
//! ψⱼ = −‖a‖/(4π) · [SRT·θ/Q + (a·c ln‖c‖² − a·b ln‖b‖²)/Q − 2],
//! φⱼ₊₁ −= 1/(2π) · [BA·(ln‖c‖² − ln‖b‖²)/(2Q) − (BA·A₁₀)·R/Q],
//! φⱼ   += 1/(2π) · [BA·(ln‖c‖² − ln‖b‖²)/(2Q) − (BA·A₁₀)·(2 + R/Q)],
//!
//! with BA = −b·(‖a‖n(a)) and BA·A₁₀ = ±θ/2 (the sign of BA). (The paper writes
//! BA = b·(‖a‖n) with its orientation convention; with outward normals of a positively
//! oriented polygon, as here, the sign is the opposite — checked by reproduction, Σφ = 1.) These are the paper's terms
//! rearranged so that nothing cancels catastrophically: its A₁₀ = (atan((2Q + R)/SRT) −
//! atan(R/SRT))/SRT is θ/SRT, and the products of a vanishing factor with a diverging
//! logarithm at a vertex are taken as their limit, 0.
//!
//! # Domain
//! The coordinates are defined **inside** the cage only; the boundary is included as the
//! limit from inside (on an edge BA·A₁₀ = −π/2). Outside, the formulas evaluate to finite
//! numbers that are *not* coordinates (Green's identity gives 0 there, not η), so callers
//! must not map outside points: [`Green2::contains`] tells, and the image warp reports such
//! requests as an error rather than mapping them. The orientation of the cage is normalised
//! internally; weights are returned in the caller's vertex and edge order.
//!
//! # Guarantees and complexity
//! Σφᵢ = 1 and Σφᵢvᵢ + Σψⱼn(tⱼ) = η inside (reproduction; tested to 1e-9), similarity
//! invariance, finite weights up to the boundary. Green coordinates do **not** interpolate
//! the cage: the boundary moves close to, not onto, the deformed cage. O(n) per point with
//! two logarithms and one atan2 per edge; construction O(n²) (the simple-polygon check).
//!
//! ```
//! use morphkit::cage::{Cage2, Coordinates2, Green2};
//! use morphkit::geom::Point2;
//! let square = [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)].map(|(x, y)| Point2::new(x, y));
//! let green = Green2::new(&Cage2 { vertices: square.to_vec() }).unwrap();
//! // Rotate the cage by 90° about the origin: an inside point rotates with it.
//! let turned: Vec<Point2> = square.iter().map(|p| Point2::new(-p.y, p.x)).collect();
//! let basis = green.basis(&turned);
//! let mut scratch = vec![0.0; green.len()];
//! let p = green.map(&basis, Point2::new(0.5, 1.5), &mut scratch);
//! assert!((p.x + 1.5).abs() < 1e-9 && (p.y - 0.5).abs() < 1e-9);
//! ```

use super::polygon::{locate_in_polygon, signed_area, validate_polygon, PointInPolygon};
use super::{Cage2, CageError, Coordinates2};
use crate::geom::Point2;
use std::f64::consts::PI;

/// Green coordinates of a rest polygon cage (module docs). `len()` is 2n: the n vertex
/// terms φ, then the n edge terms ψ (edge j joins vertex j to vertex j + 1).
#[derive(Clone, Debug)]
pub struct Green2 {
    vertices: Vec<Point2>,
    /// True when the caller's order is positively oriented (the paper's convention).
    positive: bool,
    /// ‖tⱼ‖ of the rest cage.
    lengths: Vec<f64>,
}

/// f·ln(s), taken as 0 when f = 0 (the limit where f vanishes with s at a vertex).
#[inline]
fn mul_log(f: f64, s: f64) -> f64 {
    if f == 0.0 {
        0.0
    } else {
        f * s.ln()
    }
}

impl Green2 {
    /// Checks the cage as [`validate_polygon`] does and notes its orientation.
    pub fn new(cage: &Cage2) -> Result<Self, CageError> {
        validate_polygon(&cage.vertices)?;
        let v = &cage.vertices;
        let n = v.len();
        Ok(Green2 {
            positive: signed_area(v) > 0.0,
            lengths: (0..n)
                .map(|j| {
                    let (p, q) = (v[j], v[(j + 1) % n]);
                    (q.x - p.x).hypot(q.y - p.y)
                })
                .collect(),
            vertices: v.clone(),
        })
    }

    /// The rest cage's vertices.
    pub fn vertices(&self) -> &[Point2] {
        &self.vertices
    }

    /// 2n: φ per vertex, then ψ per edge.
    pub fn len(&self) -> usize {
        2 * self.vertices.len()
    }

    /// Never true: a cage has at least three vertices.
    pub fn is_empty(&self) -> bool {
        self.vertices.is_empty()
    }

    /// True when `x` is inside the cage or on its boundary, where the coordinates are defined.
    pub fn contains(&self, x: Point2) -> bool {
        locate_in_polygon(&self.vertices, x) != PointInPolygon::Outside
    }

    /// Edge j as (start, end, direction) in the positively oriented traversal.
    #[inline]
    fn edge(&self, v: &[Point2], j: usize) -> (usize, usize, Point2) {
        let n = v.len();
        let (s, e) = if self.positive {
            (j, (j + 1) % n)
        } else {
            ((j + 1) % n, j)
        };
        (s, e, Point2::new(v[e].x - v[s].x, v[e].y - v[s].y))
    }

    /// φ (first n) and ψ (last n) of `x` into `out` (module docs). Meaningful only where
    /// [`contains`](Self::contains) holds.
    ///
    /// # Panics
    /// When `out.len() != self.len()`.
    pub fn weights(&self, x: Point2, out: &mut [f64]) {
        let v = &self.vertices;
        let n = v.len();
        assert_eq!(out.len(), 2 * n, "φ per vertex and ψ per edge");
        out.fill(0.0);
        let x = match v.iter().position(|&p| p == x) {
            Some(k) => self.nudged_inside(k),
            None => x,
        };
        let (phi, psi) = out.split_at_mut(n);
        for (j, psi_j) in psi.iter_mut().enumerate() {
            let (s, e, a) = self.edge(v, j);
            let b = Point2::new(v[s].x - x.x, v[s].y - x.y);
            let c = Point2::new(v[e].x - x.x, v[e].y - x.y);
            let q = a.x * a.x + a.y * a.y;
            let (ab, ac) = (a.x * b.x + a.y * b.y, a.x * c.x + a.y * c.y);
            let r = 2.0 * ab;
            let (sb, sc) = (b.x * b.x + b.y * b.y, c.x * c.x + c.y * c.y);
            // a × b = a × c: from the shorter of b and c, whose rounding error is small next
            // to it (near a vertex the other is ≈ ∓a and a × it would cancel).
            let near = if sb <= sc { b } else { c };
            // ‖a‖ n(a) = (a.y, −a.x) for a positively oriented polygon; BA = −b·‖a‖n(a) =
            // a × b, negative inside near the edge, 0 on its line (the inside limit is taken
            // there).
            let ba = a.x * near.y - a.y * near.x;
            let theta = ba.abs().atan2(b.x * c.x + b.y * c.y);
            let srt = 2.0 * ba.abs();
            let len = q.sqrt();
            let ba_a10 = if ba > 0.0 { theta / 2.0 } else { -theta / 2.0 };
            let ba_l10 = mul_log(ba, sc) - mul_log(ba, sb);
            *psi_j = -len / (4.0 * PI)
                * (srt * theta / q + (mul_log(ac, sc) - mul_log(ab, sb)) / q - 2.0);
            phi[e] -= (ba_l10 / (2.0 * q) - ba_a10 * r / q) / (2.0 * PI);
            phi[s] += (ba_l10 / (2.0 * q) - ba_a10 * (2.0 + r / q)) / (2.0 * PI);
        }
    }

    /// A point 10⁻¹⁰ of the shorter adjacent edge inside vertex k, along the bisector of
    /// its interior angle: where the coordinates at the vertex are evaluated. (At the vertex
    /// itself the angles its two edges subtend are undefined; the inside limit is the
    /// value just inside, within about 10⁻⁹.)
    fn nudged_inside(&self, k: usize) -> Point2 {
        let v = &self.vertices;
        let n = v.len();
        let (prev, next) = (v[(k + n - 1) % n], v[(k + 1) % n]);
        let unit = |p: Point2| {
            let (dx, dy) = (p.x - v[k].x, p.y - v[k].y);
            let l = dx.hypot(dy);
            (dx / l, dy / l)
        };
        let (e0, e1) = (unit(prev), unit(next));
        // The left normals of the outgoing and incoming edges (inside, when positive).
        let sign = if self.positive { 1.0 } else { -1.0 };
        let (dx, dy) = (sign * (e0.1 - e1.1), sign * (e1.0 - e0.0));
        let length = self.lengths[k].min(self.lengths[(k + n - 1) % n]);
        let step = 1e-10 * length / dx.hypot(dy);
        Point2::new(v[k].x + step * dx, v[k].y + step * dy)
    }

    /// The basis a deformed cage gives the weights: its vertices, then sⱼn(tⱼ′) per edge
    /// (the outward normal by the rest cage's orientation, scaled by ‖tⱼ′‖/‖tⱼ‖).
    ///
    /// # Panics
    /// When `deformed` has a different vertex count (check it with
    /// [`check_deformed`](super::check_deformed)).
    pub fn basis(&self, deformed: &[Point2]) -> Vec<Point2> {
        assert_eq!(deformed.len(), self.vertices.len(), "deformed vertex count");
        let normals = (0..deformed.len()).map(|j| {
            let (_, _, a) = self.edge(deformed, j);
            // s n(t′) = (‖t′‖/‖t‖) (a.y, −a.x)/‖t′‖.
            Point2::new(a.y / self.lengths[j], -a.x / self.lengths[j])
        });
        deformed.iter().copied().chain(normals).collect()
    }
}

impl Coordinates2 for Green2 {
    fn rest_vertices(&self) -> &[Point2] {
        &self.vertices
    }
    fn len(&self) -> usize {
        Green2::len(self)
    }
    fn weights(&self, x: Point2, out: &mut [f64]) {
        Green2::weights(self, x, out);
    }
    fn basis(&self, deformed: &[Point2]) -> Vec<Point2> {
        Green2::basis(self, deformed)
    }
    fn defined_at(&self, x: Point2) -> bool {
        self.contains(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn cage(v: &[(f64, f64)]) -> Green2 {
        Green2::new(&Cage2::from_xy(v)).unwrap()
    }

    use crate::cage::TEST_ARROW as ARROW;

    fn moved(g: &Green2, deformed: &[Point2], x: Point2) -> Point2 {
        let mut scratch = vec![0.0; g.len()];
        g.map(&g.basis(deformed), x, &mut scratch)
    }

    fn inside_points() -> Vec<Point2> {
        [
            (1.0, 1.0),
            (5.0, 1.0),
            (0.5, 5.5),
            (2.0, 1.0),
            (0.3, 3.0),
            (3.0, 5.8),
        ]
        .map(|(x, y)| Point2::new(x, y))
        .to_vec()
    }

    #[test]
    fn reproduction_and_partition_of_unity_inside_both_orientations() {
        let reversed: Vec<(f64, f64)> = ARROW.iter().rev().copied().collect();
        for g in [cage(&ARROW), cage(&reversed)] {
            let mut w = vec![0.0; g.len()];
            for x in inside_points() {
                assert!(g.contains(x));
                g.weights(x, &mut w);
                let unity: f64 = w[..g.vertices().len()].iter().sum();
                assert!((unity - 1.0).abs() < 1e-9, "{x:?}: Σφ = {unity}");
                let y = moved(&g, g.vertices(), x);
                assert!(y.distance_squared(x).sqrt() < 1e-9, "{x:?} → {y:?}");
            }
            assert!(!g.contains(Point2::new(3.0, 3.0)), "the notch is outside");
        }
    }

    #[test]
    fn a_similarity_of_the_cage_moves_inside_points_by_it() {
        let g = cage(&ARROW);
        let (angle, scale) = (0.7f64, 1.8);
        let (c, s) = (scale * angle.cos(), scale * angle.sin());
        let f = |p: Point2| Point2::new(c * p.x - s * p.y + 10.0, s * p.x + c * p.y - 4.0);
        let deformed: Vec<Point2> = ARROW.iter().map(|&(x, y)| f(Point2::new(x, y))).collect();
        for x in inside_points() {
            let y = moved(&g, &deformed, x);
            assert!(
                y.distance_squared(f(x)).sqrt() < 1e-9,
                "{x:?} → {y:?}, expected {:?}",
                f(x)
            );
        }
    }

    #[test]
    fn weights_up_to_the_boundary_are_finite_and_continuous() {
        let g = cage(&ARROW);
        let mut w = vec![0.0; g.len()];
        let mut near = vec![0.0; g.len()];
        // On edge 0, at vertex 0 and at the reflex vertex 3, and 1e-9 inside of each.
        for (on, inside) in [
            ((2.0, 0.0), (2.0, 1e-9)),
            ((0.0, 0.0), (1e-9, 1e-9)),
            ((3.0, 1.5), (3.0 - 1e-9, 1.5)),
            ((6.0, 1.0), (6.0 - 1e-9, 1.0)),
        ] {
            g.weights(Point2::new(on.0, on.1), &mut w);
            g.weights(Point2::new(inside.0, inside.1), &mut near);
            for (a, b) in w.iter().zip(&near) {
                assert!(
                    a.is_finite() && b.is_finite() && (a - b).abs() < 1e-6,
                    "{on:?}: {w:?} vs {near:?}"
                );
            }
            // The boundary value still reproduces the point.
            let p = Point2::new(on.0, on.1);
            let err = moved(&g, g.vertices(), p).distance_squared(p).sqrt();
            assert!(err < 1e-9, "{on:?}: {err:e}");
        }
    }

    /// The coordinates as the boundary integrals of Green's third identity they come from
    /// (φᵢ = ∫ Γᵢ ∂G/∂n, ψⱼ = −∫ G over edge j, G = ln‖ξ − η‖ / 2π, Γᵢ the hat function of
    /// vertex i), by composite Gauss–Legendre quadrature: an evaluation independent of the
    /// closed form.
    fn by_quadrature(v: &[Point2], x: Point2) -> Vec<f64> {
        let n = v.len();
        let positive = super::signed_area(v) > 0.0;
        let mut out = vec![0.0; 2 * n];
        let nodes = [
            (-0.906_179_845_938_664, 0.236_926_885_056_189),
            (-0.538_469_310_105_683, 0.478_628_670_499_366),
            (0.0, 0.568_888_888_888_889),
            (0.538_469_310_105_683, 0.478_628_670_499_366),
            (0.906_179_845_938_664, 0.236_926_885_056_189),
        ];
        const PIECES: usize = 400;
        for j in 0..n {
            let (p, q) = (v[j], v[(j + 1) % n]);
            let (ax, ay) = (q.x - p.x, q.y - p.y);
            let len = ax.hypot(ay);
            let sign = if positive { 1.0 } else { -1.0 };
            let normal = (sign * ay / len, -sign * ax / len);
            for k in 0..PIECES {
                for (node, weight) in nodes {
                    let t = (k as f64 + 0.5 + 0.5 * node) / PIECES as f64;
                    let dw = 0.5 * weight / PIECES as f64 * len;
                    let (ex, ey) = (p.x + t * ax - x.x, p.y + t * ay - x.y);
                    let r2 = ex * ex + ey * ey;
                    let dgdn = (ex * normal.0 + ey * normal.1) / r2 / (2.0 * PI);
                    out[j] += (1.0 - t) * dgdn * dw;
                    out[(j + 1) % n] += t * dgdn * dw;
                    out[n + j] -= r2.ln() / (4.0 * PI) * dw;
                }
            }
        }
        out
    }

    #[test]
    fn the_closed_form_matches_the_boundary_integrals() {
        let reversed: Vec<(f64, f64)> = ARROW.iter().rev().copied().collect();
        for g in [cage(&ARROW), cage(&reversed)] {
            let mut w = vec![0.0; g.len()];
            for x in inside_points() {
                g.weights(x, &mut w);
                let r = by_quadrature(g.vertices(), x);
                for (a, b) in w.iter().zip(&r) {
                    assert!((a - b).abs() < 1e-9, "{x:?}: {w:?} vs {r:?}");
                }
            }
        }
    }

    proptest! {
        #[test]
        fn similarity_invariance_for_random_convex_cages(
            radii in prop::collection::vec(0.5f64..3.0, 3..10),
            t in (0.0f64..0.9, 0.0f64..1.0),
            sim in (-3.0f64..3.0, 0.2f64..4.0, -5.0f64..5.0),
        ) {
            // A star-shaped polygon around the origin and a point inside one of its
            // triangles (origin, vᵢ, vᵢ₊₁).
            let n = radii.len();
            let v: Vec<Point2> = radii.iter().enumerate().map(|(k, r)| {
                let a = k as f64 / n as f64 * std::f64::consts::TAU;
                Point2::new(r * a.cos(), r * a.sin())
            }).collect();
            // Strictly increasing angles and positive radii: always a simple polygon, so the
            // cage is always accepted (a rejection fails the test instead of skipping it).
            let g = Green2::new(&Cage2 { vertices: v.clone() }).unwrap();
            let (p, q) = (v[0], v[1]);
            let x = Point2::new(t.0 * (p.x + t.1 * (q.x - p.x)), t.0 * (p.y + t.1 * (q.y - p.y)));
            let (c, s) = (sim.1 * sim.0.cos(), sim.1 * sim.0.sin());
            let f = |p: Point2| Point2::new(c * p.x - s * p.y + sim.2, s * p.x + c * p.y);
            let deformed: Vec<Point2> = v.iter().map(|&p| f(p)).collect();
            let y = moved(&g, &deformed, x);
            prop_assert!(y.distance_squared(f(x)).sqrt() < 1e-8 * (1.0 + sim.1), "{:?} → {:?}", x, y);
        }
    }
}
