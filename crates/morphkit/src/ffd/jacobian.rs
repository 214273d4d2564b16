//! The Jacobian of a free-form deformation: local volume change, folds, and normals.
//!
//! With X̂ = X + Σ wᵢⱼₖ(s, t, u) Dᵢⱼₖ and (s, t, u) = M (X − X₀),
//! J = ∂X̂/∂X = I + G M, where G = Σ Dᵢⱼₖ ∇_{stu} wᵢⱼₖᵀ (3 × 3). det J is the factor by which
//! the deformation scales volume near X (Sederberg & Parry §4: a volume-preserving FFD has
//! det J = 1 everywhere); det J ≤ 0 marks a fold (space turned inside out). Outside the
//! lattice J = I.
//!
//! **Normals** transform with the cofactor matrix cof J = det J · J⁻ᵀ (exactly, not
//! recomputed from faces): n̂ ∝ cof(J) n. The cofactor form needs no division, so it is
//! defined even where det J = 0, and it flips the normal where the deformation folds, as the
//! surface itself flips.
//!
//! Cost per point: the same as one evaluation, with derivative weights.
//!
//! ```
//! use morphkit::ffd::{Basis, Ffd, Lattice};
//! let mut lat = Lattice::rest(Basis::Bernstein, [0.0; 3],
//!     [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [1, 1, 1]).unwrap();
//! for p in lat.control_points.iter_mut() { p[0] *= 2.0; } // stretch x by 2
//! let ffd = Ffd::new(&lat).unwrap();
//! assert!((ffd.jacobian_det([0.3, 0.6, 0.2]) - 2.0).abs() < 1e-14);
//! ```

use super::deformation::Ffd;
use crate::geom::vec3::det3;

/// The range of det J over a set of points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JacobianStats {
    pub min: f64,
    pub max: f64,
    /// Points with det J ≤ 0 (the deformation folds there).
    pub folds: usize,
}

impl JacobianStats {
    /// The statistics of a list of determinants.
    pub fn of(dets: &[f64]) -> JacobianStats {
        JacobianStats {
            min: dets.iter().copied().fold(f64::INFINITY, f64::min),
            max: dets.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            folds: dets.iter().filter(|&&d| d <= 0.0).count(),
        }
    }
}

impl Ffd {
    /// J = ∂X̂/∂X at X, rows = output coordinates (the identity outside the lattice).
    pub fn jacobian(&self, x: [f64; 3]) -> [[f64; 3]; 3] {
        let mut j = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let stu = self.local_coords(x);
        if !self.contains(stu) {
            return j;
        }
        let w = self.weights(stu, true);
        let mut g = [[0.0; 3]; 3];
        self.for_each_weight(&w, |index, _, grad| {
            let d = self.displacement[index];
            for r in 0..3 {
                for c in 0..3 {
                    g[r][c] += d[r] * grad[c];
                }
            }
        });
        for (r, row) in j.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v += (0..3).map(|a| g[r][a] * self.rows[a][c]).sum::<f64>();
            }
        }
        j
    }

    /// det J at X (for a 2D lattice, the 2 × 2 determinant: area change).
    pub fn jacobian_det(&self, x: [f64; 3]) -> f64 {
        det3(self.jacobian(x))
    }

    /// The deformed normal at X: cof(J) n, normalised (n itself if that is zero).
    pub fn transform_normal(&self, x: [f64; 3], n: [f64; 3]) -> [f64; 3] {
        transform_normal(self.jacobian(x), n)
    }
}

/// A colour for det J, for pictures of volume change: white where volume is kept (det J = 1),
/// shading to blue where it shrinks to half or less and to red where it doubles or more
/// (log₂ scale); black where the deformation folds (det J ≤ 0). RGB in [0, 1].
pub fn det_colour(det: f64) -> [f32; 3] {
    if det.is_nan() || det <= 0.0 {
        return [0.0, 0.0, 0.0];
    }
    let t = det.log2().clamp(-1.0, 1.0) as f32;
    if t >= 0.0 {
        [1.0, 1.0 - 0.85 * t, 1.0 - 0.85 * t]
    } else {
        [1.0 + 0.85 * t, 1.0 + 0.85 * t, 1.0]
    }
}

