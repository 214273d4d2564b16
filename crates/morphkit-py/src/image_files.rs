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

/// Writes an animation frame by frame: path .gif (a 256-colour palette per frame), .mp4
/// (H.264, what browsers play) or .webp (lossy, alpha kept); frames, any iterable of uint8
/// or uint16 images of one size — a list, a generator, or `morph_frames(...)` — each coded
/// as it comes (the file is never held whole); one frame per delay_ms. Written atomically.
/// Returns the number of frames. As `morphkit morph … -o OUT.gif|.mp4|.webp`.
///
/// >>> import numpy as np, morphkit
/// >>> frames = (np.full((48, 64, 3), 40 * k, np.uint8) for k in range(5))
/// >>> morphkit.write_video("/tmp/fade.gif", frames, delay_ms=100)
/// 5
#[pyfunction]
#[pyo3(signature = (path, frames, delay_ms = 40))]
pub(crate) fn write_video(
    py: Python<'_>,
    path: std::path::PathBuf,
    frames: &Bound<'_, PyAny>,
    delay_ms: u32,
) -> PyResult<usize> {
    use morphkit::raster::video::{FrameSink, GifWriter, Mp4Writer, WebpWriter};
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if !["gif", "mp4", "webp"].contains(&ext.as_str()) {
        return Err(input(format!(
            "'{}': expected a .gif, .mp4 or .webp file name",
            path.display()
        )));
    }
    if delay_ms == 0 {
        return Err(input("delay_ms 0: expected at least 1 ms per frame"));
    }
    let shown = path.display().to_string();
    let frames = frames
        .try_iter()
        .map_err(|_| input("frames: expected an iterable of images"))?;
    let mut count = 0;
    morphkit::atomic_write::write_atomic_file(&path, |file| -> PyResult<()> {
        let mut sink: Box<dyn FrameSink + Send + '_> = match ext.as_str() {
            "gif" => Box::new(GifWriter::new(file, delay_ms, &shown)),
            "mp4" => Box::new(Mp4Writer::new(file.get_mut(), delay_ms, &shown)),
            _ => Box::new(WebpWriter::new(file, delay_ms, &shown)),
        };
        for frame in frames {
            let frame = photo_in(&frame?)
                .map_err(|e| input(format!("frames[{count}]: {}", e.value(py))))?;
            py.allow_threads(|| sink.push(frame))
                .map_err(|e| input(format!("frames[{count}]: {e}")))?;
            count += 1;
        }
        if count == 0 {
            return Err(input("frames: none given; expected at least one image"));
        }
        py.allow_threads(|| sink.finish()).map_err(input)?;
        Ok(())
    })
    // A file that cannot be written is bad input here, as for write_image.
    .map_err(|e| {
        if e.is_instance_of::<pyo3::exceptions::PyOSError>(py) {
            input(e.value(py).to_string())
        } else {
            e
        }
    })?;
    Ok(count)
}
