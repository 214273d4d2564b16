//! Interpolating an image between pixel centres.
//!
//! - **Nearest**: the pixel whose square contains the point.
//! - **Bilinear**: the 2 × 2 pixel centres around the point, weights (1 − fx, fx) × (1 − fy, fy).
//! - **Bicubic**: the 4 × 4 neighbourhood with Keys' cubic convolution kernel, a = −0.5
//!   (Catmull–Rom; Keys 1981), which interpolates and reproduces quadratics. It can overshoot;
//!   results are clamped to the sample range.
//!
//! Positions are quantised to 1/4096 px (the 8-bit bilinear fast path of
//! [`affine_span`](crate::raster::span::affine_span) to 1/256 px).
//! Outside the image the nearest edge pixel is used (clamp-to-edge). Images with alpha are
//! interpolated premultiplied: colour = Σ wᵢ aᵢ cᵢ / Σ wᵢ aᵢ and alpha = Σ wᵢ aᵢ, so that
//! transparent pixels do not bleed their (meaningless) colour into the result. Where every
//! contributing pixel is fully transparent the colour is interpolated with the plain weights,
//! so that sampling exactly at a pixel centre always returns that pixel unchanged.

use super::image::{Image, Sample};

/// Interpolation method. Default value: bilinear.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Interpolation {
    Nearest,
    #[default]
    Bilinear,
    Bicubic,
}

/// Keys' cubic convolution kernel with a = −0.5.
#[inline(always)]
fn keys(t: f32) -> f32 {
    let t = t.abs();
    if t < 1.0 {
        (1.5 * t - 2.5) * t * t + 1.0
    } else if t < 2.0 {
        ((-0.5 * t + 2.5) * t - 4.0) * t + 2.0
    } else {
        0.0
    }
}

/// Samples `img` at (x, y) into `out` (one value per channel, in the sample's own range
/// 0 … `T::MAX`, not yet rounded).
#[inline]
pub fn sample<T: Sample>(
    img: &Image<T>,
    x: f32,
    y: f32,
    interpolation: Interpolation,
    out: &mut [f32],
) {
    let (w, h) = (img.width as isize, img.height as isize);
    let clamp_x = |i: isize| i.clamp(0, w - 1) as usize;
    let clamp_y = |j: isize| j.clamp(0, h - 1) as usize;
    let c = img.channels;
    match interpolation {
        Interpolation::Nearest => {
            let px = img.pixel(
                clamp_x((x + 0.5).floor() as isize),
                clamp_y((y + 0.5).floor() as isize),
            );
            for (o, v) in out.iter_mut().zip(px) {
                *o = v.to_f32();
            }
        }
        Interpolation::Bilinear | Interpolation::Bicubic => {
            // Positions are quantised to 1/4096 px, so that a position within rounding error
            // of a pixel centre samples exactly that pixel.
            let (x, y) = ((x * 4096.0).round() / 4096.0, (y * 4096.0).round() / 4096.0);
            let (x0, y0) = (x.floor(), y.floor());
            let (fx, fy) = (x - x0, y - y0);
            let (x0, y0) = (x0 as isize, y0 as isize);
            let (wx, wy, base): ([f32; 4], [f32; 4], isize) =
                if interpolation == Interpolation::Bilinear {
                    ([1.0 - fx, fx, 0.0, 0.0], [1.0 - fy, fy, 0.0, 0.0], 0)
                } else {
                    (
                        [keys(1.0 + fx), keys(fx), keys(1.0 - fx), keys(2.0 - fx)],
                        [keys(1.0 + fy), keys(fy), keys(1.0 - fy), keys(2.0 - fy)],
                        -1,
                    )
                };
            let taps = if interpolation == Interpolation::Bilinear {
                2
            } else {
                4
            };
            out[..c].iter_mut().for_each(|o| *o = 0.0);
            let alpha = img.has_alpha();
            let mut weight_alpha = 0.0f32;
            let mut plain = [0.0f32; 4];
            for (j, &wyj) in wy.iter().enumerate().take(taps) {
                if wyj == 0.0 {
                    continue;
                }
                let row = img.row(clamp_y(y0 + base + j as isize));
                for (i, &wxi) in wx.iter().enumerate().take(taps) {
                    let wgt = wxi * wyj;
                    if wgt == 0.0 {
                        continue;
                    }
                    let xi = clamp_x(x0 + base + i as isize) * c;
                    let px = &row[xi..xi + c];
                    if alpha {
                        let a = px[c - 1].to_f32() * wgt;
                        weight_alpha += a;
                        for k in 0..c - 1 {
                            out[k] += a * px[k].to_f32();
                            plain[k] += wgt * px[k].to_f32();
                        }
                    } else {
                        for k in 0..c {
                            out[k] += wgt * px[k].to_f32();
                        }
                    }
                }
            }
            if alpha {
                for (o, p) in out[..c - 1].iter_mut().zip(plain) {
                    *o = if weight_alpha > 0.0 {
                        *o / weight_alpha
                    } else {
                        p
                    };
                }
                out[c - 1] = weight_alpha;
            }
        }
    }
}

