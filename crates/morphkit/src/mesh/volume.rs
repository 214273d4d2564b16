//! Enclosed volume and closedness.
//!
//! **Volume** (divergence theorem): for a closed, consistently oriented mesh,
//! V = Σ over fan triangles (a, b, c) of a · (b × c) / 6 — positive when the faces are
//! oriented counter-clockwise seen from outside (outward normals), negative when inward.
//! On an open mesh the sum depends on the origin and means nothing; check
//! [`closedness`] first. O(corners). To limit cancellation far from the origin, the
//! positions are taken relative to the first vertex (the sum does not change for a closed
//! mesh).
//!
//! **Closed**: every undirected edge is used by exactly two faces, once in each direction.
//! [`closedness`] reports the first edge (in face order) that breaks this: a boundary edge
//! (used once), a non-manifold edge (used three or more times), an edge used twice in the
//! same direction (inconsistent orientation), or a degenerate edge (both ends the same
//! vertex). O(E log E) by sorting the directed edges.
//!
//! ```
//! use morphkit::mesh::primitives::cuboid;
//! use morphkit::mesh::volume::{closedness, signed_volume};
//! let mut m = cuboid([0.0; 3], [2.0, 3.0, 4.0]).unwrap();
//! assert!(closedness(&m).is_ok());
//! assert!((signed_volume(&m) - 24.0).abs() < 1e-12);
//! m.face_offsets.pop(); // remove the last face
//! m.face_indices.truncate(*m.face_offsets.last().unwrap() as usize);
//! let defect = closedness(&m).unwrap_err();
//! assert_eq!(defect.uses, 1);
//! ```

use super::Mesh;
use std::fmt;

/// Why a mesh is not closed: the first offending edge.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EdgeDefect {
    /// The edge's vertices, as the first face using it has them.
    pub edge: [u32; 2],
    /// The first face (in face order) that uses the edge.
    pub face: usize,
    /// How many faces use the edge (either direction).
    pub uses: usize,
    /// What is wrong.
    pub kind: EdgeDefectKind,
}

/// The ways an edge breaks closedness.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EdgeDefectKind {
    /// Used by one face only: the mesh has a hole there.
    Boundary,
    /// Used by three or more faces.
    NonManifold,
    /// Used by two faces in the same direction: their orientations disagree.
    SameDirection,
    /// Both ends are the same vertex.
    Degenerate,
}

impl fmt::Display for EdgeDefect {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [a, b] = self.edge;
        let what = match self.kind {
            EdgeDefectKind::Boundary => "is a boundary edge (used by one face only)".to_string(),
            EdgeDefectKind::NonManifold => format!("is used by {} faces; expected 2", self.uses),
            EdgeDefectKind::SameDirection => {
                "is used twice in the same direction (inconsistent orientation)".to_string()
            }
            EdgeDefectKind::Degenerate => "joins a vertex to itself".to_string(),
        };
        write!(f, "edge {a}–{b} of face {} {what}", self.face)
    }
}

impl std::error::Error for EdgeDefect {}

/// Checks that every undirected edge is used by exactly two faces, once in each direction;
/// returns the first edge that is not.
pub fn closedness(mesh: &Mesh) -> Result<(), EdgeDefect> {
    // (min, max, forward?, face, position in face order)
    let mut edges: Vec<(u32, u32, bool, u32)> = Vec::with_capacity(mesh.face_indices.len());
    for (f, face) in mesh.faces().enumerate() {
        for (k, &a) in face.iter().enumerate() {
            let b = face[(k + 1) % face.len()];
            if a == b {
                return Err(EdgeDefect {
                    edge: [a, b],
                    face: f,
                    uses: 1,
                    kind: EdgeDefectKind::Degenerate,
                });
            }
            edges.push((a.min(b), a.max(b), a < b, f as u32));
        }
    }
    edges.sort_unstable();
    let mut worst: Option<EdgeDefect> = None;
    for group in edges.chunk_by(|x, y| x.0 == y.0 && x.1 == y.1) {
        let kind = match group.len() {
            1 => EdgeDefectKind::Boundary,
            2 if group[0].2 == group[1].2 => EdgeDefectKind::SameDirection,
            2 => continue,
            _ => EdgeDefectKind::NonManifold,
        };
        let first = group.iter().min_by_key(|e| e.3).unwrap();
        if worst.as_ref().is_none_or(|w| (first.3 as usize) < w.face) {
            let edge = if first.2 {
                [first.0, first.1]
            } else {
                [first.1, first.0]
            };
            worst = Some(EdgeDefect {
                edge,
                face: first.3 as usize,
                uses: group.len(),
                kind,
            });
        }
    }
    worst.map_or(Ok(()), Err)
}

