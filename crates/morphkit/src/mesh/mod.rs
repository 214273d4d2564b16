//! Polygon meshes: the [`Mesh`] data structure and its files (OBJ, PLY, STL, OFF, glTF).
//!
//! | file | what it computes |
//! |---|---|
//! | [`polygon_mesh`] | [`Mesh`]: positions, polygon faces (CSR), normals, colours, and what the file held besides |
//! | [`mod@error`] | [`MeshError`]: the file, the element, the line or byte offset, and what was expected |
//! | [`obj`] | Wavefront OBJ: `v` (with `w` or colours), `vt`, `vn`, `f` with any corner form; everything else kept verbatim |
//! | [`ply`] | PLY: ASCII and binary (both byte orders), every scalar type, lists, extra properties and elements kept |
//! | [`stl`] | STL: ASCII and binary (detected by size), vertices welded by exact position |
//! | [`off`] | Geomview OFF, COFF, NOFF, CNOFF |
//! | [`gltf`](mod@gltf) | glTF 2.0, `.gltf` and `.glb`: the scene's triangles with node transforms, normals, vertex colours |
//! | [`io`] | [`read_mesh`] / [`write_mesh`] by extension, [`MeshFormat`] |
//! | [`volume`] | enclosed signed volume (divergence theorem) and the closedness check |
//! | [`vertex_normals`] | area-weighted per-vertex normals |
//! | [`edges`](mod@edges) | the polygon edges, each once (wireframes) |
//! | [`primitives`] | icosphere, torus, box and octahedron meshes for demos and tests |
//!
//! A [`Mesh`] is plain data: positions, polygon faces in CSR form (offsets into one index
//! array), optional normals and per-vertex colours. Everything else a file held — OBJ `vt`,
//! groups, materials and comments, PLY extra properties, elements and property types, STL
//! headers, OFF face colours — is kept in a private field, so that writing the mesh back to
//! the format it came from keeps it. That private data is only written while the mesh still
//! has the vertex and face counts (and, for OBJ, the face sizes) it was read with; after
//! other edits it is dropped with a warning, never written out of step with the geometry.
//!
//! Indices are `u32`: a mesh holds at most 2³² − 1 vertices, faces and face corners; the
//! readers reject bigger files with an error.
//!
//! ```
//! use morphkit::mesh::{Mesh, volume::signed_volume};
//! // A tetrahedron, faces oriented outwards.
//! let m = Mesh::from_triangles(
//!     vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
//!     &[[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
//! );
//! m.validate().unwrap();
//! assert_eq!(m.num_faces(), 4);
//! assert!((signed_volume(&m) - 1.0 / 6.0).abs() < 1e-15);
//! ```

pub mod edges;
pub mod error;
pub mod gltf;
pub mod io;
pub mod obj;
pub mod off;
pub mod ply;
pub mod polygon_mesh;
pub mod primitives;
pub mod stl;
pub mod vertex_normals;
pub mod volume;

#[cfg(test)]
mod robustness_tests;

pub use error::{Location, MeshError};
pub use io::{encode_mesh, parse_mesh, read_mesh, write_mesh, Encoded, MeshFormat, WriteOptions};

pub(crate) use polygon_mesh::offsets_fingerprint;
pub use polygon_mesh::{Mesh, NO_INDEX};

/// What a file held beyond the public fields, by the format it came from.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) enum Extras {
    #[default]
    None,
    Obj(Box<obj::ObjExtras>),
    Ply(Box<ply::PlyExtras>),
    Stl(Box<stl::StlExtras>),
    Off(Box<off::OffExtras>),
}

/// A closed, outward-oriented tetrahedron, for tests.
#[cfg(test)]
pub(crate) fn tetra() -> Mesh {
    Mesh::from_triangles(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ],
        &[[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    )
}
