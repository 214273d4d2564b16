//! One frame of a morph between images A and B with corresponding points PA and PB.
//!
//! # Definition
//! At time t ∈ [0, 1] the intermediate points are P(t) = (1 − t)·PA + t·PB. Image A is warped
//! so that its points PA land on P(t), image B so that PB lands on P(t), with the same warp
//! method; the frame is the cross-dissolve (1 − t)·A′ + t·B′. At t = 0 the frame is A, at t = 1
//! it is B. Both images must have the same size and channels.
//!
//! # Complexity
//! With the piecewise affine warp (without anti-aliasing) the frame is one fused pass: P(t)
//! is triangulated once, each triangle scanned once, and both images sampled and blended per
//! span before the single write. With any other [`Method`], two warps and a blend pass.
//!
//! ```
//! use morphkit::geom::Point2;
//! use morphkit::morph::morph_frame;
//! use morphkit::raster::Image;
//! use morphkit::warp::{Method, WarpSettings};
//! let (a, b) = (Image::<u8>::new(32, 32, 3), Image::<u8>::new(32, 32, 3));
//! let pa = [Point2::new(8.0, 8.0), Point2::new(24.0, 8.0), Point2::new(16.0, 24.0)];
//! let pb = [Point2::new(10.0, 8.0), Point2::new(22.0, 10.0), Point2::new(16.0, 20.0)];
//! let mid = morph_frame(&a, &b, &pa, &pb, 0.5, Method::PiecewiseAffine, &WarpSettings::default()).unwrap();
//! assert_eq!((mid.width, mid.height), (32, 32));
//! ```

use crate::geom::Point2;
use crate::raster::{Image, ImageView, Sample};
use crate::warp::{ControlPoints, Method, Outside, PiecewiseAffine, Warp, WarpError, WarpSettings};
use rayon::prelude::*;

/// Why a morph frame cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MorphError {
    #[error("the images differ in size or channels: {}x{} with {} channels and {}x{} with {}; expected the same", a.0, a.1, a.2, b.0, b.1, b.2)]
    DifferentImages {
        a: (usize, usize, usize),
        b: (usize, usize, usize),
    },
    #[error("one image is 8-bit and the other 16-bit; expected the same depth")]
    DifferentDepths,
    #[error("the two eye centres coincide; expected two distinct eyes to align the face")]
    CoincidentEyes,
    #[error("t = {} is outside [0, 1]", crate::number_text::shown_number(*.0))]
    TimeOutOfRange(f64),
    #[error("image {which}: {source}")]
    Warp { which: char, source: WarpError },
}

/// P(t) = (1 − t)·PA + t·PB.
pub fn intermediate_points(pa: &[Point2], pb: &[Point2], t: f64) -> Vec<Point2> {
    pa.iter()
        .zip(pb)
        .map(|(a, b)| Point2::new((1.0 - t) * a.x + t * b.x, (1.0 - t) * a.y + t * b.y))
        .collect()
}

/// The morph frame at time `t` (see the module docs).
pub fn morph_frame<'v, T: Sample>(
    a: impl Into<ImageView<'v, T>>,
    b: impl Into<ImageView<'v, T>>,
    pa: &[Point2],
    pb: &[Point2],
    t: f64,
    method: Method,
    settings: &WarpSettings,
) -> Result<Image<T>, MorphError> {
    let a = a.into();
    let b = b.into();
    let shape = |i: ImageView<T>| (i.width, i.height, i.channels);
    if shape(a) != shape(b) {
        return Err(MorphError::DifferentImages {
            a: shape(a),
            b: shape(b),
        });
    }
    if !(0.0..=1.0).contains(&t) {
        return Err(MorphError::TimeOutOfRange(t));
    }
    let pt = intermediate_points(pa, pb, t);
    if method == Method::PiecewiseAffine && !settings.antialias {
        // Fused: one triangulation of P(t), one scan, both images sampled and blended per span.
        let err_a = |source| MorphError::Warp { which: 'A', source };
        let err_b = |source| MorphError::Warp { which: 'B', source };
        let cp_a =
            ControlPoints::new(pa, &pt, a.width, a.height, Outside::Anchor, 3).map_err(err_a)?;
        let cp_b =
            ControlPoints::new(pb, &pt, b.width, b.height, Outside::Anchor, 3).map_err(err_b)?;
        let warp = PiecewiseAffine::new(cp_a).map_err(err_a)?;
        return Ok(warp.warp_blend(a, b, &cp_b.src, t, settings.interpolation));
    }
    let wa = warp_to(a, pa, &pt, method, settings)
        .map_err(|source| MorphError::Warp { which: 'A', source })?;
    let wb = warp_to(b, pb, &pt, method, settings)
        .map_err(|source| MorphError::Warp { which: 'B', source })?;
    Ok(dissolve(&wa, &wb, t))
}

