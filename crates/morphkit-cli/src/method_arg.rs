//! The image-warp arguments shared by subcommands: `--method` of `warp`, `morph` and
//! `average` (the names of [`morphkit::warp::Method`], with their help texts), `--interp`
//! of `warp` and `ffd apply`, and `--fit` of `morph` and `average`.

use clap::builder::{PossibleValue, PossibleValuesParser};
use clap::ValueEnum;
use morphkit::raster::Interpolation;
use morphkit::warp::Method;

/// Accepts the names of [`Method::from_name`].
pub fn parser() -> PossibleValuesParser {
    PossibleValuesParser::new([
        PossibleValue::new("affine")
            .help("Piecewise affine over the Delaunay triangulation of the destination points"),
        PossibleValue::new("tps")
            .help("Thin-plate spline (Bookstein 1989): smooth, exact at the control points"),
        PossibleValue::new("mls-affine")
            .help("Moving least squares, affine (Schaefer, McPhail & Warren 2006)"),
        PossibleValue::new("mls-similarity").help("Moving least squares, similarity"),
        PossibleValue::new("mls-rigid").help("Moving least squares, as-rigid-as-possible"),
    ])
}

/// The method named `name` (default affine; the parser admits only valid names), with the
/// spline's smoothing λ.
pub fn method(name: Option<&str>, regularization: f64) -> Method {
    name.and_then(|n| Method::from_name(n, regularization))
        .unwrap_or_default()
}

/// `--interp`: how the input is sampled.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Interp {
    Nearest,
    Bilinear,
    Bicubic,
}

impl Interp {
    /// The library's interpolation.
    pub fn interpolation(self) -> Interpolation {
        match self {
            Interp::Nearest => Interpolation::Nearest,
            Interp::Bilinear => Interpolation::Bilinear,
            Interp::Bicubic => Interpolation::Bicubic,
        }
    }
}

/// `--fit`: how `--size` treats an image of another aspect ratio.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FitArg {
    /// Scale each axis on its own (distorts).
    Stretch,
    /// Scale by the larger factor and crop the centre.
    Cover,
    /// Scale by the smaller factor and centre on a transparent (black) canvas.
    Contain,
}

impl FitArg {
    /// The library's fit.
    pub fn fit(self) -> morphkit::morph::fit::Fit {
        use morphkit::morph::fit::Fit;
        match self {
            FitArg::Stretch => Fit::Stretch,
            FitArg::Cover => Fit::Cover,
            FitArg::Contain => Fit::Contain,
        }
    }
}
