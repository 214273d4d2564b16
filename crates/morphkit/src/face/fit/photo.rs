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
        let (x0, y0) = (x.floor() as usize, y.floor() as usize);
        let (x1, y1) = ((x0 + 1).min(self.width - 1), (y0 + 1).min(self.height - 1));
        let (fx, fy) = ((x - x0 as f64) as f32, (y - y0 as f64) as f32);
        let at = |x: usize, y: usize| self.rgb[y * self.width + x];
        let (a, b, c, d) = (at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1));
        Some(std::array::from_fn(|k| {
            let top = a[k] + fx * (b[k] - a[k]);
            let bottom = c[k] + fx * (d[k] - c[k]);
            top + fy * (bottom - top)
        }))
    }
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
}
