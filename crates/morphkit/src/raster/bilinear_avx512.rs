//! The 8-bit RGB bilinear span kernel with AVX-512 (F, BW, VBMI): sixteen pixels per step,
//! with the corners fetched by byte permutes instead of gathers.
//!
//! Along an affine span, sixteen consecutive output pixels usually sample a short stretch of
//! at most two source rows: when their x0 (the left corners' column) spans at most 19
//! columns and their y0 at most 2 rows, the 2 × 2 footprints of all sixteen lie in three
//! 64-byte windows (rows y0min … y0min + 2, columns x0min … x0min + 20). Each window is one
//! masked load, and one `vpermb` per window and corner column puts every pixel's corner into
//! its lane, where the AVX2 kernel needs a gather of 8 per corner. Groups that are spread
//! wider (a strong minification, or steep spans) fall back to masked 16-lane gathers. The
//! arithmetic is the AVX2 kernel's: 16.16 lane positions, 8-bit weights, two channels per
//! 16-bit multiply, each lerp rounded to nearest. The last group of a span is masked, so any
//! length runs here.
//!
//! Measured on the 4096² benchmark warp (`benchmarks/warp.sh`), this replaced the AVX2
//! kernel's gathers where the CPU has AVX-512 VBMI; see BENCHMARKS.md.

use std::arch::x86_64::*;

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
}

/// Fills `out` (3 bytes per pixel) from positions (sx, sy) + k·(dx, dy) in 40.24 fixed point.
///
/// # Safety
/// [`available`] must hold; every position's 2 × 2 footprint must lie inside the image with
/// 1 ≤ x0 < width − 2 and y0 ≥ 1 (the lanes' 16.16 positions may be slightly lower); `data`
/// must be shorter than 2³¹ bytes and both image sides below 32,768 px.
#[target_feature(enable = "avx512f,avx512bw,avx512vbmi")]
pub(super) unsafe fn rgb8_bilinear(data: &[u8], stride: usize, out: &mut [u8], span: [i64; 4]) {
    let mut k = Kernel::new(stride, span);
    for group in out.chunks_mut(48) {
        let lanes = group.len() / 3;
        // SAFETY: the caller's footprint guarantee, passed on.
        let (rb, g) = unsafe { k.next(data, lanes) };
        // SAFETY: `group` holds `lanes` pixels.
        unsafe { store(group, lanes, rb, g) };
    }
}

/// `out` = (1 − t)·A + t·B, t = `t8` / 256, each image sampled along its own span as
/// [`rgb8_bilinear`] does.
///
/// # Safety
/// As [`rgb8_bilinear`], for both images (same row stride).
#[target_feature(enable = "avx512f,avx512bw,avx512vbmi")]
pub(super) unsafe fn rgb8_blend(
    data: [&[u8]; 2],
    stride: usize,
    out: &mut [u8],
    spans: [[i64; 4]; 2],
    t8: u32,
) {
    let mut ka = Kernel::new(stride, spans[0]);
    let mut kb = Kernel::new(stride, spans[1]);
    let (wa, wb) = (
        _mm512_set1_epi16((256 - t8) as i16),
        _mm512_set1_epi16(t8 as i16),
    );
    for group in out.chunks_mut(48) {
        let lanes = group.len() / 3;
        // SAFETY: the caller's footprint guarantee, passed on.
        let ((rb_a, g_a), (rb_b, g_b)) =
            unsafe { (ka.next(data[0], lanes), kb.next(data[1], lanes)) };
        // SAFETY: `group` holds `lanes` pixels.
        unsafe {
            store(
                group,
                lanes,
                lerp(rb_a, rb_b, wa, wb),
                lerp(g_a, g_b, wa, wb),
            )
        };
    }
}

/// (a·wa + b·wb + 128) >> 8 in each 16-bit half.
#[inline]
#[target_feature(enable = "avx512f,avx512bw")]
fn lerp(a: __m512i, b: __m512i, wa: __m512i, wb: __m512i) -> __m512i {
    let sum = _mm512_add_epi16(
        _mm512_add_epi16(_mm512_mullo_epi16(a, wa), _mm512_mullo_epi16(b, wb)),
        _mm512_set1_epi16(128),
    );
    _mm512_srli_epi16::<8>(sum)
}

