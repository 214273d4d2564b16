//! Distances between points and a triangle surface.
//!
//! [`point_triangle_distance_squared`] finds the closest point of a closed triangle by the
//! Voronoi-region case analysis of Ericson, *Real-Time Collision Detection* (2005), §5.1.5:
//! O(1), no square roots, correct for degenerate triangles too. [`min_distance`] finds the
//! point of a set closest to a cage: a [`TriangleGrid`] of the cage, and for each point only
//! the triangles within the best distance found so far (shared between threads), so the
//! cost is about O(points · triangles per cell) once a close point is known. Floating point:
//! the distances carry the rounding of a few products, ~1e-16 relative to the coordinates.

use super::triangle_grid::TriangleGrid;
use super::Cage3;
use crate::geom::vec3::{dot, sub};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// The squared distance from `p` to the closed triangle `[a, b, c]`.
///
/// ```
/// use morphkit::cage::distance::point_triangle_distance_squared;
/// let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
/// assert_eq!(point_triangle_distance_squared([0.2, 0.2, 3.0], t), 9.0);
/// assert_eq!(point_triangle_distance_squared([-1.0, 0.0, 0.0], t), 1.0);
/// ```
pub fn point_triangle_distance_squared(p: [f64; 3], [a, b, c]: [[f64; 3]; 3]) -> f64 {
    let closest = {
        let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
        let (d1, d2) = (dot(ab, ap), dot(ac, ap));
        let bp = sub(p, b);
        let (d3, d4) = (dot(ab, bp), dot(ac, bp));
        let cp = sub(p, c);
        let (d5, d6) = (dot(ab, cp), dot(ac, cp));
        let (va, vb, vc) = (d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2);
        let along = |o: [f64; 3], d: [f64; 3], t: f64| std::array::from_fn(|k| o[k] + t * d[k]);
        if d1 <= 0.0 && d2 <= 0.0 {
            a
        } else if d3 >= 0.0 && d4 <= d3 {
            b
        } else if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            along(a, ab, d1 / (d1 - d3))
        } else if d6 >= 0.0 && d5 <= d6 {
            c
        } else if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            along(a, ac, d2 / (d2 - d6))
        } else if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
            along(b, sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6)))
        } else {
            let denom = va + vb + vc;
            if denom == 0.0 || !denom.is_finite() {
                // Degenerate triangle not caught above: the nearest of its corners.
                return [a, b, c]
                    .iter()
                    .map(|&q| dot(sub(p, q), sub(p, q)))
                    .fold(f64::INFINITY, f64::min);
            }
            let (v, w) = (vb / denom, vc / denom);
            std::array::from_fn(|k| a[k] + ab[k] * v + ac[k] * w)
        }
    };
    let d = sub(p, closest);
    dot(d, d)
}

/// The smallest distance from `points` to the cage surface, and the index of a point at
/// that distance; `None` without points or triangles.
pub fn min_distance(points: &[[f64; 3]], cage: &Cage3) -> Option<(f64, usize)> {
    if points.is_empty() || cage.triangles.is_empty() {
        return None;
    }
    let grid = TriangleGrid::of_triangles(&cage.vertices, &cage.triangles);
    let tri = |t: u32| cage.triangles[t as usize].map(|i| cage.vertices[i as usize]);
    let brute = |p: [f64; 3]| {
        (0..cage.triangles.len() as u32)
            .map(|t| point_triangle_distance_squared(p, tri(t)))
            .fold(f64::INFINITY, f64::min)
    };
    // Non-negative f64s order like their bit patterns.
    let best = AtomicU64::new(brute(points[0]).sqrt().to_bits());
    let found = points
        .par_iter()
        .enumerate()
        .map_init(Vec::new, |candidates, (i, &p)| {
            let r = f64::from_bits(best.load(Ordering::Relaxed));
            let b = [p.map(|c| c - r), p.map(|c| c + r)];
            grid.candidates(&b, candidates);
            let d2 = candidates
                .iter()
                .map(|&t| point_triangle_distance_squared(p, tri(t)))
                .fold(f64::INFINITY, f64::min);
            let d = d2.sqrt();
            if d <= r {
                best.fetch_min(d.to_bits(), Ordering::Relaxed);
                (d, i)
            } else {
                (f64::INFINITY, i)
            }
        })
        .reduce(
            || (f64::INFINITY, usize::MAX),
            |x, y| {
                if y.0 < x.0 || (y.0 == x.0 && y.1 < x.1) {
                    y
                } else {
                    x
                }
            },
        );
    let d0 = brute(points[0]).sqrt();
    Some(if found.0 <= d0 { found } else { (d0, 0) })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::Rng;

    #[test]
    fn against_sampling_the_triangle() {
        let mut rng = Rng::new(3);
        for _ in 0..200 {
            let mut r = || {
                [
                    rng.uniform() * 2.0 - 1.0,
                    rng.uniform() * 2.0 - 1.0,
                    rng.uniform() * 2.0 - 1.0,
                ]
            };
            let t = [r(), r(), r()];
            let p = r();
            let d = point_triangle_distance_squared(p, t);
            let mut sampled = f64::INFINITY;
            let n = 60;
            for i in 0..=n {
                for j in 0..=n - i {
                    let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                    let q: [f64; 3] = std::array::from_fn(|k| {
                        t[0][k] + u * (t[1][k] - t[0][k]) + v * (t[2][k] - t[0][k])
                    });
                    sampled = sampled.min(dot(sub(p, q), sub(p, q)));
                }
            }
            assert!(d <= sampled + 1e-12, "{d} > {sampled}");
            assert!(sampled.sqrt() - d.sqrt() < 0.05, "{d} vs {sampled}");
        }
    }

    #[test]
    fn min_distance_matches_brute_force() {
        let m = crate::mesh::primitives::icosphere(2, 1.0).unwrap();
        let cage = Cage3 {
            triangles: m.triangles().collect(),
            vertices: m.positions,
        };
        let mut rng = Rng::new(5);
        let points: Vec<[f64; 3]> = (0..500)
            .map(|_| std::array::from_fn(|_| rng.uniform() * 1.6 - 0.8))
            .collect();
        let (d, i) = min_distance(&points, &cage).unwrap();
        let brute = points
            .iter()
            .map(|&p| {
                cage.triangles
                    .iter()
                    .map(|t| {
                        point_triangle_distance_squared(p, t.map(|k| cage.vertices[k as usize]))
                    })
                    .fold(f64::INFINITY, f64::min)
                    .sqrt()
            })
            .fold(f64::INFINITY, f64::min);
        assert_eq!(d, brute);
        let di = cage
            .triangles
            .iter()
            .map(|t| {
                point_triangle_distance_squared(points[i], t.map(|k| cage.vertices[k as usize]))
            })
            .fold(f64::INFINITY, f64::min)
            .sqrt();
        assert_eq!(di, d);
    }
}
