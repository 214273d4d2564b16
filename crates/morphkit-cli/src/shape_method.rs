//! The warp choice shared by `morph` and `average`.

use clap::ValueEnum;
use morphkit::morph::WarpMethod;

/// How images are warped to the shared shape.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ShapeMethod {
    /// Piecewise affine (a morph frame is then one fused pass).
    Affine,
    /// Thin-plate spline (within 0.05 px of the exact spline).
    Tps,
}

impl ShapeMethod {
    pub fn warp_method(self) -> WarpMethod {
        match self {
            ShapeMethod::Affine => WarpMethod::PiecewiseAffine,
            ShapeMethod::Tps => WarpMethod::ThinPlateSpline { tolerance: 0.05 },
        }
    }
}
