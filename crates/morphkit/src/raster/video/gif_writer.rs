//! Animated GIF: one NeuQuant palette per frame, frames quantised and LZW-coded in parallel batches (see the [module documentation](super)).

use super::*;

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
