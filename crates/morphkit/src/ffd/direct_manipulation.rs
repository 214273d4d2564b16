//! Direct manipulation of a free-form deformation (Hsu, Hughes & Kaufman, "Direct
//! manipulation of free-form deformations", SIGGRAPH 1992): the user drags points of the
//! object, not control points, and the lattice changes as little as possible to follow.
//!
//! # Algorithm
//! The deformed position of a point is linear in the control points,
//! X̂ₐ = Xₐ + Σₚ wₚ(Xₐ) Dₚ. To move points X₁ … X_m to targets Q₁ … Q_m, write the weights as
//! the m × N matrix B (Bₐₚ = wₚ(Xₐ)) and the still-missing motion as R (Rₐ = Qₐ − X̂ₐ); the
//! smallest change of the control points (in the least-squares sense over all of them) that
//! achieves it is ΔD = B⁺R, with B⁺ the Moore–Penrose pseudo-inverse, from a thin SVD (faer).
//! When the targets are reachable (B has full row rank: no more constraints than the lattice
//! can satisfy, and no two constrained points with the same weights) they are hit exactly,
//! else in the least-squares sense; the remaining distance is returned.
//!
//! With `keep_boundary`, the control points on the lattice's faces stay fixed, so the result
//! stays continuous with the identity outside the lattice (at the price of fewer degrees of
//! freedom).
//!
//! Cost: O(m N min(m, N)) for the SVD, N = number of control points.
//!
//! ```
//! use morphkit::ffd::{Basis, Ffd, Lattice, direct_manipulation::drag};
//! let lat = Lattice::rest(Basis::Bernstein, [0.0; 3],
//!     [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [3, 3, 3]).unwrap();
//! let moved = drag(&lat, &[([0.5, 0.5, 0.5], [0.6, 0.5, 0.4])], false).unwrap();
//! let p = Ffd::new(&moved.lattice).unwrap().deform([0.5, 0.5, 0.5]);
//! assert!((p[0] - 0.6).abs() < 1e-12 && (p[2] - 0.4).abs() < 1e-12);
//! ```

use super::{Ffd, FfdError, Lattice};
use faer::Mat;

/// The lattice after a drag and how close it came.
#[derive(Clone, Debug)]
pub struct Dragged {
    pub lattice: Lattice,
    /// The largest distance between a dragged point's new position and its target (0 up to
    /// rounding when the targets are reachable).
    pub max_miss: f64,
}

