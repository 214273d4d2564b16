//! A lattice's control net: the segments between neighbouring control points (Pᵢⱼₖ to
//! Pᵢ₊₁ⱼₖ, Pᵢⱼ₊₁ₖ and Pᵢⱼₖ₊₁), which is how lattices are drawn over the object they deform.
//! A lattice with counts (a, b, c) has (a−1)bc + a(b−1)c + ab(c−1) segments.
//!
//! ```
//! use morphkit::ffd::{Basis, Lattice};
//! let lat = Lattice::around_box(Basis::Bernstein, 3, [0.0; 3], [1.0; 3], [1, 1, 1], 0.0).unwrap();
//! assert_eq!(lat.net_edges().len(), 12); // a cube's edges
//! ```

use super::Lattice;

impl Lattice {
    /// Index pairs (into `control_points`) of neighbouring control points, each once, in
    /// storage order of their first point.
    pub fn net_edges(&self) -> Vec<[usize; 2]> {
        let [cl, cm, cn] = self.counts();
        let mut edges = Vec::new();
        for i in 0..cl {
            for j in 0..cm {
                for k in 0..cn {
                    let p = self.index(i, j, k);
                    if i + 1 < cl {
                        edges.push([p, self.index(i + 1, j, k)]);
                    }
                    if j + 1 < cm {
                        edges.push([p, self.index(i, j + 1, k)]);
                    }
                    if k + 1 < cn {
                        edges.push([p, self.index(i, j, k + 1)]);
                    }
                }
            }
        }
        edges
    }

    /// The control net as segments between control point positions.
    pub fn net_segments(&self) -> Vec<[[f64; 3]; 2]> {
        self.net_edges()
            .into_iter()
            .map(|[a, b]| [self.control_points[a], self.control_points[b]])
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use crate::ffd::{Basis, Lattice};

    #[test]
    fn counts_of_segments() {
        let lat =
            Lattice::around_box(Basis::Bernstein, 3, [0.0; 3], [1.0; 3], [3, 2, 1], 0.0).unwrap();
        let (a, b, c) = (4, 3, 2);
        assert_eq!(
            lat.net_edges().len(),
            (a - 1) * b * c + a * (b - 1) * c + a * b * (c - 1)
        );
        let flat = Lattice::around_box(
            Basis::Bernstein,
            2,
            [0.0; 3],
            [1.0, 1.0, 0.0],
            [3, 3, 0],
            0.0,
        )
        .unwrap();
        assert_eq!(flat.net_edges().len(), 2 * 3 * 4);
        // Every segment joins points one step apart on one axis.
        for [p, q] in lat.net_edges() {
            let (u, v) = (lat.ijk(p), lat.ijk(q));
            let steps: usize = (0..3).map(|a| v[a] - u[a]).sum();
            assert_eq!(steps, 1);
        }
    }
}
