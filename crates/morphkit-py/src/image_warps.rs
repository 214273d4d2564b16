//! Control-point and cage warps of images.

use super::*;

pub(crate) fn interpolation(name: &str) -> PyResult<Interpolation> {
    match name {
        "nearest" => Ok(Interpolation::Nearest),
        "bilinear" => Ok(Interpolation::Bilinear),
        "bicubic" => Ok(Interpolation::Bicubic),
        other => Err(input(format!(
            "interp '{other}': expected nearest, bilinear or bicubic"
        ))),
    }
}

pub(crate) fn method(name: &str, regularization: f64) -> PyResult<Method> {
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

pub(crate) fn check_tolerance(tolerance: f64) -> PyResult<()> {
    if tolerance > 0.0 && tolerance.is_finite() {
        Ok(())
    } else {
        Err(input(format!(
            "tolerance {tolerance}: expected a positive number of pixels"
        )))
    }
}

/// The settings of an image warp from the call's arguments, the tolerance checked.
fn settings(
    interp: &str,
    antialias: bool,
    tolerance: f64,
    add_alpha: bool,
) -> PyResult<WarpSettings> {
    check_tolerance(tolerance)?;
    Ok(WarpSettings {
        interpolation: interpolation(interp)?,
        antialias,
        tolerance,
        add_alpha,
    })
}

/// Warps image ([h, w] or [h, w, c], uint8, uint16 or float32) so that the content at each
/// source point src[i] (pixels: x right, y down, the top-left pixel's centre at (0, 0))
/// ends up at dst[i]. Returns an image of the same size and dtype, exactly as
/// `morphkit warp` computes it. A C-contiguous image is read in place with the GIL released
/// (no copy): do not write to it from another thread during the call.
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
pub(crate) fn warp<'py>(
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
    let settings = settings(
        interp,
        antialias,
        tolerance,
        outside == Outside::Transparent,
    )?;
    let (src, dst) = (points2(src, "src")?, points2(dst, "dst")?);
    let (img, flat) = array_in(image, "image")?;
    let ((w, h), view) = (img.size(), img.view());
    let out = py.allow_threads(|| -> Result<AnyImg, String> {
        let points = ControlPoints::new(&src, &dst, w, h, outside, 3).map_err(|e| e.to_string())?;
        let warp = m.prepare(&points).map_err(|e| e.to_string())?;
        Ok(with_view!(view, i => warp.warp_image(i, &settings).image))
    });
    image_out(py, out.map_err(input)?, flat)
}

/// Deforms image by moving a polygon cage: cage[k, 2] the vertices of a simple polygon in
/// order, moved[k, 2] the same vertices moved. coords: "mvc" (mean value coordinates) or
/// "green" (Green coordinates, inside the cage only). outside: "extend" (mvc's default),
/// "transparent" (green's default; adds alpha) or "keep" (the warped inside drawn over the
/// original). As `morphkit warp --cage … --to-cage …`. A C-contiguous image is read in place
/// with the GIL released: do not write to it from another thread during the call.
#[pyfunction]
#[pyo3(signature = (image, cage, moved, coords = "mvc", outside = None, interp = "bilinear", antialias = false, tolerance = 0.05))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn cage_warp<'py>(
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
    let settings = settings(interp, antialias, tolerance, true)?;
    let rest = Cage2 {
        vertices: points2(cage, "cage")?,
    };
    let moved = points2(moved, "moved")?;
    let (img, flat) = array_in(image, "image")?;
    let ((w, h), view) = (img.size(), img.view());
    let out = py.allow_threads(|| -> Result<AnyImg, String> {
        let c: Box<dyn Coordinates2> = if green {
            Box::new(Green2::new(&rest).map_err(|e| format!("cage: {e}"))?)
        } else {
            Box::new(MeanValue2::new(&rest).map_err(|e| format!("cage: {e}"))?)
        };
        let warp = CageWarp::new(c.as_ref(), &moved, w, h, outside, tolerance)
            .map_err(|e| e.to_string())?;
        Ok(with_view!(view, i => warp.warp_image(i, &settings).image))
    });
    image_out(py, out.map_err(input)?, flat)
}
