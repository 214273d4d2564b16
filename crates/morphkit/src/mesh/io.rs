//! Reading and writing mesh files, the format chosen by extension.
//!
//! [`read_mesh`] reads the whole file into memory and parses it with the format's reader;
//! [`write_mesh`] encodes in memory and writes the file (not atomically: the CLI writes
//! through a temporary file). Writing returns warnings for data the target format cannot
//! hold — colours to STL, texture coordinates from OBJ to PLY, the extra PLY elements to
//! OBJ — and never fails for a valid mesh.
//!
//! ```
//! use morphkit::mesh::{encode_mesh, parse_mesh, primitives::icosphere, MeshFormat, WriteOptions};
//! let sphere = icosphere(1, 1.0).unwrap();
//! let stl = encode_mesh(&sphere, MeshFormat::Stl, &WriteOptions::default()).unwrap();
//! let back = parse_mesh(&stl.bytes, MeshFormat::Stl, "sphere.stl").unwrap();
//! assert_eq!(back.positions.len(), sphere.positions.len()); // welded on read
//! ```

use super::{gltf, obj, off, ply, stl, Extras, Mesh, MeshError};
use std::path::Path;

/// A mesh file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MeshFormat {
    /// Wavefront `.obj`.
    Obj,
    /// Stanford `.ply` (ASCII or binary).
    Ply,
    /// `.stl` (ASCII or binary).
    Stl,
    /// Geomview `.off`.
    Off,
    /// glTF 2.0 JSON `.gltf` (written with its buffer embedded).
    Gltf,
    /// glTF 2.0 binary `.glb`.
    Glb,
}

impl MeshFormat {
    /// The format for a path's extension (case-insensitive), if it is a mesh format.
    pub fn from_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Some(MeshFormat::Obj),
            "ply" => Some(MeshFormat::Ply),
            "stl" => Some(MeshFormat::Stl),
            "off" => Some(MeshFormat::Off),
            "gltf" => Some(MeshFormat::Gltf),
            "glb" => Some(MeshFormat::Glb),
            _ => None,
        }
    }

    /// The format's usual name.
    pub fn name(self) -> &'static str {
        match self {
            MeshFormat::Obj => "OBJ",
            MeshFormat::Ply => "PLY",
            MeshFormat::Stl => "STL",
            MeshFormat::Off => "OFF",
            MeshFormat::Gltf => "glTF",
            MeshFormat::Glb => "GLB",
        }
    }
}

/// How to encode a file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WriteOptions {
    /// `Some(true)`: ASCII PLY / STL; `Some(false)`: binary (little-endian PLY).
    /// Default `None`: the encoding the mesh was read with when it came from the same
    /// format, else binary little-endian for PLY and binary for STL. OBJ and OFF are text
    /// and ignore it.
    pub ascii: Option<bool>,
}

/// An encoded file and the warnings about what it could not hold.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Encoded {
    /// The file's contents.
    pub bytes: Vec<u8>,
    /// Data of the mesh the file does not hold, one sentence each.
    pub warnings: Vec<String>,
}

fn format_of(path: &Path) -> Result<MeshFormat, MeshError> {
    MeshFormat::from_path(path).ok_or_else(|| MeshError::UnknownFormat {
        file: path.display().to_string(),
    })
}

/// Reads a mesh file, choosing the format by extension.
pub fn read_mesh(path: &Path) -> Result<Mesh, MeshError> {
    let file = path.display().to_string();
    let format = format_of(path)?;
    let bytes = std::fs::read(path).map_err(|e| MeshError::Read {
        file: file.clone(),
        message: e.to_string(),
    })?;
    if format == MeshFormat::Gltf {
        // A .gltf may name buffer files beside it.
        let folder = path.parent().unwrap_or(Path::new("."));
        return gltf::parse_gltf(&bytes, &file, Some(folder));
    }
    parse_mesh(&bytes, format, &file)
}

/// Parses a file's bytes in `format`; `file` names it in errors.
pub fn parse_mesh(bytes: &[u8], format: MeshFormat, file: &str) -> Result<Mesh, MeshError> {
    match format {
        MeshFormat::Obj => obj::parse_obj(bytes, file),
        MeshFormat::Ply => ply::parse_ply(bytes, file),
        MeshFormat::Stl => stl::parse_stl(bytes, file),
        MeshFormat::Off => off::parse_off(bytes, file),
        MeshFormat::Gltf | MeshFormat::Glb => gltf::parse_gltf(bytes, file, None),
    }
}

/// Encodes a mesh in `format`. Fails only for a mesh that does not pass
/// [`Mesh::validate`].
pub fn encode_mesh(
    mesh: &Mesh,
    format: MeshFormat,
    options: &WriteOptions,
) -> Result<Encoded, MeshError> {
    let mut encoded = match format {
        MeshFormat::Obj => obj::write_obj(mesh)?,
        MeshFormat::Ply => ply::write_ply(mesh, ply_encoding(mesh, options))?,
        MeshFormat::Stl => stl::write_stl(mesh, stl_ascii(mesh, options))?,
        MeshFormat::Off => off::write_off(mesh)?,
        MeshFormat::Gltf => gltf::write_gltf(mesh, false)?,
        MeshFormat::Glb => gltf::write_gltf(mesh, true)?,
    };
    if let Some(from) = mesh.source_format().filter(|&f| f != format) {
        let kept = match &mesh.extras {
            Extras::Obj(e) => e.kept_data(),
            Extras::Ply(e) => e.kept_data(),
            Extras::Stl(e) => e.kept_data(),
            Extras::Off(e) => e.kept_data(),
            Extras::None => Vec::new(),
        };
        if !kept.is_empty() {
            encoded.warnings.insert(
                0,
                format!(
                    "{} data not converted to {} and dropped: {}",
                    from.name(),
                    format.name(),
                    kept.join(", ")
                ),
            );
        }
    }
    Ok(encoded)
}

