//! `morph -o OUT.mp4 | OUT.webp | OUT.gif` (issue 16, §3): real animations, written while the
//! frames are made. Each is decoded back — the MP4's H.264 by OpenH264's decoder, the WebP
//! and the GIF by the `image` crate — and compared with the PNG frames of the same morph
//! (`-o DIR/`): the frame count, the delays, and pixels within a PSNR bound.

mod common;

use common::{assert_input_error, morphkit, scratch, stderr};
use image::AnimationDecoder;
use std::path::{Path, PathBuf};

fn data(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/data")
        .join(name)
        .display()
        .to_string()
}

/// Runs the morph of the two example portraits at `size` with `frames` frames into `out`.
fn morph(dir: &Path, size: &str, frames: usize, out: &str, extra: &[&str]) {
    let (a, b) = (data("grace_hopper.jpg"), data("astronaut.jpg"));
    let (pa, pb) = (data("grace_hopper.pts"), data("astronaut.pts"));
    let n = frames.to_string();
    let mut args = vec![
        "morph",
        &a,
        &b,
        "--points-a",
        &pa,
        "--points-b",
        &pb,
        "--size",
        size,
        "--frames",
        &n,
        "-o",
        out,
    ];
    args.extend_from_slice(extra);
    let o = morphkit(&args, dir);
    assert!(o.status.success(), "{out}: {}", stderr(&o));
    // Nothing from the coders' own logging (OpenH264 warns about rate control by default).
    assert!(!stderr(&o).contains("OpenH264"), "{out}: {}", stderr(&o));
}

/// The PNG frames of the same morph, as RGB.
fn png_frames(dir: &Path, size: &str, frames: usize) -> Vec<(usize, usize, Vec<u8>)> {
    morph(dir, size, frames, "png/", &[]);
    (0..frames)
        .map(|k| {
            let img = image::open(dir.join(format!("png/frame_{k:03}.png")))
                .unwrap()
                .into_rgb8();
            (img.width() as usize, img.height() as usize, img.into_raw())
        })
        .collect()
}

/// Peak signal-to-noise ratio of two RGB buffers, in dB.
fn psnr(a: &[u8], b: &[u8]) -> f64 {
    assert_eq!(a.len(), b.len());
    let mse = a
        .iter()
        .zip(b)
        .map(|(&x, &y)| (f64::from(x) - f64::from(y)).powi(2))
        .sum::<f64>()
        / a.len() as f64;
    10.0 * (255.0f64.powi(2) / mse.max(1e-12)).log10()
}

/// Decodes every sample of the MP4's one H.264 track: (video width, height, RGB frames,
/// sample durations in ms).
fn decode_mp4(path: &Path) -> (usize, usize, Vec<Vec<u8>>, Vec<u32>) {
    use openh264::formats::YUVSource;
    let bytes = std::fs::read(path).unwrap();
    // A proper MP4 that starts playing at once: ftyp, then the moov box with the sample
    // tables, then the media data.
    assert_eq!(&bytes[4..8], b"ftyp");
    let ftyp = u32::from_be_bytes(bytes[..4].try_into().unwrap()) as usize;
    assert_eq!(&bytes[ftyp + 4..ftyp + 8], b"moov", "moov right after ftyp");
    let moov = u32::from_be_bytes(bytes[ftyp..ftyp + 4].try_into().unwrap()) as usize;
    assert_eq!(
        &bytes[ftyp + moov + 4..ftyp + moov + 8],
        b"mdat",
        "then mdat"
    );
    let size = bytes.len() as u64;
    let mut mp4 = mp4::Mp4Reader::read_header(std::io::Cursor::new(bytes), size).unwrap();
    assert_eq!(mp4.tracks().len(), 1);
    let track = mp4.tracks().values().next().unwrap();
    assert_eq!(track.box_type().unwrap().to_string(), "avc1");
    let id = track.track_id();
    let (w, h) = (track.width() as usize, track.height() as usize);
    let start = |nal: &[u8]| [&[0, 0, 0, 1][..], nal].concat();
    let mut head = start(track.sequence_parameter_set().unwrap());
    head.extend(start(track.picture_parameter_set().unwrap()));
    let mut decoder = openh264::decoder::Decoder::new().unwrap();
    let (mut frames, mut durations) = (Vec::new(), Vec::new());
    for k in 1..=mp4.sample_count(id).unwrap() {
        let sample = mp4.read_sample(id, k).unwrap().unwrap();
        if k == 1 {
            assert!(sample.is_sync, "the first frame is a key frame");
        }
        durations.push(sample.duration);
        // Length-prefixed NAL units (avcC) to Annex B.
        let mut packet = if k == 1 { head.clone() } else { Vec::new() };
        let mut at = 0;
        let data = &sample.bytes[..];
        while at + 4 <= data.len() {
            let len = u32::from_be_bytes(data[at..at + 4].try_into().unwrap()) as usize;
            packet.extend(start(&data[at + 4..at + 4 + len]));
            at += 4 + len;
        }
        assert_eq!(at, data.len(), "sample {k}: NAL lengths add up");
        let yuv = decoder
            .decode(&packet)
            .unwrap()
            .expect("a picture per sample");
        assert_eq!(yuv.dimensions(), (w, h));
        let mut rgb = vec![0; w * h * 3];
        yuv.write_rgb8(&mut rgb);
        frames.push(rgb);
    }
    (w, h, frames, durations)
}

