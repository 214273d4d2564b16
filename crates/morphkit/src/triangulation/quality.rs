//! Triangulation quality: the angle vector and its lexicographic order.
//!
//! The *angle vector* α(T) of a triangulation with t triangles lists all 3t interior angles in
//! ascending order. Triangulation T is better than T′ when α(T) > α(T′) lexicographically:
//! the smallest angle decides, then the second smallest, and so on. The Delaunay
//! triangulation maximises α over all triangulations of a point set (Sibson 1978; de Berg et
//! al., *Computational Geometry*, Thm. 9.9) — for points in general position it is the unique
//! maximum, and so in particular it maximises the minimum angle.
//!
//! Angles are in radians, computed as atan2(|u × v|, u · v), accurate to a few ulps. Angle
//! vectors are compared with a tolerance of [`ANGLE_TOLERANCE`] radians per entry, so that two
//! triangulations with the same triangles compare equal despite rounding.

use super::Triangulation;
use crate::geom::Point2;
use std::cmp::Ordering;

/// Two angles closer than this (radians) compare equal in [`compare_angle_vectors`].
pub const ANGLE_TOLERANCE: f64 = 1e-10;

/// The three interior angles (radians) of triangle (a, b, c), at a, b and c.
pub fn triangle_angles(a: Point2, b: Point2, c: Point2) -> [f64; 3] {
    let angle = |o: Point2, p: Point2, q: Point2| {
        let (ux, uy, vx, vy) = (p.x - o.x, p.y - o.y, q.x - o.x, q.y - o.y);
        (ux * vy - uy * vx).abs().atan2(ux * vx + uy * vy)
    };
    [angle(a, b, c), angle(b, c, a), angle(c, a, b)]
}

fn angles_of(points: &[Point2], [a, b, c]: [u32; 3]) -> [f64; 3] {
    triangle_angles(points[a as usize], points[b as usize], points[c as usize])
}

/// α(T): all 3t angles, ascending, in radians.
pub fn angle_vector(points: &[Point2], t: &Triangulation) -> Vec<f64> {
    let mut v: Vec<f64> = t.iter().flat_map(|tri| angles_of(points, tri)).collect();
    v.sort_unstable_by(f64::total_cmp);
    v
}

/// Lexicographic order of two angle vectors (`Greater`: the first triangulation is better).
/// Entries within [`ANGLE_TOLERANCE`] count as equal; a vector that is a prefix of the other
/// is smaller (only happens for triangulations of different point sets).
pub fn compare_angle_vectors(a: &[f64], b: &[f64]) -> Ordering {
    for (x, y) in a.iter().zip(b) {
        if (x - y).abs() > ANGLE_TOLERANCE {
            return x.total_cmp(y);
        }
    }
    a.len().cmp(&b.len())
}

/// Where two angle vectors first differ (beyond [`ANGLE_TOLERANCE`]): the position and the
/// two angles, radians; `None` when they are equal up to the shorter length.
pub fn first_difference(a: &[f64], b: &[f64]) -> Option<(usize, f64, f64)> {
    a.iter()
        .zip(b)
        .enumerate()
        .find(|(_, (x, y))| (*x - *y).abs() > ANGLE_TOLERANCE)
        .map(|(i, (x, y))| (i, *x, *y))
}

/// The smallest angle of each triangle, radians.
pub fn min_angles(points: &[Point2], t: &Triangulation) -> Vec<f64> {
    t.iter()
        .map(|tri| {
            angles_of(points, tri)
                .into_iter()
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

/// Summary statistics of a triangulation's angles.
#[derive(Clone, Debug, PartialEq)]
pub struct QualityReport {
    pub triangles: usize,
    /// Smallest angle of all triangles, degrees.
    pub min_angle_deg: f64,
    /// Mean over triangles of each triangle's smallest angle, degrees.
    pub mean_min_angle_deg: f64,
    /// Largest angle of all triangles, degrees.
    pub max_angle_deg: f64,
    /// Count of triangles whose smallest angle falls in [10k, 10k + 10) degrees, k = 0..6
    /// (the smallest angle of a triangle is at most 60°).
    pub min_angle_histogram: [usize; 6],
}

impl QualityReport {
    /// The report for triangulation `t` of `points`.
    pub fn new(points: &[Point2], t: &Triangulation) -> Self {
        let mut hist = [0usize; 6];
        let (mut lo, mut hi, mut sum_min) = (f64::INFINITY, 0.0f64, 0.0);
        for tri in t.iter() {
            let angles = angles_of(points, tri).map(f64::to_degrees);
            let m = angles.iter().copied().fold(f64::INFINITY, f64::min);
            lo = lo.min(m);
            hi = angles.iter().copied().fold(hi, f64::max);
            sum_min += m;
            hist[((m / 10.0) as usize).min(5)] += 1;
        }
        QualityReport {
            triangles: t.len(),
            min_angle_deg: lo,
            mean_min_angle_deg: sum_min / t.len().max(1) as f64,
            max_angle_deg: hi,
            min_angle_histogram: hist,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equilateral_angles() {
        let s = 3f64.sqrt();
        let a = triangle_angles(
            Point2::new(0.0, 0.0),
            Point2::new(2.0, 0.0),
            Point2::new(1.0, s),
        );
        for x in a {
            assert!((x - std::f64::consts::FRAC_PI_3).abs() < 1e-14);
        }
    }

    #[test]
    fn first_difference_position() {
        assert_eq!(
            first_difference(&[0.1, 0.2, 0.3], &[0.1, 0.25, 0.3]),
            Some((1, 0.2, 0.25))
        );
        assert_eq!(first_difference(&[0.1], &[0.1, 0.2]), None);
    }

    #[test]
    fn lexicographic_order() {
        assert_eq!(
            compare_angle_vectors(&[0.1, 0.5], &[0.2, 0.3]),
            Ordering::Less
        );
        assert_eq!(
            compare_angle_vectors(&[0.2, 0.5], &[0.2, 0.3]),
            Ordering::Greater
        );
        assert_eq!(
            compare_angle_vectors(&[0.2, 0.3], &[0.2 + 1e-13, 0.3]),
            Ordering::Equal
        );
    }
}
