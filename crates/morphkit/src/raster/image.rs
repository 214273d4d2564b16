//! [`Image`]: a plain interleaved pixel buffer.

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
        _img: &Image<Self>,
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
        _a: &Image<Self>,
        _b: &Image<Self>,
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
        img: &Image<u8>,
        out: &mut [u8],
        out_channels: usize,
        start: [f64; 2],
        step: [f64; 2],
    ) -> bool {
        super::bilinear_fixed::bilinear_span_u8(img.plane(), out, out_channels, start, step);
        true
    }
    fn bilinear_blend_span(
        a: &Image<u8>,
        b: &Image<u8>,
        out: &mut [u8],
        spans: [([f64; 2], [f64; 2]); 2],
        t8: u32,
    ) -> std::ops::Range<usize> {
        super::bilinear_fixed::bilinear_blend_span_u8(a.plane(), b.plane(), out, spans, t8)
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

    /// True for grey + alpha and RGBA.
    pub fn has_alpha(&self) -> bool {
        self.channels == 2 || self.channels == 4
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
        if self.has_alpha() {
            return self.clone();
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

/// An image of either sample depth, as read from a file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum AnyImage {
    U8(Image<u8>),
    U16(Image<u16>),
}

impl Image<u8> {
    /// The buffer borrowed as plain data, for the fixed-point kernels.
    pub(crate) fn plane(&self) -> super::bilinear_fixed::Plane<'_> {
        super::bilinear_fixed::Plane {
            data: &self.data,
            width: self.width,
            height: self.height,
            channels: self.channels,
        }
    }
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
