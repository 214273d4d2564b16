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
