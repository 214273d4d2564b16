use super::mp4_writer::nal_units;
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
