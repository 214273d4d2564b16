//! Cage bindings.

use super::*;

/// Points bound to a 3D cage: `deform(new_cage_vertices)` moves them with the cage.
#[pyclass(module = "morphkit")]
pub(crate) struct Binding {
    pub(crate) inner: morphkit::cage::binding::Binding,
}

#[pymethods]
impl Binding {
    /// deform(cage_vertices) -> points: the bound points moved by the deformed cage's
    /// vertices [k, 3] (same count and order as the rest cage's).
    pub(crate) fn deform<'py>(
        &self,
        py: Python<'py>,
        cage_vertices: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let v = rows::<3>(cage_vertices, "cage_vertices")?;
        let d = py
            .allow_threads(|| self.inner.deform_cage(&v))
            .map_err(input)?;
        rows_out(py, &d.positions)
    }

    /// "mvc" or "green".
    #[getter]
    pub(crate) fn coords(&self) -> String {
        self.inner.coordinates.clone()
    }

    /// Number of points bound.
    #[getter]
    pub(crate) fn points(&self) -> usize {
        self.inner.points
    }

    /// save(path): the binding file (as `morphkit cage bind -o FILE.binding` writes it, read
    /// by `morphkit cage deform --binding`), atomically.
    pub(crate) fn save(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        py.allow_threads(|| morphkit::atomic_write::write_atomic(&path, &self.inner.encode()))
            .map_err(input)
    }

    /// Binding.load(path): a binding file written by `save` or `morphkit cage bind`.
    #[staticmethod]
    pub(crate) fn load(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Binding> {
        let inner = py
            .allow_threads(|| -> Result<_, String> {
                let bytes = std::fs::read(&path)
                    .map_err(|e| format!("cannot read '{}': {e}", path.display()))?;
                morphkit::cage::binding::Binding::parse(&bytes, &path.display().to_string())
                    .map_err(|e| e.to_string())
            })
            .map_err(input)?;
        Ok(Binding { inner })
    }
}

/// Binds points [n, 3] to a closed, consistently oriented triangle cage (vertices [k, 3],
/// triangles [t, 3]) by mean value ("mvc") or Green ("green") coordinates. As
/// `morphkit cage bind`.
///
/// >>> b = morphkit.bind(mesh["vertices"], cage["vertices"], cage["triangles"])  # doctest: +SKIP
/// >>> moved = b.deform(bent["vertices"])  # doctest: +SKIP
#[pyfunction]
#[pyo3(signature = (points, cage_vertices, cage_triangles, coords = "mvc", progress = None))]
pub(crate) fn bind(
    py: Python<'_>,
    points: &Bound<'_, PyAny>,
    cage_vertices: &Bound<'_, PyAny>,
    cage_triangles: &Bound<'_, PyAny>,
    coords: &str,
    progress: Option<Py<PyAny>>,
) -> PyResult<Binding> {
    use morphkit::cage::binding::Coords;
    let c = Coords::from_name(coords)
        .ok_or_else(|| input(format!("coords '{coords}': expected mvc or green")))?;
    let cage = morphkit::cage::Cage3 {
        vertices: rows::<3>(cage_vertices, "cage_vertices")?,
        triangles: triangles(cage_triangles, "cage_triangles")?,
    };
    let pts = rows::<3>(points, "points")?;
    let cb = Callback::new(progress);
    let b = py.allow_threads(|| -> Result<_, String> {
        morphkit::cage::validate::validate(&cage).map_err(|e| format!("cage: {e}"))?;
        morphkit::cage::binding::Binding::with_coords(c, &cage, &pts, &|d| cb.total(d))
            .map_err(|e| e.to_string())
    });
    cb.finish()?;
    Ok(Binding {
        inner: b.map_err(input)?,
    })
}

/// Makes a closed triangle cage around a mesh (vertices [n, 3], triangles [m, 3] or None for
/// a point cloud): `faces=N`, at most N triangles following the shape (a voxel envelope
/// simplified by edge collapse; `resolution` voxels along the longest side, default 3√N
/// clamped to 16–128), or `box=K`, the bounding box with each side cut into K × K squares.
/// margin: the smallest distance between the mesh's vertices and the cage, as a fraction of
/// the bounding-box diagonal (for a box: how far it is enlarged). Every vertex is checked
/// inside. Returns {"vertices": [k, 3], "triangles": [t, 3]}, ready for `bind`. As
/// `morphkit cage make`.
///
/// >>> import numpy as np, morphkit
/// >>> pts = np.random.default_rng(0).uniform(0, 1, (50, 3))
/// >>> morphkit.make_cage(pts, box=2)["triangles"].shape
/// (48, 3)
#[pyfunction]
#[pyo3(signature = (vertices, triangles = None, faces = None, r#box = None, margin = 0.02, resolution = None))]
pub(crate) fn make_cage<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    triangles: Option<&Bound<'py, PyAny>>,
    faces: Option<usize>,
    r#box: Option<usize>,
    margin: f64,
    resolution: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    use morphkit::cage::make::{cage_around, CageShape};
    let shape = match (faces, r#box) {
        (Some(faces), None) => CageShape::Envelope { faces, resolution },
        (None, Some(divisions)) if resolution.is_none() => CageShape::Box { divisions },
        (None, Some(_)) => return Err(input("resolution: only for faces=N, not box=K")),
        _ => {
            return Err(input(
                "expected one of faces=N (an envelope) or box=K (the bounding box)",
            ))
        }
    };
    let positions = rows::<3>(vertices, "vertices")?;
    let tris = match triangles {
        Some(t) => self::triangles(t, "triangles")?,
        None => Vec::new(),
    };
    let cage = py
        .allow_threads(|| cage_around(&positions, &tris, &shape, margin))
        .map_err(input)?;
    let d = PyDict::new(py);
    d.set_item("vertices", rows_out(py, &cage.vertices)?)?;
    d.set_item("triangles", triangles_out(py, &cage.triangles)?)?;
    Ok(d)
}