/// Bilinear interpolation of an 8-bit image without alpha along an affine span, in fixed
/// point: positions advance by integer steps with 24 fractional bits (drift below 1e-4 px
/// over 4096 px), weights have 8 bits (positions rounded to 1/256 px). Spans whose 2 × 2
/// footprint stays inside the image run without clamping.
pub(crate) fn bilinear_span_u8(
    img: &Image<u8>,
    out: &mut [u8],
    out_channels: usize,
    start: [f64; 2],
    step: [f64; 2],
) {
    match (img.channels, out_channels) {
        (1, 1) => bilinear_span::<1, 1>(img, out, start, step),
        (1, 2) => bilinear_span::<1, 2>(img, out, start, step),
        (3, 3) => bilinear_span::<3, 3>(img, out, start, step),
        (3, 4) => bilinear_span::<3, 4>(img, out, start, step),
        _ => unreachable!("images without alpha have 1 or 3 channels"),
    }
}

const FRAC: u32 = 24;

/// A span's start and step in 40.24 fixed point, the start rounded to the nearest 1/256 px.
fn fixed_span(start: [f64; 2], step: [f64; 2]) -> [i64; 4] {
    let one = (1i64 << FRAC) as f64;
    // Round positions to the nearest 1/256 px by adding half of that once.
    let half = 1i64 << (FRAC - 9);
    let fixed = |v: f64| (v * one).clamp(-9e18, 9e18) as i64;
    [
        fixed(start[0]) + half,
        fixed(start[1]) + half,
        fixed(step[0]),
        fixed(step[1]),
    ]
}

/// The last position of an n-pixel fixed-point span.
fn span_end([sx, sy, dx, dy]: [i64; 4], n: usize) -> (i64, i64) {
    let last = (n - 1) as i64;
    (
        sx.saturating_add(dx.saturating_mul(last)),
        sy.saturating_add(dy.saturating_mul(last)),
    )
}

/// Whether every position of the span has its 2 × 2 footprint inside the image (the
/// position moves linearly, so checking both ends suffices).
fn footprint_inside<T>(img: &Image<T>, span: [i64; 4], n: usize) -> bool {
    let (w, h) = (img.width as i64, img.height as i64);
    let inside = |x: i64, y: i64| {
        let (x0, y0) = (x >> FRAC, y >> FRAC);
        x0 >= 0 && y0 >= 0 && x0 < w - 1 && y0 < h - 1
    };
    let end = span_end(span, n);
    inside(span[0], span[1]) && inside(end.0, end.1)
}

