//! Image buffers, sampling and triangle scan conversion — shared by every image warp and the
//! renderer.
//!
//! | file | what it computes |
//! |---|---|
//! | [`affine_triangles`] | drawing triangles that each carry an affine map onto the source (piecewise affine, cage and morph warps) |
//! | [`refined_grid`] | drawing by any backward map: exact on a refined grid, interpolated within a tolerance (TPS, MLS, FFD warps) |
//! | `bilinear_fixed` | the 8-bit bilinear fast path along affine spans, and the fused morph blend, in fixed point |
//! | `bilinear_avx2` | its AVX2 kernel: corners by gathers |
//! | `bilinear_avx512` | the 8-bit RGB bilinear span kernel with AVX-512: corners by byte permutes, not gathers |
//! | [`digits`] | numbers in a built-in 3 × 5 pixel font, for labelling points in overlays |
//! | [`draw`] | anti-aliased lines for debugging overlays |
//! | [`image_warp`] | [`Warp`](image_warp::Warp): the interface of every image warp, its settings and result |
//! | [`image`] | [`Image`]: an interleaved 8-, 16-bit or float buffer with 1–4 channels; [`ImageView`]: the same, borrowed |
//! | [`image_limits`] | [`ImageLimits`](image_limits::ImageLimits): the largest image decoded, against decompression bombs |
//! | [`io`] | decoding and encoding PNG, JPEG, TIFF, WebP, GIF through the `image` crate |
//! | [`resize`] | resizing with a box filter when shrinking |
//! | [`sample`] | nearest, bilinear and bicubic interpolation, alpha-weighted (premultiplied) |
//! | [`span`] | the inner loop of every warp: sample the input along a run of output pixels |
//! | [`video`] | animations written frame by frame, in bounded memory: GIF (parallel quantisation), H.264 in MP4, animated WebP |
//! | [`triangle_scan`] | which pixel centres a triangle covers: exact fixed-point edge functions with a top-left fill rule |
//!
//! Pixel convention: pixel (i, j) is the unit square centred at (i, j); the image covers
//! [−0.5, w − 0.5] × [−0.5, h − 0.5], y down.

pub mod affine_triangles;
#[cfg(target_arch = "x86_64")]
mod bilinear_avx2;
#[cfg(target_arch = "x86_64")]
pub(crate) mod bilinear_avx512;
mod bilinear_fixed;
pub mod digits;
pub mod draw;
pub mod image;
pub mod image_limits;
pub mod image_warp;
pub mod io;
pub mod refined_grid;
pub mod resize;
pub mod sample;
pub mod span;
pub mod triangle_scan;
pub mod video;

pub use self::image::{AnyImage, Image, ImageView, Sample};
pub use sample::Interpolation;