/// Moves the lattice minimally so that each `(point, target)` pair's point is deformed onto
/// its target (see the module docs).
///
/// # Errors
/// A point outside the lattice (no control point can move it), a non-finite value, or no
/// pairs.
pub fn drag(
    lattice: &Lattice,
    pairs: &[([f64; 3], [f64; 3])],
    keep_boundary: bool,
) -> Result<Dragged, FfdError> {
    let ffd = Ffd::new(lattice)?;
    if pairs.is_empty() {
        return Err(FfdError::Invalid("no points to drag".into()));
    }
    let dim = lattice.dim;
    let free: Vec<usize> = (0..lattice.control_points.len())
        .filter(|&p| !keep_boundary || !on_boundary(lattice, p))
        .collect();
    let mut column = vec![usize::MAX; lattice.control_points.len()];
    for (c, &p) in free.iter().enumerate() {
        column[p] = c;
    }
    let m = pairs.len();
    let mut b = Mat::<f64>::zeros(m, free.len().max(1));
    let mut r = Mat::<f64>::zeros(m, dim);
    for (a, (x, q)) in pairs.iter().enumerate() {
        if x.iter().chain(q).any(|v| !v.is_finite()) || (dim == 2 && (x[2] != 0.0 || q[2] != 0.0)) {
            return Err(FfdError::Invalid(format!(
                "drag {a}: point {:?} → {:?} is not finite (or not in the plane)",
                &x[..dim],
                &q[..dim]
            )));
        }
        let weights = ffd.weights_at(*x);
        if weights.is_empty() {
            return Err(FfdError::Invalid(format!(
                "drag {a}: point {:?} is outside the lattice, so no control point moves it",
                &x[..dim]
            )));
        }
        for (p, w) in weights {
            if column[p] != usize::MAX {
                b[(a, column[p])] = w;
            }
        }
        let now = ffd.deform(*x);
        for c in 0..dim {
            r[(a, c)] = q[c] - now[c];
        }
    }
    let svd = b.thin_svd().map_err(|_| {
        FfdError::Invalid("the drag system could not be solved (SVD failed)".into())
    })?;
    let delta = svd.pseudoinverse() * &r;
    let mut out = lattice.clone();
    for (c, &p) in free.iter().enumerate() {
        for k in 0..dim {
            out.control_points[p][k] += delta[(c, k)];
        }
    }
    out.validate()?;
    let moved = Ffd::new(&out)?;
    let max_miss = pairs
        .iter()
        .map(|(x, q)| {
            let p = moved.deform(*x);
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max);
    Ok(Dragged {
        lattice: out,
        max_miss,
    })
}

/// Whether control point `p` lies on a face of the lattice.
fn on_boundary(lattice: &Lattice, p: usize) -> bool {
    let ijk = lattice.ijk(p);
    (0..lattice.dim).any(|a| ijk[a] == 0 || ijk[a] == lattice.divisions[a])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ffd::Basis;

    fn cube(basis: Basis, d: usize) -> Lattice {
        Lattice::rest(
            basis,
            [0.0; 3],
            [[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            [d, d, d],
        )
        .unwrap()
    }

    #[test]
    fn several_drags_hit_their_targets() {
        for basis in [Basis::Bernstein, Basis::BSpline] {
            let lat = cube(basis, 4);
            let pairs = [
                ([0.5, 0.5, 0.5], [0.7, 0.4, 0.5]),
                ([1.5, 0.2, 0.8], [1.4, 0.3, 0.9]),
                ([1.0, 0.9, 0.1], [1.0, 0.9, 0.3]),
            ];
            for keep in [false, true] {
                let d = drag(&lat, &pairs, keep).unwrap();
                assert!(d.max_miss < 1e-10, "{basis:?} keep={keep}: {}", d.max_miss);
                if keep {
                    let ffd = Ffd::new(&d.lattice).unwrap();
                    // The boundary is unmoved: a point on a face stays.
                    assert_eq!(ffd.deform([0.0, 0.3, 0.6]), [0.0, 0.3, 0.6]);
                }
            }
        }
    }

    #[test]
    fn the_change_is_the_smallest_one() {
        // One drag: ΔD = Bᵀ r / ‖B‖², so every control point moves parallel to r in
        // proportion to its weight.
        let lat = cube(Basis::Bernstein, 2);
        let x = [0.6, 0.3, 0.7];
        let d = drag(&lat, &[(x, [0.7, 0.3, 0.7])], false).unwrap();
        let w = Ffd::new(&lat).unwrap().weights_at(x);
        let norm2: f64 = w.iter().map(|(_, w)| w * w).sum();
        for (p, wp) in w {
            let moved = d.lattice.control_points[p][0] - lat.control_points[p][0];
            assert!((moved - 0.1 * wp / norm2).abs() < 1e-12);
        }
    }

    #[test]
    fn conflicting_drags_are_least_squares_and_outside_points_are_errors() {
        let lat = cube(Basis::Bernstein, 1);
        let x = [1.0, 0.5, 0.5];
        let d = drag(&lat, &[(x, [1.1, 0.5, 0.5]), (x, [0.9, 0.5, 0.5])], false).unwrap();
        assert!((d.max_miss - 0.1).abs() < 1e-12);
        let e = drag(&lat, &[([3.0, 0.5, 0.5], [3.0, 0.6, 0.5])], false).unwrap_err();
        assert!(e.to_string().contains("outside the lattice"), "{e}");
    }
}
