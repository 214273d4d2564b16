//! The demo's face-morph page: two public-domain portraits (scikit-image's astronaut, Eileen
//! Collins; matplotlib's Grace Hopper), their 468 face landmarks found automatically, and the
//! morph between them with the faces aligned by their eyes.

use anyhow::Result;
use morphkit::landmarks::{self, Scheme};
use morphkit::morph::align::align_to_eyes;
use morphkit::raster::io::decode_image;
use morphkit::raster::resize::resize;
use morphkit::raster::{AnyImage, Image, Interpolation};
use morphkit::warp::Method;

const ASTRONAUT: &[u8] = include_bytes!("../../../morphkit/tests/data/landmarks/astronaut.png");
const HOPPER: &[u8] = include_bytes!("../../../morphkit/tests/data/landmarks/grace_hopper.jpg");

/// The morph's frame size.
const SIZE: (usize, usize) = (320, 384);

/// (the two portraits with their landmarks drawn, side by side; the morph's frames).
pub fn portraits() -> Result<(Image<u8>, Vec<AnyImage>)> {
    let photos = [
        decode_image(ASTRONAUT, "astronaut.png")?,
        decode_image(HOPPER, "grace_hopper.jpg")?,
    ];
    let landmarker = landmarks::shared()?;
    let mut overlays = Vec::new();
    let mut aligned = Vec::new();
    for photo in &photos {
        let face = landmarker.largest_face(photo)?;
        let drawn =
            crate::landmarks::overlay(photo, std::slice::from_ref(&face), Scheme::Mediapipe468);
        let AnyImage::U8(drawn) = drawn else {
            unreachable!("the overlay is 8-bit RGB")
        };
        // Both overlays at the morph's height.
        let h = SIZE.1;
        let w = drawn.width * h / drawn.height;
        overlays.push(resize(&drawn, w, h, Interpolation::Bilinear));
        aligned.push(align_to_eyes(
            photo,
            &face.points,
            face.eye_centres(),
            SIZE,
        )?);
    }
    let frames = super::morph_frames(
        [&aligned[0].0, &aligned[1].0],
        [&aligned[0].1, &aligned[1].1],
        24,
        Method::PiecewiseAffine,
    )?;
    Ok((super::side_by_side(&[&overlays[0], &overlays[1]]), frames))
}
