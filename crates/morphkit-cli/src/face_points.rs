//! Automatic points for `morph` and `average`: the 468 landmarks of the largest face in each
//! image (`morphkit::landmarks`), and optionally the faces aligned by their eyes.

use crate::failure::bad_input;
use anyhow::{Context, Result};
use morphkit::geom::Point2;
use morphkit::landmarks::{self, LandmarkError};
use morphkit::morph::align::align_to_eyes;
use morphkit::raster::AnyImage;
use std::path::Path;

/// An image's points and eye centres: from its largest face when `points` is `None` (the
/// error names the image and `hand`, the flag that gives points by hand), else as given
/// (no eyes then).
pub fn points_of(
    img: &AnyImage,
    path: &Path,
    points: Option<Vec<Point2>>,
    hand: &str,
) -> Result<(Vec<Point2>, Option<[Point2; 2]>)> {
    if let Some(p) = points {
        return Ok((p, None));
    }
    let name = path.display();
    let landmarker = landmarks::shared().context("cannot load the face landmark models")?;
    match landmarker.largest_face(img) {
        Ok(face) => Ok((face.points.clone(), Some(face.eye_centres()))),
        Err(LandmarkError::NoFace) => Err(bad_input(format!(
            "no face found in {name}; give its points by hand with {hand}"
        ))),
        Err(e @ LandmarkError::TooSmall { .. }) => Err(bad_input(format!("{name}: {e}"))),
        Err(e) => Err(anyhow::Error::new(e).context(format!("landmarks of {name}"))),
    }
}

/// `img` and `points` aligned by `eyes` to a `size` output (`--align`); the error says that
/// alignment needs automatic points.
pub fn aligned(
    img: &AnyImage,
    points: &[Point2],
    eyes: Option<[Point2; 2]>,
    path: &Path,
    size: (usize, usize),
) -> Result<(AnyImage, Vec<Point2>)> {
    let eyes = eyes.ok_or_else(|| {
        bad_input(format!(
            "--align places the eyes found by the automatic landmarks; {} has points given by hand (omit them to align)",
            path.display()
        ))
    })?;
    align_to_eyes(img, points, eyes, size).with_context(|| path.display().to_string())
}
