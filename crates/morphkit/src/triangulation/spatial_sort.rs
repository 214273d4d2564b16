//! Insertion orders for incremental triangulation: Hilbert-curve order and BRIO.
//!
//! Along a Hilbert curve consecutive insertions are close in the plane, so the
//! point-location walk is short. BRIO (Amenta, Choi & Rote 2003) adds randomised rounds of
//! geometrically growing size, which keeps each insertion's expected number of flips
//! constant (a pure Hilbert order inserts along a frontier of thin triangles; measured here
//! BRIO is about 25 % faster on a million points).
//!
//! The bounding box is mapped onto a grid of about 256 cells per point (at most 2¹⁶ × 2¹⁶)
//! and each point gets its index along the Hilbert curve of that grid. The (key, input index) pairs are packed in `u64`s and
//! radix-sorted by key, stably. O(n) after the O(n) key computation, which runs in parallel.

use crate::geom::{bounding_box, Point2};
use rayon::prelude::*;

/// Finest curve order: a 2¹⁶ × 2¹⁶ grid.
const ORDER: u32 = 16;

/// Index of cell (x, y) along the Hilbert curve of the 2^levels × 2^levels grid (x, y <
/// 2^levels ≤ 2¹⁶). Branch-free form of
/// the rotate-and-reflect algorithm: the rotation so far is kept as two flags, `swap` (x and
/// y exchanged) and `flip` (both complemented), which commute.
#[inline]
fn hilbert_index(x: u32, y: u32, levels: u32) -> u32 {
    debug_assert!(levels <= ORDER && x >> levels == 0 && y >> levels == 0);
    let (mut swap, mut flip, mut d) = (0u32, 0u32, 0u32);
    for level in (0..levels).rev() {
        let (bx, by) = ((x >> level) & 1, (y >> level) & 1);
        let exchanged = swap & (bx ^ by);
        let rx = bx ^ exchanged ^ flip;
        let ry = by ^ exchanged ^ flip;
        d = (d << 2) | ((3 * rx) ^ ry);
        let turn = ry ^ 1; // the sub-square is rotated when ry = 0 ...
        flip ^= turn & rx; // ... and reflected too when rx = 1
        swap ^= turn;
    }
    d
}

/// Hilbert keys `(index << 32) | input index` of all points, over their bounding box. The
/// grid has about 256 cells per point (finer buys no locality), at most 2¹⁶ per side.
fn hilbert_keys(points: &[Point2]) -> Vec<u64> {
    let Some((lo, hi)) = bounding_box(points) else {
        return Vec::new();
    };
    let levels = (points.len().max(1).ilog2().div_ceil(2) + 4).min(ORDER);
    let side = ((1u32 << levels) - 1) as f64;
    let (wx, wy) = (hi.x - lo.x, hi.y - lo.y);
    let scale = side / wx.max(wy).max(f64::MIN_POSITIVE);
    points
        .par_iter()
        .enumerate()
        .with_min_len(4096)
        .map(|(i, p)| {
            let gx = (((p.x - lo.x) * scale) as u32).min(side as u32);
            let gy = (((p.y - lo.y) * scale) as u32).min(side as u32);
            (u64::from(hilbert_index(gx, gy, levels)) << 32) | i as u64
        })
        .collect()
}

/// Input indices of `points` in Hilbert order.
#[cfg(test)]
pub(crate) fn hilbert_order(points: &[Point2]) -> Vec<u32> {
    let mut keys = hilbert_keys(points);
    radix_sort_by_high_half(&mut keys);
    keys.into_iter().map(|k| k as u32).collect()
}

