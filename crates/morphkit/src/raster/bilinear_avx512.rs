//! The 8-bit RGB bilinear span kernel with AVX-512 (F, BW, VBMI; and BMI2): sixteen pixels
//! per step, with the corners fetched by byte permutes instead of gathers.
//!
//! Along an affine span, sixteen consecutive output pixels usually sample a short stretch of
//! at most two source rows: when their x0 (the left corners' column) spans at most 19
//! columns and their y0 at most 2 rows, the 2 × 2 footprints of all sixteen lie in three
//! 64-byte windows (rows y0min … y0min + 2, columns x0min … x0min + 20). Each window is one
//! masked load, and one `vpermb` per window and half of the group puts every pixel's corners
//! into its 8-byte slot, where the AVX2 kernel needs a gather of 8 per corner. Groups that are
//! spread wider (a strong minification, or steep spans) fall back to masked 16-lane gathers.
//! The last group of a span is masked, so any length runs here.
//!
//! # Arithmetic
//! A pixel's slot holds its top (or bottom) corners channel by channel, left and right
//! interleaved (R R′ G G′ B B′, offset by −128 to be signed), so one `vpmaddubsw` with the
//! weights (128 − fx, fx) (unsigned, fx in 1/128 px, rounded) interpolates all three channels
//! of a row: h = 128·value − 16384, exact in 16 bits. The rows are combined by
//! h_top + ((h_bottom − h_top)·fy·128 + 2¹⁴) >> 15 (`vpmulhrsw`, fy in 1/256 px), and the
//! result rounded once: (h + 16384 + 64) >> 7. A morph frame blends the two images' h the
//! same way (t in 1/256) before that single rounding. Horizontal positions are thus quantised
//! to 1/128 px (OpenCV's remap uses 1/32 px), vertical ones to 1/256 px; results are within
//! ±1.5 levels of the f32 sampler (±2 for a morph frame's blend; both tested), and exact at
//! pixel centres.
//!
//! Measured on the 4096² benchmark warp (`benchmarks/warp.sh`), this replaced the AVX2
//! kernel where the CPU has AVX-512 VBMI; see BENCHMARKS.md.

use std::arch::x86_64::*;

/// How many rows below its window each group prefetches: the rows the spans of the next
/// output rows read, which the hardware prefetchers miss (each output row reads only a short
/// piece of each source row). Without it the 4096² benchmark warp takes 23 ms instead of
/// 18.5 ms, the morph frame 49 ms instead of 39 ms; 3 to 8 rows measured the same.
pub(crate) const PREFETCH_ROWS: usize = 4;

/// From 40.24 positions to 16.16.
const SHIFT: u32 = 24 - 16;

/// Whether the CPU runs this kernel.
pub(super) fn available() -> bool {
    #[cfg(test)]
    if AVX2_ONLY.with(std::cell::Cell::get) {
        return false;
    }
    std::is_x86_feature_detected!("avx512f")
        && std::is_x86_feature_detected!("avx512bw")
        && std::is_x86_feature_detected!("avx512vbmi")
        && std::is_x86_feature_detected!("bmi2")
}

/// Fills `out` (3 bytes per pixel) from positions (sx, sy) + k·(dx, dy) in 40.24 fixed point.
///
/// # Safety
/// [`available`] must hold; every position's 2 × 2 footprint must lie inside the image with
/// 1 ≤ x0 < width − 3 and y0 ≥ 1 (the lanes' 16.16 positions may be slightly lower, and x is
/// rounded up to 1/256 px higher); `data` must be shorter than 2³¹ bytes and both image
/// sides below 32,768 px.
#[target_feature(enable = "avx512f,avx512bw,avx512vbmi,bmi2")]
pub(super) unsafe fn rgb8_bilinear(data: &[u8], stride: usize, out: &mut [u8], span: [i64; 4]) {
    let mut k = Kernel::new(stride, span);
    for group in out.chunks_mut(48) {
        let lanes = group.len() / 3;
        // SAFETY: the caller's footprint guarantee, passed on.
        let h = unsafe { k.next(data, lanes) };
        // SAFETY: `group` holds `lanes` pixels.
        unsafe { store(group, lanes, h) };
    }
}

