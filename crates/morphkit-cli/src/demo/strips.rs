//! Putting the demo's pictures together: RGB from RGBA, over white, side by side, stacked.

use morphkit::raster::Image;

/// The RGB part of an RGBA image.
pub fn rgb(img: &Image<u8>) -> Image<u8> {
    let mut out = Image::<u8>::new(img.width, img.height, 3);
    for (o, i) in out.data.chunks_exact_mut(3).zip(img.data.chunks_exact(4)) {
        o.copy_from_slice(&i[..3]);
    }
    out
}

/// An RGBA image composited over white (an RGB image as it is).
pub fn rgb_over_white(img: &Image<u8>) -> Image<u8> {
    if img.channels == 3 {
        return img.clone();
    }
    let mut out = Image::<u8>::new(img.width, img.height, 3);
    for (o, i) in out.data.chunks_exact_mut(3).zip(img.data.chunks_exact(4)) {
        let a = u32::from(i[3]);
        for c in 0..3 {
            o[c] = ((u32::from(i[c]) * a + 255 * (255 - a) + 127) / 255) as u8;
        }
    }
    out
}

/// Images of equal height next to each other with a white gap.
pub fn side_by_side(images: &[&Image<u8>]) -> Image<u8> {
    let gap = 12;
    let h = images.iter().map(|i| i.height).max().unwrap_or(0);
    let w = images.iter().map(|i| i.width).sum::<usize>() + gap * images.len().saturating_sub(1);
    let mut out = Image::<u8>::new(w, h, 3);
    out.data.iter_mut().for_each(|v| *v = 255);
    let mut x0 = 0;
    for img in images {
        for y in 0..img.height {
            let row = &img.row(y)[..img.width * 3];
            out.data[(y * w + x0) * 3..(y * w + x0 + img.width) * 3].copy_from_slice(row);
        }
        x0 += img.width + gap;
    }
    out
}

/// Images one above another, left-aligned, with a white gap.
pub fn one_above_another(images: &[&Image<u8>]) -> Image<u8> {
    let gap = 12;
    let w = images.iter().map(|i| i.width).max().unwrap_or(0);
    let h = images.iter().map(|i| i.height).sum::<usize>() + gap * images.len().saturating_sub(1);
    let mut out = Image::<u8>::new(w, h, 3);
    out.data.iter_mut().for_each(|v| *v = 255);
    let mut y0 = 0;
    for img in images {
        for y in 0..img.height {
            let row = &img.row(y)[..img.width * 3];
            out.data[(y0 + y) * w * 3..((y0 + y) * w + img.width) * 3].copy_from_slice(row);
        }
        y0 += img.height + gap;
    }
    out
}
