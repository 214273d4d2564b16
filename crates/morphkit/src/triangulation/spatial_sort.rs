//! Spatial sort along a Hilbert curve, so that consecutive insertions are close in the plane
//! and the point-location walk is short (Amenta, Choi & Rote 2003 use a randomised version,
//! BRIO; a plain Hilbert order is what CGAL and most fast triangulators use in practice).
//!
//! The bounding box is mapped onto a 2¹⁶ × 2¹⁶ grid and each point gets its 32-bit index
//! along the order-16 Hilbert curve (the iterative rotate-and-reflect algorithm). The
//! (key, input index) pairs are packed in `u64`s and sorted, so points in one grid cell keep
//! their input order: the first of several duplicates is always inserted first. O(n log n).

use crate::geom::{bounding_box, Point2};
use rayon::prelude::*;

const ORDER: u32 = 16;
const SIDE: f64 = ((1u32 << ORDER) - 1) as f64;

/// Index of cell (x, y) along the Hilbert curve of the 2¹⁶ × 2¹⁶ grid.
#[inline]
fn hilbert_index(mut x: u32, mut y: u32) -> u32 {
    debug_assert!(x <= 0xffff && y <= 0xffff);
    let mut d: u32 = 0;
    let mut s: u32 = 1 << (ORDER - 1);
    while s > 0 {
        let rx = u32::from(x & s != 0);
        let ry = u32::from(y & s != 0);
        d += s * s * ((3 * rx) ^ ry);
        if ry == 0 {
            if rx == 1 {
                x = 0xffff - x;
                y = 0xffff - y;
            }
            std::mem::swap(&mut x, &mut y);
        }
        s >>= 1;
    }
    d
}

/// Input indices of `points` in Hilbert order.
pub(crate) fn hilbert_order(points: &[Point2]) -> Vec<u32> {
    let Some((lo, hi)) = bounding_box(points) else { return Vec::new() };
    let (wx, wy) = (hi.x - lo.x, hi.y - lo.y);
    let scale = SIDE / wx.max(wy).max(f64::MIN_POSITIVE);
    let mut keys: Vec<u64> = points
        .par_iter()
        .enumerate()
        .with_min_len(4096)
        .map(|(i, p)| {
            let gx = (((p.x - lo.x) * scale) as u32).min(SIDE as u32);
            let gy = (((p.y - lo.y) * scale) as u32).min(SIDE as u32);
            (u64::from(hilbert_index(gx, gy)) << 32) | i as u64
        })
        .collect();
    if keys.len() > 50_000 {
        keys.par_sort_unstable();
    } else {
        keys.sort_unstable();
    }
    keys.into_iter().map(|k| k as u32).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hilbert_index_is_a_bijection_with_unit_steps_on_a_small_grid() {
        // On the top-left 16×16 block of the 2^16 grid the curve visits every cell once and
        // each step moves to a 4-neighbour.
        let mut cells: Vec<(u32, u32, u32)> = Vec::new();
        for x in 0..16 {
            for y in 0..16 {
                cells.push((hilbert_index(x, y), x, y));
            }
        }
        cells.sort();
        for w in cells.windows(2) {
            let (d0, x0, y0) = w[0];
            let (d1, x1, y1) = w[1];
            assert_eq!(d1, d0 + 1);
            assert_eq!(x0.abs_diff(x1) + y0.abs_diff(y1), 1);
        }
    }

    #[test]
    fn order_is_a_permutation_and_keeps_duplicates_in_input_order() {
        let pts: Vec<Point2> = [(3.0, 1.0), (0.0, 0.0), (3.0, 1.0), (9.0, 9.0), (3.0, 1.0)]
            .iter()
            .map(|&(x, y)| Point2::new(x, y))
            .collect();
        let order = hilbert_order(&pts);
        let mut sorted = order.clone();
        sorted.sort();
        assert_eq!(sorted, vec![0, 1, 2, 3, 4]);
        let dups: Vec<u32> = order.into_iter().filter(|&i| pts[i as usize] == pts[0]).collect();
        assert_eq!(dups, vec![0, 2, 4]);
    }
}
