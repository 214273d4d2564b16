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

/// An owned image of any of the three sample types.
pub(crate) enum AnyImg {
    U8(Image<u8>),
    U16(Image<u16>),
    F32(Image<f32>),
}

/// Evaluates `$body` with `$img` bound to the [`ImageView`] inside an [`AnyView`], wrapping
/// its result in the [`AnyImg`] variant of the same sample type.
macro_rules! with_view {
    ($any:expr, $img:ident => $body:expr) => {
        match $any {
            AnyView::U8($img) => AnyImg::U8($body),
            AnyView::U16($img) => AnyImg::U16($body),
            AnyView::F32($img) => AnyImg::F32($body),
        }
    };
}

pub(crate) struct InImage {
    pub(crate) image: AnyImg,
    pub(crate) flat: bool,
}

/// The pixels of a numpy image: the array itself when it is C-contiguous (read in place,
/// no copy), else a copy in logical (row-major) order (strided views, Fortran order).
///
/// Read in place, the array must not be written by other Python threads during the call
/// (the GIL is released): numpy does not lock it, as for any extension reading its buffer.
enum Pixels<'py, T: Element> {
    InPlace(PyReadonlyArrayDyn<'py, T>),
    Copied(Vec<T>),
}

/// A numpy image of one sample type, with its size.
pub(crate) struct ArrayImage<'py, T: Element> {
    pixels: Pixels<'py, T>,
    width: usize,
    height: usize,
    channels: usize,
}

impl<'py, T: Sample + Element> ArrayImage<'py, T> {
    fn of(a: PyReadonlyArrayDyn<'py, T>, name: &str) -> PyResult<(Self, bool)> {
        let shape = a.shape().to_vec();
        let (height, width, channels, flat) = match shape[..] {
            [h, w] => (h, w, 1, true),
            [h, w, c] if (1..=4).contains(&c) => (h, w, c, false),
            _ => {
                return Err(input(format!(
                    "{name}: shape {shape:?}; expected [height, width] or [height, width, channels] with 1 to 4 channels"
                )))
            }
        };
        if height == 0 || width == 0 {
            return Err(input(format!(
                "{name}: the image is empty ({width} × {height})"
            )));
        }
        let pixels = if a.is_c_contiguous() && a.as_slice().is_ok() {
            Pixels::InPlace(a)
        } else {
            Pixels::Copied(a.as_array().iter().copied().collect())
        };
        let img = ArrayImage {
            pixels,
            width,
            height,
            channels,
        };
        Ok((img, flat))
    }

    fn data(&self) -> &[T] {
        match &self.pixels {
            Pixels::InPlace(a) => a
                .as_slice()
                .expect("C-contiguous: checked in ArrayImage::of"),
            Pixels::Copied(v) => v,
        }
    }

    pub(crate) fn view(&self) -> ImageView<'_, T> {
        ImageView {
            width: self.width,
            height: self.height,
            channels: self.channels,
            data: self.data(),
        }
    }

    /// The pixels in an owned [`Image`]: one copy of an array read in place (into the
    /// library's buffer, on huge pages), none of one already copied.
    fn into_image(self) -> Image<T> {
        let (width, height, channels) = (self.width, self.height, self.channels);
        let data = match self.pixels {
            Pixels::InPlace(a) => morphkit::buffer::copy_of(
                a.as_slice()
                    .expect("C-contiguous: checked in ArrayImage::of"),
            ),
            Pixels::Copied(v) => v,
        };
        Image {
            width,
            height,
            channels,
            data,
        }
    }
}

/// A numpy image of any of the three sample types.
pub(crate) enum AnyArray<'py> {
    U8(ArrayImage<'py, u8>),
    U16(ArrayImage<'py, u16>),
    F32(ArrayImage<'py, f32>),
}

/// The borrowed pixels of an [`AnyArray`]: what a call with the GIL released reads.
#[derive(Clone, Copy)]
pub(crate) enum AnyView<'a> {
    U8(ImageView<'a, u8>),
    U16(ImageView<'a, u16>),
    F32(ImageView<'a, f32>),
}

impl AnyArray<'_> {
    pub(crate) fn view(&self) -> AnyView<'_> {
        match self {
            AnyArray::U8(i) => AnyView::U8(i.view()),
            AnyArray::U16(i) => AnyView::U16(i.view()),
            AnyArray::F32(i) => AnyView::F32(i.view()),
        }
    }

    /// (width, height).
    pub(crate) fn size(&self) -> (usize, usize) {
        match self {
            AnyArray::U8(i) => (i.width, i.height),
            AnyArray::U16(i) => (i.width, i.height),
            AnyArray::F32(i) => (i.width, i.height),
        }
    }
}

/// `obj` as an image read in place where its layout allows, and whether it came as [h, w].
pub(crate) fn array_in<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<(AnyArray<'py>, bool)> {
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<u8>>() {
        let (i, flat) = ArrayImage::of(a, name)?;
        return Ok((AnyArray::U8(i), flat));
    }
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<u16>>() {
        let (i, flat) = ArrayImage::of(a, name)?;
        return Ok((AnyArray::U16(i), flat));
    }
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<f32>>() {
        let (i, flat) = ArrayImage::of(a, name)?;
        return Ok((AnyArray::F32(i), flat));
    }
    let what = obj
        .getattr("dtype")
        .map(|d| d.to_string())
        .unwrap_or_else(|_| obj.get_type().to_string());
    Err(input(format!(
        "{name}: {what}; expected a numpy array of uint8, uint16 or float32"
    )))
}

/// `obj` as an owned image (for calls that keep it beyond this one, e.g. frame iterators).
pub(crate) fn image_in(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<InImage> {
    let (array, flat) = array_in(obj, name)?;
    let image = match array {
        AnyArray::U8(i) => AnyImg::U8(i.into_image()),
        AnyArray::U16(i) => AnyImg::U16(i.into_image()),
        AnyArray::F32(i) => AnyImg::F32(i.into_image()),
    };
    Ok(InImage { image, flat })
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
