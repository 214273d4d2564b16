//! The 8-bit RGB bilinear kernel with AVX2: eight pixels at a time, corners fetched with
//! gathers, two channels per 16-bit multiply (each lerp rounds to nearest, so results may
//! differ from the scalar kernel by one level).
//! Used where the CPU lacks AVX-512 VBMI ([`super::bilinear_avx512`]).

use super::bilinear_fixed::FRAC;
use crate::raster::bilinear_avx512::prefetch;
use std::arch::x86_64::*;

/// From 40.24 positions to 16.16.
const SHIFT: u32 = FRAC - 16;

#[inline]
#[target_feature(enable = "avx2")]
fn lerp(a: __m256i, b: __m256i, wa: __m256i, wb: __m256i) -> __m256i {
    let round = _mm256_set1_epi32(0x0080_0080);
    let sum = _mm256_add_epi16(
        _mm256_add_epi16(_mm256_mullo_epi16(a, wa), _mm256_mullo_epi16(b, wb)),
        round,
    );
    _mm256_srli_epi16::<8>(sum)
}

/// Weights (256 − f, f), each in both 16-bit halves of every lane.
#[inline]
#[target_feature(enable = "avx2")]
fn weights(f: __m256i) -> (__m256i, __m256i) {
    let g = _mm256_sub_epi32(_mm256_set1_epi32(256), f);
    (
        _mm256_or_si256(g, _mm256_slli_epi32::<16>(g)),
        _mm256_or_si256(f, _mm256_slli_epi32::<16>(f)),
    )
}

/// Fills `out` (a multiple of 24 bytes: groups of 8 RGB pixels) from positions
/// (sx, sy) + k·(dx, dy) in 40.24 fixed point.
///
/// # Safety
/// AVX2 must be available, every position's 2 × 2 footprint must lie inside the image
/// with 1 ≤ x0 < width − 2 and y0 ≥ 1 (the lanes' 16.16 positions may be slightly
/// lower), and `data` must be shorter than 2³¹ bytes.
#[target_feature(enable = "avx2")]
pub(crate) unsafe fn rgb8_bilinear_groups(
    data: &[u8],
    stride: usize,
    out: &mut [u8],
    span: [i64; 4],
) {
    let mut k = Kernel::new(stride, span);
    for group in out.chunks_exact_mut(24) {
        // SAFETY: the caller's footprint guarantee, passed on.
        let (rb, g) = unsafe { k.next(data) };
        store(group, rb, g);
    }
}

/// `out` = (1 − t)·A + t·B, t = `t8` / 256, each image sampled along its own span
/// (40.24 fixed point) as [`rgb8_bilinear_groups`] does.
///
/// # Safety
/// As [`rgb8_bilinear_groups`], for both images (same row stride).
#[target_feature(enable = "avx2")]
pub(crate) unsafe fn rgb8_blend_groups(
    data: [&[u8]; 2],
    stride: usize,
    out: &mut [u8],
    spans: [[i64; 4]; 2],
    t8: u32,
) {
    let mut ka = Kernel::new(stride, spans[0]);
    let mut kb = Kernel::new(stride, spans[1]);
    let (wa, wb) = (
        _mm256_set1_epi16((256 - t8) as i16),
        _mm256_set1_epi16(t8 as i16),
    );
    for group in out.chunks_exact_mut(24) {
        // SAFETY: the caller's footprint guarantee, passed on.
        let ((rb_a, g_a), (rb_b, g_b)) = unsafe { (ka.next(data[0]), kb.next(data[1])) };
        store(group, lerp(rb_a, rb_b, wa, wb), lerp(g_a, g_b, wa, wb));
    }
}

/// Eight bilinear RGB samples per step along a fixed-point span.
struct Kernel {
    x: i64,
    y: i64,
    step: (i64, i64),
    offset: (__m256i, __m256i),
    stride: usize,
}

impl Kernel {
    #[inline]
    #[target_feature(enable = "avx2")]
    fn new(stride: usize, [sx, sy, dx, dy]: [i64; 4]) -> Kernel {
        let lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        Kernel {
            x: sx,
            y: sy,
            step: (dx, dy),
            offset: (
                _mm256_mullo_epi32(lanes, _mm256_set1_epi32((dx >> SHIFT) as i32)),
                _mm256_mullo_epi32(lanes, _mm256_set1_epi32((dy >> SHIFT) as i32)),
            ),
            stride,
        }
    }

    /// The next 8 pixels as (red|blue, green) in 16-bit halves of each 32-bit lane.
    ///
    /// # Safety
    /// AVX2; every corner of the 8 positions plus one byte inside `data`.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn next(&mut self, data: &[u8]) -> (__m256i, __m256i) {
        let mask = _mm256_set1_epi32(0x00ff_00ff);
        let byte = _mm256_set1_epi32(255);
        let x = _mm256_add_epi32(_mm256_set1_epi32((self.x >> SHIFT) as i32), self.offset.0);
        let y = _mm256_add_epi32(_mm256_set1_epi32((self.y >> SHIFT) as i32), self.offset.1);
        let (x0, y0) = (_mm256_srai_epi32::<16>(x), _mm256_srai_epi32::<16>(y));
        let (fx, fy) = (
            _mm256_and_si256(_mm256_srai_epi32::<8>(x), byte),
            _mm256_and_si256(_mm256_srai_epi32::<8>(y), byte),
        );
        let index = _mm256_add_epi32(
            _mm256_mullo_epi32(y0, _mm256_set1_epi32(self.stride as i32)),
            _mm256_add_epi32(x0, _mm256_add_epi32(x0, x0)),
        );
        let stride = self.stride;
        let (x0s, y0s) = ((self.x >> FRAC) as usize, (self.y >> FRAC) as usize);
        let rows = crate::raster::bilinear_avx512::PREFETCH_ROWS;
        prefetch(data, (y0s + rows) * stride + x0s * 3, 27);
        let base = data.as_ptr() as *const i32;
        // SAFETY (all four): the caller guarantees every corner plus one byte is inside `data`.
        let p00 = unsafe { _mm256_i32gather_epi32::<1>(base, index) };
        let p01 = unsafe { _mm256_i32gather_epi32::<1>(base.byte_add(3), index) };
        let p10 = unsafe { _mm256_i32gather_epi32::<1>(base.byte_add(stride), index) };
        let p11 = unsafe { _mm256_i32gather_epi32::<1>(base.byte_add(stride + 3), index) };
        let (wx0, wx1) = weights(fx);
        let (wy0, wy1) = weights(fy);
        let rb = |p: __m256i| _mm256_and_si256(p, mask);
        let g = |p: __m256i| _mm256_and_si256(_mm256_srli_epi32::<8>(p), mask);
        self.x += 8 * self.step.0;
        self.y += 8 * self.step.1;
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

/// Packs (red|blue, green) lanes into 8 RGB pixels (24 bytes).
#[inline]
#[target_feature(enable = "avx2")]
fn store(group: &mut [u8], rb: __m256i, g: __m256i) {
    let pack = _mm256_setr_epi8(
        0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1, 0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13,
        14, -1, -1, -1, -1,
    );
    let pixels = _mm256_shuffle_epi8(_mm256_or_si256(rb, _mm256_slli_epi32::<8>(g)), pack);
    let mut bytes = [0u8; 32];
    // SAFETY: `bytes` is 32 bytes, the size of one __m256i.
    unsafe { _mm256_storeu_si256(bytes.as_mut_ptr() as *mut __m256i, pixels) };
    group[..12].copy_from_slice(&bytes[..12]);
    group[12..].copy_from_slice(&bytes[16..28]);
}
