//! The Python module `morphkit._native` (re-exported as `morphkit`): every job of the
//! library as one call on numpy arrays.
//!
//! This crate only converts: numpy arrays and Python values in, the library call with the
//! GIL released, numpy arrays out. It has no logic of its own. Bad input — the library's
//! errors, and wrong dtypes or shapes — raises `morphkit.InputError` (a `ValueError`) with
//! the library's message. Long calls take an optional `progress` callable, called with the
//! number of items (points, iterations, frames) just finished, so `tqdm(...).update` fits.

use morphkit::cage::{Cage2, CageOutside, CageWarp, Coordinates2, Green2, MeanValue2};
use morphkit::geom::Point2;
use morphkit::raster::image_warp::{Warp, WarpSettings};
use morphkit::raster::{Image, Interpolation, Sample};
use morphkit::warp::{ControlPoints, Method, Outside};
use numpy::{
    Element, IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

pyo3::create_exception!(
    morphkit,
    InputError,
    PyValueError,
    "Bad input to a morphkit call: a malformed file, a value out of range, a wrong dtype or shape. The message is the library's."
);

/// An InputError with `e`'s message.
fn input(e: impl std::fmt::Display) -> PyErr {
    InputError::new_err(e.to_string())
}

// ---------------------------------------------------------------------------------------
// Arrays in and out.

/// `obj` as a C-ordered float64 numpy array (numpy converts lists, ints, strided views).
fn f64_array<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    let np = obj.py().import("numpy")?;
    let arr = np
        .call_method1("ascontiguousarray", (obj, "float64"))
        .map_err(|e| input(format!("{name}: not an array of numbers: {e}")))?;
    arr.extract::<PyReadonlyArrayDyn<f64>>()
        .map_err(|e| input(format!("{name}: {e}")))
}

/// An [n, k] float64 array as rows.
fn rows<const K: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[f64; K]>> {
    let a = f64_array(obj, name)?;
    let shape = a.shape().to_vec();
    if shape.len() != 2 || shape[1] != K {
        return Err(input(format!("{name}: shape {shape:?}; expected [n, {K}]")));
    }
    let data = a.as_slice().map_err(input)?;
    Ok(data
        .chunks_exact(K)
        .map(|c| std::array::from_fn(|i| c[i]))
        .collect())
}

/// An [n, 2] array of points.
fn points2(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<Point2>> {
    Ok(rows::<2>(obj, name)?
        .into_iter()
        .map(|[x, y]| Point2::new(x, y))
        .collect())
}

/// An [m, 3] array of vertex indices (any integer dtype, checked ≥ 0 and < 2³²).
fn triangles(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[u32; 3]>> {
    let np = obj.py().import("numpy")?;
    let arr = np
        .call_method1("ascontiguousarray", (obj,))
        .map_err(|e| input(format!("{name}: {e}")))?;
    let arr = np
        .call_method1("asarray", (arr, "int64"))
        .map_err(|e| input(format!("{name}: expected integer vertex indices: {e}")))?;
    let a = arr.extract::<PyReadonlyArrayDyn<i64>>()?;
    let shape = a.shape().to_vec();
    if shape.len() != 2 || shape[1] != 3 {
        return Err(input(format!("{name}: shape {shape:?}; expected [m, 3]")));
    }
    let data = a.as_slice().map_err(input)?;
    if let Some(&bad) = data.iter().find(|&&v| !(0..=u32::MAX as i64).contains(&v)) {
        return Err(input(format!("{name}: index {bad} is not a vertex index")));
    }
    Ok(data
        .chunks_exact(3)
        .map(|c| [c[0] as u32, c[1] as u32, c[2] as u32])
        .collect())
}

/// A numpy array of `shape` owning `data` (no copy).
fn array_out<'py, T: Element>(
    py: Python<'py>,
    data: Vec<T>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let flat: Bound<'py, PyArray1<T>> = data.into_pyarray(py);
    Ok(flat.reshape(shape)?.into_any())
}

/// Rows as an [n, K] float64 array.
fn rows_out<'py, const K: usize>(
    py: Python<'py>,
    rows: &[[f64; K]],
) -> PyResult<Bound<'py, PyAny>> {
    array_out(
        py,
        rows.iter().flatten().copied().collect(),
        &[rows.len(), K],
    )
}

fn points_out<'py>(py: Python<'py>, pts: &[Point2]) -> PyResult<Bound<'py, PyAny>> {
    array_out(
        py,
        pts.iter().flat_map(|p| [p.x, p.y]).collect(),
        &[pts.len(), 2],
    )
}

fn triangles_out<'py>(py: Python<'py>, t: &[[u32; 3]]) -> PyResult<Bound<'py, PyAny>> {
    array_out(py, t.iter().flatten().copied().collect(), &[t.len(), 3])
}

/// An image of any of the three sample types, and whether it came as [h, w].
enum AnyImg {
    U8(Image<u8>),
    U16(Image<u16>),
    F32(Image<f32>),
}

/// Calls `$body` with `$img` bound to the image inside an [`AnyImg`], wrapping its result
/// back in the same variant (`map`) or not (`any`).
macro_rules! with_img {
    ($any:expr, $img:ident => $body:expr) => {
        match $any {
            AnyImg::U8($img) => AnyImg::U8($body),
            AnyImg::U16($img) => AnyImg::U16($body),
            AnyImg::F32($img) => AnyImg::F32($body),
        }
    };
}

struct InImage {
    image: AnyImg,
    flat: bool,
}

fn image_of<T: Sample + Element>(
    a: PyReadonlyArrayDyn<'_, T>,
    name: &str,
) -> PyResult<(Image<T>, bool)> {
    let shape = a.shape().to_vec();
    let (h, w, c, flat) = match shape[..] {
        [h, w] => (h, w, 1, true),
        [h, w, c] if (1..=4).contains(&c) => (h, w, c, false),
        _ => {
            return Err(input(format!(
                "{name}: shape {shape:?}; expected [height, width] or [height, width, channels] with 1 to 4 channels"
            )))
        }
    };
    if h == 0 || w == 0 {
        return Err(input(format!("{name}: the image is empty ({w} × {h})")));
    }
    // One copy into the library's buffer; any other layout (strided, Fortran order) is read
    // in logical (row-major) order.
    let data = match a.as_slice() {
        Ok(s) if a.is_c_contiguous() => morphkit::buffer::copy_of(s),
        _ => a.as_array().iter().copied().collect(),
    };
    Ok((
        Image {
            width: w,
            height: h,
            channels: c,
            data,
        },
        flat,
    ))
}

