//! Morphing two images with corresponding points.
//!
//! | file | what it computes |
//! |---|---|
//! | [`frame`] | one morph frame: interpolate the point sets, warp both images to them, cross-dissolve |

pub mod frame;

pub use frame::{dissolve, intermediate_points, morph_frame, MorphError, WarpMethod};
