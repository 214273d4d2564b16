//! Several free-form deformations applied one after the other — the lecture's "may need many
//! FFDs": a coarse lattice for the overall bend, a finer one for a detail.
//!
//! X̂ = Fₖ(… F₂(F₁(X))), with the chain rule J = Jₖ ⋯ J₂ J₁ (each Jᵢ at the point as it
//! arrives at lattice i), so det J and the normals of a composition are exact too. Cost: the
//! sum of the parts.
//!
//! ```
//! use morphkit::ffd::{Basis, Ffd, Lattice, Sequence};
//! let mut a = Lattice::rest(Basis::Bernstein, [0.0; 3],
//!     [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [1, 1, 1]).unwrap();
//! for p in a.control_points.iter_mut() { p[0] *= 2.0; } // x doubles
//! let b = a.clone();
//! let seq = Sequence::new(vec![Ffd::new(&a).unwrap(), Ffd::new(&b).unwrap()]);
//! // 0.2 → 0.4 (first) → 0.8 (second, still inside [0, 1])
//! assert!((seq.deform([0.2, 0.5, 0.5])[0] - 0.8).abs() < 1e-15);
//! assert!((seq.jacobian_det([0.2, 0.5, 0.5]) - 4.0).abs() < 1e-12);
//! ```

use super::apply::Coord;
use super::deformation::Ffd;
use super::jacobian::transform_normal;
use crate::geom::vec3::det3;

/// Lattices applied in order.
#[derive(Clone, Debug)]
pub struct Sequence {
    pub stages: Vec<Ffd>,
}

impl Sequence {
    pub fn new(stages: Vec<Ffd>) -> Sequence {
        Sequence { stages }
    }

    /// X̂ = Fₖ(… F₁(X)).
    pub fn deform(&self, x: [f64; 3]) -> [f64; 3] {
        self.stages.iter().fold(x, |p, f| f.deform(p))
    }

    /// Deforms `points` in place, stage by stage (each stage in parallel).
    pub fn deform_points<T: Coord>(
        &self,
        points: &mut [[T; 3]],
        progress: &(dyn Fn(usize) + Sync),
    ) {
        let n = points.len();
        for (s, f) in self.stages.iter().enumerate() {
            f.deform_points_with_progress(points, &|done| progress(s * n + done));
        }
    }

    /// J = Jₖ ⋯ J₁ at X.
    pub fn jacobian(&self, x: [f64; 3]) -> [[f64; 3]; 3] {
        let mut j = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut p = x;
        for f in &self.stages {
            let js = f.jacobian(p);
            j = std::array::from_fn(|r| {
                std::array::from_fn(|c| (0..3).map(|a| js[r][a] * j[a][c]).sum())
            });
            p = f.deform(p);
        }
        j
    }

    /// det J at X.
    pub fn jacobian_det(&self, x: [f64; 3]) -> f64 {
        det3(self.jacobian(x))
    }

    /// The normal n at X carried through every stage (cofactor rule).
    pub fn transform_normal(&self, x: [f64; 3], n: [f64; 3]) -> [f64; 3] {
        transform_normal(self.jacobian(x), n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ffd::{Basis, Lattice};

    /// Two different bent lattices over the same box.
    fn two_stages() -> Sequence {
        let stage = |phase: f64| {
            let mut lat = Lattice::rest(
                Basis::Bernstein,
                [0.0; 3],
                [[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.5]],
                [2, 2, 3],
            )
            .unwrap();
            for (n, p) in lat.control_points.iter_mut().enumerate() {
                p[0] += 0.15 * (n as f64 * 0.7 + phase).sin();
                p[1] += 0.1 * (n as f64 * 1.3 + phase).cos();
                p[2] += 0.1 * (n as f64 * 0.4 + phase).sin();
            }
            Ffd::new(&lat).unwrap()
        };
        Sequence::new(vec![stage(0.0), stage(1.0)])
    }

    #[test]
    fn progress_counts_the_points_of_every_stage_in_turn() {
        let seq = two_stages();
        let n = 50_000;
        let mut points: Vec<[f64; 3]> = (0..n)
            .map(|i| {
                let t = i as f64 / n as f64;
                [2.0 * t, (7.0 * t).fract(), 1.5 * (13.0 * t).fract()]
            })
            .collect();
        let want: Vec<[f64; 3]> = points.iter().map(|&p| seq.deform(p)).collect();
        let seen = std::sync::Mutex::new(Vec::new());
        seq.deform_points(&mut points, &|done| seen.lock().unwrap().push(done));
        for (p, q) in points.iter().zip(&want) {
            assert!((0..3).all(|k| (p[k] - q[k]).abs() < 1e-12));
        }
        let seen = seen.into_inner().unwrap();
        assert_eq!(
            seen.iter().max(),
            Some(&(2 * n)),
            "both stages counted: 2n in all"
        );
        assert!(
            seen.iter().any(|&d| d <= n),
            "the first stage reports 0 … n"
        );
        assert!(seen.iter().any(|&d| d > n), "the second n … 2n");
    }

    #[test]
    fn a_normal_is_carried_through_both_stages() {
        // The normal of a tiny triangle at x, deformed by both stages, is the transformed
        // normal (to first order in its size).
        let seq = two_stages();
        let x = [1.1, 0.4, 0.8];
        let n = [0.3, -0.5, 0.81];
        let t1 = [0.5, 0.3, 0.0];
        let t2 = crate::geom::vec3::cross(n, t1);
        let h = 1e-5;
        let at = |t: [f64; 3]| seq.deform(std::array::from_fn(|k| x[k] + h * t[k]));
        let o = seq.deform(x);
        let (a, b) = (at(t1), at(t2));
        let d = |p: [f64; 3]| -> [f64; 3] { std::array::from_fn(|k| p[k] - o[k]) };
        let want = crate::geom::vec3::normalize(crate::geom::vec3::cross(d(a), d(b)));
        let got = crate::geom::vec3::normalize(seq.transform_normal(x, n));
        let dot: f64 = (0..3).map(|k| want[k] * got[k]).sum();
        assert!(dot > 1.0 - 1e-8, "{got:?} against {want:?}");
        let single = crate::geom::vec3::normalize(seq.stages[0].transform_normal(x, n));
        let apart: f64 = (0..3).map(|k| want[k] * single[k]).sum();
        assert!(apart < 1.0 - 1e-6, "the second stage changes the normal");
    }
}