fn image_in(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<InImage> {
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<u8>>() {
        let (i, flat) = image_of(a, name)?;
        return Ok(InImage {
            image: AnyImg::U8(i),
            flat,
        });
    }
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<u16>>() {
        let (i, flat) = image_of(a, name)?;
        return Ok(InImage {
            image: AnyImg::U16(i),
            flat,
        });
    }
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<f32>>() {
        let (i, flat) = image_of(a, name)?;
        return Ok(InImage {
            image: AnyImg::F32(i),
            flat,
        });
    }
    let what = obj
        .getattr("dtype")
        .map(|d| d.to_string())
        .unwrap_or_else(|_| obj.get_type().to_string());
    Err(input(format!(
        "{name}: {what}; expected a numpy array of uint8, uint16 or float32"
    )))
}

fn image_out_t<'py, T: Sample + Element>(
    py: Python<'py>,
    img: Image<T>,
    flat: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let (h, w, c) = (img.height, img.width, img.channels);
    if flat && c == 1 {
        array_out(py, img.data, &[h, w])
    } else {
        array_out(py, img.data, &[h, w, c])
    }
}

fn image_out<'py>(py: Python<'py>, img: AnyImg, flat: bool) -> PyResult<Bound<'py, PyAny>> {
    match img {
        AnyImg::U8(i) => image_out_t(py, i, flat),
        AnyImg::U16(i) => image_out_t(py, i, flat),
        AnyImg::F32(i) => image_out_t(py, i, flat),
    }
}

// ---------------------------------------------------------------------------------------
// Progress.

/// A Python progress callable, called from any thread (taking the GIL for the call) with the
/// number of items just done; its first exception is raised when the call returns.
struct Callback {
    callable: Option<Py<PyAny>>,
    error: Mutex<Option<PyErr>>,
    last: AtomicUsize,
}

impl Callback {
    fn new(callable: Option<Py<PyAny>>) -> Self {
        Callback {
            callable,
            error: Mutex::new(None),
            last: AtomicUsize::new(0),
        }
    }

    /// `n` more items done.
    fn add(&self, n: usize) {
        let Some(cb) = &self.callable else { return };
        Python::with_gil(|py| {
            if let Err(e) = cb.call1(py, (n,)) {
                let mut first = self.error.lock().unwrap();
                if first.is_none() {
                    *first = Some(e);
                }
            }
        });
    }

    /// For library calls that report the running total (in any order from worker threads):
    /// passes on the increase.
    fn total(&self, done: usize) {
        let prev = self.last.fetch_max(done, Ordering::Relaxed);
        if done > prev {
            self.add(done - prev);
        }
    }

