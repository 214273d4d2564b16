//! Lattices and free-form deformation.

use super::*;

/// A lattice of control points for free-form deformation (2D or 3D; Bernstein or cubic
/// B-spline basis).
///
/// Lattice(lo, hi, divisions=None, basis="bernstein", margin=0.0): an axis-aligned lattice
/// at rest around the box [lo, hi] (2 or 3 coordinates each), grown by `margin` (a fraction
/// of each side); divisions: the degree (Bernstein) or spans (B-spline) per axis, 3 by
/// default. As `morphkit ffd init`.
///
/// >>> lat = morphkit.Lattice([0, 0, 0], [1, 1, 1], divisions=[1, 1, 1])
/// >>> lat.move("1,*,*", [0.5, 0, 0]).control_points.shape
/// (8, 3)
#[pyclass(module = "morphkit")]
#[derive(Clone)]
pub(crate) struct Lattice {
    pub(crate) inner: morphkit::ffd::Lattice,
}

#[pymethods]
impl Lattice {
    #[new]
    #[pyo3(signature = (lo, hi, divisions = None, basis = "bernstein", margin = 0.0))]
    pub(crate) fn new(
        lo: Vec<f64>,
        hi: Vec<f64>,
        divisions: Option<Vec<usize>>,
        basis: &str,
        margin: f64,
    ) -> PyResult<Self> {
        use morphkit::ffd::Basis;
        let dim = lo.len();
        if !(2..=3).contains(&dim) || hi.len() != dim {
            return Err(input(format!(
                "lo has {} and hi {} coordinates; expected 2 or 3 each, the same",
                lo.len(),
                hi.len()
            )));
        }
        let basis = match basis {
            "bernstein" => Basis::Bernstein,
            "bspline" => Basis::BSpline,
            other => {
                return Err(input(format!(
                    "basis '{other}': expected bernstein or bspline"
                )))
            }
        };
        let divisions = divisions.unwrap_or_else(|| vec![3; dim]);
        if divisions.len() != dim {
            return Err(input(format!(
                "divisions {divisions:?}: expected {dim} integers for a {dim}D lattice"
            )));
        }
        let pad = |v: &[f64]| [v[0], v[1], if dim == 3 { v[2] } else { 0.0 }];
        let div = [
            divisions[0],
            divisions[1],
            if dim == 3 { divisions[2] } else { 0 },
        ];
        let inner = morphkit::ffd::Lattice::around_box(basis, dim, pad(&lo), pad(&hi), div, margin)
            .map_err(input)?;
        Ok(Lattice { inner })
    }

    /// Parses a lattice file's JSON text (as written by `morphkit ffd` or `to_json`).
    #[staticmethod]
    #[pyo3(signature = (text, name = "lattice"))]
    pub(crate) fn from_json(text: &str, name: &str) -> PyResult<Self> {
        let inner = morphkit::ffd::lattice_file::parse_lattice(text, name).map_err(input)?;
        Ok(Lattice { inner })
    }

    /// The lattice file's JSON text.
    pub(crate) fn to_json(&self) -> String {
        morphkit::ffd::lattice_file::to_json(&self.inner)
    }

    /// 2 or 3.
    #[getter]
    pub(crate) fn dim(&self) -> usize {
        self.inner.dim
    }

