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
//!   source, in an MP4 container (`mp4` crate; `moov` after the media data), 8-bit 4:2:0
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

// ---------------------------------------------------------------------------------------
// GIF

/// A GIF palette and the frame's pixels as indices into it.
pub struct Quantised {
    /// Palette colours, RGB, at most 256.
    pub palette: Vec<u8>,
    /// One palette index per pixel.
    pub indices: Vec<u8>,
    /// The index of transparent pixels, if the frame has any.
    pub transparent: Option<u8>,
}

/// The pixels NeuQuant learns a GIF palette from (at most; all of a smaller frame).
const TRAINED: usize = 30_000;

/// Quantises an 8-bit RGBA frame to 256 colours (see the module documentation).
pub fn quantise(rgba: &[u8]) -> Quantised {
    let pixels = rgba.len() / 4;
    let transparent = rgba.chunks_exact(4).any(|p| p[3] < 128);
    // NeuQuant learns on one pixel in `samplefac` (1–30, spread over the image by a prime
    // step); the opaque pixels only, as opaque colours.
    let opaque: std::borrow::Cow<[u8]> = if transparent {
        rgba.chunks_exact(4)
            .filter(|p| p[3] >= 128)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect::<Vec<u8>>()
            .into()
    } else {
        rgba.into()
    };
    let colours = if transparent { 255 } else { 256 };
    let learnt = opaque.len() / 4;
    let mut palette;
    let mut indices = vec![0u8; pixels];
    if learnt == 0 {
        palette = vec![0; 3];
    } else {
        // About TRAINED learning steps: every `stride`-th opaque pixel is offered to NeuQuant,
        // which learns on one in `samplefac` of them.
        let stride = learnt.div_ceil(TRAINED * 30).max(1);
        let offered: Vec<u8>;
        let training: &[u8] = if learnt < 1024 {
            // NeuQuant needs a few hundred pixels to learn from: a tiny frame is repeated.
            offered = opaque.repeat(1024 / learnt + 1);
            &offered
        } else if stride > 1 {
            offered = opaque
                .chunks_exact(4)
                .step_by(stride)
                .flatten()
                .copied()
                .collect();
            &offered
        } else {
            &opaque
        };
        let samplefac = (training.len() / 4 / TRAINED).clamp(1, 30) as i32;
        let nq = color_quant::NeuQuant::new(samplefac, colours, training);
        palette = nq.color_map_rgb();
        // The nearest palette colour of each 6-bit bin, found when first needed.
        const UNKNOWN: u16 = u16::MAX;
        let mut cache = vec![UNKNOWN; 1 << 18];
        for (px, index) in rgba.chunks_exact(4).zip(indices.iter_mut()) {
            if px[3] < 128 {
                continue;
            }
            let bin = (usize::from(px[0] >> 2) << 12)
                | (usize::from(px[1] >> 2) << 6)
                | usize::from(px[2] >> 2);
            let mut found = cache[bin];
            if found == UNKNOWN {
                let centre = |v: u8| (v & !3) | 2;
                found = nq.index_of(&[centre(px[0]), centre(px[1]), centre(px[2]), 255]) as u16;
                cache[bin] = found;
            }
            *index = found as u8;
        }
    }
    let transparent_index = transparent.then(|| {
        let k = palette.len() / 3;
        palette.extend([0, 0, 0]);
        for (px, index) in rgba.chunks_exact(4).zip(indices.iter_mut()) {
            if px[3] < 128 {
                *index = k as u8;
            }
        }
        k as u8
    });
    Quantised {
        palette,
        indices,
        transparent: transparent_index,
    }
}

/// A looping animated GIF, written frame by frame; frames are quantised and LZW-coded in
/// parallel, a batch at a time.
pub struct GifWriter<W: Write> {
    encoder: Option<gif::Encoder<W>>,
    /// Until the first frame gives the size.
    writer: Option<W>,
    delay_cs: u16,
    file: String,
    size: Option<(usize, usize)>,
    held: Vec<AnyImage>,
    written: usize,
    finished: bool,
}

