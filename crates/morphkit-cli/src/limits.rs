//! The resource limits of the CLI and their overrides from the environment: the largest input
//! image (against decompression bombs) and the memory a job may plan to use.
//!
//! Every limit is checked before the work starts, so an input or a flag too big for the
//! machine is a clear usage error (exit 2) instead of an abort or a hang:
//! - `MORPHKIT_MAX_IMAGE_PIXELS` (default 2²⁸ = 268 435 456) and `MORPHKIT_MAX_IMAGE_BYTES`
//!   (default 2³¹ = 2 GiB): every input image, from its header
//!   ([`morphkit::raster::image_limits`]);
//! - `MORPHKIT_MAX_MEMORY` (default 2³³ bytes = 8 GiB): the memory a command computes it will
//!   need from its flags (`morph --size/--frames`, `average --size`, `face synth --count`).

use crate::failure::bad_input;
use anyhow::Result;
use morphkit::raster::image_limits::ImageLimits;
use morphkit::raster::io::read_image_within;
use morphkit::raster::AnyImage;
use std::path::Path;

const MAX_PIXELS: &str = "MORPHKIT_MAX_IMAGE_PIXELS";
const MAX_BYTES: &str = "MORPHKIT_MAX_IMAGE_BYTES";
const MAX_MEMORY: &str = "MORPHKIT_MAX_MEMORY";
/// The default of `MORPHKIT_MAX_MEMORY`.
const DEFAULT_MEMORY: u64 = 1 << 33;

/// The value of environment variable `name` as a whole number ≥ 1, or `default` when unset.
fn from_env(name: &str, default: u64) -> Result<u64> {
    match std::env::var(name) {
        Err(std::env::VarError::NotPresent) => Ok(default),
        Ok(text) => text
            .trim()
            .parse::<u64>()
            .ok()
            .filter(|&v| v >= 1)
            .ok_or_else(|| {
                bad_input(format!(
                    "{name}={}: expected a whole number ≥ 1",
                    morphkit::number_text::shorten(&text)
                ))
            }),
        Err(std::env::VarError::NotUnicode(_)) => Err(bad_input(format!(
            "{name}: expected a whole number ≥ 1, not non-UTF-8 text"
        ))),
    }
}

/// The image limits: the defaults, or what the environment sets.
fn image_limits() -> Result<ImageLimits> {
    Ok(ImageLimits {
        max_pixels: from_env(MAX_PIXELS, ImageLimits::DEFAULT.max_pixels)?,
        max_bytes: from_env(MAX_BYTES, ImageLimits::DEFAULT.max_bytes)?,
    })
}

/// Reads an input image within the limits; an image over them is an input error that says
/// how to raise them.
pub fn read_image(path: &Path) -> Result<AnyImage> {
    read_image_within(path, &image_limits()?).map_err(|e| {
        if e.is_over_limit() {
            bad_input(format!(
                "{e} (set {MAX_PIXELS} or {MAX_BYTES} to allow bigger images)"
            ))
        } else {
            e.into()
        }
    })
}

/// Fails with an input error when `what` needs more than the memory budget. `bytes` is
/// computed by the caller from its flags, in u128 so that it cannot overflow.
pub fn check_memory(what: &str, bytes: u128) -> Result<()> {
    let budget = from_env(MAX_MEMORY, DEFAULT_MEMORY)?;
    if bytes <= u128::from(budget) {
        return Ok(());
    }
    Err(bad_input(format!(
        "{what} needs about {}, more than the limit of {} (set {MAX_MEMORY}=BYTES to allow more)",
        human_bytes(bytes),
        human_bytes(u128::from(budget))
    )))
}

/// The bytes of a w × h image with `per_pixel` bytes per pixel, for [`check_memory`].
pub fn image_bytes((w, h): (usize, usize), per_pixel: usize) -> u128 {
    w as u128 * h as u128 * per_pixel as u128
}

/// The threads a parallel job runs on: each holds its own working buffers.
pub fn threads() -> u128 {
    std::thread::available_parallelism().map_or(1, |n| n.get()) as u128
}

/// Bytes in binary units, three significant digits: "30.0 GiB".
fn human_bytes(bytes: u128) -> String {
    const UNITS: [&str; 7] = ["bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{bytes} bytes")
    } else if value >= 1024.0 {
        format!("{value:.3e} {}", UNITS[unit])
    } else {
        format!("{value:.1} {}", UNITS[unit])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_are_shown_in_binary_units() {
        assert_eq!(human_bytes(512), "512 bytes");
        assert_eq!(human_bytes(30_000_000_000), "27.9 GiB");
        assert_eq!(human_bytes(3 << 30), "3.0 GiB");
        assert_eq!(human_bytes(u128::MAX), "2.951e20 EiB");
    }
}