/// Whether the AVX2 RGB kernel may run on a span whose footprint is inside the image: at
/// least one group of 8, 4-byte gathers within rows (x0 < w − 2), positions that fit 16.16
/// fixed point in 32 bits (both sides below 32,768 px), 32-bit offsets.
#[cfg(target_arch = "x86_64")]
fn vector_ok(img: &Image<u8>, span: [i64; 4], n: usize) -> bool {
    n >= 8
        && img.channels == 3
        && img.width < 32_768
        && img.height < 32_768
        && img.data.len() < (1 << 31) - 64
        && (span[0].max(span_end(span, n).0) >> FRAC) < img.width as i64 - 2
        && std::is_x86_feature_detected!("avx2")
}

/// The fused morph kernel: `out` (8-bit RGB) = (1 − t)·A + t·B with A and B sampled
/// bilinearly along their own affine spans, t = `t8` / 256, for as many whole groups of 8
/// pixels as the AVX2 kernel can take; returns the pixels written (a prefix of `out`, 0
/// when the spans leave their images or the CPU lacks AVX2). The rest is the caller's.
pub(crate) fn bilinear_blend_span_u8(
    a: &Image<u8>,
    b: &Image<u8>,
    out: &mut [u8],
    spans: [([f64; 2], [f64; 2]); 2],
    t8: u32,
) -> usize {
    let n = out.len() / 3;
    if n < 8 || a.channels != 3 || b.channels != 3 || a.width != b.width {
        return 0;
    }
    let (fa, fb) = (
        fixed_span(spans[0].0, spans[0].1),
        fixed_span(spans[1].0, spans[1].1),
    );
    #[cfg(target_arch = "x86_64")]
    if footprint_inside(a, fa, n)
        && footprint_inside(b, fb, n)
        && vector_ok(a, fa, n)
        && vector_ok(b, fb, n)
    {
        let groups = n / 8;
        // SAFETY: AVX2 is available and both spans satisfy the kernel's footprint conditions
        // (checked above); the output slice holds `groups` × 24 bytes.
        unsafe {
            avx2::rgb8_blend_groups(
                [&a.data, &b.data],
                a.width * 3,
                &mut out[..groups * 24],
                [fa, fb],
                t8.min(256),
            )
        };
        return groups * 8;
    }
    let _ = (fa, fb, t8);
    0
}