impl<W: Write> GifWriter<W> {
    /// A GIF of `delay_ms` per frame (rounded to 10 ms, at least 10 ms) into `writer`;
    /// `file` names the output in errors.
    pub fn new(writer: W, delay_ms: u32, file: &str) -> Self {
        let delay_cs = (delay_ms.saturating_add(5) / 10).clamp(1, u32::from(u16::MAX)) as u16;
        GifWriter {
            encoder: None,
            writer: Some(writer),
            delay_cs,
            file: file.to_string(),
            size: None,
            held: Vec::new(),
            written: 0,
            finished: false,
        }
    }

    /// Quantises and codes the held frames in parallel, and writes them in order.
    fn flush(&mut self) -> Result<(), ImageIoError> {
        if self.held.is_empty() {
            return Ok(());
        }
        let (w, h) = self.size.expect("a frame was pushed");
        let delay = self.delay_cs;
        let frames: Vec<gif::Frame<'static>> = std::mem::take(&mut self.held)
            .into_par_iter()
            .map(|f| {
                let q = quantise(&rgba8(&f));
                drop(f);
                let mut frame = gif::Frame {
                    width: w as u16,
                    height: h as u16,
                    delay,
                    transparent: q.transparent,
                    dispose: if q.transparent.is_some() {
                        gif::DisposalMethod::Background
                    } else {
                        gif::DisposalMethod::Keep
                    },
                    palette: Some(q.palette),
                    buffer: q.indices.into(),
                    ..gif::Frame::default()
                };
                frame.make_lzw_pre_encoded();
                frame
            })
            .collect();
        let file = &self.file;
        if self.encoder.is_none() {
            let writer = self.writer.take().expect("the writer before the encoder");
            let mut encoder = gif::Encoder::new(writer, w as u16, h as u16, &[])
                .map_err(|e| encode_error(file, e))?;
            encoder
                .set_repeat(gif::Repeat::Infinite)
                .map_err(|e| encode_error(file, e))?;
            self.encoder = Some(encoder);
        }
        let encoder = self.encoder.as_mut().expect("made above");
        for frame in &frames {
            encoder
                .write_lzw_pre_encoded_frame(frame)
                .map_err(|e| encode_error(file, e))?;
            self.written += 1;
        }
        Ok(())
    }

    /// The writer, after [`FrameSink::finish`].
    pub fn into_inner(self) -> Option<W> {
        self.writer
    }
}

impl<W: Write> FrameSink for GifWriter<W> {
    fn push(&mut self, frame: AnyImage) -> Result<usize, ImageIoError> {
        let max = usize::from(u16::MAX);
        check_frame(
            self.finished,
            &mut self.size,
            &frame,
            &self.file,
            max,
            "a GIF",
        )?;
        self.held.push(frame);
        if self.held.len() >= batch_len() {
            self.flush()?;
        }
        Ok(self.written)
    }

    fn finish(&mut self) -> Result<usize, ImageIoError> {
        if self.finished {
            return Ok(self.written);
        }
        self.flush()?;
        self.finished = true;
        let file = self.file.clone();
        let Some(encoder) = self.encoder.take() else {
            return Err(encode_error(&file, "no frames"));
        };
        self.writer = Some(encoder.into_inner().map_err(|e| encode_error(&file, e))?);
        self.writer
            .as_mut()
            .expect("just set")
            .flush()
            .map_err(|e| write_error(&file, e))?;
        Ok(self.written)
    }
}

/// Encodes frames held in memory as a looping animated GIF, `delay_ms` per frame (see
/// [`GifWriter`]).
pub fn encode_gif(frames: &[AnyImage], delay_ms: u32, file: &str) -> Result<Vec<u8>, ImageIoError> {
    let mut gif = GifWriter::new(Vec::new(), delay_ms, file);
    for f in frames {
        gif.push(f.clone())?;
    }
    gif.finish()?;
    Ok(gif.into_inner().expect("finished"))
}

// ---------------------------------------------------------------------------------------
// MP4 (H.264)

/// An H.264 video in an MP4 file, written frame by frame (see the module documentation).
pub struct Mp4Writer<W: Write + Seek> {
    /// Until the first frame gives the size and the parameter sets.
    writer: Option<W>,
    mp4: Option<mp4::Mp4Writer<W>>,
    encoder: Option<openh264::encoder::Encoder>,
    delay_ms: u32,
    file: String,
    size: Option<(usize, usize)>,
    written: usize,
    finished: bool,
}

