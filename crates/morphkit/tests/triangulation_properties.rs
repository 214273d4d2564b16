//! Property tests of the triangulations over random, clustered, grid and near-degenerate
//! point sets: structural validity (CCW triangles, symmetric half-edges, Euler, convex and
//! complete hull, area), the empty-circumcircle property against every point (exact), and
//! the lecture's claim that the Delaunay triangulation has the lexicographically largest
//! angle vector.

use morphkit::geom::{incircle, Point2};
use morphkit::random;
use morphkit::triangulation::validate::{is_delaunay, validate};
use morphkit::triangulation::{
    angle_vector, compare_angle_vectors, delaunay, flip_to_delaunay, locate, naive, EdgeOrder,
    Triangulation,
};
use proptest::prelude::*;
use std::cmp::Ordering;

/// Empty circumcircle of every triangle against every point, exactly: O(n·t).
fn assert_empty_circles(points: &[Point2], t: &Triangulation) {
    // Tiny sets are scaled up exactly (a power of two) so the determinant cannot underflow.
    let points = &morphkit::triangulation::scaled_for_predicates(points)[..];
    for [a, b, c] in t.iter() {
        let (pa, pb, pc) = (points[a as usize], points[b as usize], points[c as usize]);
        for (i, &p) in points.iter().enumerate() {
            assert!(
                incircle(pa, pb, pc, p) <= 0.0,
                "point {i} inside the circumcircle of ({a}, {b}, {c})"
            );
        }
    }
}

fn check_delaunay(points: &[Point2]) -> Triangulation {
    let t = delaunay(points).expect("triangulates");
    validate(points, &t).unwrap_or_else(|e| panic!("invalid: {e}"));
    assert_empty_circles(points, &t);
    t
}

/// Point sets of every kind the issue names, from a seed.
fn point_set() -> impl Strategy<Value = Vec<Point2>> {
    let uniform = (3usize..200, any::<u64>()).prop_map(|(n, s)| random::uniform(n, s, 100.0));
    let clustered = (3usize..200, 1usize..5, any::<u64>())
        .prop_map(|(n, c, s)| random::clustered(n, c, s, 100.0));
    let grid = (3usize..150).prop_map(|n| random::grid(n.max(4), 0.0, 0));
    let jittered = (4usize..150, any::<u64>()).prop_map(|(n, s)| random::grid(n, 1e-12, s));
    // Points on a circle (co-circular up to rounding) plus its centre.
    let circle = (4usize..60, any::<u64>()).prop_map(|(n, s)| {
        let mut r = random::Rng::new(s);
        let mut v: Vec<Point2> = (0..n)
            .map(|_| {
                let a = r.uniform() * std::f64::consts::TAU;
                Point2::new(10.0 * a.cos(), 10.0 * a.sin())
            })
            .collect();
        v.push(Point2::new(0.0, 0.0));
        v
    });
    // Nearly collinear: a line with perturbations of a few ulps, and one point off the line.
    let near_line = (3usize..80, any::<u64>()).prop_map(|(n, s)| {
        let mut r = random::Rng::new(s);
        let mut v: Vec<Point2> = (0..n)
            .map(|_| {
                let x = r.uniform() * 1e3;
                let y = 0.5 * x;
                Point2::new(x, f64::from_bits(y.to_bits() + (r.next_u64() % 5)))
            })
            .collect();
        v.push(Point2::new(500.0, 251.0));
        v
    });
    // Huge and tiny coordinates, with duplicates.
    let scaled = (
        3usize..100,
        any::<u64>(),
        prop_oneof![
            Just(1e-200),
            Just(1e-80),
            Just(1e-9),
            Just(1e9),
            Just(1e70),
            Just(1.0)
        ],
    )
        .prop_map(|(n, s, k)| {
            let mut v = random::uniform(n, s, 1.0);
            v.iter_mut()
                .for_each(|p| *p = Point2::new(p.x * k + 3.0 * k, p.y * k - 7.0 * k));
            let copies: Vec<Point2> = v.iter().step_by(5).copied().collect();
            v.extend(copies);
            v
        });
    prop_oneof![uniform, clustered, grid, jittered, circle, near_line, scaled]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn delaunay_is_valid_and_empty_circle(points in point_set()) {
        check_delaunay(&points);
    }

    #[test]
    fn naive_is_a_valid_triangulation(points in point_set(), shortest in any::<bool>()) {
        let order = if shortest { EdgeOrder::Shortest } else { EdgeOrder::Input };
        let t = naive(&points, order).expect("triangulates");
        validate(&points, &t).unwrap_or_else(|e| panic!("invalid: {e}"));
        // Same vertex set and hull size as Delaunay, so the same triangle count (2n − h − 2).
        let d = delaunay(&points).unwrap();
        prop_assert_eq!(t.len(), d.len());
        prop_assert_eq!(&t.duplicates, &d.duplicates);
    }

    #[test]
    fn flipping_any_triangulation_gives_delaunay(points in point_set()) {
        let mut t = naive(&points, EdgeOrder::Input).unwrap();
        let stats = flip_to_delaunay(&points, &mut t, None);
        prop_assert!(stats.complete);
        validate(&points, &t).unwrap_or_else(|e| panic!("invalid: {e}"));
        prop_assert!(is_delaunay(&points, &t));
        assert_empty_circles(&points, &t);
    }

    /// The lecture's claim: α(Delaunay) ≥ α(T) for every triangulation T we can produce —
    /// naive in both orders, and every partially flipped one on the way to Delaunay.
    #[test]
    fn delaunay_has_the_largest_angle_vector(n in 4usize..80, seed in any::<u64>(), cut in 0usize..20) {
        let points = random::uniform(n, seed, 100.0); // general position with probability 1
        let best = angle_vector(&points, &delaunay(&points).unwrap());
        for order in [EdgeOrder::Input, EdgeOrder::Shortest] {
            let mut t = naive(&points, order).unwrap();
            let full = naive(&points, order).unwrap();
            prop_assert_ne!(compare_angle_vectors(&best, &angle_vector(&points, &full)), Ordering::Less);
            flip_to_delaunay(&points, &mut t, Some(cut));
            validate(&points, &t).unwrap();
            prop_assert_ne!(compare_angle_vectors(&best, &angle_vector(&points, &t)), Ordering::Less);
        }
    }

    /// Each flip increases the angle vector (Lawson's argument, step by step).
    #[test]
    fn every_flip_improves_the_angle_vector(n in 4usize..40, seed in any::<u64>()) {
        let points = random::uniform(n, seed, 100.0);
        let mut t = naive(&points, EdgeOrder::Input).unwrap();
        let mut previous = angle_vector(&points, &t);
        loop {
            let stats = flip_to_delaunay(&points, &mut t, Some(1));
            if stats.flips == 0 {
                break;
            }
            let now = angle_vector(&points, &t);
            prop_assert_eq!(compare_angle_vectors(&now, &previous), Ordering::Greater);
            previous = now;
        }
    }

    #[test]
    fn locate_finds_a_containing_triangle(points in point_set(), qx in 0.0f64..1.0, qy in 0.0f64..1.0) {
        let t = delaunay(&points).unwrap();
        let (lo, hi) = morphkit::geom::bounding_box(&points).unwrap();
        let q = Point2::new(lo.x + qx * (hi.x - lo.x), lo.y + qy * (hi.y - lo.y));
        let inside_hull = {
            let h = &t.hull;
            (0..h.len()).all(|i| {
                morphkit::geom::orient2d_any_scale(points[h[i] as usize], points[h[(i + 1) % h.len()] as usize], q) >= 0.0
            })
        };
        match locate(&points, &t, q, None) {
            Some(hit) => {
                prop_assert!(inside_hull);
                let v = t.triangle(hit.triangle).map(|i| points[i as usize]);
                let [g, a, b] = hit.barycentric;
                let tol = 1e-6;
                prop_assert!(g >= -tol && a >= -tol && b >= -tol);
                let x = g * v[0].x + a * v[1].x + b * v[2].x;
                let y = g * v[0].y + a * v[1].y + b * v[2].y;
                let scale = (hi.x - lo.x).max(hi.y - lo.y);
                prop_assert!((x - q.x).abs() <= 1e-9 * scale && (y - q.y).abs() <= 1e-9 * scale);
            }
            None => prop_assert!(!inside_hull),
        }
    }
}

