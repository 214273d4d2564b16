//! A mesh moved by a cage binding: its positions replaced by the binding's product, its
//! normals recomputed from the moved surface (area-weighted, as
//! [`vertex_normals`]); everything else the mesh holds —
//! faces, colours, the file's extra attributes — is kept.
//!
//! Normals are recomputed rather than transformed for both coordinate systems: the moved
//! surface is known exactly, so its normals are too (O(faces)).

use super::binding::Binding;
use super::{Cage3, CageError};
use crate::mesh::vertex_normals::vertex_normals;
use crate::mesh::{Mesh, NO_INDEX};

/// Moves `mesh` (the model the binding was made for: same vertex count and order) by the
/// deformed cage's vertex positions. Returns the binding's error bound for this deformation
/// (0 for a dense binding).
pub fn deform_mesh(
    binding: &Binding,
    deformed_cage: &[[f64; 3]],
    mesh: &mut Mesh,
) -> Result<f64, CageError> {
    if binding.points != mesh.positions.len() {
        return Err(CageError::Invalid(format!(
            "the binding is for {} points but the mesh has {} vertices; bind this mesh, or use the mesh the binding was made for",
            binding.points,
            mesh.positions.len()
        )));
    }
    let moved = binding.deform_cage(deformed_cage)?;
    mesh.positions = moved.positions;
    if !mesh.normals.is_empty() {
        let fresh = vertex_normals(mesh);
        for (n, &v) in mesh.normals.iter_mut().zip(&mesh.normal_vertex) {
            if v != NO_INDEX {
                *n = fresh[v as usize];
            }
        }
    }
    Ok(moved.error_bound)
}

impl Cage3 {
    /// The cage of a mesh's faces (polygons split into triangle fans, as
    /// [`Mesh::triangles`] does). Not validated: see [`validate`](super::validate::validate).
    pub fn from_mesh(mesh: &Mesh) -> Cage3 {
        Cage3 {
            vertices: mesh.positions.clone(),
            triangles: mesh.triangles().collect(),
        }
    }

    /// Whether `other` has the same triangles (a deformed copy of this cage); if not, the
    /// first difference ([`CageError::DifferentTopology`]).
    pub fn same_topology(&self, other: &Cage3) -> Result<(), CageError> {
        let differs = |m: String| Err(CageError::DifferentTopology(m));
        if self.vertices.len() != other.vertices.len() {
            return differs(format!(
                "{} vertices, but the rest cage has {}",
                other.vertices.len(),
                self.vertices.len()
            ));
        }
        if self.triangles.len() != other.triangles.len() {
            return differs(format!(
                "{} triangles, but the rest cage has {}",
                other.triangles.len(),
                self.triangles.len()
            ));
        }
        match self
            .triangles
            .iter()
            .zip(&other.triangles)
            .position(|(a, b)| a != b)
        {
            Some(t) => differs(format!(
                "triangle {t} is {:?}, but the rest cage's is {:?}; expected the same triangles in the same order",
                other.triangles[t], self.triangles[t]
            )),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cage::binding::Coords;
    use crate::mesh::primitives::{cuboid, icosphere};

    #[test]
    fn a_scaled_cage_scales_the_mesh_and_its_normals_follow() {
        let cage = Cage3::from_mesh(&cuboid([-1.0; 3], [1.0; 3]).unwrap());
        let mut mesh = icosphere(2, 0.7).unwrap();
        mesh.normals = vertex_normals(&mesh);
        mesh.normal_vertex = (0..mesh.positions.len() as u32).collect();
        let b = Binding::with_coords(Coords::MeanValue, &cage, &mesh.positions, &|_| {}).unwrap();
        let moved: Vec<[f64; 3]> = cage
            .vertices
            .iter()
            .map(|v| [3.0 * v[0], v[1], v[2]])
            .collect();
        let before = mesh.clone();
        assert_eq!(deform_mesh(&b, &moved, &mut mesh).unwrap(), 0.0);
        for (p, q) in before.positions.iter().zip(&mesh.positions) {
            assert!((q[0] - 3.0 * p[0]).abs() < 1e-5 && (q[1] - p[1]).abs() < 1e-5);
        }
        // A stretched sphere's normals tilt towards the poles of the stretch axis.
        let n = &mesh.normals[0];
        let expect = vertex_normals(&mesh)[0];
        assert!((0..3).all(|k| (n[k] - expect[k]).abs() < 1e-12));
        assert_eq!(mesh.face_indices, before.face_indices);
        let mut other = icosphere(1, 0.7).unwrap();
        assert!(deform_mesh(&b, &moved, &mut other).is_err());
    }

    #[test]
    fn topology_differences_are_named() {
        let a = Cage3::from_mesh(&cuboid([-1.0; 3], [1.0; 3]).unwrap());
        let mut b = a.clone();
        assert!(a.same_topology(&b).is_ok());
        b.triangles.swap(2, 3);
        assert!(a
            .same_topology(&b)
            .unwrap_err()
            .to_string()
            .contains("triangle 2"));
    }
}
