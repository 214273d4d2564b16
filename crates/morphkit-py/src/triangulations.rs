//! Triangulations, their quality and comparison.

use super::*;

pub(crate) fn triangulation_of(
    pts: &[Point2],
    method: &str,
) -> Result<morphkit::triangulation::Triangulation, String> {
    use morphkit::triangulation::{delaunay, flip_to_delaunay, naive, EdgeOrder};
    match method {
        "delaunay" => delaunay(pts).map_err(|e| e.to_string()),
        "naive" => naive(pts, EdgeOrder::Input).map_err(|e| e.to_string()),
        "flip" => {
            let mut t = naive(pts, EdgeOrder::Input).map_err(|e| e.to_string())?;
            flip_to_delaunay(pts, &mut t, None);
            Ok(t)
        }
        other => Err(format!(
            "method '{other}': expected delaunay, naive or flip"
        )),
    }
}

/// Triangulates points[n, 2] (pixels): "delaunay" (the default), "naive" (the O(n³)
/// lecture algorithm) or "flip" (naive, then Lawson flips to Delaunay). Returns an [m, 3]
/// uint32 array of indices into points, each triangle counter-clockwise in x-right/y-down
/// pixel coordinates as the library orients them. Duplicate points are merged into the
/// first.
///
/// >>> import numpy as np, morphkit
/// >>> morphkit.triangulate(np.array([[0, 0], [10, 0], [0, 10], [10, 10]])).shape
/// (2, 3)
#[pyfunction]
#[pyo3(signature = (points, method = "delaunay"))]
pub(crate) fn triangulate<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    method: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let pts = points2(points, "points")?;
    let t = py
        .allow_threads(|| triangulation_of(&pts, method))
        .map_err(input)?;
    let tris: Vec<[u32; 3]> = t.iter().collect();
    triangles_out(py, &tris)
}

pub(crate) fn triangulation_in(
    pts: &[Point2],
    tris: &Bound<'_, PyAny>,
    name: &str,
) -> PyResult<morphkit::triangulation::Triangulation> {
    let t = triangles(tris, name)?;
    let t = morphkit::triangulation::Triangulation::from_triangles(
        t.into_iter().flatten().collect(),
        pts.len(),
    )
    .map_err(|e| input(format!("{name}: {e}")))?;
    morphkit::triangulation::validate::validate(pts, &t)
        .map_err(|e| input(format!("{name}: not a valid triangulation: {e}")))?;
    Ok(t)
}

/// The angle statistics of a triangulation (degrees): "triangles", "min_angle_deg",
/// "mean_min_angle_deg", "max_angle_deg" and "min_angle_histogram" (counts of triangles
/// whose smallest angle is in [0, 10), [10, 20), … [50, 60]).
#[pyfunction]
pub(crate) fn quality<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    triangles: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let pts = points2(points, "points")?;
    let t = triangulation_in(&pts, triangles, "triangles")?;
    let q = morphkit::triangulation::QualityReport::new(&pts, &t);
    let d = PyDict::new(py);
    d.set_item("triangles", q.triangles)?;
    d.set_item("min_angle_deg", q.min_angle_deg)?;
    d.set_item("mean_min_angle_deg", q.mean_min_angle_deg)?;
    d.set_item("max_angle_deg", q.max_angle_deg)?;
    d.set_item("min_angle_histogram", q.min_angle_histogram.to_vec())?;
    Ok(d)
}

/// Where two angle vectors first differ: (angle index, radians in a, radians in b).
pub(crate) type Difference = (usize, f64, f64);

/// Compares two triangulations of the same points by their sorted angle vectors: 1 if a is
/// better (lexicographically larger), -1 if b is, 0 if equal (to 1e-10 rad); and where the
/// vectors first differ (angle index, radians in a, radians in b), or None.
#[pyfunction]
pub(crate) fn compare<'py>(
    points: &Bound<'py, PyAny>,
    a: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
) -> PyResult<(i32, Option<Difference>)> {
    use morphkit::triangulation::{angle_vector, compare_angle_vectors, first_difference};
    let pts = points2(points, "points")?;
    let ta = triangulation_in(&pts, a, "a")?;
    let tb = triangulation_in(&pts, b, "b")?;
    let (va, vb) = (angle_vector(&pts, &ta), angle_vector(&pts, &tb));
    let order = match compare_angle_vectors(&va, &vb) {
        std::cmp::Ordering::Greater => 1,
        std::cmp::Ordering::Less => -1,
        std::cmp::Ordering::Equal => 0,
    };
    Ok((
        order,
        if order == 0 {
            None
        } else {
            first_difference(&va, &vb)
        },
    ))
}