impl<W: Write + Seek> Mp4Writer<W> {
    /// A video of one frame per `delay_ms` (at least 1) into `writer`; `file` names the
    /// output in errors.
    pub fn new(writer: W, delay_ms: u32, file: &str) -> Self {
        Mp4Writer {
            writer: Some(writer),
            mp4: None,
            encoder: None,
            delay_ms: delay_ms.max(1),
            file: file.to_string(),
            size: None,
            written: 0,
            finished: false,
        }
    }

    /// The writer, after [`FrameSink::finish`].
    pub fn into_inner(self) -> Option<W> {
        self.writer
    }

    /// The even size the video has for frames of `(w, h)`.
    pub fn video_size((w, h): (usize, usize)) -> (usize, usize) {
        (w + w % 2, h + h % 2)
    }

    fn start(&mut self, (w, h): (usize, usize)) -> Result<(), ImageIoError> {
        use openh264::encoder::{
            BitRate, Encoder, EncoderConfig, FrameRate, IntraFramePeriod, RateControlMode,
            UsageType, VuiConfig,
        };
        let fps = 1000.0 / self.delay_ms as f32;
        // About 0.2 bits per pixel per frame (at least 1 Mbit/s): close to the frames.
        let bps = (w as f64 * h as f64 * f64::from(fps) * 0.2).clamp(1e6, 400e6) as u32;
        let config = EncoderConfig::new()
            .usage_type(UsageType::CameraVideoRealTime)
            .rate_control_mode(RateControlMode::Quality)
            .bitrate(BitRate::from_bps(bps))
            .max_frame_rate(FrameRate::from_hz(fps))
            .skip_frames(false)
            .intra_frame_period(IntraFramePeriod::from_num_frames(
                (2.0 * fps).round().max(1.0) as u32,
            ))
            .vui(VuiConfig::bt601());
        let encoder = Encoder::with_api_config(openh264::OpenH264API::from_source(), config)
            .map_err(|e| encode_error(&self.file, e))?;
        self.encoder = Some(encoder);
        Ok(())
    }

    /// The frame as I420 (yuv420p) of the even video size: alpha over black, the last
    /// column and row repeated to an even size.
    fn yuv(frame: &AnyImage) -> openh264::formats::YUVBuffer {
        let (w, h) = frame.size();
        let (vw, vh) = Self::video_size((w, h));
        let rgba = rgba8(frame);
        let mut rgb = vec![0u8; vw * vh * 3];
        rgb.par_chunks_mut(vw * 3).enumerate().for_each(|(y, row)| {
            let src = &rgba[y.min(h - 1) * w * 4..][..w * 4];
            for x in 0..vw {
                let p = &src[x.min(w - 1) * 4..][..4];
                let a = u16::from(p[3]);
                for c in 0..3 {
                    row[x * 3 + c] = ((u16::from(p[c]) * a + 127) / 255) as u8;
                }
            }
        });
        openh264::formats::YUVBuffer::from_rgb8_source(openh264::formats::RgbSliceU8::new(
            &rgb,
            (vw, vh),
        ))
    }
}

/// The NAL units of an Annex B stream (start codes removed).
fn nal_units(stream: &[u8]) -> Vec<&[u8]> {
    let mut starts = Vec::new();
    let mut i = 0;
    while i + 3 <= stream.len() {
        if stream[i] == 0 && stream[i + 1] == 0 && stream[i + 2] == 1 {
            starts.push(i + 3);
            i += 3;
        } else {
            i += 1;
        }
    }
    let mut units = Vec::new();
    for (k, &s) in starts.iter().enumerate() {
        let mut end = starts.get(k + 1).map_or(stream.len(), |&n| n - 3);
        // A 4-byte start code's leading zero, and trailing zeros, belong to no unit.
        while end > s && stream[end - 1] == 0 {
            end -= 1;
        }
        if end > s {
            units.push(&stream[s..end]);
        }
    }
    units
}

