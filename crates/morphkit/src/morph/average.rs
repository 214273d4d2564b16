//! The average of several images with corresponding points — the classic "average face".
//!
//! # Definition
//! The mean shape is the point-wise mean of the point sets, P̄ = (1/m) Σₖ Pₖ. Every image is
//! warped so that its points land on P̄ (the same warp for all), and the warped images are
//! averaged sample by sample. With m = 2 this is the morph frame at t = ½ (up to rounding: the
//! frame's fused kernel blends before rounding).
//!
//! # Complexity
//! m warps and one accumulation pass per image; memory for one f32 accumulator image.

use super::frame::{warp_to, MorphError};
use crate::geom::Point2;
use crate::raster::{AnyImage, Image, Sample};
use crate::warp::{Method, WarpError, WarpSettings};
use std::borrow::Borrow;

/// Why images cannot be averaged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AverageError {
    #[error("no images to average")]
    Empty,
    #[error("{images} images but {point_sets} point sets; expected one point set per image")]
    CountMismatch { images: usize, point_sets: usize },
    #[error("point set {index} has {len} points, point set 0 has {first}; expected the same points in the same order")]
    PointCount {
        index: usize,
        len: usize,
        first: usize,
    },
    #[error("image {index}: {source}")]
    Image { index: usize, source: MorphError },
    #[error("image {index}: {source}")]
    Warp { index: usize, source: WarpError },
    #[error("the images mix 8-bit and 16-bit; expected one depth")]
    MixedDepths,
}

/// The mean shape of the point sets (all the same length).
pub fn mean_shape(point_sets: &[Vec<Point2>]) -> Vec<Point2> {
    let m = point_sets.len().max(1) as f64;
    let n = point_sets.first().map_or(0, Vec::len);
    (0..n)
        .map(|i| {
            let (sx, sy) = point_sets
                .iter()
                .fold((0.0, 0.0), |(x, y), s| (x + s[i].x, y + s[i].y));
            Point2::new(sx / m, sy / m)
        })
        .collect()
}

/// Warps every image to the mean shape and averages them. Returns the average and the mean
/// shape.
pub fn average<T: Sample, I: Borrow<Image<T>>>(
    images: &[I],
    point_sets: &[Vec<Point2>],
    method: Method,
    settings: &WarpSettings,
) -> Result<(Image<T>, Vec<Point2>), AverageError> {
    let first: &Image<T> = images.first().ok_or(AverageError::Empty)?.borrow();
    if images.len() != point_sets.len() {
        return Err(AverageError::CountMismatch {
            images: images.len(),
            point_sets: point_sets.len(),
        });
    }
    let n = point_sets[0].len();
    if let Some((index, s)) = point_sets.iter().enumerate().find(|(_, s)| s.len() != n) {
        return Err(AverageError::PointCount {
            index,
            len: s.len(),
            first: n,
        });
    }
    let shape = mean_shape(point_sets);
    let mut sum = vec![0.0f32; first.data.len()];
    for (index, (img, pts)) in images.iter().zip(point_sets).enumerate() {
        let img: &Image<T> = img.borrow();
        let err = |source| AverageError::Image { index, source };
        if (img.width, img.height, img.channels) != (first.width, first.height, first.channels) {
            let dims = |i: &Image<T>| (i.width, i.height, i.channels);
            return Err(err(MorphError::DifferentImages {
                a: dims(first),
                b: dims(img),
            }));
        }
        let warped = warp_to(img, pts, &shape, method, settings)
            .map_err(|source| AverageError::Warp { index, source })?;
        sum.iter_mut()
            .zip(&warped.data)
            .for_each(|(s, v)| *s += v.to_f32());
    }
    let m = images.len() as f32;
    let data = sum.into_iter().map(|s| T::from_f32(s / m)).collect();
    Ok((
        Image {
            width: first.width,
            height: first.height,
            channels: first.channels,
            data,
        },
        shape,
    ))
}

/// [`average`] of images of either depth (all the same one, else
/// [`AverageError::MixedDepths`]).
pub fn average_any(
    images: &[AnyImage],
    point_sets: &[Vec<Point2>],
    method: Method,
    settings: &WarpSettings,
) -> Result<(AnyImage, Vec<Point2>), AverageError> {
    let u8s: Option<Vec<&Image<u8>>> = images
        .iter()
        .map(|i| {
            if let AnyImage::U8(x) = i {
                Some(x)
            } else {
                None
            }
        })
        .collect();
    let u16s: Option<Vec<&Image<u16>>> = images
        .iter()
        .map(|i| {
            if let AnyImage::U16(x) = i {
                Some(x)
            } else {
                None
            }
        })
        .collect();
    match (u8s, u16s) {
        (Some(imgs), _) => {
            let (a, s) = average(&imgs, point_sets, method, settings)?;
            Ok((AnyImage::U8(a), s))
        }
        (_, Some(imgs)) => {
            let (a, s) = average(&imgs, point_sets, method, settings)?;
            Ok((AnyImage::U16(a), s))
        }
        _ => Err(AverageError::MixedDepths),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn average_of_identical_shapes_is_the_pixel_mean() {
        let mk = |v: u8| Image::<u8> {
            width: 20,
            height: 10,
            channels: 1,
            data: vec![v; 200],
        };
        let pts = vec![
            Point2::new(3.0, 3.0),
            Point2::new(15.0, 4.0),
            Point2::new(9.0, 8.0),
        ];
        let (avg, shape) = average(
            &[mk(10), mk(20), mk(60)],
            &[pts.clone(), pts.clone(), pts.clone()],
            Method::PiecewiseAffine,
            &WarpSettings::default(),
        )
        .unwrap();
        assert!(avg.data.iter().all(|&v| v == 30));
        assert_eq!(shape, pts);
        let moved: Vec<Point2> = pts.iter().map(|p| Point2::new(p.x + 2.0, p.y)).collect();
        assert_eq!(mean_shape(&[pts.clone(), moved])[0], Point2::new(4.0, 3.0));
        assert!(matches!(
            average::<u8, Image<u8>>(&[], &[], Method::PiecewiseAffine, &WarpSettings::default()),
            Err(AverageError::Empty)
        ));
        assert!(matches!(
            average(
                &[mk(1)],
                &[pts[..2].to_vec(), pts.clone()],
                Method::PiecewiseAffine,
                &WarpSettings::default()
            ),
            Err(AverageError::CountMismatch { .. })
        ));
    }
}
