//! [`Image`]: a plain interleaved pixel buffer, and [`ImageView`], the same layout borrowed
//! (from an `Image`, or from memory the caller owns, such as a numpy array).
//!
//! The warps, the morph, the resize and the sampler read their input through an `ImageView`
//! (taking anything that converts into one, `&Image` included), so a binding can warp pixels
//! where they are without copying them into an owned buffer first.
//!
//! ```
//! use morphkit::raster::{Image, ImageView};
//! let pixels = vec![0u8; 4 * 3 * 3];
//! let view = ImageView::new(4, 3, 3, &pixels).unwrap();
//! assert_eq!(view.row(2).len(), 12);
//! let owned = Image::<u8>::new(4, 3, 3);
//! assert_eq!(owned.view(), view);
//! ```

/// A sample type: `u8`, `u16` or `f32` (0 … 1, not clamped: the bindings' float images),
/// with its maximum value.
pub trait Sample: Copy + Default + Send + Sync + 'static {
    /// The largest value (full intensity, opaque alpha).
    const MAX: f32;
    /// The sample as f32 (0 … MAX).
    fn to_f32(self) -> f32;
    /// Rounds and clamps an f32 to the sample range.
    fn from_f32(v: f32) -> Self;
    /// (1 − t)·a + t·b for a weight t = `tb` / 65536 (`tb` ≤ 65536), rounded.
    #[inline(always)]
    fn blend(a: Self, b: Self, tb: u32) -> Self {
        let t = tb as f32 / 65536.0;
        Self::from_f32((1.0 - t) * a.to_f32() + t * b.to_f32())
    }
    /// A fast bilinear kernel for images without alpha along an affine span of source
    /// positions (see [`affine_span`](crate::raster::span::affine_span)); returns false
    /// when this sample type has none.
    #[doc(hidden)]
    fn bilinear_span(
        _img: ImageView<'_, Self>,
        _out: &mut [Self],
        _out_channels: usize,
        _start: [f64; 2],
        _step: [f64; 2],
    ) -> bool {
        false
    }
    /// A fast fused kernel for morph frames: `out` = blend of A and B (t = `t8` / 256), each
    /// sampled bilinearly along its own affine span (start, step), images without alpha;
    /// returns the run of pixels it wrote (empty when this sample type has none).
    #[doc(hidden)]
    fn bilinear_blend_span(
        _a: ImageView<'_, Self>,
        _b: ImageView<'_, Self>,
        _out: &mut [Self],
        _spans: [([f64; 2], [f64; 2]); 2],
        _t8: u32,
    ) -> std::ops::Range<usize> {
        0..0
    }
}

impl Sample for u8 {
    const MAX: f32 = 255.0;
    #[inline(always)]
    fn to_f32(self) -> f32 {
        f32::from(self)
    }
    #[inline(always)]
    fn from_f32(v: f32) -> Self {
        (v + 0.5).clamp(0.0, 255.0) as u8
    }
    #[inline(always)]
    fn blend(a: u8, b: u8, tb: u32) -> u8 {
        ((u32::from(a) * (65536 - tb) + u32::from(b) * tb + 32768) >> 16) as u8
    }
    fn bilinear_span(
        img: ImageView<'_, u8>,
        out: &mut [u8],
        out_channels: usize,
        start: [f64; 2],
        step: [f64; 2],
    ) -> bool {
        super::bilinear_fixed::bilinear_span_u8(img, out, out_channels, start, step);
        true
    }
    fn bilinear_blend_span(
        a: ImageView<'_, u8>,
        b: ImageView<'_, u8>,
        out: &mut [u8],
        spans: [([f64; 2], [f64; 2]); 2],
        t8: u32,
    ) -> std::ops::Range<usize> {
        super::bilinear_fixed::bilinear_blend_span_u8(a, b, out, spans, t8)
    }
}

impl Sample for u16 {
    const MAX: f32 = 65535.0;
    #[inline(always)]
    fn to_f32(self) -> f32 {
        f32::from(self)
    }
    #[inline(always)]
    fn from_f32(v: f32) -> Self {
        (v + 0.5).clamp(0.0, 65535.0) as u16
    }
}