/// `out` = (1 − t)·A + t·B, t = `t8` / 256, each image sampled along its own span as
/// [`rgb8_bilinear`] does.
///
/// # Safety
/// As [`rgb8_bilinear`], for both images (same row stride).
#[target_feature(enable = "avx512f,avx512bw,avx512vbmi,bmi2")]
pub(super) unsafe fn rgb8_blend(
    data: [&[u8]; 2],
    stride: usize,
    out: &mut [u8],
    spans: [[i64; 4]; 2],
    t8: u32,
) {
    let mut ka = Kernel::new(stride, spans[0]);
    let mut kb = Kernel::new(stride, spans[1]);
    // t in Q15; t = 1 becomes 32767/32768, which the final rounding absorbs.
    let t = _mm512_set1_epi16(((t8.min(256) * 32767 + 128) / 256) as i16);
    for group in out.chunks_mut(48) {
        let lanes = group.len() / 3;
        // SAFETY: the caller's footprint guarantee, passed on.
        let (a, b) = unsafe { (ka.next(data[0], lanes), kb.next(data[1], lanes)) };
        let mix = |a: __m512i, b: __m512i| {
            _mm512_add_epi16(a, _mm512_mulhrs_epi16(_mm512_sub_epi16(b, a), t))
        };
        // SAFETY: `group` holds `lanes` pixels.
        unsafe { store(group, lanes, [mix(a[0], b[0]), mix(a[1], b[1])]) };
    }
}

/// Sixteen bilinear RGB samples per step along a fixed-point span.
struct Kernel {
    x: i64,
    y: i64,
    step: (i64, i64),
    /// The 16.16 step per lane.
    lane_step: (i32, i32),
    offset: (__m512i, __m512i),
    stride: usize,
}

impl Kernel {
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn new(stride: usize, [sx, sy, dx, dy]: [i64; 4]) -> Kernel {
        let lanes = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
        let lane_step = ((dx >> SHIFT) as i32, (dy >> SHIFT) as i32);
        Kernel {
            x: sx,
            y: sy,
            step: (dx, dy),
            lane_step,
            offset: (
                _mm512_mullo_epi32(lanes, _mm512_set1_epi32(lane_step.0)),
                _mm512_mullo_epi32(lanes, _mm512_set1_epi32(lane_step.1)),
            ),
            stride,
        }
    }

