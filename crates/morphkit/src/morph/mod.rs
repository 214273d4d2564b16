//! Morphing two images with corresponding points, and averaging many.
//!
//! | file | what it computes |
//! |---|---|
//! | [`frame`] | one morph frame: interpolate the point sets, warp both images to them, cross-dissolve |
//! | [`average`] | the mean shape of many point sets, every image warped to it, averaged |

pub mod average;
pub mod frame;

pub use average::{average, mean_shape, AverageError};
pub use frame::{dissolve, intermediate_points, morph_frame, warp_to, MorphError, WarpMethod};
