//! Morphing two images with corresponding points, and averaging many.
//!
//! | file | what it computes |
//! |---|---|
//! | [`frame`] | one morph frame: interpolate the point sets, warp both images to them, cross-dissolve |
//! | [`fit`] | bringing an image of another aspect ratio to a size: stretch, cover (crop the centre), contain |
//! | [`sequence`] | the frames at a list of times, one at a time to a sink; bringing two images to one size |
//! | [`align`] | a similarity putting a face's eyes at fixed positions of the output, before a morph or an average |
//! | [`average`] | the mean shape of many point sets, every image warped to it, averaged |

pub mod align;
pub mod average;
pub mod fit;
pub mod frame;
pub mod sequence;

pub use average::{average, average_any, mean_shape, AverageError};
pub use frame::{dissolve, intermediate_points, morph_frame, warp_to, MorphError};
pub use sequence::{frame_times, sequence, to_size};