impl<W: Write + Seek> FrameSink for Mp4Writer<W> {
    fn push(&mut self, frame: AnyImage) -> Result<usize, ImageIoError> {
        check_frame(
            self.finished,
            &mut self.size,
            &frame,
            &self.file,
            usize::MAX,
            "",
        )?;
        let (vw, vh) = Self::video_size(frame.size());
        if vw > usize::from(u16::MAX) || vh > usize::from(u16::MAX) {
            return Err(encode_error(
                &self.file,
                format!("{vw}x{vh} frames; an MP4 track holds at most 65535x65535 pixels"),
            ));
        }
        if self.encoder.is_none() {
            self.start((vw, vh))?;
        }
        let yuv = Self::yuv(&frame);
        drop(frame);
        let time = self.written as u64 * u64::from(self.delay_ms);
        let file = self.file.clone();
        let encoder = self.encoder.as_mut().expect("started");
        let stream = encoder
            .encode_at(&yuv, openh264::Timestamp::from_millis(time))
            .map_err(|e| encode_error(&file, e))?;
        let idr = stream.frame_type() == openh264::encoder::FrameType::IDR;
        let bytes = stream.to_vec();
        let (mut sps, mut pps) = (None, None);
        let mut sample = Vec::with_capacity(bytes.len());
        for unit in nal_units(&bytes) {
            match unit[0] & 0x1f {
                7 => sps = Some(unit.to_vec()),
                8 => pps = Some(unit.to_vec()),
                _ => {
                    sample.extend((unit.len() as u32).to_be_bytes());
                    sample.extend_from_slice(unit);
                }
            }
        }
        if sample.is_empty() {
            return Err(encode_error(&file, "the H.264 encoder gave no picture"));
        }
        if self.mp4.is_none() {
            let (Some(sps), Some(pps)) = (sps, pps) else {
                return Err(encode_error(
                    &file,
                    "the H.264 encoder gave no parameter sets",
                ));
            };
            let config = mp4::Mp4Config {
                major_brand: str::parse("isom").expect("a four-character code"),
                minor_version: 512,
                compatible_brands: ["isom", "iso2", "avc1", "mp41"]
                    .iter()
                    .map(|b| str::parse(b).expect("a four-character code"))
                    .collect(),
                timescale: 1000,
            };
            let writer = self.writer.take().expect("the writer before the muxer");
            let mut mp4 =
                mp4::Mp4Writer::write_start(writer, &config).map_err(|e| encode_error(&file, e))?;
            mp4.add_track(&mp4::TrackConfig {
                track_type: mp4::TrackType::Video,
                timescale: 1000,
                language: "und".to_string(),
                media_conf: mp4::MediaConfig::AvcConfig(mp4::AvcConfig {
                    width: vw as u16,
                    height: vh as u16,
                    seq_param_set: sps,
                    pic_param_set: pps,
                }),
            })
            .map_err(|e| encode_error(&file, e))?;
            self.mp4 = Some(mp4);
        }
        let mp4 = self.mp4.as_mut().expect("started");
        mp4.write_sample(
            1,
            &mp4::Mp4Sample {
                start_time: time,
                duration: self.delay_ms,
                rendering_offset: 0,
                is_sync: idr,
                bytes: bytes::Bytes::from(sample),
            },
        )
        .map_err(|e| encode_error(&file, e))?;
        self.written += 1;
        Ok(self.written)
    }

    fn finish(&mut self) -> Result<usize, ImageIoError> {
        if self.finished {
            return Ok(self.written);
        }
        self.finished = true;
        let file = self.file.clone();
        let Some(mut mp4) = self.mp4.take() else {
            return Err(encode_error(&file, "no frames"));
        };
        mp4.write_end().map_err(|e| encode_error(&file, e))?;
        let mut writer = mp4.into_writer();
        writer.flush().map_err(|e| write_error(&file, e))?;
        self.writer = Some(writer);
        Ok(self.written)
    }
}

// ---------------------------------------------------------------------------------------
// WebP

