//! Mesh files in and out.

use super::*;

/// Reads a mesh file (OBJ, PLY, STL, OFF, glTF/GLB by extension): a dict with "vertices"
/// [n, 3] float64, "triangles" [m, 3] uint32 (polygons fanned), "face_offsets" and
/// "face_indices" (the polygon faces, CSR: face f is face_indices[face_offsets[f]:
/// face_offsets[f+1]]), "colors" [n, 3] float32 or None, "normals" [n, 3] float64 or None
/// (per vertex only).
#[pyfunction]
pub(crate) fn read_mesh<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
) -> PyResult<Bound<'py, PyDict>> {
    let mesh = py
        .allow_threads(|| morphkit::mesh::read_mesh(&path))
        .map_err(input)?;
    mesh_out(py, &mesh)
}

/// A mesh as the dict of [`read_mesh`].
fn mesh_out<'py>(py: Python<'py>, mesh: &morphkit::mesh::Mesh) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("vertices", rows_out(py, &mesh.positions)?)?;
    let tris: Vec<[u32; 3]> = mesh.triangles().collect();
    d.set_item("triangles", triangles_out(py, &tris)?)?;
    d.set_item(
        "face_offsets",
        array_out(py, mesh.face_offsets.clone(), &[mesh.face_offsets.len()])?,
    )?;
    d.set_item(
        "face_indices",
        array_out(py, mesh.face_indices.clone(), &[mesh.face_indices.len()])?,
    )?;
    if mesh.colors.is_empty() {
        d.set_item("colors", py.None())?;
    } else {
        let c: Vec<f32> = mesh.colors.iter().flatten().copied().collect();
        d.set_item("colors", array_out(py, c, &[mesh.colors.len(), 3])?)?;
    }
    if mesh.has_per_vertex_normals() {
        d.set_item("normals", rows_out(py, &mesh.normals)?)?;
    } else {
        d.set_item("normals", py.None())?;
    }
    Ok(d)
}

pub(crate) fn colors_in(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[f32; 3]>> {
    Ok(rows::<3>(obj, name)?
        .into_iter()
        .map(|c| c.map(|v| v as f32))
        .collect())
}

/// Writes a triangle mesh (format by extension: .obj, .ply, .stl, .off, .gltf, .glb), with
/// optional per-vertex colours [n, 3] in [0, 1]. Returns the library's warnings (e.g.
/// colours a format cannot hold).
#[pyfunction]
#[pyo3(signature = (path, vertices, triangles, colors = None))]
pub(crate) fn write_mesh(
    py: Python<'_>,
    path: std::path::PathBuf,
    vertices: &Bound<'_, PyAny>,
    triangles: &Bound<'_, PyAny>,
    colors: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<String>> {
    let mut mesh = morphkit::mesh::Mesh::from_triangles(
        rows::<3>(vertices, "vertices")?,
        &self::triangles(triangles, "triangles")?,
    );
    if let Some(c) = colors {
        mesh.colors = colors_in(c, "colors")?;
    }
    mesh.validate().map_err(input)?;
    py.allow_threads(|| morphkit::mesh::write_mesh(&mesh, &path))
        .map_err(input)
}

/// A generated mesh, as the dict of `read_mesh`: "icosphere" (a subdivided icosahedron of
/// `radius`; 20·4^subdivisions triangles, subdivisions 0–10), "torus" (around the z axis,
/// radii `major` and `minor`, nu × nv quads) or "box" (an axis-aligned cube of side `size`
/// centred on the origin, 6 quads). As `morphkit mesh primitive`.
///
/// >>> morphkit.primitive("icosphere", subdivisions=1)["triangles"].shape
/// (80, 3)
#[pyfunction]
#[pyo3(signature = (shape, subdivisions = 3, radius = 1.0, major = 1.0, minor = 0.25, nu = 48, nv = 24, size = 1.0))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn primitive<'py>(
    py: Python<'py>,
    shape: &str,
    subdivisions: u32,
    radius: f64,
    major: f64,
    minor: f64,
    nu: u32,
    nv: u32,
    size: f64,
) -> PyResult<Bound<'py, PyDict>> {
    use morphkit::mesh::primitives;
    let mesh = match shape {
        "icosphere" => primitives::icosphere(subdivisions, radius),
        "torus" => primitives::torus(major, minor, nu, nv),
        "box" => {
            let h = 0.5 * size;
            primitives::cuboid([-h; 3], [h; 3])
        }
        other => {
            return Err(input(format!(
                "shape '{other}': expected icosphere, torus or box"
            )))
        }
    }
    .map_err(input)?;
    mesh_out(py, &mesh)
}

/// What `morphkit mesh info` tells of a triangle mesh (vertices [n, 3], triangles [m, 3]):
/// a dict with "vertices", "triangles" (counts), "bbox" ([min, max] corners, None without
/// vertices), "closed" (every edge used by exactly two triangles, in opposite directions),
/// "defect" (why not, or None) and "volume" (the enclosed, signed volume; None unless
/// closed).
///
/// >>> morphkit.mesh_info(**{k: v for k, v in morphkit.primitive("box", size=2.0).items() if k in ("vertices", "triangles")})["volume"]
/// 8.0
#[pyfunction]
pub(crate) fn mesh_info<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    triangles: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    use morphkit::mesh::volume::{closedness, signed_volume};
    let mesh = morphkit::mesh::Mesh::from_triangles(
        rows::<3>(vertices, "vertices")?,
        &self::triangles(triangles, "triangles")?,
    );
    mesh.validate().map_err(input)?;
    let d = PyDict::new(py);
    d.set_item("vertices", mesh.positions.len())?;
    d.set_item("triangles", mesh.num_triangles())?;
    match mesh.bounding_box() {
        Some(b) => d.set_item("bbox", rows_out(py, &b)?)?,
        None => d.set_item("bbox", py.None())?,
    }
    let closed = closedness(&mesh);
    let is_closed = closed.is_ok() && mesh.num_faces() > 0;
    d.set_item("closed", is_closed)?;
    match closed {
        Err(defect) => d.set_item("defect", defect.to_string())?,
        Ok(()) if !is_closed => d.set_item("defect", "no faces")?,
        Ok(()) => d.set_item("defect", py.None())?,
    }
    if is_closed {
        d.set_item("volume", signed_volume(&mesh))?;
    } else {
        d.set_item("volume", py.None())?;
    }
    Ok(d)
}
