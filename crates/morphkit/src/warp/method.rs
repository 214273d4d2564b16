//! The choice of control-point warp — [`Method`] — and the prepared warp it builds,
//! [`ControlPointWarp`], which implements [`Warp`] like every other image warp.
//!
//! | method | map | exact? | cost after setup |
//! |---|---|---|---|
//! | piecewise affine | affine per Delaunay triangle of the destination points | yes | O(pixels) |
//! | thin-plate spline | Bookstein's spline, smooth, interpolating (or smoothing with λ > 0) | within the tolerance | O(n) per grid point |
//! | moving least squares | Schaefer et al.'s affine, similarity or rigid deformation | within the tolerance | O(n) per grid point |
//!
//! ```
//! use morphkit::warp::{Method, MlsKind};
//! assert_eq!(Method::from_name("mls-rigid", 0.0), Some(Method::MovingLeastSquares(MlsKind::Rigid)));
//! assert_eq!(Method::PiecewiseAffine.name(), "affine");
//! ```

use super::{
    ControlPoints, MlsKind, MovingLeastSquares, Outside, PiecewiseAffine, ThinPlateSpline,
};
use super::{WarpError, WarpWarning};
use crate::raster::image_warp::{Warp, WarpSettings, Warped};
use crate::raster::{ImageView, Sample};

/// Which control-point warp. Default value: piecewise affine.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Method {
    /// The lecture's piecewise affine warp over the Delaunay triangulation of the
    /// destination points (exact; kinks straight lines at triangle edges).
    #[default]
    PiecewiseAffine,
    /// Bookstein's thin-plate spline; `regularization` λ ≥ 0 smooths instead of
    /// interpolating (0: exact at the control points).
    ThinPlateSpline { regularization: f64 },
    /// Moving least squares (Schaefer, McPhail & Warren 2006), weights 1/d².
    MovingLeastSquares(MlsKind),
}

impl Method {
    /// The name on the command line: `affine`, `tps`, `mls-affine`, `mls-similarity`,
    /// `mls-rigid`.
    pub fn name(self) -> &'static str {
        match self {
            Method::PiecewiseAffine => "affine",
            Method::ThinPlateSpline { .. } => "tps",
            Method::MovingLeastSquares(MlsKind::Affine) => "mls-affine",
            Method::MovingLeastSquares(MlsKind::Similarity) => "mls-similarity",
            Method::MovingLeastSquares(MlsKind::Rigid) => "mls-rigid",
        }
    }

    /// The method of a [`name`](Self::name); `regularization` is the spline's λ.
    pub fn from_name(name: &str, regularization: f64) -> Option<Method> {
        Some(match name {
            "affine" => Method::PiecewiseAffine,
            "tps" => Method::ThinPlateSpline { regularization },
            "mls-affine" => Method::MovingLeastSquares(MlsKind::Affine),
            "mls-similarity" => Method::MovingLeastSquares(MlsKind::Similarity),
            "mls-rigid" => Method::MovingLeastSquares(MlsKind::Rigid),
            _ => return None,
        })
    }

    /// What the method does outside the destination points' hull unless told otherwise:
    /// the piecewise affine warp pins the image frame ([`Outside::Anchor`]: it has no map
    /// outside the hull), the smooth warps compute the plain spline or moving least squares
    /// map through the given points over the whole image ([`Outside::Extend`]), as
    /// scikit-image and OpenCV do.
    ///
    /// ```
    /// use morphkit::warp::{Method, Outside};
    /// assert_eq!(Method::PiecewiseAffine.default_outside(), Outside::Anchor);
    /// assert_eq!(Method::ThinPlateSpline { regularization: 0.0 }.default_outside(), Outside::Extend);
    /// ```
    pub fn default_outside(self) -> Outside {
        match self {
            Method::PiecewiseAffine => Outside::Anchor,
            _ => Outside::Extend,
        }
    }

    /// Sets the warp up for these control points.
    pub fn prepare(self, points: &ControlPoints) -> Result<ControlPointWarp, WarpError> {
        Ok(match self {
            Method::PiecewiseAffine => {
                ControlPointWarp::PiecewiseAffine(PiecewiseAffine::new(points.clone())?)
            }
            Method::ThinPlateSpline { regularization } => {
                ControlPointWarp::ThinPlateSpline(ThinPlateSpline::new(points, regularization)?)
            }
            Method::MovingLeastSquares(kind) => {
                ControlPointWarp::MovingLeastSquares(MovingLeastSquares::new(points, kind)?)
            }
        })
    }
}

/// A control-point warp of any [`Method`], prepared once.
#[derive(Clone, Debug)]
pub enum ControlPointWarp {
    PiecewiseAffine(PiecewiseAffine),
    ThinPlateSpline(ThinPlateSpline),
    MovingLeastSquares(MovingLeastSquares),
}

impl ControlPointWarp {
    /// What is worth telling the user: fold-overs (piecewise affine only) and control points
    /// outside the image.
    pub fn warnings<'a>(&'a self, points: &'a ControlPoints) -> &'a [WarpWarning] {
        match self {
            ControlPointWarp::PiecewiseAffine(w) => w.warnings(),
            _ => &points.warnings,
        }
    }
}

impl Warp for ControlPointWarp {
    fn warp_view<T: Sample>(&self, img: ImageView<'_, T>, settings: &WarpSettings) -> Warped<T> {
        match self {
            ControlPointWarp::PiecewiseAffine(w) => w.warp_view(img, settings),
            ControlPointWarp::ThinPlateSpline(w) => w.warp_view(img, settings),
            ControlPointWarp::MovingLeastSquares(w) => w.warp_view(img, settings),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Point2;
    use crate::raster::Image;

    #[test]
    fn names_round_trip_and_every_method_warps() {
        let src = [[10.0, 10.0], [50.0, 12.0], [30.0, 40.0], [20.0, 30.0]].map(Point2::from);
        let dst = [[12.0, 9.0], [48.0, 14.0], [31.0, 38.0], [22.0, 31.0]].map(Point2::from);
        let cp = ControlPoints::new(&src, &dst, 64, 48, Outside::Anchor, 3).unwrap();
        let mut img = Image::<u8>::new(64, 48, 1);
        for (i, v) in img.data.iter_mut().enumerate() {
            *v = (i * 7 % 251) as u8;
        }
        let settings = WarpSettings::default();
        for name in ["affine", "tps", "mls-affine", "mls-similarity", "mls-rigid"] {
            let method = Method::from_name(name, 0.0).unwrap();
            assert_eq!(method.name(), name);
            let warp = method.prepare(&cp).unwrap();
            let out = warp.warp_image(&img, &settings);
            assert_eq!((out.image.width, out.image.height), (64, 48), "{name}");
            assert!(out.max_deviation <= settings.tolerance, "{name}");
            // The content at source point 0 lands at destination point 0 (within 1 level of
            // the interpolated value: both maps are smooth there).
            let want = |p: Point2| {
                let mut v = [0.0f32];
                crate::raster::sample::sample(
                    &img,
                    p.x as f32,
                    p.y as f32,
                    settings.interpolation,
                    &mut v,
                );
                v[0]
            };
            let got = f32::from(out.image.data[9 * 64 + 12]);
            assert!(
                (got - want(src[0])).abs() <= 1.0,
                "{name}: {got} vs {}",
                want(src[0])
            );
        }
        assert_eq!(Method::from_name("bogus", 0.0), None);
    }
}