/// A looping animated WebP, written frame by frame; frames are coded by libwebp in
/// parallel, a batch at a time.
pub struct WebpWriter<W: Write + Seek> {
    writer: W,
    delay_ms: u32,
    file: String,
    size: Option<(usize, usize)>,
    /// Where the RIFF size and the VP8X flags are, once the header is written.
    header_at: Option<u64>,
    alpha: bool,
    held: Vec<AnyImage>,
    written: usize,
    finished: bool,
}

/// Lossy quality of WebP frames (0–100).
const WEBP_QUALITY: f32 = 90.0;

/// One WebP chunk: its four-character code and payload, padded to an even length.
fn chunk(out: &mut Vec<u8>, fourcc: &[u8; 4], payload: &[u8]) {
    out.extend_from_slice(fourcc);
    out.extend((payload.len() as u32).to_le_bytes());
    out.extend_from_slice(payload);
    if payload.len() % 2 == 1 {
        out.push(0);
    }
}

fn u24(v: usize) -> [u8; 3] {
    let b = (v as u32).to_le_bytes();
    [b[0], b[1], b[2]]
}

/// A still WebP of the frame (lossy, alpha kept): the chunks after its RIFF header, without
/// VP8X (ALPH and VP8, or VP8L), and whether it has alpha.
fn webp_frame(frame: &AnyImage, file: &str) -> Result<(Vec<u8>, bool), ImageIoError> {
    let (w, h) = frame.size();
    let alpha = has_transparency(frame);
    let rgba = rgba8(frame);
    let mut out: *mut u8 = std::ptr::null_mut();
    // SAFETY: `rgba` holds w × h RGBA pixels with a stride of 4w bytes; libwebp allocates
    // `out`, of the returned length, freed below by WebPFree.
    let bytes = unsafe {
        let len = if alpha {
            libwebp_sys::WebPEncodeRGBA(
                rgba.as_ptr(),
                w as i32,
                h as i32,
                (w * 4) as i32,
                WEBP_QUALITY,
                &mut out,
            )
        } else {
            let rgb: Vec<u8> = rgba
                .chunks_exact(4)
                .flat_map(|p| [p[0], p[1], p[2]])
                .collect();
            libwebp_sys::WebPEncodeRGB(
                rgb.as_ptr(),
                w as i32,
                h as i32,
                (w * 3) as i32,
                WEBP_QUALITY,
                &mut out,
            )
        };
        if out.is_null() || len == 0 {
            if !out.is_null() {
                libwebp_sys::WebPFree(out.cast());
            }
            return Err(encode_error(file, "libwebp could not code a frame"));
        }
        let copy = std::slice::from_raw_parts(out, len).to_vec();
        libwebp_sys::WebPFree(out.cast());
        copy
    };
    // RIFF, size, WEBP, then chunks.
    let mut chunks = Vec::with_capacity(bytes.len());
    let mut at = 12;
    while at + 8 <= bytes.len() {
        let fourcc = &bytes[at..at + 4];
        let len = u32::from_le_bytes(bytes[at + 4..at + 8].try_into().expect("4 bytes")) as usize;
        let end = (at + 8 + len + len % 2).min(bytes.len());
        if fourcc != b"VP8X" {
            chunks.extend_from_slice(&bytes[at..end]);
        }
        at = end;
    }
    Ok((chunks, alpha))
}

impl<W: Write + Seek> WebpWriter<W> {
    /// An animated WebP of `delay_ms` per frame into `writer`; `file` names the output in
    /// errors.
    pub fn new(writer: W, delay_ms: u32, file: &str) -> Self {
        WebpWriter {
            writer,
            delay_ms: delay_ms.min((1 << 24) - 1),
            file: file.to_string(),
            size: None,
            header_at: None,
            alpha: false,
            held: Vec::new(),
            written: 0,
            finished: false,
        }
    }

    /// The writer, after [`FrameSink::finish`].
    pub fn into_inner(self) -> W {
        self.writer
    }