fn ply_encoding(mesh: &Mesh, options: &WriteOptions) -> ply::PlyEncoding {
    match (options.ascii, &mesh.extras) {
        (Some(true), _) => ply::PlyEncoding::Ascii,
        (Some(false), Extras::Ply(e)) if e.encoding() != ply::PlyEncoding::Ascii => e.encoding(),
        (Some(false), _) => ply::PlyEncoding::BinaryLittleEndian,
        (None, Extras::Ply(e)) => e.encoding(),
        (None, _) => ply::PlyEncoding::BinaryLittleEndian,
    }
}

fn stl_ascii(mesh: &Mesh, options: &WriteOptions) -> bool {
    match (options.ascii, &mesh.extras) {
        (Some(a), _) => a,
        (None, Extras::Stl(e)) => e.ascii,
        (None, _) => false,
    }
}

/// Writes a mesh file, choosing the format by extension; returns the warnings about data
/// the format cannot hold.
pub fn write_mesh(mesh: &Mesh, path: &Path) -> Result<Vec<String>, MeshError> {
    let format = format_of(path)?;
    let encoded = encode_mesh(mesh, format, &WriteOptions::default())?;
    std::fs::write(path, &encoded.bytes).map_err(|e| MeshError::Write {
        file: path.display().to_string(),
        message: e.to_string(),
    })?;
    Ok(encoded.warnings)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::primitives::{cuboid, icosphere};

    #[test]
    fn extensions() {
        assert_eq!(
            MeshFormat::from_path("a.OBJ".as_ref()),
            Some(MeshFormat::Obj)
        );
        assert_eq!(
            MeshFormat::from_path("a.ply".as_ref()),
            Some(MeshFormat::Ply)
        );
        assert_eq!(MeshFormat::from_path("a".as_ref()), None);
        assert!(read_mesh("x.dae".as_ref())
            .unwrap_err()
            .to_string()
            .contains("unknown mesh extension"));
        assert!(read_mesh("/nonexistent/x.obj".as_ref())
            .unwrap_err()
            .to_string()
            .starts_with("/nonexistent/x.obj: cannot read"));
    }

    #[test]
    fn every_format_round_trips_geometry() {
        let mut m = icosphere(2, 1.5).unwrap();
        // Exactly representable in f32, which binary STL stores.
        for p in &mut m.positions {
            *p = p.map(|c| c as f32 as f64);
        }
        crate::mesh::vertex_normals::set_vertex_normals(&mut m);
        m.colors = (0..m.positions.len())
            .map(|i| [(i % 256) as f32 / 255.0, 0.5, 1.0])
            .collect();
        for format in [
            MeshFormat::Obj,
            MeshFormat::Ply,
            MeshFormat::Stl,
            MeshFormat::Off,
        ] {
            for ascii in [Some(true), Some(false)] {
                let e = encode_mesh(&m, format, &WriteOptions { ascii }).unwrap();
                let back = parse_mesh(&e.bytes, format, "x").unwrap();
                back.validate().unwrap();
                let corners = |m: &Mesh| -> Vec<[[f64; 3]; 3]> {
                    m.triangles()
                        .map(|t| t.map(|v| m.positions[v as usize]))
                        .collect()
                };
                assert_eq!(corners(&back), corners(&m), "{format:?} {ascii:?}");
                if format == MeshFormat::Stl {
                    assert!(back.colors.is_empty() && back.normals.is_empty());
                    assert!(e.warnings.iter().any(|w| w.contains("colours dropped")));
                } else {
                    assert_eq!(back.positions, m.positions, "{format:?} {ascii:?}");
                    assert_eq!(back.face_indices, m.face_indices, "{format:?}");
                    assert_eq!(back.normals, m.normals, "{format:?} {ascii:?}");
                    assert_eq!(back.colors, m.colors, "{format:?} {ascii:?}");
                    assert!(e.warnings.is_empty(), "{format:?}: {:?}", e.warnings);
                }
                // And the second generation is identical to the first.
                let again = encode_mesh(&back, format, &WriteOptions { ascii }).unwrap();
                assert_eq!(again.bytes, e.bytes, "{format:?} {ascii:?}");
                // Read → write → read gives the same mesh, kept source data included.
                assert_eq!(parse_mesh(&again.bytes, format, "y").unwrap(), back);
            }
        }
    }

    #[test]
    fn polygons_to_stl_are_triangulated_and_say_so() {
        let cube = cuboid([0.0; 3], [1.0, 2.0, 3.0]).unwrap();
        let e = encode_mesh(&cube, MeshFormat::Stl, &WriteOptions::default()).unwrap();
        assert!(
            e.warnings.iter().any(|w| w.contains("triangulated")),
            "{:?}",
            e.warnings
        );
        let back = parse_mesh(&e.bytes, MeshFormat::Stl, "c.stl").unwrap();
        assert_eq!(back.num_faces(), 12);
        assert_eq!(back.positions.len(), 8);
        let v = crate::mesh::volume::signed_volume(&back);
        assert!((v - 6.0).abs() < 1e-12);
    }

    #[test]
    fn write_mesh_writes_a_file() {
        let dir = std::env::temp_dir().join(format!("morphkit-mesh-io-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("s.off");
        let m = icosphere(0, 1.0).unwrap();
        assert!(write_mesh(&m, &p).unwrap().is_empty());
        let back = read_mesh(&p).unwrap();
        assert_eq!(back.positions, m.positions);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
