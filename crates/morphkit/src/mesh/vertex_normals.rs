//! Per-vertex normals, area-weighted.
//!
//! Each face's area vector — for a polygon (c₀ … cₖ) the sum of its fan triangles' cross
//! products ½ Σ (cᵢ − c₀) × (cᵢ₊₁ − c₀), whose length is the area for a planar polygon —
//! is added to each of its vertices; each vertex's sum is then normalised. Large faces
//! count more, slivers little, so the result is stable under re-triangulation of flat
//! regions (angle weighting, Thürrner & Wüthrich 1998, would be fully independent of it;
//! area weighting is the common, cheaper choice). O(corners). Vertices in no face, or whose
//! faces' area vectors cancel, get (0, 0, 0). The faces' orientation decides the side: outward
//! for a consistently outward-oriented closed mesh.
//!
//! ```
//! use morphkit::mesh::{primitives::icosphere, vertex_normals::vertex_normals};
//! let sphere = icosphere(2, 1.0).unwrap();
//! let n = vertex_normals(&sphere);
//! // On a sphere the normal points along the position.
//! let (p, q) = (sphere.positions[5], n[5]);
//! assert!((p[0] * q[0] + p[1] * q[1] + p[2] * q[2] - 1.0).abs() < 1e-2);
//! ```

use super::Mesh;

/// Area-weighted unit normals, one per vertex.
pub fn vertex_normals(mesh: &Mesh) -> Vec<[f64; 3]> {
    vertex_normals_of(&mesh.positions, mesh.faces())
}

/// [`vertex_normals`] over plain buffers: the polygons `faces` (vertex indices) over
/// `positions`; triangles as `triangles.iter().map(|t| &t[..])`.
///
/// # Panics
/// When an index is out of range.
pub fn vertex_normals_of<'a>(
    positions: &[[f64; 3]],
    faces: impl Iterator<Item = &'a [u32]>,
) -> Vec<[f64; 3]> {
    let p = positions;
    let mut sums = vec![[0.0f64; 3]; p.len()];
    for face in faces {
        let mut area = [0.0; 3];
        let o = p[face[0] as usize];
        for w in face[1..].windows(2) {
            let (a, b) = (p[w[0] as usize], p[w[1] as usize]);
            let u = [a[0] - o[0], a[1] - o[1], a[2] - o[2]];
            let v = [b[0] - o[0], b[1] - o[1], b[2] - o[2]];
            area[0] += u[1] * v[2] - u[2] * v[1];
            area[1] += u[2] * v[0] - u[0] * v[2];
            area[2] += u[0] * v[1] - u[1] * v[0];
        }
        for &v in face {
            let s = &mut sums[v as usize];
            for k in 0..3 {
                s[k] += 0.5 * area[k];
            }
        }
    }
    for s in &mut sums {
        let len = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
        *s = if len > 0.0 && len.is_finite() {
            s.map(|x| x / len)
        } else {
            [0.0; 3]
        };
    }
    sums
}

/// Replaces the mesh's normals by [`vertex_normals`], normal i belonging to vertex i.
pub fn set_vertex_normals(mesh: &mut Mesh) {
    mesh.normals = vertex_normals(mesh);
    mesh.normal_vertex = (0..mesh.normals.len() as u32).collect();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_quad_and_isolated_vertex() {
        let mut m = Mesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [2.0, 0.0, 0.0],
                [2.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
                [9.0, 9.0, 9.0],
            ],
            vec![0, 4],
            vec![0, 1, 2, 3],
        );
        let n = vertex_normals(&m);
        assert_eq!(&n[..4], &[[0.0, 0.0, 1.0]; 4]);
        assert_eq!(n[4], [0.0; 3]);
        set_vertex_normals(&mut m);
        assert!(m.has_per_vertex_normals());
        m.validate().unwrap();
    }

    #[test]
    fn area_weighting() {
        // Two triangles at a shared vertex 0: a big one in the xy-plane, a small one in xz.
        let m = Mesh::from_triangles(
            vec![
                [0.0; 3],
                [10.0, 0.0, 0.0],
                [0.0, 10.0, 0.0],
                [0.0, 0.0, -1.0],
                [1.0, 0.0, 0.0],
            ],
            &[[0, 1, 2], [0, 4, 3]],
        );
        let n = vertex_normals(&m)[0];
        // Area vectors (0, 0, 50) and (0, 0.5, 0).
        let len = (50.0f64 * 50.0 + 0.25).sqrt();
        assert!(
            (n[2] - 50.0 / len).abs() < 1e-12 && (n[1] - 0.5 / len).abs() < 1e-12,
            "{n:?}"
        );
    }
}