/// The top-left `w` × `h` pixels of an RGB image `stride` pixels wide.
fn crop(rgb: &[u8], stride: usize, w: usize, h: usize) -> Vec<u8> {
    (0..h)
        .flat_map(|y| rgb[y * stride * 3..][..w * 3].iter().copied())
        .collect()
}

#[test]
fn mp4_is_h264_that_decodes_to_the_png_frames() {
    let dir = scratch("video-mp4");
    let frames = 6;
    // Even and odd sizes: the odd one is padded to even.
    for (size, even) in [("96x120", (96, 120)), ("95x119", (96, 120))] {
        let png = png_frames(&dir, size, frames);
        morph(&dir, size, frames, "m.mp4", &["--delay", "40"]);
        let (w, h, decoded, durations) = decode_mp4(&dir.join("m.mp4"));
        assert_eq!((w, h), even, "{size}");
        assert_eq!(decoded.len(), frames, "{size}");
        assert_eq!(durations, vec![40; frames], "{size}");
        let (pw, ph) = (png[0].0, png[0].1);
        let psnrs: Vec<f64> = png
            .iter()
            .zip(&decoded)
            .map(|((_, _, want), got)| psnr(want, &crop(got, w, pw, ph)))
            .collect();
        // 4:2:0 and lossy at these small sizes: about 31–36 dB (37 dB at 1600x1920).
        assert!(
            psnrs.iter().all(|&p| p > 30.0),
            "{size}: PSNR {psnrs:.1?} dB"
        );
        // In order: each decoded frame is nearer its own PNG frame than the next one.
        for k in 0..frames - 1 {
            let next = psnr(&png[k + 1].2, &crop(&decoded[k], w, pw, ph));
            assert!(
                psnrs[k] > next + 1.0,
                "{size} frame {k}: {:.1} vs {next:.1} dB",
                psnrs[k]
            );
        }
        // The padding repeats the last column and row.
        if (w, h) != (png[0].0, png[0].1) {
            let (pw, last) = (png[0].0, &decoded[0]);
            let edge: Vec<u8> = (0..h)
                .flat_map(|y| last[(y * w + pw - 1) * 3..][..3].to_vec())
                .collect();
            let pad: Vec<u8> = (0..h)
                .flat_map(|y| last[(y * w + pw) * 3..][..3].to_vec())
                .collect();
            assert!(psnr(&edge, &pad) > 30.0, "padding is the last column");
        }
    }
    // No temporary file is left beside it.
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn webp_is_an_animation_of_the_png_frames() {
    let dir = scratch("video-webp");
    let frames = 5;
    let png = png_frames(&dir, "96x120", frames);
    morph(&dir, "96x120", frames, "m.webp", &["--delay", "70"]);
    let file = std::fs::File::open(dir.join("m.webp")).unwrap();
    let decoder = image::codecs::webp::WebPDecoder::new(std::io::BufReader::new(file)).unwrap();
    let decoded = decoder.into_frames().collect_frames().unwrap();
    assert_eq!(decoded.len(), frames);
    for (k, ((w, h, want), got)) in png.iter().zip(&decoded).enumerate() {
        assert_eq!(got.delay().numer_denom_ms(), (70, 1), "frame {k}");
        let rgba = got.buffer();
        assert_eq!((rgba.width() as usize, rgba.height() as usize), (*w, *h));
        let rgb: Vec<u8> = rgba.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect();
        let p = psnr(want, &rgb);
        assert!(p > 32.0, "frame {k}: PSNR {p:.1} dB");
    }
    // With --t, .webp is one still image.
    let o = morphkit(
        &[
            "morph",
            &data("grace_hopper.jpg"),
            &data("astronaut.jpg"),
            "--points-a",
            &data("grace_hopper.pts"),
            "--points-b",
            &data("astronaut.pts"),
            "--size",
            "96x120",
            "--t",
            "0.5",
            "-o",
            "one.webp",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(image::open(dir.join("one.webp")).unwrap().width(), 96);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn streamed_gif_has_the_png_frames_no_worse_than_the_image_crates_encoder() {
    let dir = scratch("video-gif");
    let frames = 5;
    let png = png_frames(&dir, "96x120", frames);
    morph(&dir, "96x120", frames, "m.gif", &["--delay", "50"]);
    let file = std::fs::File::open(dir.join("m.gif")).unwrap();
    let decoded = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(file))
        .unwrap()
        .into_frames()
        .collect_frames()
        .unwrap();
    assert_eq!(decoded.len(), frames);
    for (k, ((w, h, want), got)) in png.iter().zip(&decoded).enumerate() {
        assert_eq!(got.delay().numer_denom_ms(), (50, 1), "frame {k}");
        let rgb: Vec<u8> = got
            .buffer()
            .pixels()
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect();
        assert_eq!(rgb.len(), w * h * 3);
        // The frame as the image crate's own GIF encoder (the earlier encode_gif) gives it.
        let mut before = Vec::new();
        {
            let mut enc = image::codecs::gif::GifEncoder::new_with_speed(&mut before, 10);
            let rgba = image::RgbImage::from_raw(*w as u32, *h as u32, want.clone()).unwrap();
            enc.encode_frame(image::Frame::new(
                image::DynamicImage::ImageRgb8(rgba).into_rgba8(),
            ))
            .unwrap();
        }
        let old = image::load_from_memory(&before)
            .unwrap()
            .into_rgb8()
            .into_raw();
        let (p, p_old) = (psnr(want, &rgb), psnr(want, &old));
        assert!(
            p > 28.0 && p > p_old - 1.0,
            "frame {k}: PSNR {p:.1} dB, the earlier encoder's {p_old:.1} dB"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn other_video_extensions_and_one_frame_animations_are_refused() {
    let dir = scratch("video-bad");
    let (a, b) = (data("grace_hopper.jpg"), data("astronaut.jpg"));
    let (pa, pb) = (data("grace_hopper.pts"), data("astronaut.pts"));
    let base = [
        "morph",
        &a,
        &b,
        "--points-a",
        &pa,
        "--points-b",
        &pb,
        "--size",
        "64x64",
    ];
    for (extra, message) in [
        (
            &["--frames", "3", "-o", "x.mov"][..],
            "output 'x.mov': morphkit writes no .mov files here; expected an animation (OUT.gif, OUT.mp4, OUT.webp)",
        ),
        (&["--frames", "3", "-o", "x.webm"], "morphkit writes no .webm files"),
        (&["--frames", "3", "-o", "x.MKV"], "morphkit writes no .MKV files"),
        (&["--t", "0.5", "-o", "x.mp4"], "--t gives one frame, but 'x.mp4' is an animation"),
        (&["--t", "0.5", "-o", "x.gif"], "--t gives one frame, but 'x.gif' is an animation"),
        (&["--frames", "1", "-o", "x.mp4"], "--frames 1: expected at least 2 frames"),
        (&["--frames", "3", "-o", "no/such/x.mp4"], "the folder 'no/such' does not exist"),
    ] {
        let mut args = base.to_vec();
        args.extend_from_slice(extra);
        let o = morphkit(&args, &dir);
        assert_input_error(&o, message);
    }
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert!(left.is_empty(), "nothing is written: {left:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}
