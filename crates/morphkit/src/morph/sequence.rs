//! A morph sequence: the frames at times t₀ … tₙ₋₁ between images A and B (see
//! [`frame`](super::frame) for one frame), handed one at a time to a sink — a GIF encoder, a
//! folder of PNGs, a video stream — so memory holds one frame, not the sequence.
//!
//! The images and their points are first brought to one size ([`to_size`]: box-filtered
//! when shrinking, points moved with the pixels) and must then agree in size, depth and
//! point count. Frame k costs one morph frame (a fused pass with the piecewise affine warp);
//! frames run one after another, each in parallel inside. [`frame_times`] gives the usual
//! evenly spaced times, 0 and 1 included.
//!
//! ```
//! use morphkit::geom::Point2;
//! use morphkit::morph::{frame_times, sequence};
//! use morphkit::raster::{AnyImage, Image};
//! use morphkit::warp::{Method, WarpSettings};
//! let a = AnyImage::U8(Image::new(32, 32, 3));
//! let b = AnyImage::U8(Image::new(32, 32, 3));
//! let pa = [Point2::new(8.0, 8.0), Point2::new(24.0, 8.0), Point2::new(16.0, 24.0)];
//! let pb = [Point2::new(10.0, 8.0), Point2::new(22.0, 10.0), Point2::new(16.0, 20.0)];
//! let mut frames = Vec::new();
//! let times = frame_times(5);
//! let method = Method::PiecewiseAffine;
//! sequence(&a, &b, &pa, &pb, &times, method, &WarpSettings::default(), &mut |k, frame| {
//!     frames.push((k, frame.size()));
//!     Ok::<(), morphkit::morph::MorphError>(())
//! }, &morphkit::progress::silent).unwrap();
//! assert_eq!(frames.len(), 5);
//! ```

use super::frame::{morph_frame, MorphError};
use crate::geom::Point2;
use crate::progress::Progress;
use crate::raster::resize::{resize, resize_points};
use crate::raster::{AnyImage, Interpolation};
use crate::warp::{Method, WarpSettings};

/// `n` evenly spaced times from 0 to 1, both included (`[0]` for n = 1, none for n = 0).
///
/// ```
/// assert_eq!(morphkit::morph::frame_times(3), vec![0.0, 0.5, 1.0]);
/// ```
pub fn frame_times(n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![0.0],
        _ => (0..n).map(|k| k as f64 / (n - 1) as f64).collect(),
    }
}

/// `img` and its `points` resized to `size` = (width, height) (bilinear, box-filtered when
/// shrinking; the points follow the pixels).
pub fn to_size(img: &AnyImage, points: &[Point2], size: (usize, usize)) -> (AnyImage, Vec<Point2>) {
    let moved = resize_points(points, img.size(), size);
    let resized = crate::map_image!(img, i => resize(i, size.0, size.1, Interpolation::Bilinear));
    (resized, moved)
}

/// Calls `sink(k, frame)` with the morph frame at each time `times[k]`, in order, and
/// `progress(1)` after each; stops at the first error, the sink's or the morph's. Both
/// images must have the same size, depth and channels (else [`MorphError::DifferentImages`]
/// or [`MorphError::DifferentDepths`]); every time must lie in [0, 1].
#[allow(clippy::too_many_arguments)]
pub fn sequence<E: From<MorphError>>(
    a: &AnyImage,
    b: &AnyImage,
    pa: &[Point2],
    pb: &[Point2],
    times: &[f64],
    method: Method,
    settings: &WarpSettings,
    sink: &mut dyn FnMut(usize, AnyImage) -> Result<(), E>,
    progress: &Progress,
) -> Result<(), E> {
    if let Some(&t) = times.iter().find(|t| !(0.0..=1.0).contains(*t)) {
        return Err(MorphError::TimeOutOfRange(t).into());
    }
    for (k, &t) in times.iter().enumerate() {
        let frame = match (a, b) {
            (AnyImage::U8(x), AnyImage::U8(y)) => {
                AnyImage::U8(morph_frame(x, y, pa, pb, t, method, settings)?)
            }
            (AnyImage::U16(x), AnyImage::U16(y)) => {
                AnyImage::U16(morph_frame(x, y, pa, pb, t, method, settings)?)
            }
            _ => return Err(MorphError::DifferentDepths.into()),
        };
        sink(k, frame)?;
        progress(1);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::Image;

    fn ramp(w: usize, h: usize) -> Image<u8> {
        let mut img = Image::new(w, h, 3);
        for (i, v) in img.data.iter_mut().enumerate() {
            *v = (i % 253) as u8;
        }
        img
    }

    #[test]
    fn frames_equal_single_morph_frames_and_progress_counts_them() {
        let (a, b) = (ramp(40, 30), ramp(40, 30));
        let pa = [[8.0, 8.0], [30.0, 7.0], [20.0, 24.0]].map(Point2::from);
        let pb = [[10.0, 9.0], [28.0, 10.0], [19.0, 20.0]].map(Point2::from);
        let times = frame_times(4);
        let settings = WarpSettings::default();
        let method = Method::PiecewiseAffine;
        let done = std::sync::atomic::AtomicUsize::new(0);
        let mut got = Vec::new();
        sequence(
            &AnyImage::U8(a.clone()),
            &AnyImage::U8(b.clone()),
            &pa,
            &pb,
            &times,
            method,
            &settings,
            &mut |k, f| {
                got.push((k, f));
                Ok::<(), MorphError>(())
            },
            &|n| {
                done.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
            },
        )
        .unwrap();
        assert_eq!(done.into_inner(), 4);
        for (k, frame) in got {
            let want = morph_frame(&a, &b, &pa, &pb, times[k], method, &settings).unwrap();
            assert_eq!(frame, AnyImage::U8(want), "frame {k}");
        }
    }

    #[test]
    fn mixed_depths_and_bad_times_are_errors() {
        let pa = [[8.0, 8.0], [30.0, 7.0], [20.0, 24.0]].map(Point2::from);
        let a = AnyImage::U8(ramp(40, 30));
        let b = AnyImage::U16(Image::new(40, 30, 3));
        let mut sink = |_: usize, _: AnyImage| Ok::<(), MorphError>(());
        let run =
            |b: &AnyImage,
             times: &[f64],
             sink: &mut dyn FnMut(usize, AnyImage) -> Result<(), MorphError>| {
                sequence(
                    &a,
                    b,
                    &pa,
                    &pa,
                    times,
                    Method::PiecewiseAffine,
                    &WarpSettings::default(),
                    sink,
                    &crate::progress::silent,
                )
            };
        assert_eq!(run(&b, &[0.5], &mut sink), Err(MorphError::DifferentDepths));
        assert_eq!(
            run(&a, &[0.5, 1.5], &mut sink),
            Err(MorphError::TimeOutOfRange(1.5))
        );
    }

    #[test]
    fn to_size_moves_points_with_the_pixels() {
        let img = AnyImage::U8(ramp(40, 30));
        let (small, pts) = to_size(
            &img,
            &[Point2::new(-0.5, -0.5), Point2::new(39.5, 29.5)],
            (20, 15),
        );
        assert_eq!(small.size(), (20, 15));
        assert_eq!(pts, vec![Point2::new(-0.5, -0.5), Point2::new(19.5, 14.5)]);
    }
}