    fn finish(self) -> PyResult<()> {
        match self.error.into_inner().unwrap() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Triangulation.

fn triangulation_of(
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
fn triangulate<'py>(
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

fn triangulation_in(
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
fn quality<'py>(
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
type Difference = (usize, f64, f64);

/// Compares two triangulations of the same points by their sorted angle vectors: 1 if a is
/// better (lexicographically larger), -1 if b is, 0 if equal (to 1e-10 rad); and where the
/// vectors first differ (angle index, radians in a, radians in b), or None.
#[pyfunction]
fn compare<'py>(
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

// ---------------------------------------------------------------------------------------
// Image warps.

fn interpolation(name: &str) -> PyResult<Interpolation> {
    match name {
        "nearest" => Ok(Interpolation::Nearest),
        "bilinear" => Ok(Interpolation::Bilinear),
        "bicubic" => Ok(Interpolation::Bicubic),
        other => Err(input(format!(
            "interp '{other}': expected nearest, bilinear or bicubic"
        ))),
    }
}

fn method(name: &str, regularization: f64) -> PyResult<Method> {
    if !(regularization >= 0.0 && regularization.is_finite()) {
        return Err(input(format!(
            "regularization {regularization}: expected a number ≥ 0"
        )));
    }
    Method::from_name(name, regularization).ok_or_else(|| {
        input(format!(
            "method '{name}': expected affine, tps, mls-affine, mls-similarity or mls-rigid"
        ))
    })
}

fn check_tolerance(tolerance: f64) -> PyResult<()> {
    if tolerance > 0.0 && tolerance.is_finite() {
        Ok(())
    } else {
        Err(input(format!(
            "tolerance {tolerance}: expected a positive number of pixels"
        )))
    }
}

fn size_of(img: &AnyImg) -> (usize, usize) {
    match img {
        AnyImg::U8(i) => (i.width, i.height),
        AnyImg::U16(i) => (i.width, i.height),
        AnyImg::F32(i) => (i.width, i.height),
    }
}

/// Warps image ([h, w] or [h, w, c], uint8, uint16 or float32) so that the content at each
/// source point src[i] (pixels: x right, y down, the top-left pixel's centre at (0, 0))
/// ends up at dst[i]. Returns an image of the same size and dtype, exactly as
/// `morphkit warp` computes it.
///
/// method: "affine" (piecewise affine over the Delaunay triangulation of dst), "tps"
/// (thin-plate spline; regularization λ ≥ 0 smooths), "mls-affine", "mls-similarity",
/// "mls-rigid" (moving least squares). outside: "anchor" (the image frame pinned; affine's
/// default), "extend" (the smooth warps' default), "transparent" (adds an alpha channel,
/// 0 outside the hull of dst). tolerance: the largest deviation in pixels of the fast
/// evaluation of tps/mls from the exact map.
///
/// >>> import numpy as np, morphkit
/// >>> img = np.zeros((48, 64, 3), np.uint8)
/// >>> src = [[10, 10], [50, 12], [30, 40]]
/// >>> morphkit.warp(img, src, [[12, 9], [48, 14], [31, 38]]).shape
/// (48, 64, 3)
#[pyfunction]
#[pyo3(signature = (image, src, dst, method = "affine", interp = "bilinear", outside = None, antialias = false, tolerance = 0.05, regularization = 0.0))]
#[allow(clippy::too_many_arguments)]
fn warp<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    src: &Bound<'py, PyAny>,
    dst: &Bound<'py, PyAny>,
    method: &str,
    interp: &str,
    outside: Option<&str>,
    antialias: bool,
    tolerance: f64,
    regularization: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let m = self::method(method, regularization)?;
    let outside = match outside {
        None => m.default_outside(),
        Some("anchor") => Outside::Anchor,
        Some("extend") => Outside::Extend,
        Some("transparent") => Outside::Transparent,
        Some(other) => {
            return Err(input(format!(
                "outside '{other}': expected anchor, extend or transparent"
            )))
        }
    };
    check_tolerance(tolerance)?;
    let settings = WarpSettings {
        interpolation: interpolation(interp)?,
        antialias,
        tolerance,
        add_alpha: outside == Outside::Transparent,
    };
    let (src, dst) = (points2(src, "src")?, points2(dst, "dst")?);
    let img = image_in(image, "image")?;
    let (w, h) = size_of(&img.image);
    let out = py.allow_threads(|| -> Result<AnyImg, String> {
        let points = ControlPoints::new(&src, &dst, w, h, outside, 3).map_err(|e| e.to_string())?;
        let warp = m.prepare(&points).map_err(|e| e.to_string())?;
        Ok(with_img!(&img.image, i => warp.warp_image(i, &settings).image))
    });
    image_out(py, out.map_err(input)?, img.flat)
}

/// Deforms image by moving a polygon cage: cage[k, 2] the vertices of a simple polygon in
/// order, moved[k, 2] the same vertices moved. coords: "mvc" (mean value coordinates) or
/// "green" (Green coordinates, inside the cage only). outside: "extend" (mvc's default),
/// "transparent" (green's default; adds alpha) or "keep" (the warped inside drawn over the
/// original). As `morphkit warp --cage … --to-cage …`.
#[pyfunction]
#[pyo3(signature = (image, cage, moved, coords = "mvc", outside = None, interp = "bilinear", antialias = false, tolerance = 0.05))]
#[allow(clippy::too_many_arguments)]
fn cage_warp<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    cage: &Bound<'py, PyAny>,
    moved: &Bound<'py, PyAny>,
    coords: &str,
    outside: Option<&str>,
    interp: &str,
    antialias: bool,
    tolerance: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let green = match coords {
        "mvc" => false,
        "green" => true,
        other => return Err(input(format!("coords '{other}': expected mvc or green"))),
    };
    let outside = match outside {
        None if green => CageOutside::Transparent,
        None => CageOutside::Extend,
        Some("extend") if !green => CageOutside::Extend,
        Some("extend") => {
            return Err(input(
                "outside 'extend': Green coordinates are defined only inside the cage; use transparent or keep, or coords='mvc'",
            ))
        }
        Some("transparent") => CageOutside::Transparent,
        Some("keep") => CageOutside::Keep,
        Some(other) => {
            return Err(input(format!(
                "outside '{other}': expected extend (mvc only), transparent or keep"
            )))
        }
    };
    check_tolerance(tolerance)?;
    let settings = WarpSettings {
        interpolation: interpolation(interp)?,
        antialias,
        tolerance,
        add_alpha: true,
    };
    let rest = Cage2 {
        vertices: points2(cage, "cage")?,
    };
    let moved = points2(moved, "moved")?;
    let img = image_in(image, "image")?;
    let (w, h) = size_of(&img.image);
    let out = py.allow_threads(|| -> Result<AnyImg, String> {
        let c: Box<dyn Coordinates2> = if green {
            Box::new(Green2::new(&rest).map_err(|e| format!("cage: {e}"))?)
        } else {
            Box::new(MeanValue2::new(&rest).map_err(|e| format!("cage: {e}"))?)
        };
        let warp = CageWarp::new(c.as_ref(), &moved, w, h, outside, tolerance)
            .map_err(|e| e.to_string())?;
        Ok(with_img!(&img.image, i => warp.warp_image(i, &settings).image))
    });
    image_out(py, out.map_err(input)?, img.flat)
}

// ---------------------------------------------------------------------------------------
// Morphs and averages.

fn same_images(a: InImage, b: InImage) -> PyResult<(AnyImg, AnyImg, bool)> {
    match (&a.image, &b.image) {
        (AnyImg::U8(_), AnyImg::U8(_))
        | (AnyImg::U16(_), AnyImg::U16(_))
        | (AnyImg::F32(_), AnyImg::F32(_)) => Ok((a.image, b.image, a.flat)),
        _ => Err(input(
            "a and b have different dtypes; expected the same (uint8, uint16 or float32)",
        )),
    }
}

fn morph_one(
    a: &AnyImg,
    b: &AnyImg,
    pa: &[Point2],
    pb: &[Point2],
    t: f64,
    m: Method,
    settings: &WarpSettings,
) -> Result<AnyImg, String> {
    use morphkit::morph::morph_frame;
    let e = |e: morphkit::morph::MorphError| e.to_string();
    Ok(match (a, b) {
        (AnyImg::U8(x), AnyImg::U8(y)) => {
            AnyImg::U8(morph_frame(x, y, pa, pb, t, m, settings).map_err(e)?)
        }
        (AnyImg::U16(x), AnyImg::U16(y)) => {
            AnyImg::U16(morph_frame(x, y, pa, pb, t, m, settings).map_err(e)?)
        }
        (AnyImg::F32(x), AnyImg::F32(y)) => {
            AnyImg::F32(morph_frame(x, y, pa, pb, t, m, settings).map_err(e)?)
        }
        _ => return Err("a and b have different dtypes".into()),
    })
}

fn morph_points(pa: &[Point2], pb: &[Point2]) -> PyResult<()> {
    if pa.len() != pb.len() {
        return Err(input(format!(
            "pa has {} points but pb has {}; expected the same points in the same order",
            pa.len(),
            pb.len()
        )));
    }
    Ok(())
}

/// The morph frame at time t in [0, 1] between images a and b (same shape and dtype) with
/// corresponding points pa, pb: both warped to (1 − t)·pa + t·pb (the frame anchored) and
/// cross-dissolved. As one frame of `morphkit morph`.
#[pyfunction]
#[pyo3(signature = (a, b, pa, pb, t, method = "affine", interp = "bilinear"))]
#[allow(clippy::too_many_arguments)]
fn morph<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
    pa: &Bound<'py, PyAny>,
    pb: &Bound<'py, PyAny>,
    t: f64,
    method: &str,
    interp: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let m = self::method(method, 0.0)?;
    let settings = WarpSettings {
        interpolation: interpolation(interp)?,
        ..WarpSettings::default()
    };
    let (pa, pb) = (points2(pa, "pa")?, points2(pb, "pb")?);
    morph_points(&pa, &pb)?;
    let (a, b, flat) = same_images(image_in(a, "a")?, image_in(b, "b")?)?;
    let out = py
        .allow_threads(|| morph_one(&a, &b, &pa, &pb, t, m, &settings))
        .map_err(input)?;
    image_out(py, out, flat)
}

/// The frames of a morph, computed one at a time as the iterator advances.
#[pyclass(module = "morphkit")]
struct MorphFrames {
    a: AnyImg,
    b: AnyImg,
    pa: Vec<Point2>,
    pb: Vec<Point2>,
    times: Vec<f64>,
    next: usize,
    method: Method,
    settings: WarpSettings,
    flat: bool,
}

#[pymethods]
impl MorphFrames {
    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __len__(&self) -> usize {
        self.times.len()
    }