/// Warps `img` so that its points `from` move to `to` (frame anchors fixed), by `method`.
pub fn warp_to<'v, T: Sample>(
    img: impl Into<ImageView<'v, T>>,
    from: &[Point2],
    to: &[Point2],
    method: Method,
    settings: &WarpSettings,
) -> Result<Image<T>, WarpError> {
    let img = img.into();
    let cp = ControlPoints::new(from, to, img.width, img.height, Outside::Anchor, 3)?;
    Ok(method.prepare(&cp)?.warp_image(img, settings).image)
}

/// (1 − t)·A + t·B, per sample.
pub fn dissolve<'v, T: Sample>(
    a: impl Into<ImageView<'v, T>>,
    b: impl Into<ImageView<'v, T>>,
    t: f64,
) -> Image<T> {
    let a = a.into();
    let b = b.into();
    let t = t as f32;
    let data = a
        .data
        .par_iter()
        .zip(b.data)
        .map(|(x, y)| T::from_f32((1.0 - t) * x.to_f32() + t * y.to_f32()))
        .collect();
    Image {
        width: a.width,
        height: a.height,
        channels: a.channels,
        data,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(value: u8) -> Image<u8> {
        let mut i = Image::<u8>::new(40, 30, 3);
        i.data
            .iter_mut()
            .enumerate()
            .for_each(|(k, v)| *v = value.wrapping_add((k % 97) as u8));
        i
    }

    #[test]
    fn ends_are_the_inputs_and_the_middle_is_a_blend() {
        let (a, b) = (image(0), image(100));
        let pa = [
            Point2::new(10.0, 10.0),
            Point2::new(30.0, 10.0),
            Point2::new(20.0, 25.0),
        ];
        let pb = [
            Point2::new(12.0, 9.0),
            Point2::new(28.0, 12.0),
            Point2::new(21.0, 22.0),
        ];
        for method in [
            Method::PiecewiseAffine,
            Method::ThinPlateSpline {
                regularization: 0.0,
            },
        ] {
            assert_eq!(
                morph_frame(&a, &b, &pa, &pb, 0.0, method, &WarpSettings::default()).unwrap(),
                a
            );
            assert_eq!(
                morph_frame(&a, &b, &pa, &pb, 1.0, method, &WarpSettings::default()).unwrap(),
                b
            );
        }
        // The fused piecewise affine frame equals two warps and a dissolve (to ±1 level).
        let pt = intermediate_points(&pa, &pb, 0.3);
        let separate = dissolve(
            &warp_to(
                &a,
                &pa,
                &pt,
                Method::PiecewiseAffine,
                &WarpSettings::default(),
            )
            .unwrap(),
            &warp_to(
                &b,
                &pb,
                &pt,
                Method::PiecewiseAffine,
                &WarpSettings::default(),
            )
            .unwrap(),
            0.3,
        );
        let fused = morph_frame(
            &a,
            &b,
            &pa,
            &pb,
            0.3,
            Method::PiecewiseAffine,
            &WarpSettings::default(),
        )
        .unwrap();
        assert!(fused
            .data
            .iter()
            .zip(&separate.data)
            .all(|(x, y)| x.abs_diff(*y) <= 1));
        // With no motion the middle frame is the plain dissolve.
        let mid = morph_frame(
            &a,
            &b,
            &pa,
            &pa,
            0.5,
            Method::PiecewiseAffine,
            &WarpSettings::default(),
        )
        .unwrap();
        assert_eq!(mid, dissolve(&a, &b, 0.5));
        assert!(matches!(
            morph_frame(
                &a,
                &Image::<u8>::new(10, 10, 3),
                &pa,
                &pb,
                0.5,
                Method::PiecewiseAffine,
                &WarpSettings::default()
            ),
            Err(MorphError::DifferentImages { .. })
        ));
        assert!(matches!(
            morph_frame(
                &a,
                &b,
                &pa,
                &pb,
                1.5,
                Method::PiecewiseAffine,
                &WarpSettings::default()
            ),
            Err(MorphError::TimeOutOfRange(_))
        ));
    }
}