/// cof(J) n, normalised; n itself when the result is zero or not finite.
pub fn transform_normal(j: [[f64; 3]; 3], n: [f64; 3]) -> [f64; 3] {
    let cof = cofactor(j);
    let m: [f64; 3] = std::array::from_fn(|r| (0..3).map(|c| cof[r][c] * n[c]).sum());
    let len = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
    if len > 0.0 && len.is_finite() {
        m.map(|v| v / len)
    } else {
        n
    }
}

/// The cofactor matrix det(J) J⁻ᵀ.
pub fn cofactor(j: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let c =
        |r0: usize, r1: usize, c0: usize, c1: usize| j[r0][c0] * j[r1][c1] - j[r0][c1] * j[r1][c0];
    [
        [c(1, 2, 1, 2), -c(1, 2, 0, 2), c(1, 2, 0, 1)],
        [-c(0, 2, 1, 2), c(0, 2, 0, 2), -c(0, 2, 0, 1)],
        [c(0, 1, 1, 2), -c(0, 1, 0, 2), c(0, 1, 0, 1)],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ffd::{Basis, Lattice};

    fn bent(basis: Basis) -> Ffd {
        let mut lat = Lattice::rest(
            basis,
            [0.0, 0.0, 0.0],
            [[2.0, 0.0, 0.0], [0.3, 1.0, 0.0], [0.0, 0.2, 1.5]],
            [3, 2, 4],
        )
        .unwrap();
        for (n, p) in lat.control_points.iter_mut().enumerate() {
            p[0] += 0.2 * (n as f64 * 0.7).sin();
            p[1] += 0.15 * (n as f64 * 1.3).cos();
            p[2] += 0.1 * (n as f64 * 0.4).sin();
        }
        Ffd::new(&lat).unwrap()
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        for basis in [Basis::Bernstein, Basis::BSpline] {
            let ffd = bent(basis);
            for x in [[1.0, 0.5, 0.7], [0.4, 0.2, 0.3], [1.6, 0.9, 1.2]] {
                assert!(ffd.contains(ffd.local_coords(x)));
                let j = ffd.jacobian(x);
                let h = 1e-6;
                for c in 0..3 {
                    let (mut xp, mut xm) = (x, x);
                    xp[c] += h;
                    xm[c] -= h;
                    let (p, m) = (ffd.deform(xp), ffd.deform(xm));
                    for r in 0..3 {
                        let fd = (p[r] - m[r]) / (2.0 * h);
                        assert!((fd - j[r][c]).abs() < 1e-7, "{basis:?} J[{r}][{c}]");
                    }
                }
            }
        }
    }

    #[test]
    fn normals_stay_perpendicular_to_deformed_tangents() {
        let ffd = bent(Basis::Bernstein);
        let x = [1.0, 0.5, 0.7];
        let j = ffd.jacobian(x);
        let (t1, t2) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let n = [0.0, 0.0, 1.0];
        let nn = ffd.transform_normal(x, n);
        for t in [t1, t2] {
            let jt: [f64; 3] = std::array::from_fn(|r| (0..3).map(|c| j[r][c] * t[c]).sum());
            let dot: f64 = (0..3).map(|c| jt[c] * nn[c]).sum();
            assert!(dot.abs() < 1e-13);
        }
    }

    #[test]
    fn stats() {
        let s = JacobianStats::of(&[1.0, -0.5, 2.0, 0.0]);
        assert_eq!(
            s,
            JacobianStats {
                min: -0.5,
                max: 2.0,
                folds: 2
            }
        );
    }
}
