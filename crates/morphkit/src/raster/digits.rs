//! Numbers drawn with a built-in 3 × 5 pixel font of the digits 0–9, for labelling points in
//! debugging overlays (a warp's control points, a lattice's control points). Each font pixel
//! becomes a `scale` × `scale` square; digits are 4·scale apart. With an outline, every
//! font pixel's 8 neighbours are first drawn in the outline colour, so labels stay readable
//! on any background.
//!
//! ```
//! use morphkit::raster::{digits::{draw_number, number_size}, Image};
//! let mut img = Image::<u8>::new(20, 9, 1);
//! draw_number(&mut img, 1, 1, 407, 1, &[255.0], None);
//! assert_eq!(number_size(407, 1), (11, 5));
//! // The top row of '4' is "#.#".
//! assert_eq!((img.pixel(1, 1), img.pixel(2, 1), img.pixel(3, 1)), (&[255][..], &[0][..], &[255][..]));
//! ```

use super::image::{Image, Sample};

/// The 3 × 5 glyphs: five rows of three bits each, the high bit on the left.
const GLYPHS: [[u8; 5]; 10] = [
    [0b111, 0b101, 0b101, 0b101, 0b111], // 0
    [0b010, 0b110, 0b010, 0b010, 0b111], // 1
    [0b111, 0b001, 0b111, 0b100, 0b111], // 2
    [0b111, 0b001, 0b011, 0b001, 0b111], // 3
    [0b101, 0b101, 0b111, 0b001, 0b001], // 4
    [0b111, 0b100, 0b111, 0b001, 0b111], // 5
    [0b111, 0b100, 0b111, 0b101, 0b111], // 6
    [0b111, 0b001, 0b010, 0b010, 0b010], // 7
    [0b111, 0b101, 0b111, 0b101, 0b111], // 8
    [0b111, 0b101, 0b111, 0b001, 0b111], // 9
];

/// The width and height in pixels of `n` drawn at `scale` (without outline).
pub fn number_size(n: usize, scale: usize) -> (usize, usize) {
    let digits = n.to_string().len();
    ((4 * digits - 1) * scale, 5 * scale)
}

/// Draws the decimal digits of `n` with their top-left corner at pixel (x, y), each font
/// pixel a `scale` × `scale` square in `color` (one value per channel, in the sample range;
/// alpha, if any, becomes opaque where drawn), after an `outline` of one font pixel in that
/// colour if given. Parts outside the image are clipped.
pub fn draw_number<T: Sample>(
    img: &mut Image<T>,
    x: i64,
    y: i64,
    n: usize,
    scale: usize,
    color: &[f32],
    outline: Option<&[f32]>,
) {
    let s = scale.max(1) as i64;
    let text = n.to_string();
    let font_pixels = || {
        text.bytes().enumerate().flat_map(move |(k, d)| {
            let glyph = GLYPHS[(d - b'0') as usize];
            (0..5i64).flat_map(move |r| {
                (0..3i64)
                    .filter(move |&c| glyph[r as usize] >> (2 - c) & 1 == 1)
                    .map(move |c| (4 * k as i64 + c, r))
            })
        })
    };
    if let Some(o) = outline {
        for (c, r) in font_pixels() {
            for (dc, dr) in [
                (-1, -1),
                (0, -1),
                (1, -1),
                (-1, 0),
                (1, 0),
                (-1, 1),
                (0, 1),
                (1, 1),
            ] {
                fill_square(img, x + (c + dc) * s, y + (r + dr) * s, s, o);
            }
        }
    }
    for (c, r) in font_pixels() {
        fill_square(img, x + c * s, y + r * s, s, color);
    }
}

/// The font scale for labels on a `width` × `height` image: 1 up to 767 pixels on the
/// smaller side, then one more per 512 pixels (digits about 1 % of the image high).
pub fn label_scale(width: usize, height: usize) -> usize {
    (width.min(height) / 512).max(1)
}

