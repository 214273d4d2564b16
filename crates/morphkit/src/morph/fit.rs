//! Bringing an image of another aspect ratio to a size, before a morph or an average:
//! [`Fit::Stretch`] scales each axis on its own (faces get wider or taller), [`Fit::Cover`]
//! scales both by the larger factor and crops the centre (nothing is distorted, the edges of
//! the longer side are cut), [`Fit::Contain`] scales both by the smaller factor and centres
//! the image on a canvas of zeros (transparent with alpha, black without), so nothing is cut.
//! The points move with the pixels in every case.
//!
//! ```
//! use morphkit::geom::Point2;
//! use morphkit::morph::fit::{to_size_fit, Fit};
//! use morphkit::raster::{AnyImage, Image};
//! let wide = AnyImage::U8(Image::new(40, 20, 3));
//! let centre = [Point2::new(19.5, 9.5)];
//! for fit in [Fit::Stretch, Fit::Cover, Fit::Contain] {
//!     let (img, p) = to_size_fit(&wide, &centre, (20, 20), fit);
//!     assert_eq!(img.size(), (20, 20));
//!     assert!((p[0].x - 9.5).abs() < 1e-9 && (p[0].y - 9.5).abs() < 1e-9);
//! }
//! ```

use super::sequence::to_size;
use crate::geom::Point2;
use crate::raster::{AnyImage, Image, Sample};

/// How an image is brought to a size of another aspect ratio (module docs). Default: cover.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Fit {
    /// Each axis scaled to the size on its own.
    Stretch,
    /// Scaled by the larger factor, the centre cropped.
    #[default]
    Cover,
    /// Scaled by the smaller factor, centred on a canvas of zeros.
    Contain,
}

/// `img` and its `points` brought to `size` = (width, height) by `fit` (module docs).
pub fn to_size_fit(
    img: &AnyImage,
    points: &[Point2],
    size: (usize, usize),
    fit: Fit,
) -> (AnyImage, Vec<Point2>) {
    let (w, h) = img.size();
    let (sx, sy) = (size.0 as f64 / w as f64, size.1 as f64 / h as f64);
    let s = match fit {
        Fit::Stretch => return to_size(img, points, size),
        Fit::Cover => sx.max(sy),
        Fit::Contain => sx.min(sy),
    };
    // The scaled size, within one pixel of the target along the axis that decides.
    let scaled = (
        ((w as f64 * s).round() as usize).max(1),
        ((h as f64 * s).round() as usize).max(1),
    );
    let (resized, moved) = to_size(img, points, scaled);
    // Where the scaled image's top-left corner goes on the canvas (negative: cropped).
    let offset = (
        (size.0 as isize - scaled.0 as isize) / 2,
        (size.1 as isize - scaled.1 as isize) / 2,
    );
    let placed = crate::map_image!(&resized, i => place(i, size, offset));
    let moved = moved
        .iter()
        .map(|p| Point2::new(p.x + offset.0 as f64, p.y + offset.1 as f64))
        .collect();
    (placed, moved)
}

/// `img` on a canvas of zeros of `size`, its top-left corner at `offset` (either sign).
fn place<T: Sample>(img: &Image<T>, size: (usize, usize), offset: (isize, isize)) -> Image<T> {
    let c = img.channels;
    let mut out = Image::new(size.0, size.1, c);
    // The columns of the canvas the image covers, and the first of them in the image.
    let x0 = offset.0.max(0) as usize;
    let x1 = (offset.0 + img.width as isize).clamp(0, size.0 as isize) as usize;
    if x1 <= x0 {
        return out;
    }
    let src_x = (x0 as isize - offset.0) as usize;
    for y in 0..size.1 {
        let sy = y as isize - offset.1;
        if sy < 0 || sy >= img.height as isize {
            continue;
        }
        let from = &img.row(sy as usize)[src_x * c..(src_x + x1 - x0) * c];
        out.data[(y * size.0 + x0) * c..(y * size.0 + x1) * c].copy_from_slice(from);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cover_crops_the_centre_and_contain_pads_it() {
        // 4 × 2, one value per column.
        let img = AnyImage::U8(Image {
            width: 4,
            height: 2,
            channels: 1,
            data: vec![10, 20, 30, 40, 10, 20, 30, 40],
        });
        let (AnyImage::U8(cover), _) = to_size_fit(&img, &[], (2, 2), Fit::Cover) else {
            panic!()
        };
        assert_eq!(cover.data, [20, 30, 20, 30]);
        let (AnyImage::U8(contain), p) =
            to_size_fit(&img, &[Point2::new(0.0, 0.0)], (4, 4), Fit::Contain)
        else {
            panic!()
        };
        assert_eq!(
            contain.data,
            [0, 0, 0, 0, 10, 20, 30, 40, 10, 20, 30, 40, 0, 0, 0, 0]
        );
        assert_eq!(p, [Point2::new(0.0, 1.0)]);
        let (AnyImage::U8(stretch), _) = to_size_fit(&img, &[], (2, 2), Fit::Stretch) else {
            panic!()
        };
        assert_eq!((stretch.width, stretch.height), (2, 2));
        assert_ne!(stretch.data, cover.data);
    }
}
