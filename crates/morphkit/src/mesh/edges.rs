//! The edges of a mesh's polygons: each pair of consecutive corners of a face (the last back
//! to the first), undirected and listed once however many faces share it — the wireframe of
//! a mesh or a cage. Diagonals of the fan triangulation are not edges. O(corners log
//! corners).
//!
//! ```
//! use morphkit::mesh::primitives::cuboid;
//! let cube = cuboid([0.0; 3], [1.0; 3]).unwrap(); // six quads
//! assert_eq!(cube.edges().len(), 12);
//! ```

use super::Mesh;

impl Mesh {
    /// The polygon edges as vertex index pairs `[a, b]` with a < b, sorted, each once. An
    /// edge from a vertex to itself (a repeated corner) is left out.
    pub fn edges(&self) -> Vec<[u32; 2]> {
        let mut edges: Vec<[u32; 2]> = self
            .faces()
            .flat_map(|f| {
                (0..f.len()).map(move |k| {
                    let (a, b) = (f[k], f[(k + 1) % f.len()]);
                    [a.min(b), a.max(b)]
                })
            })
            .filter(|[a, b]| a != b)
            .collect();
        edges.sort_unstable();
        edges.dedup();
        edges
    }

    /// [`edges`](Self::edges) as segments between vertex positions (indices out of range
    /// skipped).
    pub fn edge_segments(&self) -> Vec<[[f64; 3]; 2]> {
        let at = |i: u32| self.positions.get(i as usize).copied();
        self.edges()
            .into_iter()
            .filter_map(|[a, b]| Some([at(a)?, at(b)?]))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use crate::mesh::primitives::icosphere;

    #[test]
    fn a_closed_triangle_mesh_has_three_halves_of_its_faces_edges() {
        let s = icosphere(2, 1.0).unwrap();
        // Euler: E = 3F/2 for a closed triangle mesh.
        assert_eq!(s.edges().len(), 3 * s.num_faces() / 2);
        assert_eq!(s.edge_segments().len(), s.edges().len());
    }
}