    /// The next `lanes` (1–16) pixels as h = 128·value − 16384 per channel (16 bits; R, G, B
    /// and a meaningless fourth), in two halves: the first holds pixels 0, 1, 4, 5, 8, 9, 12,
    /// 13, the second 2, 3, 6, 7, 10, 11, 14, 15 (the order of byte unpacking within 128-bit
    /// lanes, which `store` undoes). Lanes beyond `lanes` hold garbage.
    ///
    /// # Safety
    /// AVX-512 F/BW/VBMI, BMI2; every corner of the `lanes` positions plus one byte inside
    /// `data`.
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512vbmi,bmi2")]
    unsafe fn next(&mut self, data: &[u8], lanes: usize) -> [__m512i; 2] {
        // x is rounded to 1/128 px (+1/512 px on top of the span's +1/512 px) before its
        // column and weight are split off, so a fraction rounding up moves to the next
        // column (hence the caller's x0 < width − 3 for exact positions).
        let (bx, by) = ((self.x >> SHIFT) as i32 + 128, (self.y >> SHIFT) as i32);
        let x = _mm512_add_epi32(_mm512_set1_epi32(bx), self.offset.0);
        let y = _mm512_add_epi32(_mm512_set1_epi32(by), self.offset.1);
        let (x0, y0) = (_mm512_srai_epi32::<16>(x), _mm512_srai_epi32::<16>(y));
        // The lanes' positions are linear in the lane: the extremes are the first and last.
        let last = lanes as i32 - 1;
        let (xa, xb) = (bx >> 16, (bx + last * self.lane_step.0) >> 16);
        let (ya, yb) = (by >> 16, (by + last * self.lane_step.1) >> 16);
        let (xmin, xmax, ymin, ymax) = (xa.min(xb), xa.max(xb), ya.min(yb), ya.max(yb));
        let stride = self.stride;
        let signed = _mm512_set1_epi8(-128);
        // Each row's corners in the slots: [top (lo, hi), bottom (lo, hi)].
        let rows = if xmax - xmin <= 19 && ymax - ymin <= 1 {
            // Permutes from windows of rows ymin, ymin + 1 (and ymin + 2) at column xmin;
            // each window holds the bytes of columns xmin … xmax + 1 (at most 63).
            let start = ymin as usize * stride + xmin as usize * 3;
            let bytes = (xmax - xmin + 2) as u32 * 3;
            let load_mask = (1u64 << bytes) - 1;
            prefetch(data, start + PREFETCH_ROWS * stride, 63);
            // SAFETY: the window's bytes are the footprints' own (inside `data`), the rest
            // is masked off (masked lanes are not accessed).
            let window = |row: usize| unsafe {
                _mm512_xor_si512(
                    _mm512_maskz_loadu_epi8(
                        load_mask,
                        data.as_ptr().add(start + row * stride) as *const i8,
                    ),
                    signed,
                )
            };
            // Byte indices of a pixel's left corner (b, b + 1, b + 2, b + 3) and right corner
            // (b + 3, …), interleaved into its slot as the unpacking of the gathers would.
            let rel = _mm512_sub_epi32(x0, _mm512_set1_epi32(xmin));
            let rel = _mm512_add_epi32(rel, _mm512_add_epi32(rel, rel));
            let left = _mm512_add_epi32(
                _mm512_mullo_epi32(rel, _mm512_set1_epi32(0x0101_0101)),
                _mm512_set1_epi32(0x0302_0100),
            );
            let right = _mm512_add_epi32(left, _mm512_set1_epi32(0x0303_0303));
            let ctrl = [
                _mm512_unpacklo_epi8(left, right),
                _mm512_unpackhi_epi8(left, right),
            ];
            let (r0, r1) = (window(0), window(1));
            let perm = |c: __m512i, w: __m512i| _mm512_permutexvar_epi8(c, w);
            if ymax == ymin {
                [
                    perm(ctrl[0], r0),
                    perm(ctrl[1], r0),
                    perm(ctrl[0], r1),
                    perm(ctrl[1], r1),
                ]
            } else {
                let r2 = window(2);
                // Lanes one row down, as masks of each half's 8 slots.
                let lower = u32::from(_mm512_cmpgt_epi32_mask(y0, _mm512_set1_epi32(ymin)));
                let half = [
                    _pext_u32(lower, 0x3333) as u8,
                    _pext_u32(lower, 0xcccc) as u8,
                ];
                let pick = |h: usize, a: __m512i, b: __m512i| {
                    _mm512_mask_blend_epi64(half[h], perm(ctrl[h], a), perm(ctrl[h], b))
                };
                [
                    pick(0, r0, r1),
                    pick(1, r0, r1),
                    pick(0, r1, r2),
                    pick(1, r1, r2),
                ]
            }
        } else {
            let index = _mm512_add_epi32(
                _mm512_mullo_epi32(y0, _mm512_set1_epi32(stride as i32)),
                _mm512_add_epi32(x0, _mm512_add_epi32(x0, x0)),
            );
            prefetch(
                data,
                (ymin as usize + PREFETCH_ROWS) * stride + xmin as usize * 3,
                (xmax - xmin) as usize * 3 + 5,
            );
            let zero = _mm512_setzero_si512();
            let mask = (1u32 << lanes).wrapping_sub(1) as u16;
            let base = data.as_ptr();
            // SAFETY: the caller guarantees every corner of the unmasked lanes plus one byte
            // is inside `data`; masked lanes are not accessed.
            let gather = |offset: usize| unsafe {
                _mm512_xor_si512(
                    _mm512_mask_i32gather_epi32::<1>(
                        zero,
                        mask,
                        index,
                        base.add(offset) as *const i32,
                    ),
                    signed,
                )
            };
            let (p00, p01) = (gather(0), gather(3));
            let (p10, p11) = (gather(stride), gather(stride + 3));
            [
                _mm512_unpacklo_epi8(p00, p01),
                _mm512_unpackhi_epi8(p00, p01),
                _mm512_unpacklo_epi8(p10, p11),
                _mm512_unpackhi_epi8(p10, p11),
            ]
        };
        // Horizontal weights (128 − fx, fx) in 1/128 px as byte pairs repeated over each
        // slot; vertical fy·128 (fy in 1/256 px) as 16-bit words.
        let fx = _mm512_and_si512(_mm512_srai_epi32::<9>(x), _mm512_set1_epi32(127));
        let pair = _mm512_or_si512(
            _mm512_sub_epi32(_mm512_set1_epi32(128), fx),
            _mm512_slli_epi32::<8>(fx),
        );
        let wx = _mm512_or_si512(pair, _mm512_slli_epi32::<16>(pair));
        let fy = _mm512_slli_epi32::<7>(_mm512_and_si512(
            _mm512_srai_epi32::<8>(y),
            _mm512_set1_epi32(255),
        ));
        let wy = _mm512_or_si512(fy, _mm512_slli_epi32::<16>(fy));
        let (wx, wy) = (
            [_mm512_unpacklo_epi32(wx, wx), _mm512_unpackhi_epi32(wx, wx)],
            [_mm512_unpacklo_epi32(wy, wy), _mm512_unpackhi_epi32(wy, wy)],
        );
        self.x += lanes as i64 * self.step.0;
        self.y += lanes as i64 * self.step.1;
        let row = |h: usize| {
            let top = _mm512_maddubs_epi16(wx[h], rows[h]);
            let bottom = _mm512_maddubs_epi16(wx[h], rows[2 + h]);
            _mm512_add_epi16(
                top,
                _mm512_mulhrs_epi16(_mm512_sub_epi16(bottom, top), wy[h]),
            )
        };
        [row(0), row(1)]
    }
}

