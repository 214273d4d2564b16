//! The rotated square crop that feeds both networks (MediaPipe's `ImageToTensorCalculator`).
//!
//! A region of interest is a rectangle in image pixels: centre, width, height and a rotation
//! (radians, clockwise on screen, i.e. from +x towards +y with y down). The crop maps the
//! rectangle's corners onto the tensor's corners — MediaPipe's OpenCV path builds the same
//! map with `getPerspectiveTransform(boxPoints(roi), {(0, H), (0, 0), (W, 0), (W, H)})` — so
//! tensor pixel (i, j) samples the image at
//! `centre + R(rotation) · ((i / W − ½)·width, (j / H − ½)·height)`, pixel centres at
//! integers, by bilinear interpolation of the 8-bit image with sub-pixel positions rounded to
//! 1/32 pixel (OpenCV's `INTER_LINEAR` table) and the result rounded to 8 bits, as
//! `warpPerspective` on a `CV_8UC3` image does. Points found in tensor coordinates map back
//! through [`Roi::to_image`], the same map. Cost: O(W·H), 3 channels, rows in parallel.

use super::Rgb8;
use crate::geom::Point2;
use rayon::prelude::*;

/// A rotated rectangle in image pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Roi {
    pub center: Point2,
    pub width: f64,
    pub height: f64,
    /// Radians; 0 is upright, positive turns the rectangle's x axis towards +y.
    pub rotation: f64,
}

/// What the crop takes where the rectangle leaves the image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Border {
    /// Black (OpenCV `BORDER_CONSTANT` with 0; the detector's letterbox).
    Zero,
    /// The nearest edge pixel (OpenCV `BORDER_REPLICATE`; the face mesh crop).
    Replicate,
}

impl Roi {
    /// The image position of normalised ROI coordinates (u, v) ∈ [0, 1]², (0, 0) the
    /// rectangle's top-left corner before rotation.
    pub fn to_image(&self, u: f64, v: f64) -> Point2 {
        let (s, c) = self.rotation.sin_cos();
        let x = (u - 0.5) * self.width;
        let y = (v - 0.5) * self.height;
        Point2 {
            x: self.center.x + c * x - s * y,
            y: self.center.y + s * x + c * y,
        }
    }
}

/// The crop of `img` to an `out_w` × `out_h` RGB tensor, `value = sample · scale + offset`
/// for each 8-bit sample (NHWC order, as the networks take it).
pub fn crop_tensor(
    img: &Rgb8,
    roi: &Roi,
    out_w: usize,
    out_h: usize,
    border: Border,
    scale: f32,
    offset: f32,
) -> Vec<f32> {
    let mut out = vec![0f32; out_w * out_h * 3];
    let (s, c) = roi.rotation.sin_cos();
    // Image position of tensor pixel (i, j): origin + i·step_i + j·step_j.
    let (du, dv) = (roi.width / out_w as f64, roi.height / out_h as f64);
    let step_i = (c * du, s * du);
    let step_j = (-s * dv, c * dv);
    let origin = roi.to_image(0.0, 0.0);
    let (w, h) = (img.width as i64, img.height as i64);
    let data = &img.data[..];
    let row = (w * 3) as usize;
    // One tap where the 2 × 2 neighbourhood leaves the image: the nearest edge pixel, or
    // black (a black tap adds w·0 = 0 to the sum: the same as leaving it out).
    let tap = |x: i64, y: i64| -> [f32; 3] {
        let (x, y) = match border {
            Border::Zero if x < 0 || y < 0 || x >= w || y >= h => return [0.0; 3],
            Border::Zero => (x, y),
            Border::Replicate => (x.clamp(0, w - 1), y.clamp(0, h - 1)),
        };
        let k = ((y * w + x) * 3) as usize;
        [0, 1, 2].map(|c| f32::from(data[k + c]))
    };
    // Rows in parallel (each pixel is computed on its own, so the result does not depend on
    // the split).
    out.par_chunks_exact_mut(out_w * 3)
        .enumerate()
        .for_each(|(j, out_row)| {
            for (i, o) in out_row.chunks_exact_mut(3).enumerate() {
                let x = origin.x + i as f64 * step_i.0 + j as f64 * step_j.0;
                let y = origin.y + i as f64 * step_i.1 + j as f64 * step_j.1;
                // OpenCV: positions in 1/32 pixel, rounded (without `f64::round`, a libm call
                // on baseline x86-64).
                let (fx, fy) = (round_i64(x * 32.0), round_i64(y * 32.0));
                let (x0, y0) = (fx >> 5, fy >> 5);
                let (ax, ay) = ((fx & 31) as f32 / 32.0, (fy & 31) as f32 / 32.0);
                let w4 = [
                    (1.0 - ax) * (1.0 - ay),
                    ax * (1.0 - ay),
                    (1.0 - ax) * ay,
                    ax * ay,
                ];
                let [p00, p01, p10, p11] = if x0 >= 0 && y0 >= 0 && x0 + 1 < w && y0 + 1 < h {
                    let k = ((y0 * w + x0) * 3) as usize;
                    let (top, bottom) = (&data[k..k + 6], &data[k + row..k + row + 6]);
                    let at = |p: &[u8], k: usize| [0, 1, 2].map(|c| f32::from(p[k + c]));
                    [at(top, 0), at(top, 3), at(bottom, 0), at(bottom, 3)]
                } else {
                    [
                        tap(x0, y0),
                        tap(x0 + 1, y0),
                        tap(x0, y0 + 1),
                        tap(x0 + 1, y0 + 1),
                    ]
                };
                for c in 0..3 {
                    let a = w4[0] * p00[c] + w4[1] * p01[c] + w4[2] * p10[c] + w4[3] * p11[c];
                    // a ≥ 0: truncation of a + ½ rounds it.
                    let v = ((a + 0.5) as i32).min(255) as f32;
                    o[c] = v * scale + offset;
                }
            }
        });
    out
}

