//! [`Outside::Transparent`](super::Outside::Transparent) for the smooth warps: the thin-plate
//! spline and moving least squares maps are defined everywhere, so the pixels whose centres
//! lie outside the convex hull of the user's destination points are cleared afterwards
//! (every channel 0: transparent when the image has alpha, black otherwise), as the
//! piecewise affine warp leaves them.
//!
//! Each row is cut against the hull once: the hull is convex, so its pixel centres on a row
//! form one run [x₀, x₁], found from the hull's edges in O(corners); clearing is O(pixels).

use crate::geom::convex_hull::hull_contains;
use crate::geom::Point2;
use crate::raster::image_warp::{WarpSettings, Warped};
use crate::raster::refined_grid::{warp_by_map, warped_by_map};
use crate::raster::{Image, ImageView, Sample};
use rayon::prelude::*;

/// A smooth warp's image: the backward map `map` drawn on the refined grid
/// ([`warped_by_map`]), then, with a `hull`, the pixels outside it cleared — with an added
/// alpha channel (opaque inside) when `settings.add_alpha` and the input has none.
pub fn warped_within<'v, T: Sample, F: Fn(f64, f64) -> [f64; 2] + Sync>(
    map: &F,
    img: impl Into<ImageView<'v, T>>,
    settings: &WarpSettings,
    hull: Option<&[Point2]>,
) -> Warped<T> {
    let img = img.into();
    let Some(hull) = hull else {
        return warped_by_map(map, img, settings);
    };
    let alpha = settings.add_alpha && !img.has_alpha();
    let mut image = Image::new(img.width, img.height, img.channels + usize::from(alpha));
    let max_deviation = warp_by_map(
        map,
        img,
        &mut image,
        settings.interpolation,
        settings.tolerance,
        settings.antialias,
    );
    clear_outside_hull(&mut image, hull);
    Warped {
        image,
        max_deviation,
    }
}

/// Sets every channel to 0 at the pixels of `img` whose centres are outside the convex
/// polygon `hull` (positively oriented, as [`convex_hull`](crate::geom::convex_hull) returns
/// it; points on its boundary count as inside). A hull of fewer than three corners clears
/// everything.
pub fn clear_outside_hull<T: Sample>(img: &mut Image<T>, hull: &[Point2]) {
    let (w, c) = (img.width, img.channels);
    if w == 0 || c == 0 {
        return;
    }
    img.data
        .par_chunks_mut(w * c)
        .enumerate()
        .for_each(|(y, row)| {
            let keep = row_run(hull, y as f64, w);
            for (x, px) in row.chunks_exact_mut(c).enumerate() {
                if !keep.is_some_and(|(a, b)| (a..=b).contains(&x)) {
                    px.fill(T::default());
                }
            }
        });
}

/// The first and last pixel column (0 ≤ x < `width`) whose centre (x, y) is inside `hull`.
fn row_run(hull: &[Point2], y: f64, width: usize) -> Option<(usize, usize)> {
    if hull.len() < 3 {
        return None;
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..hull.len() {
        let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
        if (a.y <= y && y <= b.y) || (b.y <= y && y <= a.y) {
            let x = if a.y == b.y {
                lo = lo.min(a.x.min(b.x));
                a.x.max(b.x)
            } else {
                a.x + (y - a.y) / (b.y - a.y) * (b.x - a.x)
            };
            lo = lo.min(x);
            hi = hi.max(x);
        }
    }
    if lo > hi {
        return None;
    }
    // Candidate columns from the rounded crossings, then the exact test at both ends.
    let first = lo.ceil().max(0.0) as usize;
    let last = (hi.floor().min(width as f64 - 1.0)).max(-1.0);
    if last < 0.0 {
        return None;
    }
    let (mut first, mut last) = (first.saturating_sub(1), (last as usize + 1).min(width - 1));
    let inside = |x: usize| hull_contains(hull, Point2::new(x as f64, y));
    while first <= last && !inside(first) {
        first += 1;
    }
    while last > first && !inside(last) {
        last -= 1;
    }
    (first <= last && inside(first)).then_some((first, last))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::convex_hull::convex_hull;

    #[test]
    fn clears_exactly_the_pixels_outside() {
        let pts = [(2.0, 1.0), (9.0, 3.0), (5.5, 8.0), (1.0, 6.5), (4.0, 4.0)]
            .map(|(x, y)| Point2::new(x, y));
        let hull = convex_hull(&pts);
        let mut img = Image::<u8>::new(12, 10, 2);
        img.data.fill(7);
        clear_outside_hull(&mut img, &hull);
        for y in 0..10 {
            for x in 0..12 {
                let inside = hull_contains(&hull, Point2::new(x as f64, y as f64));
                let want: &[u8] = if inside { &[7, 7] } else { &[0, 0] };
                assert_eq!(img.pixel(x, y), want, "({x}, {y})");
            }
        }
        let mut all = Image::<u8>::new(3, 3, 1);
        all.data.fill(1);
        clear_outside_hull(&mut all, &hull[..2]);
        assert!(all.data.iter().all(|&v| v == 0));
    }
}
