//! Drawing lines on an image, for debugging overlays (e.g. a warp's triangulation).

use super::image::{Image, Sample};
use crate::geom::Point2;

/// Draws the segment a–b, one pixel wide and anti-aliased (Wu 1991: along the major axis,
/// each step covers the two pixels nearest the line in proportion), in `color` (one value
/// per channel, in the sample range; alpha, if any, becomes opaque where drawn).
pub fn draw_line<T: Sample>(img: &mut Image<T>, a: Point2, b: Point2, color: &[f32]) {
    if !(a.is_finite() && b.is_finite()) || color.is_empty() {
        return;
    }
    let steep = (b.y - a.y).abs() > (b.x - a.x).abs();
    // Work in (major, minor) coordinates.
    let (mut p, mut q) = if steep {
        ((a.y, a.x), (b.y, b.x))
    } else {
        ((a.x, a.y), (b.x, b.y))
    };
    if p.0 > q.0 {
        std::mem::swap(&mut p, &mut q);
    }
    let slope = if q.0 > p.0 {
        (q.1 - p.1) / (q.0 - p.0)
    } else {
        0.0
    };
    let limit = if steep { img.height } else { img.width } as f64;
    let (start, end) = (p.0.round().max(0.0), q.0.round().min(limit - 1.0));
    let mut major = start;
    while major <= end {
        let minor = p.1 + slope * (major - p.0);
        let base = minor.floor();
        let f = (minor - base) as f32;
        for (m, cover) in [(base, 1.0 - f), (base + 1.0, f)] {
            let (x, y) = if steep { (m, major) } else { (major, m) };
            blend(img, x, y, cover, color);
        }
        major += 1.0;
    }
}

fn blend<T: Sample>(img: &mut Image<T>, x: f64, y: f64, cover: f32, color: &[f32]) {
    if cover <= 0.0 || x < 0.0 || y < 0.0 || x >= img.width as f64 || y >= img.height as f64 {
        return;
    }
    let c = img.channels;
    let alpha = img.has_alpha();
    let i = (y as usize * img.width + x as usize) * c;
    let px = &mut img.data[i..i + c];
    let colour_channels = if alpha { c - 1 } else { c };
    for (ch, v) in px.iter_mut().enumerate().take(colour_channels) {
        let old = v.to_f32();
        *v = T::from_f32(old + cover * (color[ch.min(color.len() - 1)] - old));
    }
    if alpha {
        px[c - 1] = T::from_f32(T::MAX);
    }
}

/// The colour of debugging overlays: yellow, opaque, in `T`'s sample range.
pub fn overlay_color<T: Sample>() -> [f32; 4] {
    [T::MAX, T::MAX * 0.85, 0.0, T::MAX]
}

/// Draws the closed polygon through `vertices` (in order, last back to first) with
/// [`draw_line`].
pub fn draw_polygon<T: Sample>(img: &mut Image<T>, vertices: &[Point2], color: &[f32]) {
    for (i, &p) in vertices.iter().enumerate() {
        draw_line(img, p, vertices[(i + 1) % vertices.len()], color);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_within_the_image_only() {
        let mut img = Image::<u8>::new(10, 10, 3);
        draw_line(
            &mut img,
            Point2::new(-5.0, 5.0),
            Point2::new(15.0, 5.0),
            &[255.0, 0.0, 0.0],
        );
        assert!((0..10).all(|x| img.pixel(x, 5)[0] == 255 && img.pixel(x, 5)[1] == 0));
        assert!((0..10).all(|x| img.pixel(x, 2) == [0, 0, 0]));
    }
}