/// ⌊v + ½⌋ (finite v within i64).
#[inline(always)]
fn round_i64(v: f64) -> i64 {
    let u = v + 0.5;
    let t = u as i64;
    t - i64::from((t as f64) > u)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(w: usize, h: usize) -> Rgb8 {
        let mut data = Vec::new();
        for y in 0..h {
            for x in 0..w {
                data.extend_from_slice(&[x as u8, y as u8, 7]);
            }
        }
        Rgb8 {
            width: w,
            height: h,
            data,
        }
    }

    #[test]
    fn rounding() {
        for (v, r) in [
            (0.4, 0),
            (0.5, 1),
            (-0.5, 0),
            (-0.6, -1),
            (-1.2, -1),
            (31.5, 32),
        ] {
            assert_eq!(round_i64(v), r, "{v}");
        }
    }

    /// The crop as first written, tap by tap (the reference for [`crop_tensor`]).
    fn reference_crop(
        img: &Rgb8,
        roi: &Roi,
        out_w: usize,
        out_h: usize,
        border: Border,
        scale: f32,
        offset: f32,
    ) -> Vec<f32> {
        let mut out = Vec::with_capacity(out_w * out_h * 3);
        let (s, c) = roi.rotation.sin_cos();
        // Image position of tensor pixel (i, j): origin + i·step_i + j·step_j.
        let (du, dv) = (roi.width / out_w as f64, roi.height / out_h as f64);
        let step_i = (c * du, s * du);
        let step_j = (-s * dv, c * dv);
        let origin = roi.to_image(0.0, 0.0);
        let (w, h) = (img.width as i64, img.height as i64);
        let data = &img.data;
        let tap = |x: i64, y: i64| -> Option<[u8; 3]> {
            let (x, y) = match border {
                Border::Zero if x < 0 || y < 0 || x >= w || y >= h => return None,
                Border::Zero => (x, y),
                Border::Replicate => (x.clamp(0, w - 1), y.clamp(0, h - 1)),
            };
            let k = ((y * w + x) * 3) as usize;
            Some([data[k], data[k + 1], data[k + 2]])
        };
        for j in 0..out_h {
            for i in 0..out_w {
                let x = origin.x + i as f64 * step_i.0 + j as f64 * step_j.0;
                let y = origin.y + i as f64 * step_i.1 + j as f64 * step_j.1;
                // OpenCV: positions in 1/32 pixel, rounded (without `f64::round`, a libm call
                // on baseline x86-64).
                let (fx, fy) = (round_i64(x * 32.0), round_i64(y * 32.0));
                let (x0, y0) = (fx >> 5, fy >> 5);
                let (ax, ay) = ((fx & 31) as f32 / 32.0, (fy & 31) as f32 / 32.0);
                let w4 = [
                    (1.0 - ax) * (1.0 - ay),
                    ax * (1.0 - ay),
                    (1.0 - ax) * ay,
                    ax * ay,
                ];
                let mut acc = [0f32; 3];
                if x0 >= 0 && y0 >= 0 && x0 + 1 < w && y0 + 1 < h {
                    // Inside: the four taps directly, summed in registers (the same sums, in the
                    // same order, as below: adding a zero-weight tap changes nothing).
                    let k = ((y0 * w + x0) * 3) as usize;
                    let row = (w * 3) as usize;
                    let (p00, p01) = (&data[k..k + 3], &data[k + 3..k + 6]);
                    let (p10, p11) = (&data[k + row..k + row + 3], &data[k + row + 3..k + row + 6]);
                    for (c, a) in acc.iter_mut().enumerate() {
                        *a = w4[0] * f32::from(p00[c])
                            + w4[1] * f32::from(p01[c])
                            + w4[2] * f32::from(p10[c])
                            + w4[3] * f32::from(p11[c]);
                    }
                } else {
                    for (t, (dx, dy)) in [(0, 0), (1, 0), (0, 1), (1, 1)].into_iter().enumerate() {
                        let wgt = w4[t];
                        if wgt == 0.0 {
                            continue;
                        }
                        if let Some(px) = tap(x0 + dx, y0 + dy) {
                            for ch in 0..3 {
                                acc[ch] += wgt * f32::from(px[ch]);
                            }
                        }
                    }
                }
                for a in acc {
                    // a ≥ 0: truncation of a + ½ rounds it.
                    let v = ((a + 0.5) as i32).min(255) as f32;
                    out.push(v * scale + offset);
                }
            }
        }
        out
    }

    #[test]
    fn the_crop_equals_its_reference_everywhere_also_across_the_border() {
        let mut img = ramp(61, 47);
        for (k, v) in img.data.iter_mut().enumerate() {
            *v = v.wrapping_mul(7).wrapping_add((k % 13) as u8 * 19);
        }
        let mut rng = crate::random::Rng::new(11);
        for _ in 0..200 {
            let roi = Roi {
                center: Point2 {
                    x: 90.0 * rng.uniform() - 15.0,
                    y: 70.0 * rng.uniform() - 12.0,
                },
                width: 5.0 + 80.0 * rng.uniform(),
                height: 5.0 + 80.0 * rng.uniform(),
                rotation: 7.0 * rng.uniform() - 3.5,
            };
            for border in [Border::Zero, Border::Replicate] {
                let (a, b) = (
                    crop_tensor(&img, &roi, 19, 23, border, 1.0 / 127.5, -1.0),
                    reference_crop(&img, &roi, 19, 23, border, 1.0 / 127.5, -1.0),
                );
                assert_eq!(a, b, "{roi:?} {border:?}");
            }
        }
    }

    #[test]
    fn upright_crop_samples_left_top_plus_step() {
        let img = ramp(64, 64);
        let roi = Roi {
            center: Point2 { x: 32.0, y: 32.0 },
            width: 32.0,
            height: 32.0,
            rotation: 0.0,
        };
        let t = crop_tensor(&img, &roi, 16, 16, Border::Zero, 1.0, 0.0);
        // Tensor pixel (i, j) samples (16 + 2i, 16 + 2j).
        assert_eq!(t[0..3], [16.0, 16.0, 7.0]);
        let k = (5 * 16 + 3) * 3;
        assert_eq!(t[k..k + 3], [22.0, 26.0, 7.0]);
    }

    #[test]
    fn rotation_quarter_turn_and_borders() {
        let img = ramp(64, 64);
        let roi = Roi {
            center: Point2 { x: 32.0, y: 32.0 },
            width: 32.0,
            height: 32.0,
            rotation: std::f64::consts::FRAC_PI_2,
        };
        // The crop's x axis runs down the image.
        let p = roi.to_image(1.0, 0.5);
        assert!((p.x - 32.0).abs() < 1e-9 && (p.y - 48.0).abs() < 1e-9);
        let outside = Roi {
            center: Point2 { x: -100.0, y: 10.0 },
            ..roi
        };
        let z = crop_tensor(&img, &outside, 4, 4, Border::Zero, 1.0, 0.0);
        assert!(z.iter().all(|&v| v == 0.0));
        let r = crop_tensor(&img, &outside, 4, 4, Border::Replicate, 1.0, 0.0);
        assert!(r.chunks(3).all(|p| p[0] == 0.0 && p[2] == 7.0));
    }
}