    fn flush(&mut self) -> Result<(), ImageIoError> {
        if self.held.is_empty() {
            return Ok(());
        }
        let (w, h) = self.size.expect("a frame was pushed");
        let file = self.file.clone();
        let coded: Vec<Result<(Vec<u8>, bool), ImageIoError>> = std::mem::take(&mut self.held)
            .into_par_iter()
            .map(|f| webp_frame(&f, &file))
            .collect();
        let io = |e| write_error(&file, e);
        if self.header_at.is_none() {
            self.header_at = Some(self.writer.stream_position().map_err(io)?);
            let mut head = Vec::new();
            head.extend_from_slice(b"RIFF");
            head.extend(0u32.to_le_bytes()); // patched by finish
            head.extend_from_slice(b"WEBP");
            let mut vp8x = vec![0x02, 0, 0, 0]; // animation; alpha patched by finish
            vp8x.extend(u24(w - 1));
            vp8x.extend(u24(h - 1));
            chunk(&mut head, b"VP8X", &vp8x);
            // Background colour (BGRA) transparent black, loop forever.
            chunk(&mut head, b"ANIM", &[0, 0, 0, 0, 0, 0]);
            self.writer.write_all(&head).map_err(io)?;
        }
        for result in coded {
            let (data, alpha) = result?;
            self.alpha |= alpha;
            let mut anmf = Vec::with_capacity(16 + data.len());
            anmf.extend(u24(0));
            anmf.extend(u24(0));
            anmf.extend(u24(w - 1));
            anmf.extend(u24(h - 1));
            anmf.extend(u24(self.delay_ms as usize));
            anmf.push(0b10); // do not blend, do not dispose
            anmf.extend_from_slice(&data);
            let mut out = Vec::with_capacity(anmf.len() + 9);
            chunk(&mut out, b"ANMF", &anmf);
            self.writer.write_all(&out).map_err(io)?;
            self.written += 1;
        }
        Ok(())
    }
}

impl<W: Write + Seek> FrameSink for WebpWriter<W> {
    fn push(&mut self, frame: AnyImage) -> Result<usize, ImageIoError> {
        check_frame(
            self.finished,
            &mut self.size,
            &frame,
            &self.file,
            16383,
            "a WebP frame",
        )?;
        self.held.push(frame);
        if self.held.len() >= batch_len() {
            self.flush()?;
        }
        Ok(self.written)
    }

