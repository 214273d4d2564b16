//! Free-form deformation of a mesh: positions through the batch kernel, normals transformed
//! exactly with the Jacobian (cofactor rule, at each normal's vertex as it was before the
//! deformation) instead of being recomputed from the faces, and det J per vertex on request.
//!
//! Cost: one batch deformation of the vertices, plus one Jacobian per normal and per vertex
//! asked for (O(lattice size) each), all in parallel.
//!
//! ```
//! use morphkit::ffd::{Basis, Ffd, Lattice, Sequence};
//! use morphkit::ffd::deform_mesh::deform_mesh;
//! use morphkit::mesh::primitives::icosphere;
//! let mut mesh = icosphere(2, 1.0).unwrap();
//! let [lo, hi] = mesh.bounding_box().unwrap();
//! let mut lat = Lattice::around_box(Basis::Bernstein, 3, lo, hi, [2, 2, 2], 0.1).unwrap();
//! let top = lat.index(1, 1, 2);
//! lat.control_points[top][2] += 0.5;
//! let seq = Sequence::new(vec![Ffd::new(&lat).unwrap()]);
//! deform_mesh(&seq, &mut mesh, &|_| {});
//! assert!(mesh.bounding_box().unwrap()[1][2] > hi[2]);
//! ```

use super::jacobian::transform_normal;
use super::Sequence;
use crate::mesh::{Mesh, NO_INDEX};
use rayon::prelude::*;

/// Deforms `mesh` in place: positions, and its normals exactly (see the module docs).
/// `progress(vertices done)` is called as the positions are deformed.
pub fn deform_mesh(seq: &Sequence, mesh: &mut Mesh, progress: &(dyn Fn(usize) + Sync)) {
    let Mesh {
        positions,
        normals,
        normal_vertex,
        ..
    } = mesh;
    transform_normals(seq, positions, normals, normal_vertex);
    seq.deform_points(positions, progress);
}

/// Transforms `normals` by the Jacobian at the (undeformed) `positions[normal_vertex[i]]`;
/// normals with no vertex ([`NO_INDEX`]) are left as they are. With `normal_vertex` empty,
/// normal i belongs to vertex i.
pub fn transform_normals(
    seq: &Sequence,
    positions: &[[f64; 3]],
    normals: &mut [[f64; 3]],
    normal_vertex: &[u32],
) {
    normals.par_iter_mut().enumerate().for_each(|(i, n)| {
        let v = normal_vertex.get(i).copied().unwrap_or(i as u32);
        if v != NO_INDEX {
            *n = transform_normal(seq.jacobian(positions[v as usize]), *n);
        }
    });
}

/// det J at each of `positions` (before deformation), in parallel.
pub fn jacobian_dets(seq: &Sequence, positions: &[[f64; 3]]) -> Vec<f64> {
    positions.par_iter().map(|&x| seq.jacobian_det(x)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ffd::{Basis, Ffd, Lattice};
    use crate::mesh::primitives::torus;
    use crate::mesh::vertex_normals::{set_vertex_normals, vertex_normals};

    #[test]
    fn transformed_normals_match_the_deformed_surface() {
        // Exact normals of the deformed fine torus against area-weighted normals recomputed
        // from its deformed faces: close, since the mesh is fine.
        let mut mesh = torus(2.0, 0.7, 160, 80).unwrap();
        set_vertex_normals(&mut mesh);
        let [lo, hi] = mesh.bounding_box().unwrap();
        let mut lat = Lattice::around_box(Basis::Bernstein, 3, lo, hi, [3, 3, 2], 0.1).unwrap();
        for (n, p) in lat.control_points.iter_mut().enumerate() {
            p[2] += 0.6 * ((n % 4) as f64 - 1.5);
            p[0] *= 1.0 + 0.05 * (n % 3) as f64;
        }
        let seq = Sequence::new(vec![Ffd::new(&lat).unwrap()]);
        deform_mesh(&seq, &mut mesh, &|_| {});
        let recomputed = vertex_normals(&mesh);
        let worst = mesh
            .normals
            .iter()
            .zip(&recomputed)
            .map(|(a, b)| {
                (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
                    .clamp(-1.0, 1.0)
                    .acos()
            })
            .fold(0.0, f64::max);
        assert!(
            worst.to_degrees() < 2.0,
            "worst angle {}°",
            worst.to_degrees()
        );
        let dets = jacobian_dets(&seq, &mesh.positions);
        assert_eq!(dets.len(), mesh.positions.len());
    }
}