    fn __next__<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(&t) = self.times.get(self.next) else {
            return Ok(None);
        };
        self.next += 1;
        let (a, b, pa, pb, m, s) = (
            &self.a,
            &self.b,
            &self.pa,
            &self.pb,
            self.method,
            &self.settings,
        );
        let out = py
            .allow_threads(|| morph_one(a, b, pa, pb, t, m, s))
            .map_err(input)?;
        Ok(Some(image_out(py, out, self.flat)?))
    }
}

/// An iterator over the morph frames at `frames` evenly spaced times from 0 to 1 (or at
/// the given `times`), each computed when it is asked for (`len()` is the frame count).
///
/// >>> for k, frame in enumerate(morphkit.morph_frames(a, b, pa, pb, frames=10)):  # doctest: +SKIP
/// ...     imageio.imwrite(f"frame{k:02}.png", frame)
#[pyfunction]
#[pyo3(signature = (a, b, pa, pb, frames = 30, times = None, method = "affine", interp = "bilinear"))]
#[allow(clippy::too_many_arguments)]
fn morph_frames(
    a: &Bound<'_, PyAny>,
    b: &Bound<'_, PyAny>,
    pa: &Bound<'_, PyAny>,
    pb: &Bound<'_, PyAny>,
    frames: usize,
    times: Option<Vec<f64>>,
    method: &str,
    interp: &str,
) -> PyResult<MorphFrames> {
    let m = self::method(method, 0.0)?;
    let settings = WarpSettings {
        interpolation: interpolation(interp)?,
        ..WarpSettings::default()
    };
    let (pa, pb) = (points2(pa, "pa")?, points2(pb, "pb")?);
    morph_points(&pa, &pb)?;
    let times = times.unwrap_or_else(|| morphkit::morph::frame_times(frames));
    if let Some(t) = times.iter().find(|t| !(0.0..=1.0).contains(*t)) {
        return Err(input(morphkit::morph::MorphError::TimeOutOfRange(*t)));
    }
    let (a, b, flat) = same_images(image_in(a, "a")?, image_in(b, "b")?)?;
    Ok(MorphFrames {
        a,
        b,
        pa,
        pb,
        times,
        next: 0,
        method: m,
        settings,
        flat,
    })
}

/// Warps every image (same shape and dtype) from its points to the mean shape and averages
/// them; returns the average and the mean shape [n, 2]. As `morphkit average`.
#[pyfunction]
#[pyo3(signature = (images, points, method = "affine"))]
fn average<'py>(
    py: Python<'py>,
    images: Vec<Bound<'py, PyAny>>,
    points: Vec<Bound<'py, PyAny>>,
    method: &str,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    use morphkit::morph::average as avg;
    let m = self::method(method, 0.0)?;
    let sets = points
        .iter()
        .enumerate()
        .map(|(k, p)| points2(p, &format!("points[{k}]")))
        .collect::<PyResult<Vec<_>>>()?;
    let imgs = images
        .iter()
        .enumerate()
        .map(|(k, i)| image_in(i, &format!("images[{k}]")))
        .collect::<PyResult<Vec<_>>>()?;
    let flat = imgs.first().is_some_and(|i| i.flat);
    let s = WarpSettings::default();
    macro_rules! all {
        ($v:ident) => {
            imgs.iter()
                .map(|i| match &i.image {
                    AnyImg::$v(x) => Some(x),
                    _ => None,
                })
                .collect::<Option<Vec<_>>>()
        };
    }
    let (u8s, u16s, f32s) = (all!(U8), all!(U16), all!(F32));
    let result = py.allow_threads(|| -> Result<(AnyImg, Vec<Point2>), String> {
        let e = |e: morphkit::morph::AverageError| e.to_string();
        if imgs.is_empty() {
            return Err(e(morphkit::morph::AverageError::Empty));
        }
        Ok(if let Some(v) = &u8s {
            let (i, p) = avg(v, &sets, m, &s).map_err(e)?;
            (AnyImg::U8(i), p)
        } else if let Some(v) = &u16s {
            let (i, p) = avg(v, &sets, m, &s).map_err(e)?;
            (AnyImg::U16(i), p)
        } else if let Some(v) = &f32s {
            let (i, p) = avg(v, &sets, m, &s).map_err(e)?;
            (AnyImg::F32(i), p)
        } else {
            return Err(
                "the images have different dtypes; expected one (uint8, uint16 or float32)".into(),
            );
        })
    });
    let (img, shape) = result.map_err(input)?;
    Ok((image_out(py, img, flat)?, points_out(py, &shape)?))
}

// ---------------------------------------------------------------------------------------
// Meshes.

/// Reads a mesh file (OBJ, PLY, STL, OFF, glTF/GLB by extension): a dict with "vertices"
/// [n, 3] float64, "triangles" [m, 3] uint32 (polygons fanned), "face_offsets" and
/// "face_indices" (the polygon faces, CSR: face f is face_indices[face_offsets[f]:
/// face_offsets[f+1]]), "colors" [n, 3] float32 or None, "normals" [n, 3] float64 or None
/// (per vertex only).
#[pyfunction]
fn read_mesh<'py>(py: Python<'py>, path: std::path::PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let mesh = py
        .allow_threads(|| morphkit::mesh::read_mesh(&path))
        .map_err(input)?;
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