/// Weights (256 − f, f), each in both 16-bit halves of every lane.
#[inline]
#[target_feature(enable = "avx512f,avx512bw")]
fn weights(f: __m512i) -> (__m512i, __m512i) {
    let g = _mm512_sub_epi32(_mm512_set1_epi32(256), f);
    (
        _mm512_or_si512(g, _mm512_slli_epi32::<16>(g)),
        _mm512_or_si512(f, _mm512_slli_epi32::<16>(f)),
    )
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

    /// The next `lanes` (1–16) pixels as (red|blue, green) in the 16-bit halves of each
    /// 32-bit lane (lanes beyond `lanes` hold garbage).
    ///
    /// # Safety
    /// AVX-512 F/BW/VBMI; every corner of the `lanes` positions plus one byte inside `data`.
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512vbmi")]
    unsafe fn next(&mut self, data: &[u8], lanes: usize) -> (__m512i, __m512i) {
        let (bx, by) = ((self.x >> SHIFT) as i32, (self.y >> SHIFT) as i32);
        let x = _mm512_add_epi32(_mm512_set1_epi32(bx), self.offset.0);
        let y = _mm512_add_epi32(_mm512_set1_epi32(by), self.offset.1);
        let (x0, y0) = (_mm512_srai_epi32::<16>(x), _mm512_srai_epi32::<16>(y));
        // The lanes' positions are linear in the lane: the extremes are the first and last.
        let last = lanes as i32 - 1;
        let (xa, xb) = (bx >> 16, (bx + last * self.lane_step.0) >> 16);
        let (ya, yb) = (by >> 16, (by + last * self.lane_step.1) >> 16);
        let (xmin, xmax, ymin, ymax) = (xa.min(xb), xa.max(xb), ya.min(yb), ya.max(yb));
        let mask = (1u32 << lanes).wrapping_sub(1) as u16;
        let stride = self.stride;
        let (p00, p01, p10, p11) = if xmax - xmin <= 19 && ymax - ymin <= 1 {
            // Permutes from windows of rows ymin, ymin + 1 (and ymin + 2) at column xmin;
            // each window holds the bytes of columns xmin … xmax + 1 (at most 63).
            let start = ymin as usize * stride + xmin as usize * 3;
            let bytes = (xmax - xmin + 2) as u32 * 3;
            let load_mask = (1u64 << bytes) - 1;
            // SAFETY: the window's bytes are the footprints' own (inside `data`), the rest
            // is masked off (masked lanes are not accessed).
            let window = |row: usize| unsafe {
                _mm512_maskz_loadu_epi8(
                    load_mask,
                    data.as_ptr().add(start + row * stride) as *const i8,
                )
            };
            let rel = _mm512_sub_epi32(x0, _mm512_set1_epi32(xmin));
            let rel = _mm512_add_epi32(rel, _mm512_add_epi32(rel, rel));
            let left = _mm512_add_epi32(
                _mm512_mullo_epi32(rel, _mm512_set1_epi32(0x0101_0101)),
                _mm512_set1_epi32(0x0302_0100),
            );
            let right = _mm512_add_epi32(left, _mm512_set1_epi32(0x0303_0303));
            let (r0, r1) = (window(0), window(1));
            if ymax == ymin {
                (
                    _mm512_permutexvar_epi8(left, r0),
                    _mm512_permutexvar_epi8(right, r0),
                    _mm512_permutexvar_epi8(left, r1),
                    _mm512_permutexvar_epi8(right, r1),
                )
            } else {
                let r2 = window(2);
                let lower = _mm512_cmpgt_epi32_mask(y0, _mm512_set1_epi32(ymin));
                let pick = |c: __m512i, a: __m512i, b: __m512i| {
                    _mm512_mask_blend_epi32(
                        lower,
                        _mm512_permutexvar_epi8(c, a),
                        _mm512_permutexvar_epi8(c, b),
                    )
                };
                (
                    pick(left, r0, r1),
                    pick(right, r0, r1),
                    pick(left, r1, r2),
                    pick(right, r1, r2),
                )
            }
        } else {
            let index = _mm512_add_epi32(
                _mm512_mullo_epi32(y0, _mm512_set1_epi32(stride as i32)),
                _mm512_add_epi32(x0, _mm512_add_epi32(x0, x0)),
            );
            let zero = _mm512_setzero_si512();
            let base = data.as_ptr();
            // SAFETY (all four): the caller guarantees every corner of the unmasked lanes plus
            // one byte is inside `data`; masked lanes are not accessed.
            unsafe {
                (
                    _mm512_mask_i32gather_epi32::<1>(zero, mask, index, base as *const i32),
                    _mm512_mask_i32gather_epi32::<1>(zero, mask, index, base.add(3) as *const i32),
                    _mm512_mask_i32gather_epi32::<1>(
                        zero,
                        mask,
                        index,
                        base.add(stride) as *const i32,
                    ),
                    _mm512_mask_i32gather_epi32::<1>(
                        zero,
                        mask,
                        index,
                        base.add(stride + 3) as *const i32,
                    ),
                )
            }
        };
        let byte = _mm512_set1_epi32(255);
        let (fx, fy) = (
            _mm512_and_si512(_mm512_srai_epi32::<8>(x), byte),
            _mm512_and_si512(_mm512_srai_epi32::<8>(y), byte),
        );
        let (wx0, wx1) = weights(fx);
        let (wy0, wy1) = weights(fy);
        let channels = _mm512_set1_epi32(0x00ff_00ff);
        let rb = |p: __m512i| _mm512_and_si512(p, channels);
        let g = |p: __m512i| _mm512_and_si512(_mm512_srli_epi32::<8>(p), channels);
        self.x += lanes as i64 * self.step.0;
        self.y += lanes as i64 * self.step.1;
        (
            lerp(
                lerp(rb(p00), rb(p01), wx0, wx1),
                lerp(rb(p10), rb(p11), wx0, wx1),
                wy0,
                wy1,
            ),
            lerp(
                lerp(g(p00), g(p01), wx0, wx1),
                lerp(g(p10), g(p11), wx0, wx1),
                wy0,
                wy1,
            ),
        )
    }
}

/// Packs (red|blue, green) lanes into `lanes` RGB pixels at the start of `group`.
///
/// # Safety
/// AVX-512 F/BW/VBMI; `group` holds at least `lanes` × 3 bytes.
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512vbmi")]
unsafe fn store(group: &mut [u8], lanes: usize, rb: __m512i, g: __m512i) {
    let pack = _mm512_set_epi8(
        0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 62, 61, 60, 58, 57, 56, 54, 53, 52, 50, 49,
        48, 46, 45, 44, 42, 41, 40, 38, 37, 36, 34, 33, 32, 30, 29, 28, 26, 25, 24, 22, 21, 20, 18,
        17, 16, 14, 13, 12, 10, 9, 8, 6, 5, 4, 2, 1, 0,
    );
    let pixels = _mm512_permutexvar_epi8(pack, _mm512_or_si512(rb, _mm512_slli_epi32::<8>(g)));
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