    /// "bernstein" or "bspline".
    #[getter]
    pub(crate) fn basis(&self) -> &'static str {
        self.inner.basis.name()
    }

    /// Divisions per axis (l, m, n); n = 0 in 2D.
    #[getter]
    pub(crate) fn divisions(&self) -> (usize, usize, usize) {
        let d = self.inner.divisions;
        (d[0], d[1], d[2])
    }

    /// The control points [count, dim] at index (i·(m+1) + j)·(n+1) + k (a copy).
    #[getter]
    pub(crate) fn control_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let dim = self.inner.dim;
        let cp = &self.inner.control_points;
        array_out(
            py,
            cp.iter().flat_map(|p| p[..dim].to_vec()).collect(),
            &[cp.len(), dim],
        )
    }

    /// move(selection, by) -> Lattice: a copy with the control points chosen by `selection`
    /// ("i,j[,k]" with `*` wildcards and `a..b` ranges, as `morphkit ffd move --point`)
    /// moved by the vector `by`.
    #[pyo3(name = "move")]
    pub(crate) fn move_points(&self, selection: &str, by: Vec<f64>) -> PyResult<Lattice> {
        let mut lattice = self.inner.clone();
        let dim = lattice.dim;
        if by.len() != dim || by.iter().any(|v| !v.is_finite()) {
            return Err(input(format!(
                "by {by:?}: expected {dim} finite numbers for a {dim}D lattice"
            )));
        }
        let chosen = morphkit::ffd::point_selection::select_points(&lattice, selection)
            .map_err(|e| input(format!("selection {selection}: {e}")))?;
        for index in chosen {
            for (p, d) in lattice.control_points[index].iter_mut().zip(&by) {
                *p += d;
            }
        }
        lattice.validate().map_err(input)?;
        Ok(Lattice { inner: lattice })
    }

    /// drag(points, targets, keep_boundary=False) -> (Lattice, max_miss): the smallest
    /// change of the lattice that deforms each point onto its target (Hsu, Hughes &
    /// Kaufman), and the largest distance by which a point misses its target.
    #[pyo3(signature = (points, targets, keep_boundary = false))]
    pub(crate) fn drag(
        &self,
        points: &Bound<'_, PyAny>,
        targets: &Bound<'_, PyAny>,
        keep_boundary: bool,
    ) -> PyResult<(Lattice, f64)> {
        let from = coords3(points, "points", self.inner.dim)?;
        let to = coords3(targets, "targets", self.inner.dim)?;
        if from.len() != to.len() {
            return Err(input(format!(
                "{} points but {} targets; expected one target per point",
                from.len(),
                to.len()
            )));
        }
        let pairs: Vec<_> = from.into_iter().zip(to).collect();
        let d = morphkit::ffd::direct_manipulation::drag(&self.inner, &pairs, keep_boundary)
            .map_err(input)?;
        Ok((Lattice { inner: d.lattice }, d.max_miss))
    }

    /// preserve_volume(vertices, triangles, target=None, tolerance=1e-4) -> (Lattice, info):
    /// this 3D lattice changed as little as possible so that the closed mesh (vertices
    /// [n, 3], triangles [m, 3]) deformed by it encloses `target` (default: the volume of
    /// the mesh as given), to within `tolerance` (relative; 1e-4 is 0.01 %). info: "target",
    /// "before" and "after" (the volumes deformed by this lattice and by the new one),
    /// "iterations". As `morphkit ffd apply MESH --preserve-volume` with one lattice.
    #[pyo3(signature = (vertices, triangles, target = None, tolerance = morphkit::ffd::apply_mesh::DEFAULT_VOLUME_TOLERANCE))]
    pub(crate) fn preserve_volume<'py>(
        &self,
        py: Python<'py>,
        vertices: &Bound<'py, PyAny>,
        triangles: &Bound<'py, PyAny>,
        target: Option<f64>,
        tolerance: f64,
    ) -> PyResult<(Lattice, Bound<'py, PyDict>)> {
        if self.inner.dim != 3 {
            return Err(input(
                "preserve_volume: a 3D lattice is needed (volumes are 3D)",
            ));
        }
        if !(tolerance > 0.0 && tolerance.is_finite()) {
            return Err(input(format!(
                "tolerance {tolerance}: expected a relative tolerance > 0"
            )));
        }
        let positions = rows::<3>(vertices, "vertices")?;
        let tris = self::triangles(triangles, "triangles")?;
        if let Some(&bad) = tris
            .iter()
            .flatten()
            .find(|&&i| i as usize >= positions.len())
        {
            return Err(input(format!(
                "triangles: vertex {bad}, but there are {} vertices",
                positions.len()
            )));
        }
        if let Some(t) = target {
            if !(t.is_finite() && t != 0.0) {
                return Err(input(format!("target {t}: expected a finite volume ≠ 0")));
            }
        }
        let mesh = morphkit::mesh::Mesh::from_triangles(positions.clone(), &tris);
        if let Err(defect) = morphkit::mesh::volume::closedness(&mesh) {
            return Err(input(morphkit::ffd::FfdError::NotClosed(defect)));
        }
        let kept = py
            .allow_threads(|| {
                let target = target.unwrap_or_else(|| {
                    morphkit::mesh::volume::triangles_volume(&positions, tris.iter().copied())
                });
                morphkit::ffd::volume::preserve_volume(
                    &self.inner,
                    &positions,
                    &tris,
                    target,
                    tolerance,
                )
            })
            .map_err(input)?;
        let d = PyDict::new(py);
        d.set_item("target", kept.target)?;
        d.set_item("before", kept.before)?;
        d.set_item("after", kept.after)?;
        d.set_item("iterations", kept.iterations)?;
        Ok((
            Lattice {
                inner: kept.lattice,
            },
            d,
        ))
    }

    pub(crate) fn __repr__(&self) -> String {
        format!(
            "Lattice({}D {}, {} control points)",
            self.inner.dim,
            self.inner.basis.name(),
            self.inner.control_points.len()
        )
    }
}

/// Points [n, dim] (dim 2 or 3) as 3D points (z = 0 in 2D).
pub(crate) fn coords3(obj: &Bound<'_, PyAny>, name: &str, dim: usize) -> PyResult<Vec<[f64; 3]>> {
    if dim == 2 {
        Ok(rows::<2>(obj, name)?
            .into_iter()
            .map(|[x, y]| [x, y, 0.0])
            .collect())
    } else {
        rows::<3>(obj, name)
    }
}

