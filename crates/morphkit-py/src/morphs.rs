//! Morphs, morph frames and averages.

use super::*;

pub(crate) fn same_images(a: InImage, b: InImage) -> PyResult<(AnyImg, AnyImg, bool)> {
    match (&a.image, &b.image) {
        (AnyImg::U8(_), AnyImg::U8(_))
        | (AnyImg::U16(_), AnyImg::U16(_))
        | (AnyImg::F32(_), AnyImg::F32(_)) => Ok((a.image, b.image, a.flat)),
        _ => Err(input(
            "a and b have different dtypes; expected the same (uint8, uint16 or float32)",
        )),
    }
}

pub(crate) fn morph_one(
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

pub(crate) fn morph_points(pa: &[Point2], pb: &[Point2]) -> PyResult<()> {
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
/// The arguments `morph` and `morph_frames` share: the method, the settings and the two
/// point sets, checked.
fn morph_args(
    pa: &Bound<'_, PyAny>,
    pb: &Bound<'_, PyAny>,
    method: &str,
    interp: &str,
) -> PyResult<(Method, WarpSettings, Vec<Point2>, Vec<Point2>)> {
    let m = self::method(method, 0.0)?;
    let settings = WarpSettings {
        interpolation: interpolation(interp)?,
        ..WarpSettings::default()
    };
    let (pa, pb) = (points2(pa, "pa")?, points2(pb, "pb")?);
    morph_points(&pa, &pb)?;
    Ok((m, settings, pa, pb))
}

#[pyfunction]
#[pyo3(signature = (a, b, pa, pb, t, method = "affine", interp = "bilinear"))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn morph<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
    pa: &Bound<'py, PyAny>,
    pb: &Bound<'py, PyAny>,
    t: f64,
    method: &str,
    interp: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let (m, settings, pa, pb) = morph_args(pa, pb, method, interp)?;
    let (a, b, flat) = same_images(image_in(a, "a")?, image_in(b, "b")?)?;
    let out = py
        .allow_threads(|| morph_one(&a, &b, &pa, &pb, t, m, &settings))
        .map_err(input)?;
    image_out(py, out, flat)
}

/// The frames of a morph, computed one at a time as the iterator advances.
#[pyclass(module = "morphkit")]
pub(crate) struct MorphFrames {
    pub(crate) a: AnyImg,
    pub(crate) b: AnyImg,
    pub(crate) pa: Vec<Point2>,
    pub(crate) pb: Vec<Point2>,
    pub(crate) times: Vec<f64>,
    pub(crate) next: usize,
    pub(crate) method: Method,
    pub(crate) settings: WarpSettings,
    pub(crate) flat: bool,
}

#[pymethods]
impl MorphFrames {
    pub(crate) fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    pub(crate) fn __len__(&self) -> usize {
        self.times.len()
    }

    pub(crate) fn __next__<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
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
pub(crate) fn morph_frames(
    a: &Bound<'_, PyAny>,
    b: &Bound<'_, PyAny>,
    pa: &Bound<'_, PyAny>,
    pb: &Bound<'_, PyAny>,
    frames: usize,
    times: Option<Vec<f64>>,
    method: &str,
    interp: &str,
) -> PyResult<MorphFrames> {
    let (m, settings, pa, pb) = morph_args(pa, pb, method, interp)?;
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
pub(crate) fn average<'py>(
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
