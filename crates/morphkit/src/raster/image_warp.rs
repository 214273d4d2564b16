//! The interface every image warp implements: [`Warp`], set up once (from control points, a
//! cage or a lattice) and applied to any number of images, with the per-call
//! [`WarpSettings`] and the [`Warped`] result.
//!
//! The piecewise affine, thin-plate spline and moving least squares warps (the `warp`
//! module) and the cage warp (`cage`) implement it, so a front end (the CLI, a binding, a
//! batch job) warps an image the same way whichever warp it holds, and
//! [`Warp::warp_any`] takes either sample depth of [`AnyImage`].
//!
//! ```
//! use morphkit::geom::Point2;
//! use morphkit::raster::image_warp::{Warp, WarpSettings};
//! use morphkit::raster::{AnyImage, Image};
//! use morphkit::warp::{ControlPoints, Method, Outside};
//! let img = AnyImage::U8(Image::new(64, 48, 3));
//! let src = [Point2::new(20.0, 20.0), Point2::new(40.0, 25.0), Point2::new(30.0, 35.0)];
//! let dst = [Point2::new(22.0, 18.0), Point2::new(40.0, 25.0), Point2::new(31.0, 36.0)];
//! let cp = ControlPoints::new(&src, &dst, 64, 48, Outside::Anchor, 3).unwrap();
//! let warp = Method::ThinPlateSpline { regularization: 0.0 }.prepare(&cp).unwrap();
//! let (out, deviation) = warp.warp_any(&img, &WarpSettings::default());
//! assert_eq!(out.size(), (64, 48));
//! assert!(deviation <= 0.05);
//! ```

use super::{AnyImage, Image, ImageView, Interpolation, Sample};

/// How an image is warped, per call. Default: bilinear, no anti-aliasing, 0.05 px
/// tolerance, no added alpha.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WarpSettings {
    /// How the input is sampled at each source position. Default value: bilinear.
    pub interpolation: Interpolation,
    /// Supersample where the map shrinks the image (largest singular value σ of its local
    /// linear part above 1): ⌈σ⌉² samples over each pixel's footprint, at most 8². Default
    /// value: false (the plain definition: one sample per pixel).
    pub antialias: bool,
    /// For maps evaluated on a refined grid (thin-plate spline, moving least squares, the cage
    /// mesh): the largest allowed distance, in pixels, between the interpolated and the exact
    /// map. Default value: 0.05. Exact warps (piecewise affine) ignore it.
    pub tolerance: f64,
    /// Give an image without alpha an alpha channel: opaque where the warp defines the
    /// output, transparent (0) elsewhere. Default value: false (undefined pixels are 0).
    pub add_alpha: bool,
}

impl Default for WarpSettings {
    fn default() -> Self {
        WarpSettings {
            interpolation: Interpolation::Bilinear,
            antialias: false,
            tolerance: 0.05,
            add_alpha: false,
        }
    }
}

/// A warped image and how close it is to the exact map.
#[derive(Clone, Debug, PartialEq)]
pub struct Warped<T> {
    /// The output: the input's size, its channels (plus alpha with
    /// [`WarpSettings::add_alpha`]).
    pub image: Image<T>,
    /// The largest distance, in pixels, between the map used and the exact one, measured at
    /// the check points of the refined grid (0 for exact warps).
    pub max_deviation: f64,
}

/// An image warp prepared once, applicable to any number of images.
pub trait Warp {
    /// Warps `img` into an image of the same size: what each warp implements.
    fn warp_view<T: Sample>(&self, img: ImageView<'_, T>, settings: &WarpSettings) -> Warped<T>;

    /// [`warp_view`](Self::warp_view) of an [`Image`] or an [`ImageView`].
    fn warp_image<'v, T: Sample>(
        &self,
        img: impl Into<ImageView<'v, T>>,
        settings: &WarpSettings,
    ) -> Warped<T> {
        self.warp_view(img.into(), settings)
    }

    /// [`warp_image`](Self::warp_image) for either sample depth; returns the image and its
    /// [`max_deviation`](Warped::max_deviation).
    fn warp_any(&self, img: &AnyImage, settings: &WarpSettings) -> (AnyImage, f64)
    where
        Self: Sized,
    {
        let deviation;
        let image = crate::map_image!(img, i => {
            let w = self.warp_image(i, settings);
            deviation = w.max_deviation;
            w.image
        });
        (image, deviation)
    }
}
