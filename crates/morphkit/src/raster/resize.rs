//! Resizing an image, e.g. to bring two images of a morph to one size.
//!
//! Output pixel (x, y) samples the input at ((x + ½)·w/W − ½, (y + ½)·h/H − ½), so the image
//! frames map onto each other exactly (pixel-centre convention of [`raster`](super)). When an
//! axis shrinks by s > 1, each output pixel averages ⌈s⌉ samples along it (a box filter), so
//! downscaling does not alias.
//!
//! ```
//! use morphkit::raster::{resize::resize, Image, Interpolation};
//! let img = Image::<u8>::new(64, 48, 3);
//! let half = resize(&img, 32, 24, Interpolation::Bilinear);
//! assert_eq!((half.width, half.height), (32, 24));
//! ```

use super::span::{affine_span, supersampled_span, Span};
use super::{Image, ImageView, Interpolation, Sample};
use crate::geom::Point2;
use rayon::prelude::*;

/// `img` resized to `width` × `height`.
pub fn resize<'v, T: Sample>(
    img: impl Into<ImageView<'v, T>>,
    width: usize,
    height: usize,
    interpolation: Interpolation,
) -> Image<T> {
    let img = img.into();
    let mut out = Image::new(width, height, img.channels);
    if width == 0 || height == 0 || img.width == 0 || img.height == 0 {
        return out;
    }
    let (sx, sy) = (
        img.width as f64 / width as f64,
        img.height as f64 / height as f64,
    );
    let k = sx.max(sy).ceil().clamp(1.0, 8.0) as usize;
    let c = img.channels;
    out.data
        .par_chunks_mut(width * c)
        .enumerate()
        .for_each(|(y, row)| {
            let start = [0.5 * sx - 0.5, (y as f64 + 0.5) * sy - 0.5];
            let span = Span {
                out: row,
                out_channels: c,
                start,
                step: [sx, 0.0],
            };
            if k == 1 {
                affine_span(img, span, interpolation);
            } else {
                supersampled_span(img, span, [[sx, 0.0], [0.0, sy]], k, interpolation);
            }
        });
    out
}

/// Points of an image of `from` = (w, h) pixels, moved to where they are after resizing it to
/// `to` = (W, H).
pub fn resize_points(points: &[Point2], from: (usize, usize), to: (usize, usize)) -> Vec<Point2> {
    let (fx, fy) = (to.0 as f64 / from.0 as f64, to.1 as f64 / from.1 as f64);
    points
        .iter()
        .map(|p| Point2::new((p.x + 0.5) * fx - 0.5, (p.y + 0.5) * fy - 0.5))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_output_pixel_samples_the_input_at_its_mapped_centre() {
        // An RGB image enlarged 2× across and 1.5× down: output (x, y) is the input sampled
        // at ((x + ½)·w/W − ½, (y + ½)·h/H − ½), channel by channel.
        let (w, h) = (8, 6);
        let img = Image {
            width: w,
            height: h,
            channels: 3,
            data: (0..w * h * 3).map(|i| (i * 37 % 251) as u8).collect(),
        };
        let (big_w, big_h) = (16, 9);
        let out = resize(&img, big_w, big_h, Interpolation::Bilinear);
        let (sx, sy) = (w as f64 / big_w as f64, h as f64 / big_h as f64);
        let mut value = [0.0f32; 4];
        for y in 0..big_h {
            for x in 0..big_w {
                let at = ((x as f64 + 0.5) * sx - 0.5, (y as f64 + 0.5) * sy - 0.5);
                crate::raster::sample::sample(
                    &img,
                    at.0 as f32,
                    at.1 as f32,
                    Interpolation::Bilinear,
                    &mut value,
                );
                for (c, want) in value[..3].iter().enumerate() {
                    let got = f32::from(out.pixel(x, y)[c]);
                    assert!(
                        (got - want).abs() <= 1.5,
                        "({x}, {y}) channel {c}: {got} vs {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn empty_images_resize_to_black_and_to_empty() {
        for (w, h) in [(0, 5), (5, 0), (0, 0)] {
            let out = resize(&Image::<u8>::new(w, h, 3), 4, 3, Interpolation::Bilinear);
            assert_eq!((out.width, out.height, out.channels), (4, 3, 3));
            assert!(out.data.iter().all(|&v| v == 0), "{w} × {h}");
        }
        for (w, h) in [(0, 3), (4, 0)] {
            let out = resize(&Image::<u8>::new(8, 6, 1), w, h, Interpolation::Bilinear);
            assert_eq!((out.width, out.height, out.data.len()), (w, h, 0));
        }
    }

    #[test]
    fn same_size_is_identity_and_points_follow_the_frame() {
        let mut img = Image::<u8>::new(10, 6, 1);
        img.data
            .iter_mut()
            .enumerate()
            .for_each(|(i, v)| *v = (i * 7) as u8);
        assert_eq!(resize(&img, 10, 6, Interpolation::Bilinear), img);
        let p = resize_points(
            &[Point2::new(-0.5, -0.5), Point2::new(9.5, 5.5)],
            (10, 6),
            (20, 3),
        );
        assert_eq!(p, vec![Point2::new(-0.5, -0.5), Point2::new(19.5, 2.5)]);
        // Halving a one-pixel checkerboard gives mid-grey, not aliasing.
        let mut board = Image::<u8>::new(16, 16, 1);
        board
            .data
            .iter_mut()
            .enumerate()
            .for_each(|(i, v)| *v = if (i % 16 + i / 16) % 2 == 0 { 0 } else { 255 });
        let half = resize(&board, 8, 8, Interpolation::Nearest);
        assert!(
            half.data.iter().all(|&v| (v as i32 - 128).abs() <= 1),
            "{:?}",
            half.data
        );
    }
}