#[test]
fn locate_far_away_is_outside() {
    let points = [[0.0, 0.0], [4.0, 0.0], [0.0, 4.0], [4.0, 4.0]].map(Point2::from);
    let t = delaunay(&points).unwrap();
    assert!(locate(&points, &t, Point2::new(1e200, 1e200), None).is_none());
    assert!(locate(&points, &t, Point2::new(-1e80, 2.0), None).is_none());
}

#[test]
fn tiny_triangle_is_not_collinear() {
    let points = [[0.0, 0.0], [1e-200, 0.0], [0.0, 1e-200]].map(Point2::from);
    let t = delaunay(&points).unwrap();
    validate(&points, &t).unwrap();
    let t = naive(&points, EdgeOrder::Input).unwrap();
    validate(&points, &t).unwrap();
}

#[test]
fn large_exact_grid_is_valid() {
    // 100 × 100 lattice: every quad is co-circular.
    let points = random::grid(10_000, 0.0, 0);
    let t = delaunay(&points).unwrap();
    validate(&points, &t).unwrap();
    assert!(is_delaunay(&points, &t));
    assert_eq!(t.len(), 2 * 99 * 99);
}

#[test]
fn large_random_sets_are_valid_and_delaunay() {
    for points in [
        random::uniform(200_000, 11, 1e3),
        random::clustered(100_000, 7, 12, 1e3),
    ] {
        let t = delaunay(&points).unwrap();
        validate(&points, &t).unwrap();
        assert!(is_delaunay(&points, &t));
    }
}

/// A triangulation file is also a point file: `points` reads back the sites it was made of.
#[test]
fn triangulation_file_reads_as_a_point_file() {
    let pts = random::uniform(30, 1, 10.0);
    let t = delaunay(&pts).unwrap();
    let text = morphkit::triangulation::file::to_json(&pts, &t);
    let back = morphkit::points::parse_points(&text, morphkit::points::PointFormat::Json, "t");
    assert_eq!(back.unwrap(), pts);
}
