//! Limits on the images morphkit decodes, against decompression bombs.
//!
//! A small file can claim a huge image: a 583 KB PNG of 100000 × 100000 pixels asks for 30 GB
//! when decoded, and an allocation that size aborts the process. [`ImageLimits`] bounds the
//! pixel count (width × height) and the bytes (of the file, and of the decoded buffer), and
//! [`read_image_within`](super::io::read_image_within) checks them from the file's header,
//! *before* anything of that size is allocated. The defaults ([`ImageLimits::DEFAULT`]) take
//! any photograph or scan in common use (a 16384 × 16384 image fits); a front end can raise
//! them for a job that needs more.

/// The largest image the decoder accepts (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImageLimits {
    /// The most pixels (width × height).
    pub max_pixels: u64,
    /// The most bytes of the file, and of the decoded image (width × height × channels ×
    /// bytes per sample, as the file's header declares them).
    pub max_bytes: u64,
}

impl ImageLimits {
    /// 2²⁸ pixels (268 million: 16384 × 16384) and 2³¹ bytes (2 GiB).
    pub const DEFAULT: ImageLimits = ImageLimits {
        max_pixels: 1 << 28,
        max_bytes: 1 << 31,
    };
}

impl Default for ImageLimits {
    /// [`ImageLimits::DEFAULT`].
    fn default() -> Self {
        ImageLimits::DEFAULT
    }
}
