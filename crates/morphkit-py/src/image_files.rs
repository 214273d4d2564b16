//! Image files in and out.

use super::*;

/// Reads an image file (PNG, JPEG, TIFF, WebP, GIF, BMP, PNM, TGA; 8 or 16 bit) with the
/// library's decoder, as the CLI reads it: [h, w, c] uint8 or uint16 (c = 1 grey, 2 grey +
/// alpha, 3 RGB, 4 RGBA).
#[pyfunction]
pub(crate) fn read_image<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
) -> PyResult<Bound<'py, PyAny>> {
    let img = py
        .allow_threads(|| morphkit::raster::io::read_image(&path))
        .map_err(input)?;
    match img {
        morphkit::raster::AnyImage::U8(i) => image_out_t(py, i, false),
        morphkit::raster::AnyImage::U16(i) => image_out_t(py, i, false),
    }
}

/// Writes a uint8 or uint16 image ([h, w] or [h, w, c]) in the format of the path's
/// extension, with the library's encoder (as the CLI writes it), atomically (a temporary
/// file, then a rename).
#[pyfunction]
pub(crate) fn write_image(
    py: Python<'_>,
    path: std::path::PathBuf,
    image: &Bound<'_, PyAny>,
) -> PyResult<()> {
    let img = photo_in(image)?;
    py.allow_threads(|| -> Result<(), String> {
        let bytes = morphkit::raster::io::encode_image(&img, &path).map_err(|e| e.to_string())?;
        morphkit::atomic_write::write_atomic(&path, &bytes).map_err(|e| e.to_string())
    })
    .map_err(input)
}
