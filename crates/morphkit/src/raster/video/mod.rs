//! Animations written frame by frame: animated GIF, H.264 in MP4, animated WebP.
//!
//! Every writer is a [`FrameSink`]: frames are pushed one at a time, as they are made, and
//! [`FrameSink::finish`] completes the file. None holds the whole sequence: a writer keeps
//! at most a batch of frames ([`GifWriter`], [`WebpWriter`]: twice the rayon thread count,
//! compressed in parallel and written in order) or none ([`Mp4Writer`]: each frame is coded
//! when it arrives), so memory stays bounded for any number of frames. A writer that fails
//! leaves its output incomplete: write into a temporary file and rename it on success.
//!
//! - **GIF**: each frame gets its own 256-colour palette, learnt by NeuQuant (the
//!   `color_quant` crate, the `image` crate's GIF quantiser) on a sample of about 30 000 of
//!   its pixels spread over the frame; pixels are mapped to the nearest palette colour through a cache of
//!   6-bit-per-channel bins (an error of at most 2 grey levels per channel on top of the
//!   palette's), no dithering. Pixels with alpha < 128 become the transparent index. LZW by
//!   the `gif` crate. At most 65 535 × 65 535 pixels; delays in units of 10 ms.
//! - **MP4**: H.264 (constrained baseline profile) by Cisco's OpenH264, built from its bundled
//!   source, in an MP4 container (`mp4` crate; the `moov` box moved in front of the media data
//!   at the end, [`mp4_faststart`], so browsers start playing at once), 8-bit 4:2:0
//!   (yuv420p, BT.601 limited range): what browsers play. Odd widths or heights are padded to
//!   even by repeating the last column or row; alpha is composited over black. An IDR frame
//!   every 2 seconds. One frame per `delay_ms`, timescale 1 ms.
//! - **WebP**: each frame coded by libwebp (lossy, quality 90, alpha kept), in an animated
//!   WebP container (VP8X, ANIM, one ANMF per frame, looping, no blending): whole frames, no
//!   inter-frame difference coding. Delays are whole milliseconds, at most 2²⁴ − 1.

use super::image::AnyImage;
use super::io::{to_dynamic, ImageIoError};
use rayon::prelude::*;
use std::io::{Seek, SeekFrom, Write};

mod gif_writer;
pub mod mp4_faststart;
mod mp4_writer;
mod webp_writer;

pub use gif_writer::{encode_gif, quantise, GifWriter, Quantised};
pub use mp4_writer::Mp4Writer;
pub use webp_writer::WebpWriter;

/// A destination for the frames of an animation, pushed in order.
pub trait FrameSink {
    /// Adds the next frame. Every frame must have the size of the first. Returns the number
    /// of frames written to the output so far (a writer may hold a few back to compress them
    /// in parallel).
    fn push(&mut self, frame: AnyImage) -> Result<usize, ImageIoError>;
    /// Writes the frames held back and completes the file; returns the number of frames
    /// written. A sink takes no frames after it.
    fn finish(&mut self) -> Result<usize, ImageIoError>;
}

/// The number of frames a batching writer holds before it compresses them in parallel.
fn batch_len() -> usize {
    2 * rayon::current_num_threads().max(1)
}

fn encode_error(file: &str, message: impl std::fmt::Display) -> ImageIoError {
    ImageIoError::Encode {
        file: file.to_string(),
        message: message.to_string(),
    }
}

fn write_error(file: &str, source: std::io::Error) -> ImageIoError {
    encode_error(file, format!("cannot write: {source}"))
}

/// Checks a frame pushed to a sink: not after `finish`, the first frame's size (`size`, set
/// by the first call), and sides of at most `max_side` pixels (what `format` holds).
fn check_frame(
    finished: bool,
    size: &mut Option<(usize, usize)>,
    frame: &AnyImage,
    file: &str,
    max_side: usize,
    format: &str,
) -> Result<(), ImageIoError> {
    if finished {
        return Err(encode_error(file, "a frame after the end"));
    }
    check_size(size, frame, file)?;
    let (w, h) = frame.size();
    if w > max_side || h > max_side {
        return Err(encode_error(
            file,
            format!("{w}x{h} frames; {format} holds at most {max_side}x{max_side} pixels"),
        ));
    }
    Ok(())
}

/// Checks that `frame` has the size of the first frame (`size`, set by the first call).
fn check_size(
    size: &mut Option<(usize, usize)>,
    frame: &AnyImage,
    file: &str,
) -> Result<(), ImageIoError> {
    let got = frame.size();
    match *size {
        None => {
            if got.0 == 0 || got.1 == 0 {
                return Err(encode_error(file, "an empty frame"));
            }
            *size = Some(got);
            Ok(())
        }
        Some(first) if first == got => Ok(()),
        Some((w, h)) => Err(encode_error(
            file,
            format!(
                "a frame of {}x{} after frames of {w}x{h}; expected frames of one size",
                got.0, got.1
            ),
        )),
    }
}

/// The frame as 8-bit RGBA, row by row.
pub fn rgba8(frame: &AnyImage) -> Vec<u8> {
    match frame {
        AnyImage::U8(img) if img.channels == 4 => img.data.clone(),
        AnyImage::U8(img) => {
            let mut out = Vec::with_capacity(img.width * img.height * 4);
            match img.channels {
                1 => img.data.iter().for_each(|&v| out.extend([v, v, v, 255])),
                2 => img
                    .data
                    .chunks_exact(2)
                    .for_each(|p| out.extend([p[0], p[0], p[0], p[1]])),
                _ => img
                    .data
                    .chunks_exact(3)
                    .for_each(|p| out.extend([p[0], p[1], p[2], 255])),
            }
            out
        }
        AnyImage::U16(_) => to_dynamic(frame).into_rgba8().into_raw(),
    }
}

/// True when the frame has an alpha channel with a pixel that is not opaque.
fn has_transparency(frame: &AnyImage) -> bool {
    match frame {
        AnyImage::U8(img) if img.channels % 2 == 0 => {
            let c = img.channels;
            img.data.iter().skip(c - 1).step_by(c).any(|&a| a < 255)
        }
        AnyImage::U16(img) if img.channels % 2 == 0 => {
            let c = img.channels;
            img.data.iter().skip(c - 1).step_by(c).any(|&a| a < 65535)
        }
        _ => false,
    }
}

#[cfg(test)]
mod tests;