    fn finish(&mut self) -> Result<usize, ImageIoError> {
        if self.finished {
            return Ok(self.written);
        }
        self.flush()?;
        self.finished = true;
        let file = self.file.clone();
        let io = |e| write_error(&file, e);
        let Some(start) = self.header_at else {
            return Err(encode_error(&file, "no frames"));
        };
        let end = self.writer.stream_position().map_err(io)?;
        let riff = u32::try_from(end - start - 8)
            .map_err(|_| encode_error(&file, "more than 4 GiB; a WebP file holds at most 4 GiB"))?;
        self.writer.seek(SeekFrom::Start(start + 4)).map_err(io)?;
        self.writer.write_all(&riff.to_le_bytes()).map_err(io)?;
        if self.alpha {
            // The VP8X flags byte: after RIFF, size, WEBP, VP8X and its size.
            self.writer.seek(SeekFrom::Start(start + 20)).map_err(io)?;
            self.writer.write_all(&[0x02 | 0x10]).map_err(io)?;
        }
        self.writer.seek(SeekFrom::Start(end)).map_err(io)?;
        self.writer.flush().map_err(io)?;
        Ok(self.written)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::Image;
    use ::image::AnimationDecoder;

    /// A smooth `w` × `h` frame with `channels` channels, shifted by `k`.
    fn frame(w: usize, h: usize, channels: usize, k: usize) -> AnyImage {
        let mut img = Image::<u8>::new(w, h, channels);
        for y in 0..h {
            for x in 0..w {
                let p = &mut img.data[(y * w + x) * channels..][..channels];
                for (c, v) in p.iter_mut().enumerate() {
                    *v = ((x * 255 / w + y * 3 + c * 60 + k * 20) % 256) as u8;
                }
                if channels == 4 {
                    p[3] = if x < w / 4 { 0 } else { 255 };
                }
            }
        }
        AnyImage::U8(img)
    }

    #[test]
    fn quantised_pixels_are_near_their_colours_and_transparent_ones_transparent() {
        let AnyImage::U8(img) = frame(64, 40, 4, 0) else {
            unreachable!()
        };
        let q = quantise(&img.data);
        let t = q.transparent.expect("a quarter is transparent");
        assert!(q.palette.len() <= 256 * 3);
        let mut worst = 0;
        for (px, &i) in img.data.chunks_exact(4).zip(&q.indices) {
            if px[3] == 0 {
                assert_eq!(i, t);
                continue;
            }
            assert_ne!(i, t);
            let c = &q.palette[usize::from(i) * 3..][..3];
            for k in 0..3 {
                worst = worst.max(px[k].abs_diff(c[k]));
            }
        }
        // 64 + 40 shades per channel in 255 colours: a few grey levels at most.
        assert!(worst <= 12, "worst error {worst}");
    }

    #[test]
    fn a_gif_writer_holds_at_most_a_batch_and_keeps_the_order() {
        let mut gif = GifWriter::new(Vec::new(), 30, "x.gif");
        let n = 3 * batch_len() + 1;
        for k in 0..n {
            let written = gif.push(frame(24, 16, 3, k)).unwrap();
            assert!(written + batch_len() > k, "{written} of {} pushed", k + 1);
        }
        assert_eq!(gif.finish().unwrap(), n);
        assert!(
            gif.push(frame(24, 16, 3, 0)).is_err(),
            "no frame after the end"
        );
        let bytes = gif.into_inner().unwrap();
        let frames = ::image::codecs::gif::GifDecoder::new(std::io::Cursor::new(bytes))
            .unwrap()
            .into_frames()
            .collect_frames()
            .unwrap();
        assert_eq!(frames.len(), n);
        for (k, f) in frames.iter().enumerate() {
            assert_eq!(f.delay().numer_denom_ms(), (30, 1));
            // Each frame is the one pushed k-th: its top-left pixel's shift.
            let want = ((k * 20) % 256) as i32;
            let got = i32::from(f.buffer().get_pixel(0, 0)[0]);
            assert!((want - got).abs() <= 8, "frame {k}: {got}, expected {want}");
        }
    }

    #[test]
    fn frames_of_another_size_are_refused() {
        let mut gif = GifWriter::new(Vec::new(), 30, "x.gif");
        gif.push(frame(24, 16, 3, 0)).unwrap();
        let e = gif.push(frame(24, 17, 3, 0)).unwrap_err().to_string();
        assert!(
            e.contains("x.gif") && e.contains("24x17 after frames of 24x16"),
            "{e}"
        );
        let mut none = Mp4Writer::new(std::io::Cursor::new(Vec::new()), 40, "x.mp4");
        assert!(none.finish().unwrap_err().to_string().contains("no frames"));
    }

    #[test]
    fn webp_container_has_its_sizes_and_alpha_flag() {
        let mut webp = WebpWriter::new(std::io::Cursor::new(Vec::new()), 60, "x.webp");
        for k in 0..3 {
            webp.push(frame(30, 20, 4, k)).unwrap();
        }
        assert_eq!(webp.finish().unwrap(), 3);
        let bytes = webp.into_inner().into_inner();
        assert_eq!(&bytes[..4], b"RIFF");
        assert_eq!(
            u32::from_le_bytes(bytes[4..8].try_into().unwrap()) as usize,
            bytes.len() - 8
        );
        assert_eq!(&bytes[12..16], b"VP8X");
        assert_eq!(bytes[20], 0x12, "animation and alpha");
        let frames = ::image::codecs::webp::WebPDecoder::new(std::io::Cursor::new(bytes))
            .unwrap()
            .into_frames()
            .collect_frames()
            .unwrap();
        assert_eq!(frames.len(), 3);
        let px = frames[1].buffer().get_pixel(0, 0);
        assert_eq!(px[3], 0, "transparent stays transparent");
        assert_eq!(frames[1].buffer().get_pixel(29, 19)[3], 255);
    }

    #[test]
    fn nal_units_are_split_at_start_codes() {
        let stream = [
            0, 0, 0, 1, 0x67, 1, 2, 0, 0, 1, 0x68, 3, 0, 0, 0, 1, 0x65, 0, 4,
        ];
        assert_eq!(
            nal_units(&stream),
            vec![&[0x67, 1, 2][..], &[0x68, 3], &[0x65, 0, 4]]
        );
    }
}