/// Deforms points [n, dim] (dim = the lattice's: 2 or 3) by the lattice (float64; in
/// parallel). With jacobian=True also returns det J at each point (volume change; ≤ 0 is a
/// fold). progress(n) is called as chunks of points finish.
#[pyfunction]
#[pyo3(signature = (points, lattice, jacobian = false, progress = None))]
pub(crate) fn ffd<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    lattice: &Lattice,
    jacobian: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let dim = lattice.inner.dim;
    let rest = coords3(points, "points", dim)?;
    let f = morphkit::ffd::Ffd::new(&lattice.inner).map_err(input)?;
    let cb = Callback::new(progress);
    let (moved, dets) = py.allow_threads(|| {
        let mut moved = rest.clone();
        f.deform_points_with_progress(&mut moved, &|done| cb.total(done));
        let dets: Option<Vec<f64>> =
            jacobian.then(|| rest.iter().map(|&x| f.jacobian_det(x)).collect());
        (moved, dets)
    });
    cb.finish()?;
    let n = moved.len();
    let out = array_out(
        py,
        moved.iter().flat_map(|p| p[..dim].to_vec()).collect(),
        &[n, dim],
    )?;
    match dets {
        None => Ok(out),
        Some(d) => Ok((out, array_out(py, d, &[n])?).into_pyobject(py)?.into_any()),
    }
}

/// One Lattice, or a list of them applied in order, as the library's sequence.
fn sequence(lattices: &Bound<'_, PyAny>) -> PyResult<morphkit::ffd::Sequence> {
    let list: Vec<Lattice> = match lattices.extract::<Lattice>() {
        Ok(one) => vec![one],
        Err(_) => lattices.extract().map_err(|_| {
            input("lattice: expected a Lattice or a list of Lattices (applied in order)")
        })?,
    };
    if list.is_empty() {
        return Err(input(
            "lattice: the list is empty; expected at least one Lattice",
        ));
    }
    let stages = list
        .iter()
        .enumerate()
        .map(|(k, l)| {
            morphkit::ffd::Ffd::new(&l.inner).map_err(|e| input(format!("lattice {}: {e}", k + 1)))
        })
        .collect::<PyResult<_>>()?;
    Ok(morphkit::ffd::Sequence::new(stages))
}

/// Deforms image ([h, w] or [h, w, c], uint8, uint16 or float32) by 2D lattices: the content
/// at X moves to F(X) (lattice coordinates are pixels: x right, y down, the top-left pixel's
/// centre at (0, 0)). lattice: a Lattice or a list of them, applied in order. Each output
/// pixel samples the input at F⁻¹(pixel) (Newton's method), evaluated on a refined grid within
/// `tolerance` pixels. Warns (RuntimeWarning) when the lattice folds the image over itself.
/// A C-contiguous image is read in place with the GIL released: do not write to it from
/// another thread during the call.
/// As `morphkit ffd apply IMAGE --lattice L.json …`.
///
/// >>> import numpy as np, morphkit
/// >>> lat = morphkit.Lattice([0, 0], [63, 47], divisions=[2, 2]).move("1,1", [4, -3])
/// >>> morphkit.ffd_warp(np.zeros((48, 64, 3), np.uint8), lat).shape
/// (48, 64, 3)
#[pyfunction]
#[pyo3(signature = (image, lattice, interp = "bilinear", tolerance = 0.05, antialias = false))]
pub(crate) fn ffd_warp<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    lattice: &Bound<'py, PyAny>,
    interp: &str,
    tolerance: f64,
    antialias: bool,
) -> PyResult<Bound<'py, PyAny>> {
    use morphkit::ffd::image_warp::{fold_count, warp_image};
    let seq = sequence(lattice)?;
    if let Some(k) = seq.stages.iter().position(|f| f.dim() != 2) {
        return Err(input(format!(
            "lattice {}: 3D; an image needs 2D lattices",
            k + 1
        )));
    }
    let interpolation = interpolation(interp)?;
    check_tolerance(tolerance)?;
    let (img, flat) = array_in(image, "image")?;
    let ((w, h), view) = (img.size(), img.view());
    let (out, folds) = py
        .allow_threads(|| -> Result<_, String> {
            let folds = fold_count(&seq, w, h, 4);
            let out = with_view!(view, i => {
                warp_image(&seq, i, interpolation, tolerance, antialias)
                    .map_err(|e| e.to_string())?
                    .0
            });
            Ok((out, folds))
        })
        .map_err(input)?;
    if folds.0 > 0 {
        let warning = py.get_type::<pyo3::exceptions::PyRuntimeWarning>();
        let msg = format!(
            "the lattice folds the image over itself (det J ≤ 0 at {} of the points of a 4-pixel grid; smallest det J {:.3})",
            folds.0, folds.1
        );
        PyErr::warn(py, &warning, &std::ffi::CString::new(msg)?, 1)?;
    }
    image_out(py, out, flat)
}