fn bilinear_span<const C: usize, const OC: usize>(
    img: &Image<u8>,
    out: &mut [u8],
    start: [f64; 2],
    step: [f64; 2],
) {
    let n = out.len() / OC;
    if n == 0 {
        return;
    }
    let [mut sx, mut sy, dx, dy] = fixed_span(start, step);
    let (w, h) = (img.width as i64, img.height as i64);
    let stride = img.width * C;
    let data = &img.data[..];
    let weights = |x: i64, y: i64| {
        (
            ((x >> (FRAC - 8)) & 255) as u32,
            ((y >> (FRAC - 8)) & 255) as u32,
        )
    };
    if footprint_inside(img, [sx, sy, dx, dy], n) {
        let mut done = 0;
        #[cfg(target_arch = "x86_64")]
        if C == 3 && OC == 3 && vector_ok(img, [sx, sy, dx, dy], n) {
            let groups = n / 8;
            // SAFETY: AVX2 is available (checked above); every position of the span has its
            // 2 × 2 footprint inside the image with x0 < w − 2, so each 4-byte gather at a
            // corner stays inside its row; the output slice holds `groups` × 24 bytes.
            (sx, sy) = unsafe {
                avx2::rgb8_bilinear_groups(data, stride, &mut out[..groups * 24], [sx, sy, dx, dy])
            };
            done = groups * 8;
        }
        for px in out[done * OC..].chunks_exact_mut(OC) {
            let i = (sy >> FRAC) as usize * stride + (sx >> FRAC) as usize * C;
            let (fx, fy) = weights(sx, sy);
            // The position moves linearly along the span and both ends have 0 ≤ x0 < w − 1 and
            // 0 ≤ y0 < h − 1, so the 2 × 2 footprint of every pixel is inside the image.
            let (top, bottom) = (&data[i..i + 2 * C], &data[i + stride..i + stride + 2 * C]);
            for (ch, o) in px[..C].iter_mut().enumerate() {
                let t = u32::from(top[ch]) * (256 - fx) + u32::from(top[C + ch]) * fx;
                let b = u32::from(bottom[ch]) * (256 - fx) + u32::from(bottom[C + ch]) * fx;
                *o = ((t * (256 - fy) + b * fy + 32768) >> 16) as u8;
            }
            if OC > C {
                px[C] = 255;
            }
            sx += dx;
            sy += dy;
        }
        return;
    }
    for px in out.chunks_exact_mut(OC) {
        let (x0, y0) = (sx >> FRAC, sy >> FRAC);
        let (fx, fy) = weights(sx, sy);
        let (xa, xb) = (
            x0.clamp(0, w - 1) as usize * C,
            (x0 + 1).clamp(0, w - 1) as usize * C,
        );
        let (ya, yb) = (
            y0.clamp(0, h - 1) as usize * stride,
            (y0 + 1).clamp(0, h - 1) as usize * stride,
        );
        for ch in 0..C {
            let t = u32::from(data[ya + xa + ch]) * (256 - fx) + u32::from(data[ya + xb + ch]) * fx;
            let b = u32::from(data[yb + xa + ch]) * (256 - fx) + u32::from(data[yb + xb + ch]) * fx;
            px[ch] = ((t * (256 - fy) + b * fy + 32768) >> 16) as u8;
        }
        if OC > C {
            px[C] = 255;
        }
        sx = sx.saturating_add(dx);
        sy = sy.saturating_add(dy);
    }
}