impl Sample for f32 {
    /// Full intensity of a float image is 1 (opaque alpha: 1).
    const MAX: f32 = 1.0;
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self
    }
    /// Neither rounded nor clamped: float images keep values outside [0, 1].
    #[inline(always)]
    fn from_f32(v: f32) -> Self {
        v
    }
}

/// An image: `height` rows of `width` pixels of `channels` interleaved samples (1 grey,
/// 2 grey + alpha, 3 RGB, 4 RGBA). Rows are contiguous, no padding.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image<T> {
    pub width: usize,
    pub height: usize,
    pub channels: usize,
    pub data: Vec<T>,
}

impl<T: Sample> Image<T> {
    /// A black (and, with alpha, transparent) image.
    ///
    /// # Panics
    /// When `channels` is not 1–4.
    pub fn new(width: usize, height: usize, channels: usize) -> Self {
        assert!((1..=4).contains(&channels), "1 to 4 channels");
        Image {
            width,
            height,
            channels,
            data: crate::buffer::zeroed(T::default(), width * height * channels),
        }
    }

    /// The image borrowed as an [`ImageView`].
    #[inline(always)]
    pub fn view(&self) -> ImageView<'_, T> {
        ImageView {
            width: self.width,
            height: self.height,
            channels: self.channels,
            data: &self.data,
        }
    }

    /// True for grey + alpha and RGBA.
    pub fn has_alpha(&self) -> bool {
        self.view().has_alpha()
    }

    /// The samples of pixel (x, y).
    #[inline(always)]
    pub fn pixel(&self, x: usize, y: usize) -> &[T] {
        let i = (y * self.width + x) * self.channels;
        &self.data[i..i + self.channels]
    }

    /// One row of samples.
    #[inline(always)]
    pub fn row(&self, y: usize) -> &[T] {
        let n = self.width * self.channels;
        &self.data[y * n..(y + 1) * n]
    }

    /// This image with an alpha channel added (opaque), or itself if it has one.
    pub fn with_alpha(&self) -> Image<T> {
        self.view().with_alpha()
    }
}

/// An image borrowed: the layout of [`Image`] (rows of `width` pixels of `channels`
/// interleaved samples, contiguous, no padding) over a slice the caller owns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImageView<'a, T> {
    pub width: usize,
    pub height: usize,
    pub channels: usize,
    pub data: &'a [T],
}

impl<'a, T: Sample> ImageView<'a, T> {
    /// `data` as a `width` × `height` image of `channels` samples per pixel; `None` unless
    /// `channels` is 1–4 and `data` holds exactly width × height × channels samples.
    pub fn new(width: usize, height: usize, channels: usize, data: &'a [T]) -> Option<Self> {
        let len = width.checked_mul(height)?.checked_mul(channels)?;
        ((1..=4).contains(&channels) && data.len() == len).then_some(ImageView {
            width,
            height,
            channels,
            data,
        })
    }

    /// True for grey + alpha and RGBA.
    pub fn has_alpha(&self) -> bool {
        self.channels == 2 || self.channels == 4
    }

    /// The samples of pixel (x, y).
    #[inline(always)]
    pub fn pixel(&self, x: usize, y: usize) -> &'a [T] {
        let i = (y * self.width + x) * self.channels;
        &self.data[i..i + self.channels]
    }

    /// One row of samples.
    #[inline(always)]
    pub fn row(&self, y: usize) -> &'a [T] {
        let n = self.width * self.channels;
        &self.data[y * n..(y + 1) * n]
    }

    /// A copy that owns its samples.
    pub fn to_image(&self) -> Image<T> {
        Image {
            width: self.width,
            height: self.height,
            channels: self.channels,
            data: crate::buffer::copy_of(self.data),
        }
    }

    /// This image with an alpha channel added (opaque), or a copy of it if it has one.
    pub fn with_alpha(&self) -> Image<T> {
        if self.has_alpha() {
            return self.to_image();
        }
        let opaque = T::from_f32(T::MAX);
        let mut data = Vec::with_capacity(self.width * self.height * (self.channels + 1));
        for px in self.data.chunks_exact(self.channels) {
            data.extend_from_slice(px);
            data.push(opaque);
        }
        Image {
            width: self.width,
            height: self.height,
            channels: self.channels + 1,
            data,
        }
    }
}