fn colors_in(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[f32; 3]>> {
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
fn write_mesh(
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

// ---------------------------------------------------------------------------------------
// Free-form deformation.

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
struct Lattice {
    inner: morphkit::ffd::Lattice,
}

#[pymethods]
impl Lattice {
    #[new]
    #[pyo3(signature = (lo, hi, divisions = None, basis = "bernstein", margin = 0.0))]
    fn new(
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
    fn from_json(text: &str, name: &str) -> PyResult<Self> {
        let inner = morphkit::ffd::lattice_file::parse_lattice(text, name).map_err(input)?;
        Ok(Lattice { inner })
    }

    /// The lattice file's JSON text.
    fn to_json(&self) -> String {
        morphkit::ffd::lattice_file::to_json(&self.inner)
    }

    /// 2 or 3.
    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim
    }

    /// "bernstein" or "bspline".
    #[getter]
    fn basis(&self) -> &'static str {
        self.inner.basis.name()
    }

    /// Divisions per axis (l, m, n); n = 0 in 2D.
    #[getter]
    fn divisions(&self) -> (usize, usize, usize) {
        let d = self.inner.divisions;
        (d[0], d[1], d[2])
    }

    /// The control points [count, dim] at index (i·(m+1) + j)·(n+1) + k (a copy).
    #[getter]
    fn control_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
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
    fn move_points(&self, selection: &str, by: Vec<f64>) -> PyResult<Lattice> {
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
    fn drag(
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

    fn __repr__(&self) -> String {
        format!(
            "Lattice({}D {}, {} control points)",
            self.inner.dim,
            self.inner.basis.name(),
            self.inner.control_points.len()
        )
    }
}

/// Points [n, dim] (dim 2 or 3) as 3D points (z = 0 in 2D).
fn coords3(obj: &Bound<'_, PyAny>, name: &str, dim: usize) -> PyResult<Vec<[f64; 3]>> {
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
fn ffd<'py>(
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

// ---------------------------------------------------------------------------------------
// Cages.

/// Points bound to a 3D cage: `deform(new_cage_vertices)` moves them with the cage.
#[pyclass(module = "morphkit")]
struct Binding {
    inner: morphkit::cage::binding::Binding,
}

#[pymethods]
impl Binding {
    /// deform(cage_vertices) -> points: the bound points moved by the deformed cage's
    /// vertices [k, 3] (same count and order as the rest cage's).
    fn deform<'py>(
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
    fn coords(&self) -> String {
        self.inner.coordinates.clone()
    }

    /// Number of points bound.
    #[getter]
    fn points(&self) -> usize {
        self.inner.points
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
fn bind(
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

// ---------------------------------------------------------------------------------------
// Rendering.

/// Renders a triangle mesh with per-vertex colours [n, 3] in [0, 1] (albedo 0.8 without)
/// and returns a dict: "image" [h, w, 4] uint8 (RGBA), "color" [h, w, 4] float32 (linear),
/// "depth" [h, w] float32 (view depth, inf where empty), "triangle" [h, w] uint32 (the
/// visible triangle, 4294967295 where empty), "barycentric" [h, w, 3] float32.
///
/// The camera frames the mesh (its bounding box fills `fill` of the image) after rotating
/// it by yaw, pitch, roll (degrees); projection "orthographic" or "perspective" (vertical
/// field of view fov_y_deg). ambient: RGB; lights: a list of (direction, intensity RGB)
/// pairs, direction towards the light in camera coordinates (x right, y up, z towards the
/// viewer). Default illumination: the library's (one light from the camera).
#[pyfunction]
#[pyo3(signature = (vertices, triangles, colors = None, width = 512, height = 512, yaw = 0.0, pitch = 0.0, roll = 0.0, projection = "orthographic", fov_y_deg = 30.0, fill = 0.9, ambient = None, lights = None, background = (0.0, 0.0, 0.0), supersample = 1, shadows = false, cull = true))]
#[allow(clippy::too_many_arguments)]
fn render<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    triangles: &Bound<'py, PyAny>,
    colors: Option<&Bound<'py, PyAny>>,
    width: usize,
    height: usize,
    yaw: f64,
    pitch: f64,
    roll: f64,
    projection: &str,
    fov_y_deg: f64,
    fill: f64,
    ambient: Option<[f32; 3]>,
    lights: Option<Vec<([f64; 3], [f32; 3])>>,
    background: (f32, f32, f32),
    supersample: usize,
    shadows: bool,
    cull: bool,
) -> PyResult<Bound<'py, PyDict>> {
    use morphkit::render::{
        render as draw, Background, Camera, Culling, DirectedLight, Illumination, MeshData, Pose,
        Projection, RenderOptions,
    };
    let pos = rows::<3>(vertices, "vertices")?;
    let tris = self::triangles(triangles, "triangles")?;
    let cols = colors.map(|c| colors_in(c, "colors")).transpose()?;
    let proj = match projection {
        "orthographic" => Projection::Orthographic {
            pixels_per_unit: 1.0,
        },
        "perspective" => Projection::PerspectiveFov { fov_y_deg },
        other => {
            return Err(input(format!(
                "projection '{other}': expected orthographic or perspective"
            )))
        }
    };
    let mut illumination = Illumination::default();
    if let Some(a) = ambient {
        illumination.ambient = a;
    }
    if let Some(l) = lights {
        illumination.lights = l
            .into_iter()
            .map(|(direction, intensity)| DirectedLight {
                direction,
                intensity,
            })
            .collect();
    }
    let options = RenderOptions {
        width,
        height,
        supersample,
        background: Background::Color([background.0, background.1, background.2]),
        culling: if cull {
            Culling::BackFaces
        } else {
            Culling::None
        },
        shadows,
        ..RenderOptions::default()
    };
    let out = py.allow_threads(|| {
        let camera = Camera::framing(
            &pos,
            Pose::from_euler_deg(yaw, pitch, roll),
            proj,
            width,
            height,
            fill,
        );
        let mut mesh = MeshData::new(&pos, &tris);
        if let Some(c) = &cols {
            mesh = mesh.with_colors(c);
        }
        draw(&mesh, &camera, &illumination, &options)
    });
    let r = out.map_err(input)?;
    let (w, h) = (r.buffers.width, r.buffers.height);
    let d = PyDict::new(py);
    d.set_item("image", image_out_t(py, r.image, false)?)?;
    d.set_item(
        "color",
        array_out(py, r.color.into_iter().flatten().collect(), &[h, w, 4])?,
    )?;
    d.set_item("depth", array_out(py, r.buffers.depth, &[h, w])?)?;
    d.set_item("triangle", array_out(py, r.buffers.triangle, &[h, w])?)?;
    d.set_item(
        "barycentric",
        array_out(
            py,
            r.buffers.bary.into_iter().flatten().collect(),
            &[h, w, 3],
        )?,
    )?;
    Ok(d)
}

// ---------------------------------------------------------------------------------------
// Faces.

/// A 3D morphable face model (shape, colour and expression PCAs over one mesh topology).
/// Coefficients are in standard deviations.
#[pyclass(module = "morphkit")]
struct FaceModel {
    inner: morphkit::face::FaceModel,
}

fn coefficients(
    shape: Option<Vec<f64>>,
    color: Option<Vec<f64>>,
    expression: Option<Vec<f64>>,
) -> morphkit::face::Coefficients {
    morphkit::face::Coefficients {
        shape: shape.unwrap_or_default(),
        color: color.unwrap_or_default(),
        expression: expression.unwrap_or_default(),
    }
}

fn coefficients_out<'py>(
    py: Python<'py>,
    c: &morphkit::face::Coefficients,
    d: &Bound<'py, PyDict>,
) -> PyResult<()> {
    d.set_item("shape", array_out(py, c.shape.clone(), &[c.shape.len()])?)?;
    d.set_item("color", array_out(py, c.color.clone(), &[c.color.len()])?)?;
    d.set_item(
        "expression",
        array_out(py, c.expression.clone(), &[c.expression.len()])?,
    )?;
    Ok(())
}

fn face_mesh(
    model: &morphkit::face::FaceModel,
    vertices: &Bound<'_, PyAny>,
    colors: Option<&Bound<'_, PyAny>>,
) -> PyResult<morphkit::mesh::Mesh> {
    let mut m =
        morphkit::mesh::Mesh::from_triangles(rows::<3>(vertices, "vertices")?, &model.triangles);
    if let Some(c) = colors {
        m.colors = colors_in(c, "colors")?;
    }
    Ok(m)
}

#[pymethods]
impl FaceModel {
    /// FaceModel.load(path): a model file (.safetensors, as `morphkit face build` writes).
    #[staticmethod]
    fn load(py: Python<'_>, path: std::path::PathBuf) -> PyResult<FaceModel> {
        let inner = py
            .allow_threads(|| morphkit::face::model_file::read_model(&path))
            .map_err(input)?;
        Ok(FaceModel { inner })
    }

    #[getter]
    fn num_vertices(&self) -> usize {
        self.inner.num_vertices()
    }

    /// (shape, colour, expression) component counts.
    #[getter]
    fn num_components(&self) -> (usize, usize, usize) {
        (
            self.inner.shape.num_components(),
            self.inner.color.num_components(),
            self.inner.expression.num_components(),
        )
    }

    /// The triangles [m, 3] of every face.
    #[getter]
    fn triangles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        triangles_out(py, &self.inner.triangles)
    }

    /// The landmark vertex ids.
    #[getter]
    fn landmarks(&self) -> Vec<u32> {
        self.inner.landmarks.clone()
    }

    /// The length unit of the shapes ("cm" for the synthetic faces).
    #[getter]
    fn units(&self) -> String {
        self.inner.units.clone()
    }

    /// sample(seed=0, sigma=1.0) -> dict: random coefficients αᵢ, βᵢ, γᵢ ~ N(0, sigma²)
    /// ("shape", "color", "expression" arrays), reproducible from the seed.
    #[pyo3(signature = (seed = 0, sigma = 1.0))]
    fn sample<'py>(&self, py: Python<'py>, seed: u64, sigma: f64) -> PyResult<Bound<'py, PyDict>> {
        let c = self.inner.sample(seed, sigma);
        let d = PyDict::new(py);
        coefficients_out(py, &c, &d)?;
        Ok(d)
    }

    /// instance(shape=None, color=None, expression=None) -> (vertices, colors): the face for
    /// the coefficients (missing ones are 0): vertices [n, 3] in model units, colours [n, 3]
    /// in [0, 1].
    #[pyo3(signature = (shape = None, color = None, expression = None))]
    fn instance<'py>(
        &self,
        py: Python<'py>,
        shape: Option<Vec<f64>>,
        color: Option<Vec<f64>>,
        expression: Option<Vec<f64>>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let c = coefficients(shape, color, expression);
        let m = py
            .allow_threads(|| self.inner.instance(&c))
            .map_err(input)?;
        let cols: Vec<f64> = m.colors.iter().flatten().map(|&v| f64::from(v)).collect();
        let n = m.colors.len();
        Ok((rows_out(py, &m.positions)?, array_out(py, cols, &[n, 3])?))
    }

    /// project(vertices, colors=None, prior=0.0) -> dict: the coefficients of a registered
    /// face (the model's topology) by least squares with prior weight λ, with
    /// "reconstruction" [n, 3], "rms_distance" and "rms_color".
    #[pyo3(signature = (vertices, colors = None, prior = 0.0))]
    fn project<'py>(
        &self,
        py: Python<'py>,
        vertices: &Bound<'py, PyAny>,
        colors: Option<&Bound<'py, PyAny>>,
        prior: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mesh = face_mesh(&self.inner, vertices, colors)?;
        let p = py
            .allow_threads(|| self.inner.project(&mesh, prior))
            .map_err(input)?;
        let d = PyDict::new(py);
        coefficients_out(py, &p.coefficients, &d)?;
        d.set_item("reconstruction", rows_out(py, &p.reconstruction.positions)?)?;
        d.set_item("rms_distance", p.rms_distance)?;
        d.set_item("rms_color", p.rms_color)?;
        Ok(d)
    }
}

