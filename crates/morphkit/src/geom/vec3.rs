//! 3D vectors as `[f64; 3]`: the dot and cross products, differences, lengths and 3 × 3
//! determinants that the cage, FFD and renderer modules share.
//!
//! Plain arithmetic in f64, no exact predicates: [`super::orient3d`] is the exact sign of a
//! determinant when that matters. [`normalize`] of the zero vector gives NaNs (callers that
//! can meet it check the length first).
//!
//! ```
//! use morphkit::geom::vec3::{cross, dot, norm};
//! let z = cross([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
//! assert_eq!(z, [0.0, 0.0, 1.0]);
//! assert_eq!(dot(z, [2.0, 3.0, 4.0]), 4.0);
//! assert_eq!(norm([3.0, 4.0, 0.0]), 5.0);
//! ```

/// a · b.
#[inline]
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// a × b (right-handed).
#[inline]
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// a − b.
#[inline]
pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The Euclidean length ‖a‖.
#[inline]
pub fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// a / ‖a‖ (NaNs for the zero vector).
#[inline]
pub fn normalize(a: [f64; 3]) -> [f64; 3] {
    let n = norm(a);
    a.map(|c| c / n)
}

/// The determinant of the 3 × 3 matrix with rows `m[0]`, `m[1]`, `m[2]`: m₀ · (m₁ × m₂).
#[inline]
pub fn det3(m: [[f64; 3]; 3]) -> f64 {
    dot(m[0], cross(m[1], m[2]))
}

/// The smallest box holding the points, `[min, max]`; `None` without points.
pub fn bounding_box(points: &[[f64; 3]]) -> Option<[[f64; 3]; 2]> {
    let first = *points.first()?;
    Some(points.iter().fold([first, first], |[lo, hi], p| {
        [
            std::array::from_fn(|k| lo[k].min(p[k])),
            std::array::from_fn(|k| hi[k].max(p[k])),
        ]
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identities() {
        let (a, b) = ([1.0, 2.0, 3.0], [-2.0, 0.5, 4.0]);
        let c = cross(a, b);
        assert_eq!(dot(c, a), 0.0);
        assert_eq!(dot(c, b), 0.0);
        assert_eq!(sub(a, b), [3.0, 1.5, -1.0]);
        assert!((norm(normalize(b)) - 1.0).abs() < 1e-15);
        assert_eq!(
            det3([[2.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 4.0]]),
            24.0
        );
        assert_eq!(det3([a, b, c]), dot(c, c));
    }
}
