//! H.264 (OpenH264) in an MP4 file, coded frame by frame (see the [module documentation](super)).

use super::mp4_faststart::faststart;
use super::*;
use std::io::{BufWriter, Read};

/// An H.264 video in an MP4 file, written frame by frame (see the module documentation).
/// The writer is read back at the end, to move the sample tables in front of the media data
/// ([`faststart`]).
pub struct Mp4Writer<W: Read + Write + Seek> {
    /// Until the first frame gives the size and the parameter sets.
    writer: Option<W>,
    mp4: Option<mp4::Mp4Writer<BufWriter<W>>>,
    encoder: Option<openh264::encoder::Encoder>,
    delay_ms: u32,
    file: String,
    size: Option<(usize, usize)>,
    written: usize,
    finished: bool,
}

impl<W: Read + Write + Seek> Mp4Writer<W> {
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
        let mut encoder = Encoder::with_api_config(openh264::OpenH264API::from_source(), config)
            .map_err(|e| encode_error(&self.file, e))?;
        // Quiet before the first frame initialises the encoder: with frame skipping off (a
        // morph must keep every frame), OpenH264 otherwise prints a warning on stderr that
        // the bit rate is not held. The crate sets the same quiet level, but only after that
        // initialisation.
        const ENCODER_OPTION_TRACE_LEVEL: i32 = 25; // codec_app_def.h
        let mut quiet: i32 = 0; // WELS_LOG_QUIET
                                // SAFETY: the encoder exists; the trace level is one of the options OpenH264 takes
                                // before initialisation (welsEncoderExt.cpp, SetOption), read as an int32 from a live
                                // local.
        let status = unsafe {
            encoder
                .raw_api()
                .set_option(ENCODER_OPTION_TRACE_LEVEL, (&raw mut quiet).cast())
        };
        if status != 0 {
            return Err(encode_error(
                &self.file,
                format!("OpenH264 refused the trace level (status {status})"),
            ));
        }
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
pub(super) fn nal_units(stream: &[u8]) -> Vec<&[u8]> {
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

impl<W: Read + Write + Seek> FrameSink for Mp4Writer<W> {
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
                mp4::Mp4Writer::write_start(BufWriter::with_capacity(1 << 20, writer), &config)
                    .map_err(|e| encode_error(&file, e))?;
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
        let mut writer = mp4
            .into_writer()
            .into_inner()
            .map_err(|e| write_error(&file, e.into_error()))?;
        faststart(&mut writer).map_err(|e| write_error(&file, e))?;
        self.writer = Some(writer);
        Ok(self.written)
    }
}
