//! Interpolating an image between pixel centres.
//!
//! - **Nearest**: the pixel whose square contains the point.
//! - **Bilinear**: the 2 × 2 pixel centres around the point, weights (1 − fx, fx) × (1 − fy, fy).
//! - **Bicubic**: the 4 × 4 neighbourhood with Keys' cubic convolution kernel, a = −0.5
//!   (Catmull–Rom; Keys 1981), which interpolates and reproduces quadratics. It can overshoot;
//!   results are clamped to the sample range.
//!
//! Positions are quantised to 1/4096 px (the 8-bit bilinear fast path of
//! [`affine_span`](crate::raster::span::affine_span) to 1/256 px, horizontally to 1/128 px in
//! its AVX-512 kernel).
//! Outside the image the nearest edge pixel is used (clamp-to-edge). Images with alpha are
//! interpolated premultiplied: colour = Σ wᵢ aᵢ cᵢ / Σ wᵢ aᵢ and alpha = Σ wᵢ aᵢ, so that
//! transparent pixels do not bleed their (meaningless) colour into the result. Where every
//! contributing pixel is fully transparent the colour is interpolated with the plain weights,
//! so that sampling exactly at a pixel centre always returns that pixel unchanged.

#[cfg(test)]
use super::image::Image;
use super::image::{ImageView, Sample};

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
pub fn sample<'a, T: Sample>(
    img: impl Into<ImageView<'a, T>>,
    x: f32,
    y: f32,
    interpolation: Interpolation,
    out: &mut [f32],
) {
    let img = img.into();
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
