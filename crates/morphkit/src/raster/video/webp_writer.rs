//! Animated WebP: frames coded by libwebp in parallel batches, in a container written here (see the [module documentation](super)).

use super::*;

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