/// Marks each of `points` with a square dot (2·scale + 1 pixels a side) in `color` and
/// writes its index beside it, up and to the right, outlined in `outline`. Points that are
/// not finite are skipped; their indices are still counted.
pub fn draw_labelled_points<T: Sample>(
    img: &mut Image<T>,
    points: &[crate::geom::Point2],
    scale: usize,
    color: &[f32],
    outline: &[f32],
) {
    let s = scale.max(1) as i64;
    for p in points.iter().filter(|p| p.is_finite()) {
        let (x, y) = (p.x.round() as i64, p.y.round() as i64);
        fill_square(img, x - s - 1, y - s - 1, 2 * s + 3, outline);
        fill_square(img, x - s, y - s, 2 * s + 1, color);
    }
    for (i, p) in points.iter().enumerate().filter(|(_, p)| p.is_finite()) {
        let (x, y) = (p.x.round() as i64, p.y.round() as i64);
        draw_number(img, x + 2 * s, y - 7 * s, i, scale, color, Some(outline));
    }
}

fn fill_square<T: Sample>(img: &mut Image<T>, x0: i64, y0: i64, s: i64, color: &[f32]) {
    if color.is_empty() {
        return;
    }
    let ch = img.channels;
    let alpha = img.has_alpha();
    let colour_channels = if alpha { ch - 1 } else { ch };
    for y in y0.max(0)..(y0 + s).min(img.height as i64) {
        for x in x0.max(0)..(x0 + s).min(img.width as i64) {
            let i = (y as usize * img.width + x as usize) * ch;
            let px = &mut img.data[i..i + ch];
            for (k, v) in px.iter_mut().enumerate().take(colour_channels) {
                *v = T::from_f32(color[k.min(color.len() - 1)]);
            }
            if alpha {
                px[ch - 1] = T::from_f32(T::MAX);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The glyphs as text, to check them by eye and by test.
    fn render(n: usize) -> Vec<String> {
        let (w, h) = number_size(n, 1);
        let mut img = Image::<u8>::new(w, h, 1);
        draw_number(&mut img, 0, 0, n, 1, &[1.0], None);
        (0..h)
            .map(|y| {
                (0..w)
                    .map(|x| if img.pixel(x, y)[0] > 0 { '#' } else { '.' })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn digits_read_as_digits() {
        assert_eq!(
            render(1234567890),
            [
                ".#..###.###.#.#.###.###.###.###.###.###",
                "##....#...#.#.#.#...#.....#.#.#.#.#.#.#",
                ".#..###..##.###.###.###..#..###.###.#.#",
                ".#..#.....#...#...#.#.#..#..#.#...#.#.#",
                "###.###.###...#.###.###..#..###.###.###",
            ]
        );
    }

    #[test]
    fn outline_scale_and_clipping() {
        let mut img = Image::<u8>::new(12, 14, 4);
        draw_number(
            &mut img,
            2,
            2,
            1,
            2,
            &[250.0, 0.0, 0.0],
            Some(&[0.0, 0.0, 9.0]),
        );
        // '1' at scale 2: the top stroke is font pixel (1, 0) → pixels (4..6, 2..4).
        assert_eq!(img.pixel(4, 2), &[250, 0, 0, 255]);
        // Its left neighbour (0, 0) is empty in the glyph: outline.
        assert_eq!(img.pixel(2, 2), &[0, 0, 9, 255]);
        // Far from the glyph nothing is drawn.
        assert_eq!(img.pixel(11, 0), &[0, 0, 0, 0]);
        // Labelled points: a dot at the point, the index up and to the right.
        let mut dots = Image::<u8>::new(30, 20, 1);
        let p = [
            crate::geom::Point2::new(5.0, 12.0),
            crate::geom::Point2::new(f64::NAN, 0.0),
        ];
        draw_labelled_points(&mut dots, &p, 1, &[200.0], &[50.0]);
        assert_eq!(dots.pixel(5, 12), &[200]);
        assert_eq!(dots.pixel(7, 12), &[50]);
        assert_eq!(dots.pixel(7, 5), &[200], "the top of the '0' at (7, 5)");
        assert_eq!(label_scale(640, 480), 1);
        assert_eq!(label_scale(4096, 4096), 8);
        // Partly or wholly outside: clipped, no panic.
        draw_number(&mut img, -5, -3, 98765, 3, &[1.0], Some(&[2.0]));
        draw_number(&mut img, 100, 100, 0, 1, &[1.0], None);
    }
}