/// The direction of an attribute (one label per face) in the model: faces is a list of
/// vertex arrays [n, 3] (or (vertices, colors) pairs) registered to the model. Returns
/// "shape" ΔS and "color" ΔT per label unit, "shape_coefficients", "color_coefficients",
/// "expression_coefficients", "label_mean", "label_std", "faces". As
/// `morphkit face attribute`.
#[pyfunction]
#[pyo3(signature = (model, faces, labels, attribute = "attribute"))]
fn attribute_direction<'py>(
    py: Python<'py>,
    model: &FaceModel,
    faces: &Bound<'py, PyList>,
    labels: Vec<f64>,
    attribute: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let meshes = faces
        .iter()
        .map(|f| match f.extract::<(Bound<PyAny>, Bound<PyAny>)>() {
            Ok((v, c)) => face_mesh(&model.inner, &v, Some(&c)),
            Err(_) => face_mesh(&model.inner, &f, None),
        })
        .collect::<PyResult<Vec<_>>>()?;
    let a = py
        .allow_threads(|| {
            morphkit::face::attributes::attribute_direction(
                &model.inner,
                &meshes,
                &labels,
                attribute,
            )
        })
        .map_err(input)?;
    let d = PyDict::new(py);
    let vec = |v: &Vec<f64>| array_out(py, v.clone(), &[v.len()]);
    d.set_item("attribute", &a.attribute)?;
    d.set_item("shape", vec(&a.shape)?)?;
    d.set_item("color", vec(&a.color)?)?;
    d.set_item("shape_coefficients", vec(&a.shape_coefficients)?)?;
    d.set_item("color_coefficients", vec(&a.color_coefficients)?)?;
    d.set_item("expression_coefficients", vec(&a.expression_coefficients)?)?;
    d.set_item("label_mean", a.label_mean)?;
    d.set_item("label_std", a.label_std)?;
    d.set_item("faces", a.faces)?;
    Ok(d)
}

/// An 8-bit image for the landmark networks and the fit (uint8 only: they see photos).
fn photo_in(obj: &Bound<'_, PyAny>) -> PyResult<morphkit::raster::AnyImage> {
    match image_in(obj, "image")?.image {
        AnyImg::U8(i) => Ok(morphkit::raster::AnyImage::U8(i)),
        AnyImg::U16(i) => Ok(morphkit::raster::AnyImage::U16(i)),
        AnyImg::F32(_) => Err(input("image: float32; expected uint8 or uint16")),
    }
}