/// The 8-bit RGB bilinear kernel with AVX2: eight pixels at a time, corners fetched with
/// gathers, two channels per 16-bit multiply (each lerp rounds to nearest, so results may
/// differ from the scalar kernel by one level).
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::FRAC;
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
    /// (sx, sy) + k·(dx, dy) in 40.24 fixed point; returns the position after the last pixel.
    ///
    /// # Safety
    /// AVX2 must be available, every position's 2 × 2 footprint must lie inside the image
    /// with x0 < width − 2, and `data` must be shorter than 2³¹ bytes.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn rgb8_bilinear_groups(
        data: &[u8],
        stride: usize,
        out: &mut [u8],
        span: [i64; 4],
    ) -> (i64, i64) {
        let mut k = Kernel::new(stride, span);
        for group in out.chunks_exact_mut(24) {
            // SAFETY: the caller's footprint guarantee, passed on.
            let (rb, g) = unsafe { k.next(data) };
            store(group, rb, g);
        }
        k.position()
    }

    /// `out` = (1 − t)·A + t·B, t = `t8` / 256, each image sampled along its own span
    /// (40.24 fixed point) as [`rgb8_bilinear_groups`] does.
    ///
    /// # Safety
    /// As [`rgb8_bilinear_groups`], for both images (same row stride).
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn rgb8_blend_groups(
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

        fn position(&self) -> (i64, i64) {
            (self.x, self.y)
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
            0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1, 0, 1, 2, 4, 5, 6, 8, 9, 10, 12,
            13, 14, -1, -1, -1, -1,
        );
        let pixels = _mm256_shuffle_epi8(_mm256_or_si256(rb, _mm256_slli_epi32::<8>(g)), pack);
        let mut bytes = [0u8; 32];
        // SAFETY: `bytes` is 32 bytes, the size of one __m256i.
        unsafe { _mm256_storeu_si256(bytes.as_mut_ptr() as *mut __m256i, pixels) };
        group[..12].copy_from_slice(&bytes[..12]);
        group[12..].copy_from_slice(&bytes[16..28]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> Image<u8> {
        // value = 10·x + 50·y, grey.
        let (w, h) = (5, 4);
        let data = (0..h)
            .flat_map(|y| (0..w).map(move |x| (10 * x + 50 * y) as u8))
            .collect();
        Image {
            width: w,
            height: h,
            channels: 1,
            data,
        }
    }

    #[test]
    fn interpolates_at_and_between_centres() {
        let img = ramp();
        let mut out = [0.0f32];
        for m in [
            Interpolation::Nearest,
            Interpolation::Bilinear,
            Interpolation::Bicubic,
        ] {
            sample(&img, 2.0, 1.0, m, &mut out);
            assert_eq!(out[0], 70.0, "{m:?} exact at a centre");
        }
        sample(&img, 2.25, 1.5, Interpolation::Bilinear, &mut out);
        assert!((out[0] - 97.5).abs() < 1e-4);
        // Cubic convolution reproduces linear functions away from the border.
        sample(&img, 2.25, 1.5, Interpolation::Bicubic, &mut out);
        assert!((out[0] - 97.5).abs() < 1e-3, "{}", out[0]);
        sample(&img, 2.4, 1.0, Interpolation::Nearest, &mut out);
        assert_eq!(out[0], 70.0);
        // Clamp to edge outside.
        sample(&img, -3.0, -3.0, Interpolation::Bilinear, &mut out);
        assert_eq!(out[0], 0.0);
    }

    #[test]
    fn fused_blend_kernel_matches_two_samples_and_a_blend() {
        let noise = |seed: u64| {
            let mut r = crate::sample::Rng::new(seed);
            Image {
                width: 64,
                height: 48,
                channels: 3,
                data: (0..64 * 48 * 3).map(|_| r.next_u64() as u8).collect(),
            }
        };
        let (a, b) = (noise(1), noise(2));
        let spans = [([2.3, 3.7], [0.61, 0.13]), ([40.9, 30.2], [-0.47, 0.21])];
        let mut out = vec![0u8; 37 * 3];
        let done = bilinear_blend_span_u8(&a, &b, &mut out, spans, 77);
        if !std::is_x86_feature_detected!("avx2") {
            assert_eq!(done, 0);
            return;
        }
        assert_eq!(done, 32, "whole groups of 8");
        let (mut va, mut vb) = ([0.0f32; 4], [0.0f32; 4]);
        let t = 77.0 / 256.0;
        for k in 0..done {
            let at = |(s, d): ([f64; 2], [f64; 2])| {
                (
                    (s[0] + d[0] * k as f64) as f32,
                    (s[1] + d[1] * k as f64) as f32,
                )
            };
            let ((xa, ya), (xb, yb)) = (at(spans[0]), at(spans[1]));
            sample(&a, xa, ya, Interpolation::Bilinear, &mut va);
            sample(&b, xb, yb, Interpolation::Bilinear, &mut vb);
            for ch in 0..3 {
                let want = (1.0 - t) * va[ch] + t * vb[ch];
                let got = f32::from(out[3 * k + ch]);
                assert!(
                    (got - want).abs() <= 2.0,
                    "pixel {k} channel {ch}: {got} vs {want}"
                );
            }
        }
        // A span leaving image B is not taken.
        let outside = [spans[0], ([60.0, 30.2], [0.5, 0.0])];
        assert_eq!(bilinear_blend_span_u8(&a, &b, &mut out, outside, 77), 0);
    }

    #[test]
    fn transparent_pixels_do_not_bleed_colour() {
        // Left pixel opaque red, right pixel transparent green.
        let img = Image::<u8> {
            width: 2,
            height: 1,
            channels: 4,
            data: vec![255, 0, 0, 255, 0, 255, 0, 0],
        };
        let mut out = [0.0f32; 4];
        sample(&img, 0.5, 0.0, Interpolation::Bilinear, &mut out);
        assert_eq!(out, [255.0, 0.0, 0.0, 127.5]);
    }
}