/// Prefetches the cache lines holding `data[at]` and `data[at + len]` (addresses outside
/// `data` are harmless: a prefetch never faults).
#[inline]
#[target_feature(enable = "sse")]
pub(crate) fn prefetch(data: &[u8], at: usize, len: usize) {
    let p = data.as_ptr().wrapping_add(at) as *const i8;
    _mm_prefetch::<_MM_HINT_T0>(p);
    _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(len));
}

/// Rounds h (see [`Kernel::next`]) to 8-bit RGB and writes `lanes` pixels at the start of
/// `group`.
///
/// # Safety
/// AVX-512 F/BW/VBMI; `group` holds at least `lanes` × 3 bytes.
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512vbmi")]
unsafe fn store(group: &mut [u8], lanes: usize, h: [__m512i; 2]) {
    let round = |v: __m512i| _mm512_srli_epi16::<7>(_mm512_add_epi16(v, _mm512_set1_epi16(16448)));
    // Packing the halves' words back to bytes puts the pixels in order, RGBx each.
    let rgbx = _mm512_packus_epi16(round(h[0]), round(h[1]));
    let pack = _mm512_set_epi8(
        0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 62, 61, 60, 58, 57, 56, 54, 53, 52, 50, 49,
        48, 46, 45, 44, 42, 41, 40, 38, 37, 36, 34, 33, 32, 30, 29, 28, 26, 25, 24, 22, 21, 20, 18,
        17, 16, 14, 13, 12, 10, 9, 8, 6, 5, 4, 2, 1, 0,
    );
    let pixels = _mm512_permutexvar_epi8(pack, rgbx);
    let mask = (1u64 << (3 * lanes)) - 1;
    // SAFETY: the mask covers `lanes` × 3 bytes, inside `group`.
    unsafe { _mm512_mask_storeu_epi8(group.as_mut_ptr() as *mut i8, mask, pixels) };
}

#[cfg(test)]
thread_local! {
    static AVX2_ONLY: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs `f` with this kernel switched off on the calling thread, so that tests reach the
/// AVX2 kernel on CPUs that have both.
#[cfg(test)]
pub(crate) fn without<R>(f: impl FnOnce() -> R) -> R {
    AVX2_ONLY.with(|c| c.set(true));
    let r = f();
    AVX2_ONLY.with(|c| c.set(false));
    r
}
