//! Numpy arrays in and out: points, rows, triangles, images of three sample types.

use super::*;

/// `obj` as a C-ordered float64 numpy array (numpy converts lists, ints, strided views).
pub(crate) fn f64_array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    let np = obj.py().import("numpy")?;
    let arr = np
        .call_method1("ascontiguousarray", (obj, "float64"))
        .map_err(|e| input(format!("{name}: not an array of numbers: {e}")))?;
    arr.extract::<PyReadonlyArrayDyn<f64>>()
        .map_err(|e| input(format!("{name}: {e}")))
}

/// An [n, k] float64 array as rows.
pub(crate) fn rows<const K: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[f64; K]>> {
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
pub(crate) fn points2(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<Point2>> {
    Ok(rows::<2>(obj, name)?
        .into_iter()
        .map(|[x, y]| Point2::new(x, y))
        .collect())
}

/// An [m, 3] array of vertex indices (any integer dtype, checked ≥ 0 and < 2³²).
pub(crate) fn triangles(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[u32; 3]>> {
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
pub(crate) fn array_out<'py, T: Element>(
    py: Python<'py>,
    data: Vec<T>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let flat: Bound<'py, PyArray1<T>> = data.into_pyarray(py);
    Ok(flat.reshape(shape)?.into_any())
}

/// Rows as an [n, K] float64 array.
pub(crate) fn rows_out<'py, const K: usize>(
    py: Python<'py>,
    rows: &[[f64; K]],
) -> PyResult<Bound<'py, PyAny>> {
    array_out(
        py,
        rows.iter().flatten().copied().collect(),
        &[rows.len(), K],
    )
}

pub(crate) fn points_out<'py>(py: Python<'py>, pts: &[Point2]) -> PyResult<Bound<'py, PyAny>> {
    array_out(
        py,
        pts.iter().flat_map(|p| [p.x, p.y]).collect(),
        &[pts.len(), 2],
    )
}

pub(crate) fn triangles_out<'py>(py: Python<'py>, t: &[[u32; 3]]) -> PyResult<Bound<'py, PyAny>> {
    array_out(py, t.iter().flatten().copied().collect(), &[t.len(), 3])
}

/// An image of any of the three sample types, and whether it came as [h, w].
pub(crate) enum AnyImg {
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

pub(crate) struct InImage {
    pub(crate) image: AnyImg,
    pub(crate) flat: bool,
}

pub(crate) fn image_of<T: Sample + Element>(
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

pub(crate) fn image_in(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<InImage> {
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

pub(crate) fn image_out_t<'py, T: Sample + Element>(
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

pub(crate) fn image_out<'py>(
    py: Python<'py>,
    img: AnyImg,
    flat: bool,
) -> PyResult<Bound<'py, PyAny>> {
    match img {
        AnyImg::U8(i) => image_out_t(py, i, flat),
        AnyImg::U16(i) => image_out_t(py, i, flat),
        AnyImg::F32(i) => image_out_t(py, i, flat),
    }
}