/// The faces in a photo (uint8/uint16, [h, w] or [h, w, c]) found by MediaPipe's face
/// detector and 468-point face mesh (run by tract; the networks are built in, nothing is
/// downloaded), largest first: dicts with "points" [468, 2] (pixels), "z" [468], "score",
/// "presence" and "bbox" (x0, y0, x1, y1). An empty list when there is no face.
#[pyfunction]
fn landmarks<'py>(py: Python<'py>, image: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyList>> {
    let img = photo_in(image)?;
    let faces = py
        .allow_threads(|| morphkit::landmarks::face_landmarks(&img))
        .map_err(input)?;
    let out = PyList::empty(py);
    for f in faces {
        let d = PyDict::new(py);
        d.set_item("points", points_out(py, &f.points)?)?;
        d.set_item("z", array_out(py, f.z.clone(), &[f.z.len()])?)?;
        d.set_item("score", f.score)?;
        d.set_item("presence", f.presence)?;
        d.set_item("bbox", f.bbox.to_vec())?;
        out.append(d)?;
    }
    Ok(out)
}

/// Fits the face model to a photo: landmarks [468, 2] (MediaPipe) or [68, 2] (ibug) in
/// pixels, found automatically (the largest face) when None; stage "landmarks" (camera and
/// shape from the landmarks, then the light) or "full" (then analysis by synthesis on the
/// photo, `iterations` steps, each reported to progress(1)). Returns a dict: "shape",
/// "color", "expression" coefficients (σ units); "vertices" (the fitted face [n, 3] in model
/// units); "landmark_rms_px", "photometric_rms"; "camera" (a dict: "rotation" [3, 3],
/// "translation" [3], "model" "orthographic" with "scale" px per model unit, or
/// "perspective" with "focal_px" and "principal"; "euler_deg" yaw, pitch, roll; "matrix"
/// the 3 × 4 projection to pixels); "illumination" (a dict: "ambient" RGB, "lights" a list
/// of {"direction", "intensity"}, "contrast", "gains", "offsets"); "landmark_vertices" (the
/// model vertex of each landmark at the end); "texture" [n, 3] float32 (colours read from
/// the photo, illumination divided out; model colours where hidden) and
/// "texture_from_photo" [n] (the weight of the photo in each); with texture_map_size,
/// "texture_map" [size, size, 3] float32 over the model's texture coordinates; "stages" (a
/// list of {"name", "iterations", "seconds", "losses"}). As `morphkit face fit`.
#[pyfunction]
#[pyo3(signature = (model, image, landmarks = None, stage = "full", iterations = None, prior = None, progress = None, texture_map_size = None))]
#[allow(clippy::too_many_arguments)]
fn fit<'py>(
    py: Python<'py>,
    model: &FaceModel,
    image: &Bound<'py, PyAny>,
    landmarks: Option<&Bound<'py, PyAny>>,
    stage: &str,
    iterations: Option<usize>,
    prior: Option<f64>,
    progress: Option<Py<PyAny>>,
    texture_map_size: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    use morphkit::face::fit::{
        fit_face_with_progress, FitInput, FitOptions, ImageFitOptions, LandmarkMap, Photo,
    };
    let img = photo_in(image)?;
    let given = landmarks.map(|l| points2(l, "landmarks")).transpose()?;
    let mut options = FitOptions {
        texture_map: texture_map_size,
        ..FitOptions::default()
    };
    match stage {
        "full" => {
            let mut o = ImageFitOptions::default();
            if let Some(n) = iterations {
                o.iterations = n;
            }
            if let Some(p) = prior {
                o.prior = p;
                o.color_prior = p;
            }
            options.image = Some(o);
        }
        "landmarks" => {
            options.image = None;
            if let Some(n) = iterations {
                options.landmarks.rounds = n;
            }
        }
        other => {
            return Err(input(format!(
                "stage '{other}': expected full or landmarks"
            )))
        }
    }
    if let Some(p) = prior {
        options.landmarks.prior = p;
        options.light.prior = p;
    }
    let cb = Callback::new(progress);
    let m = &model.inner;
    let result = py.allow_threads(|| -> Result<_, String> {
        let points = match given {
            Some(p) => p,
            None => {
                morphkit::landmarks::shared()
                    .and_then(|l| l.largest_face(&img))
                    .map_err(|e| format!("landmarks of the image: {e}"))?
                    .points
            }
        };
        let map = LandmarkMap::for_count(points.len()).ok_or_else(|| {
            format!(
                "{} landmarks; expected 468 (mediapipe468) or 68 (ibug68)",
                points.len()
            )
        })?;
        let correspondences = map.resolve(m, points.len()).map_err(|e| e.to_string())?;
        let photo = Photo::from_image(&img);
        let input = FitInput {
            photo: &photo,
            points: &points,
            correspondences: &correspondences,
        };
        let fit = fit_face_with_progress(m, &[input], &options, &|n| cb.add(n))
            .map_err(|e| e.to_string())?;
        let mesh = m.instance(&fit.coefficients).map_err(|e| e.to_string())?;
        Ok((fit, mesh))
    });
    cb.finish()?;
    let (fit, mesh) = result.map_err(input)?;
    let d = PyDict::new(py);
    coefficients_out(py, &fit.coefficients, &d)?;
    let v = &fit.views[0];
    d.set_item("landmark_rms_px", v.landmark_error.rms_px)?;
    d.set_item("photometric_rms", v.photometric_rms)?;
    d.set_item("vertices", rows_out(py, &mesh.positions)?)?;
    d.set_item("camera", camera_out(py, &v.camera)?)?;
    d.set_item("illumination", illumination_out(py, &v.illumination)?)?;
    d.set_item(
        "landmark_vertices",
        array_out(
            py,
            v.landmark_vertices.clone(),
            &[v.landmark_vertices.len()],
        )?,
    )?;
    let colors = &fit.texture.colors;
    d.set_item(
        "texture",
        array_out(
            py,
            colors.iter().flatten().copied().collect(),
            &[colors.len(), 3],
        )?,
    )?;
    let from = &fit.texture.from_photo;
    d.set_item(
        "texture_from_photo",
        array_out(py, from.clone(), &[from.len()])?,
    )?;
    if let Some(map) = &fit.texture_map {
        d.set_item(
            "texture_map",
            array_out(
                py,
                map.rgb.iter().flatten().copied().collect(),
                &[map.size, map.size, 3],
            )?,
        )?;
    }
    let stages = PyList::empty(py);
    for st in &fit.stages {
        let sd = PyDict::new(py);
        sd.set_item("name", st.name)?;
        sd.set_item("iterations", st.iterations)?;
        sd.set_item("seconds", st.seconds)?;
        sd.set_item("losses", st.losses.clone())?;
        stages.append(sd)?;
    }
    d.set_item("stages", stages)?;
    Ok(d)
}