/// True when the mesh is closed (see [`closedness`]).
pub fn is_closed(mesh: &Mesh) -> bool {
    closedness(mesh).is_ok()
}

/// The signed volume enclosed by a closed mesh: positive for outward-oriented faces.
/// Meaningless for an open mesh (see the module docs).
pub fn signed_volume(mesh: &Mesh) -> f64 {
    triangles_volume(&mesh.positions, mesh.triangles())
}

/// The signed volume enclosed by `triangles` over `positions`: ⅙ Σ a · (b × c), with the
/// corners taken relative to the first position (which keeps the sum accurate for meshes far
/// from the origin).
pub fn triangles_volume(positions: &[[f64; 3]], triangles: impl Iterator<Item = [u32; 3]>) -> f64 {
    let Some(&o) = positions.first() else {
        return 0.0;
    };
    let rel = |i: u32| {
        let p = positions[i as usize];
        [p[0] - o[0], p[1] - o[1], p[2] - o[2]]
    };
    let six_v: f64 = triangles
        .map(|[a, b, c]| {
            let (a, b, c) = (rel(a), rel(b), rel(c));
            a[0] * (b[1] * c[2] - b[2] * c[1])
                + a[1] * (b[2] * c[0] - b[0] * c[2])
                + a[2] * (b[0] * c[1] - b[1] * c[0])
        })
        .sum();
    six_v / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::tetra;

    #[test]
    fn tetrahedron_volume_and_orientation() {
        let mut m = tetra();
        assert!(is_closed(&m));
        assert!((signed_volume(&m) - 1.0 / 6.0).abs() < 1e-15);
        // Far from the origin the volume is still accurate.
        for p in &mut m.positions {
            p[0] += 1e8;
        }
        assert!((signed_volume(&m) - 1.0 / 6.0).abs() < 1e-9);
        // Flipping every face flips the sign.
        for f in m.face_indices.chunks_mut(3) {
            f.swap(1, 2);
        }
        assert!((signed_volume(&m) + 1.0 / 6.0).abs() < 1e-9);
        assert!(is_closed(&m));
    }

    #[test]
    fn defects() {
        let mut m = tetra();
        m.face_indices[3..6].copy_from_slice(&[0, 3, 1]); // face 1 flipped
        let d = closedness(&m).unwrap_err();
        assert_eq!(d.kind, EdgeDefectKind::SameDirection);
        assert_eq!(d.face, 0);
        assert!(d.to_string().contains("same direction"));
        let open = Mesh::from_triangles(tetra().positions, &[[0, 2, 1], [0, 1, 3]]);
        let d = closedness(&open).unwrap_err();
        assert_eq!(
            (d.kind, d.face, d.edge),
            (EdgeDefectKind::Boundary, 0, [0, 2])
        );
        let fin = Mesh::from_triangles(
            tetra().positions,
            &[[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3], [1, 0, 2]],
        );
        assert_eq!(
            closedness(&fin).unwrap_err().kind,
            EdgeDefectKind::NonManifold
        );
        let degenerate = Mesh::from_triangles(tetra().positions, &[[0, 0, 1]]);
        assert_eq!(
            closedness(&degenerate).unwrap_err().kind,
            EdgeDefectKind::Degenerate
        );
        assert_eq!(signed_volume(&Mesh::default()), 0.0);
        assert!(is_closed(&Mesh::default()));
    }
}