/// Applies an expression generic over the sample type to an [`AnyImage`]: binds the inner
/// [`Image`] of either depth to `$img` and evaluates `$body` once per depth, wrapping an
/// `Image` result back into the same variant (`map_image!(any, img => expr)`), or returning
/// it as it is (`map_image!(any, img => expr; plain)`). The one place the two depths are told
/// apart; `?` inside `$body` returns from the caller.
///
/// ```
/// use morphkit::map_image;
/// use morphkit::raster::{resize::resize, AnyImage, Image, Interpolation};
/// let any = AnyImage::U16(Image::<u16>::new(8, 6, 1));
/// let small = map_image!(&any, img => resize(img, 4, 3, Interpolation::Bilinear));
/// assert_eq!(small.size(), (4, 3));
/// let pixels = map_image!(&any, img => img.data.len(); plain);
/// assert_eq!(pixels, 48);
/// ```
#[macro_export]
macro_rules! map_image {
    ($any:expr, $img:ident => $body:expr) => {
        match $any {
            $crate::raster::AnyImage::U8($img) => $crate::raster::AnyImage::U8($body),
            $crate::raster::AnyImage::U16($img) => $crate::raster::AnyImage::U16($body),
        }
    };
    ($any:expr, $img:ident => $body:expr; plain) => {
        match $any {
            $crate::raster::AnyImage::U8($img) => $body,
            $crate::raster::AnyImage::U16($img) => $body,
        }
    };
}

impl<'a, T: Sample> From<&'a Image<T>> for ImageView<'a, T> {
    fn from(img: &'a Image<T>) -> Self {
        img.view()
    }
}

/// An image of either sample depth, as read from a file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum AnyImage {
    U8(Image<u8>),
    U16(Image<u16>),
}

impl AnyImage {
    /// (width, height).
    pub fn size(&self) -> (usize, usize) {
        match self {
            AnyImage::U8(i) => (i.width, i.height),
            AnyImage::U16(i) => (i.width, i.height),
        }
    }

    /// Number of channels.
    pub fn channels(&self) -> usize {
        match self {
            AnyImage::U8(i) => i.channels,
            AnyImage::U16(i) => i.channels,
        }
    }

    /// Bytes per pixel: channels × bytes per sample.
    pub fn bytes_per_pixel(&self) -> usize {
        match self {
            AnyImage::U8(i) => i.channels,
            AnyImage::U16(i) => 2 * i.channels,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_view_needs_one_to_four_channels_and_exactly_its_samples() {
        let data = [7u16; 24];
        let v = ImageView::new(4, 3, 2, &data).unwrap();
        assert_eq!((v.width, v.height, v.channels), (4, 3, 2));
        assert!(v.has_alpha());
        assert_eq!(v.pixel(3, 2), &[7, 7]);
        assert!(
            ImageView::new(4, 3, 3, &data).is_none(),
            "36 samples needed, 24 given"
        );
        assert!(
            ImageView::new(4, 3, 1, &data).is_none(),
            "12 samples needed, 24 given"
        );
        assert!(
            ImageView::new(12, 2, 0, &data[..0]).is_none(),
            "no channels"
        );
        assert!(ImageView::new(2, 2, 6, &data).is_none(), "6 channels");
        assert!(
            ImageView::new(usize::MAX, 2, 3, &data).is_none(),
            "overflow"
        );
    }

    #[test]
    fn a_view_and_its_owned_copy_hold_the_same_pixels() {
        let img = Image {
            width: 3,
            height: 2,
            channels: 3,
            data: (0..18).collect::<Vec<u8>>(),
        };
        let v = img.view();
        assert_eq!(v.to_image(), img);
        assert_eq!(v.row(1), img.row(1));
        assert_eq!(v.with_alpha(), img.with_alpha());
        assert_eq!(v.with_alpha().pixel(2, 1), &[15, 16, 17, 255]);
        assert_eq!(ImageView::from(&img), v);
    }
}
