//! The photo a fit compares with: linear RGB in [0, 1] (v / 255, no gamma — the renderer's
//! colour space, so a rendered model written to a PNG and read back is matched exactly),
//! sampled bilinearly at sub-pixel positions.

use crate::landmarks::Rgb8;
use crate::raster::AnyImage;

/// An RGB image with f32 channels in [0, 1].
#[derive(Clone, Debug, PartialEq)]
pub struct Photo {
    pub width: usize,
    pub height: usize,
    /// Row-major.
    pub rgb: Vec<[f32; 3]>,
}

impl Photo {
    /// Grey images become three equal channels; alpha is dropped; 16-bit samples are
    /// rounded to 8 bits.
    pub fn from_image(img: &AnyImage) -> Photo {
        let rgb8 = Rgb8::from_image(img);
        Photo {
            width: rgb8.width,
            height: rgb8.height,
            rgb: rgb8
                .data
                .chunks_exact(3)
                .map(|p| [0, 1, 2].map(|k| p[k] as f32 / 255.0))
                .collect(),
        }
    }

    /// The colour at (x, y) (pixel centres at integers), bilinear; `None` outside the pixel
    /// centres' hull.
    pub fn sample(&self, x: f64, y: f64) -> Option<[f32; 3]> {
        let (w, h) = (self.width as f64, self.height as f64);
        if !(x >= 0.0 && y >= 0.0 && x <= w - 1.0 && y <= h - 1.0) {
            return None;
        }
        Some(bilinear(&self.rgb, self.width, self.height, x, y))
    }

    /// The colour at (x, y) — clamped to the pixel centres' hull — and its derivatives
    /// ∂/∂x, ∂/∂y: those of the bilinear interpolant, exact between pixel centres (zero
    /// across a clamped side).
    pub fn sample_with_gradient(&self, x: f64, y: f64) -> ([f64; 3], [[f64; 3]; 2]) {
        let (w, h) = ((self.width - 1) as f64, (self.height - 1) as f64);
        let (cx, cy) = (x.clamp(0.0, w), y.clamp(0.0, h));
        let (cx, cy) = (
            if cx.is_finite() { cx } else { 0.0 },
            if cy.is_finite() { cy } else { 0.0 },
        );
        let (x0, y0) = (cx.floor() as usize, cy.floor() as usize);
        let (x1, y1) = ((x0 + 1).min(self.width - 1), (y0 + 1).min(self.height - 1));
        let (fx, fy) = (cx - x0 as f64, cy - y0 as f64);
        let at = |x: usize, y: usize| self.rgb[y * self.width + x].map(f64::from);
        let (a, b, c, d) = (at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1));
        let inside_x = x == cx && x1 > x0;
        let inside_y = y == cy && y1 > y0;
        let mut colour = [0.0; 3];
        let mut grad = [[0.0; 3]; 2];
        for k in 0..3 {
            let top = a[k] + fx * (b[k] - a[k]);
            let bottom = c[k] + fx * (d[k] - c[k]);
            colour[k] = top + fy * (bottom - top);
            if inside_x {
                grad[0][k] = (1.0 - fy) * (b[k] - a[k]) + fy * (d[k] - c[k]);
            }
            if inside_y {
                grad[1][k] = bottom - top;
            }
        }
        (colour, grad)
    }

    /// The next pyramid level: half the size (rounded up), each pixel the mean of a 2 × 2
    /// block (edge pixels repeated). Pixel i of the result is centred on 2i + ½ here, so a
    /// point x of the full image is at (x − (2ˡ − 1)/2) / 2ˡ on level l.
    pub fn halved(&self) -> Photo {
        let (w, h) = (self.width.div_ceil(2), self.height.div_ceil(2));
        let at = |x: usize, y: usize| {
            self.rgb[y.min(self.height - 1) * self.width + x.min(self.width - 1)]
        };
        let mut rgb = Vec::with_capacity(w * h);
        for y in 0..h {
            for x in 0..w {
                let p = [
                    at(2 * x, 2 * y),
                    at(2 * x + 1, 2 * y),
                    at(2 * x, 2 * y + 1),
                    at(2 * x + 1, 2 * y + 1),
                ];
                rgb.push(std::array::from_fn(|k| {
                    0.25 * (p[0][k] + p[1][k] + p[2][k] + p[3][k])
                }));
            }
        }
        Photo {
            width: w,
            height: h,
            rgb,
        }
    }
}

/// The bilinear mix at (x, y) of the row-major `width` × `height` colours `rgb` (pixel
/// centres at integers; (x, y) within them).
pub(crate) fn bilinear(rgb: &[[f32; 3]], width: usize, height: usize, x: f64, y: f64) -> [f32; 3] {
    let (x0, y0) = (x.floor() as usize, y.floor() as usize);
    let (x1, y1) = ((x0 + 1).min(width - 1), (y0 + 1).min(height - 1));
    let (fx, fy) = ((x - x0 as f64) as f32, (y - y0 as f64) as f32);
    let at = |x: usize, y: usize| rgb[y * width + x];
    let (a, b, c, d) = (at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1));
    std::array::from_fn(|k| {
        let top = a[k] + fx * (b[k] - a[k]);
        let bottom = c[k] + fx * (d[k] - c[k]);
        top + fy * (bottom - top)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::Image;

    #[test]
    fn bilinear_between_pixel_centres() {
        let mut img = Image::<u8>::new(2, 1, 3);
        img.data = vec![0, 0, 0, 255, 51, 255];
        let p = Photo::from_image(&AnyImage::U8(img));
        let c = p.sample(0.5, 0.0).unwrap();
        assert!((c[0] - 0.5).abs() < 1e-6 && (c[1] - 0.1).abs() < 1e-6);
        assert!(p.sample(1.2, 0.0).is_none() && p.sample(-0.1, 0.0).is_none());
    }

    #[test]
    fn gradient_is_the_bilinear_interpolants_derivative() {
        let photo = Photo {
            width: 3,
            height: 3,
            rgb: (0..9)
                .map(|i| [(i * i) as f32 / 81.0, (i % 3) as f32 / 3.0, 0.5])
                .collect(),
        };
        let (x, y, h) = (0.3, 1.6, 1e-6);
        let (c, g) = photo.sample_with_gradient(x, y);
        let s = photo.sample(x, y).unwrap();
        for k in 0..3 {
            assert!((c[k] - s[k] as f64).abs() < 1e-6);
            let dx = (photo.sample_with_gradient(x + h, y).0[k]
                - photo.sample_with_gradient(x - h, y).0[k])
                / (2.0 * h);
            let dy = (photo.sample_with_gradient(x, y + h).0[k]
                - photo.sample_with_gradient(x, y - h).0[k])
                / (2.0 * h);
            assert!((dx - g[0][k]).abs() < 1e-6 && (dy - g[1][k]).abs() < 1e-6);
        }
        // Clamped outside: the colour of the edge, no gradient across it.
        let (c, g) = photo.sample_with_gradient(-3.0, 1.0);
        assert_eq!(c, photo.sample_with_gradient(0.0, 1.0).0);
        assert_eq!(g[0], [0.0; 3]);
    }

    #[test]
    fn halving_averages_blocks_and_keeps_centres() {
        let photo = Photo {
            width: 3,
            height: 2,
            rgb: vec![[0.0; 3], [1.0; 3], [0.5; 3], [0.0; 3], [1.0; 3], [0.5; 3]],
        };
        let half = photo.halved();
        assert_eq!((half.width, half.height), (2, 1));
        assert_eq!(half.rgb, vec![[0.5; 3], [0.5; 3]]);
    }
}