/// A fitted camera as a dict (see `fit`).
fn camera_out<'py>(
    py: Python<'py>,
    c: &morphkit::face::fit::FitCamera,
) -> PyResult<Bound<'py, PyDict>> {
    use morphkit::face::fit::CameraModel;
    let d = PyDict::new(py);
    d.set_item("rotation", rows_out(py, &c.rotation)?)?;
    d.set_item("translation", c.translation.to_vec())?;
    match c.model {
        CameraModel::Orthographic { scale } => {
            d.set_item("model", "orthographic")?;
            d.set_item("scale", scale)?;
        }
        CameraModel::Perspective {
            focal_px,
            principal,
        } => {
            d.set_item("model", "perspective")?;
            d.set_item("focal_px", focal_px)?;
            d.set_item("principal", principal.to_vec())?;
        }
    }
    d.set_item("euler_deg", c.euler_deg().to_vec())?;
    d.set_item("matrix", rows_out(py, &c.matrix())?)?;
    Ok(d)
}

/// Light and colour parameters as a dict (see `fit`).
fn illumination_out<'py>(
    py: Python<'py>,
    l: &morphkit::render::Illumination,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("ambient", l.ambient.to_vec())?;
    let lights = PyList::empty(py);
    for light in &l.lights {
        let ld = PyDict::new(py);
        ld.set_item("direction", light.direction.to_vec())?;
        ld.set_item("intensity", light.intensity.to_vec())?;
        lights.append(ld)?;
    }
    d.set_item("lights", lights)?;
    d.set_item("contrast", l.contrast)?;
    d.set_item("gains", l.gains.to_vec())?;
    d.set_item("offsets", l.offsets.to_vec())?;
    Ok(d)
}

// ---------------------------------------------------------------------------------------
// Image files.

/// Reads an image file (PNG, JPEG, TIFF, WebP, GIF, BMP, PNM, TGA; 8 or 16 bit) with the
/// library's decoder, as the CLI reads it: [h, w, c] uint8 or uint16 (c = 1 grey, 2 grey +
/// alpha, 3 RGB, 4 RGBA).
#[pyfunction]
fn read_image<'py>(py: Python<'py>, path: std::path::PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let img = py
        .allow_threads(|| morphkit::raster::io::read_image(&path))
        .map_err(input)?;
    match img {
        morphkit::raster::AnyImage::U8(i) => image_out_t(py, i, false),
        morphkit::raster::AnyImage::U16(i) => image_out_t(py, i, false),
    }
}

/// Writes a uint8 or uint16 image ([h, w] or [h, w, c]) in the format of the path's
/// extension, with the library's encoder (as the CLI writes it).
#[pyfunction]
fn write_image(py: Python<'_>, path: std::path::PathBuf, image: &Bound<'_, PyAny>) -> PyResult<()> {
    let img = photo_in(image)?;
    py.allow_threads(|| -> Result<(), String> {
        let bytes = morphkit::raster::io::encode_image(&img, &path).map_err(|e| e.to_string())?;
        std::fs::write(&path, bytes).map_err(|e| format!("cannot write '{}': {e}", path.display()))
    })
    .map_err(input)
}

// ---------------------------------------------------------------------------------------
// Batch jobs.

fn job_dict<'py>(py: Python<'py>, j: &morphkit::batch::Job) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("line", j.line)?;
    d.set_item("image", &j.image)?;
    d.set_item("from", &j.from)?;
    d.set_item("to", &j.to)?;
    d.set_item("output", &j.output)?;
    d.set_item("method", j.method.name())?;
    Ok(d)
}

/// The jobs of a batch manifest (JSON lines, as `morphkit batch` reads it; relative paths
/// resolved against the manifest's folder), in line order: dicts with "line", "image",
/// "from", "to", "output", "method" — or, for a line that is not a valid job, "line" and
/// "error" (the message). Relative outputs go to output_dir when given (as
/// `morphkit batch --output-dir`). Plain dicts: they pickle, for Dask or multiprocessing.
#[pyfunction]
#[pyo3(signature = (path, output_dir = None))]
fn read_manifest<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    output_dir: Option<std::path::PathBuf>,
) -> PyResult<Bound<'py, PyList>> {
    let jobs = morphkit::batch::read_manifest(&path, output_dir.as_deref()).map_err(input)?;
    let out = PyList::empty(py);
    for j in jobs {
        match j {
            Ok(j) => out.append(job_dict(py, &j)?)?,
            Err(e) => {
                let d = PyDict::new(py);
                d.set_item("line", e.line)?;
                d.set_item("error", e.to_string())?;
                out.append(d)?;
            }
        }
    }
    Ok(out)
}

/// Runs one job dict of read_manifest: "skipped" if its output exists, else warps the
/// image and writes the output atomically, "done". Bad input raises InputError with the
/// message `morphkit batch` reports ("MANIFEST line N: …").
#[pyfunction]
#[pyo3(signature = (job, manifest = "manifest"))]
fn run_job(py: Python<'_>, job: &Bound<'_, PyDict>, manifest: &str) -> PyResult<&'static str> {
    let get = |k: &str| -> PyResult<Bound<PyAny>> {
        job.get_item(k)?
            .ok_or_else(|| input(format!("job: \"{k}\" is missing")))
    };
    if let Some(e) = job.get_item("error")? {
        return Err(input(e.extract::<String>()?));
    }
    let method_name: String = get("method")?.extract()?;
    let j = morphkit::batch::Job {
        line: get("line")?.extract()?,
        image: get("image")?.extract()?,
        from: get("from")?.extract()?,
        to: get("to")?.extract()?,
        output: get("output")?.extract()?,
        method: self::method(&method_name, 0.0)?,
    };
    let r = py
        .allow_threads(|| morphkit::batch::run_job(&j, manifest))
        .map_err(input)?;
    Ok(match r {
        morphkit::batch::Outcome::Done => "done",
        morphkit::batch::Outcome::Skipped => "skipped",
    })
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(triangulate, m)?)?;
    m.add_function(wrap_pyfunction!(quality, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(warp, m)?)?;
    m.add_function(wrap_pyfunction!(cage_warp, m)?)?;
    m.add_function(wrap_pyfunction!(morph, m)?)?;
    m.add_function(wrap_pyfunction!(morph_frames, m)?)?;
    m.add_function(wrap_pyfunction!(average, m)?)?;
    m.add_function(wrap_pyfunction!(read_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(write_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(ffd, m)?)?;
    m.add_function(wrap_pyfunction!(bind, m)?)?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(attribute_direction, m)?)?;
    m.add_function(wrap_pyfunction!(landmarks, m)?)?;
    m.add_function(wrap_pyfunction!(fit, m)?)?;
    m.add_function(wrap_pyfunction!(read_image, m)?)?;
    m.add_function(wrap_pyfunction!(write_image, m)?)?;
    m.add_function(wrap_pyfunction!(read_manifest, m)?)?;
    m.add_function(wrap_pyfunction!(run_job, m)?)?;
    m.add_class::<Lattice>()?;
    m.add_class::<Binding>()?;
    m.add_class::<FaceModel>()?;
    m.add_class::<MorphFrames>()?;
    Ok(())
}