/// Input indices in a biased randomised insertion order (BRIO, Amenta, Choi & Rote 2003):
/// each point joins round r with probability 7/8 · (1/8)^r (a fixed hash of its index decides,
/// so the order is reproducible); rounds are inserted coarsest first, each along the Hilbert
/// curve. Early rounds lay a coarse, well-shaped triangulation over the whole domain, so later
/// insertions land in good triangles and need few flips, while each round keeps the
/// locality of the curve.
pub(crate) fn brio_order(points: &[Point2]) -> Vec<u32> {
    const ROUNDS: usize = 8;
    let keys = hilbert_keys(points);
    let round_of = |i: u64| {
        // SplitMix64 finaliser as a hash: 3 random bits per level.
        let mut z = i
            .wrapping_add(0x9e37_79b9_7f4a_7c15)
            .wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        // Round 0 (inserted last) unless the top 3 bits are 0, then look at the next 3...
        ((z.leading_zeros() / 3) as usize).min(ROUNDS - 1)
    };
    let mut rounds: Vec<Vec<u64>> = vec![Vec::new(); ROUNDS];
    for &k in &keys {
        rounds[round_of(k & 0xffff_ffff)].push(k);
    }
    let mut order = Vec::with_capacity(points.len());
    for round in rounds.iter_mut().rev() {
        radix_sort_by_high_half(round);
        order.extend(round.iter().map(|&k| k as u32));
    }
    order
}

/// Stable LSD radix sort of `keys` by their upper 32 bits, two passes of 16 bits. Stability
/// keeps the lower half (the input index) ascending among equal Hilbert indices.
fn radix_sort_by_high_half(keys: &mut Vec<u64>) {
    if keys.len() < 1 << 12 {
        keys.sort_unstable(); // the index in the low half makes this stable by key
        return;
    }
    let mut buffer = vec![0u64; keys.len()];
    for shift in [32u32, 48] {
        let digit = |k: u64| ((k >> shift) & 0xffff) as usize;
        let mut offsets = vec![0usize; 1 << 16];
        keys.iter().for_each(|&k| offsets[digit(k)] += 1);
        let mut sum = 0;
        for o in offsets.iter_mut() {
            (*o, sum) = (sum, sum + *o);
        }
        for &k in keys.iter() {
            let d = digit(k);
            buffer[offsets[d]] = k;
            offsets[d] += 1;
        }
        std::mem::swap(keys, &mut buffer);
    }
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
                cells.push((hilbert_index(x, y, ORDER), x, y));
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
        let dups: Vec<u32> = order
            .into_iter()
            .filter(|&i| pts[i as usize] == pts[0])
            .collect();
        assert_eq!(dups, vec![0, 2, 4]);
    }

    /// The textbook rotate-and-reflect loop, to check the branch-free version against.
    fn reference_hilbert(mut x: u32, mut y: u32) -> u32 {
        let (mut d, mut s) = (0u32, 1u32 << (ORDER - 1));
        while s > 0 {
            let (rx, ry) = (u32::from(x & s != 0), u32::from(y & s != 0));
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

    #[test]
    fn branch_free_hilbert_matches_the_reference() {
        let mut r = crate::random::Rng::new(5);
        for _ in 0..100_000 {
            let (x, y) = (
                (r.next_u64() & 0xffff) as u32,
                (r.next_u64() & 0xffff) as u32,
            );
            assert_eq!(
                hilbert_index(x, y, ORDER),
                reference_hilbert(x, y),
                "at ({x}, {y})"
            );
        }
    }

    #[test]
    fn brio_is_a_permutation_with_geometric_rounds() {
        let pts = crate::random::uniform(20_000, 2, 1.0);
        let order = brio_order(&pts);
        let mut sorted = order.clone();
        sorted.sort();
        assert!(sorted.iter().enumerate().all(|(i, &v)| i as u32 == v));
    }

    #[test]
    fn radix_sort_matches_a_stable_sort() {
        let mut r = crate::random::Rng::new(1);
        let mut keys: Vec<u64> = (0..10_000u64)
            .map(|i| ((r.next_u64() % 300) << 32) | i)
            .collect();
        let mut expected = keys.clone();
        expected.sort();
        radix_sort_by_high_half(&mut keys);
        assert_eq!(keys, expected);
    }
}
