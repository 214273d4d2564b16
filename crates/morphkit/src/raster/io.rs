//! Reading and writing images through the `image` crate: PNG, JPEG, TIFF, WebP, GIF, BMP,
//! PNM, TGA. 8- and 16-bit grey, grey + alpha, RGB and RGBA are kept as they are; 32-bit
//! float images are converted to 16-bit.
//!
//! The format is taken from the content's magic bytes, else from the file name's extension
//! (TGA has no magic bytes). Reading checks [`ImageLimits`] from the header before decoding,
//! and refuses a JPEG whose data ends before its end-of-image marker (a truncated file would
//! otherwise decode to a silently grey lower part).

use super::image::{AnyImage, Image};
use super::image_limits::ImageLimits;
use ::image::{DynamicImage, ImageFormat};
use std::path::Path;

/// A bad or unsupported image file.
#[derive(Debug, thiserror::Error)]
pub enum ImageIoError {
    #[error("{file}: cannot read: {source}")]
    Read {
        file: String,
        source: std::io::Error,
    },
    #[error("{file}: not a supported image ({message}); expected PNG, JPEG, TIFF, WebP, GIF, BMP, PNM or TGA")]
    Decode { file: String, message: String },
    #[error("{file}: unknown image extension; expected .png, .jpg, .jpeg, .tif, .tiff, .webp, .gif, .bmp, .pnm, .tga")]
    UnknownFormat { file: String },
    #[error("{file}: cannot encode: {message}")]
    Encode { file: String, message: String },
    #[error("{file}: {width} × {height} = {pixels} pixels, more than the limit of {limit} pixels; expected a smaller image (a huge size in a small file is a decompression bomb)")]
    TooManyPixels {
        file: String,
        width: u32,
        height: u32,
        pixels: u64,
        limit: u64,
    },
    #[error("{file}: {what} is {bytes} bytes, more than the limit of {limit} bytes; expected a smaller image")]
    TooManyBytes {
        file: String,
        /// "the file" or "the decoded image".
        what: &'static str,
        bytes: u64,
        limit: u64,
    },
}

impl ImageIoError {
    /// True for an image over the [`ImageLimits`] (a front end may say how to raise them).
    pub fn is_over_limit(&self) -> bool {
        matches!(
            self,
            ImageIoError::TooManyPixels { .. } | ImageIoError::TooManyBytes { .. }
        )
    }
}

/// Decodes an image file (format from its contents, else its extension) within the default
/// [`ImageLimits`].
pub fn read_image(path: &Path) -> Result<AnyImage, ImageIoError> {
    read_image_within(path, &ImageLimits::DEFAULT)
}

/// Decodes an image file within `limits`: the file's size and the header's image size are
/// checked before the file is read or the image allocated.
pub fn read_image_within(path: &Path, limits: &ImageLimits) -> Result<AnyImage, ImageIoError> {
    let file = path.display().to_string();
    let read_error = |source| ImageIoError::Read {
        file: file.clone(),
        source,
    };
    let size = std::fs::metadata(path).map_err(read_error)?.len();
    if size > limits.max_bytes {
        return Err(ImageIoError::TooManyBytes {
            file,
            what: "the file",
            bytes: size,
            limit: limits.max_bytes,
        });
    }
    let bytes = std::fs::read(path).map_err(read_error)?;
    decode_image_within(&bytes, &file, limits)
}

/// Decodes an image file's bytes within the default [`ImageLimits`]; `file` names it in
/// errors, and its extension gives the format when the content has no magic bytes.
pub fn decode_image(bytes: &[u8], file: &str) -> Result<AnyImage, ImageIoError> {
    decode_image_within(bytes, file, &ImageLimits::DEFAULT)
}

/// [`decode_image`] within `limits`, checked from the header before decoding.
pub fn decode_image_within(
    bytes: &[u8],
    file: &str,
    limits: &ImageLimits,
) -> Result<AnyImage, ImageIoError> {
    use ::image::ImageDecoder;
    let decode = |e: ::image::ImageError| ImageIoError::Decode {
        file: file.to_string(),
        message: e.to_string(),
    };
    let mut reader = ::image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| ImageIoError::Decode {
            file: file.to_string(),
            message: e.to_string(),
        })?;
    if reader.format().is_none() {
        // No magic bytes (TGA has none): the extension says what it is.
        if let Ok(format) = ImageFormat::from_path(file) {
            reader.set_format(format);
        }
    }
    if reader.format() == Some(ImageFormat::Jpeg) && !jpeg_is_complete(bytes) {
        return Err(ImageIoError::Decode {
            file: file.to_string(),
            message: "the JPEG data ends before its end-of-image marker: the file is truncated"
                .into(),
        });
    }
    let mut decoder_limits = ::image::Limits::default();
    decoder_limits.max_alloc = Some(limits.max_bytes);
    reader.limits(decoder_limits);
    let decoder = reader.into_decoder().map_err(decode)?;
    let (width, height) = decoder.dimensions();
    let pixels = u64::from(width) * u64::from(height);
    if pixels > limits.max_pixels {
        return Err(ImageIoError::TooManyPixels {
            file: file.to_string(),
            width,
            height,
            pixels,
            limit: limits.max_pixels,
        });
    }
    if decoder.total_bytes() > limits.max_bytes {
        return Err(ImageIoError::TooManyBytes {
            file: file.to_string(),
            what: "the decoded image",
            bytes: decoder.total_bytes(),
            limit: limits.max_bytes,
        });
    }
    Ok(from_dynamic(
        DynamicImage::from_decoder(decoder).map_err(decode)?,
    ))
}

/// True when a JPEG's last scan is followed by the end-of-image marker (FF D9). Entropy-coded
/// data cannot hold FF D9 (an FF in it is stuffed as FF 00), and a thumbnail's markers come
/// before the main image's scans, so a file cut anywhere after its last start-of-scan
/// (FF DA) has no FF D9 after it.
fn jpeg_is_complete(bytes: &[u8]) -> bool {
    let last_scan = bytes.windows(2).rposition(|w| w == [0xFF, 0xDA]);
    let Some(scan) = last_scan else {
        return false;
    };
    bytes[scan..].windows(2).any(|w| w == [0xFF, 0xD9])
}

/// Our buffer from the `image` crate's.
pub fn from_dynamic(img: DynamicImage) -> AnyImage {
    let (w, h) = (img.width() as usize, img.height() as usize);
    let u8_image = |channels, data| {
        AnyImage::U8(Image {
            width: w,
            height: h,
            channels,
            data,
        })
    };
    let u16_image = |channels, data| {
        AnyImage::U16(Image {
            width: w,
            height: h,
            channels,
            data,
        })
    };
    match img {
        DynamicImage::ImageLuma8(b) => u8_image(1, b.into_raw()),
        DynamicImage::ImageLumaA8(b) => u8_image(2, b.into_raw()),
        DynamicImage::ImageRgb8(b) => u8_image(3, b.into_raw()),
        DynamicImage::ImageRgba8(b) => u8_image(4, b.into_raw()),
        DynamicImage::ImageLuma16(b) => u16_image(1, b.into_raw()),
        DynamicImage::ImageLumaA16(b) => u16_image(2, b.into_raw()),
        DynamicImage::ImageRgb16(b) => u16_image(3, b.into_raw()),
        DynamicImage::ImageRgba16(b) => u16_image(4, b.into_raw()),
        other if other.color().has_alpha() => u16_image(4, other.into_rgba16().into_raw()),
        other => u16_image(3, other.into_rgb16().into_raw()),
    }
}

/// The `image` crate's buffer from ours.
pub fn to_dynamic(img: &AnyImage) -> DynamicImage {
    use ::image::{ImageBuffer, Luma, LumaA, Rgb, Rgba};
    macro_rules! buf {
        ($px:ident, $i:expr, $variant:ident) => {
            DynamicImage::$variant(
                ImageBuffer::<$px<_>, _>::from_raw(
                    $i.width as u32,
                    $i.height as u32,
                    $i.data.clone(),
                )
                .expect("buffer size matches"),
            )
        };
    }
    match img {
        AnyImage::U8(i) => match i.channels {
            1 => buf!(Luma, i, ImageLuma8),
            2 => buf!(LumaA, i, ImageLumaA8),
            3 => buf!(Rgb, i, ImageRgb8),
            _ => buf!(Rgba, i, ImageRgba8),
        },
        AnyImage::U16(i) => match i.channels {
            1 => buf!(Luma, i, ImageLuma16),
            2 => buf!(LumaA, i, ImageLumaA16),
            3 => buf!(Rgb, i, ImageRgb16),
            _ => buf!(Rgba, i, ImageRgba16),
        },
    }
}

/// The image format that `path`'s extension names, if morphkit can write it.
pub fn output_format(path: &Path) -> Result<ImageFormat, ImageIoError> {
    let unknown = || ImageIoError::UnknownFormat {
        file: path.display().to_string(),
    };
    let format = ImageFormat::from_path(path).map_err(|_| unknown())?;
    use ImageFormat::*;
    match format {
        Png | Jpeg | Tiff | WebP | Gif | Bmp | Pnm | Tga => Ok(format),
        _ => Err(unknown()),
    }
}

/// Encodes `img` in the format of `path`'s extension. Formats that cannot hold the image's
/// depth or channels get a converted copy: JPEG gets 8-bit without alpha; GIF and WebP 8-bit.
pub fn encode_image(img: &AnyImage, path: &Path) -> Result<Vec<u8>, ImageIoError> {
    let file = path.display().to_string();
    let format = ImageFormat::from_path(path)
        .map_err(|_| ImageIoError::UnknownFormat { file: file.clone() })?;
    let mut dynamic = to_dynamic(img);
    dynamic = match format {
        ImageFormat::Jpeg => {
            if dynamic.color().has_color() {
                DynamicImage::ImageRgb8(dynamic.into_rgb8())
            } else {
                DynamicImage::ImageLuma8(dynamic.into_luma8())
            }
        }
        ImageFormat::Gif | ImageFormat::WebP => DynamicImage::ImageRgba8(dynamic.into_rgba8()),
        _ => dynamic,
    };
    let mut bytes = Vec::new();
    dynamic
        .write_to(&mut std::io::Cursor::new(&mut bytes), format)
        .map_err(|e| ImageIoError::Encode {
            file,
            message: e.to_string(),
        })?;
    Ok(bytes)
}

pub use super::video::encode_gif;

#[cfg(test)]
mod tests {
    use super::*;

    fn picture() -> AnyImage {
        let mut img = Image::<u8>::new(40, 30, 3);
        for (i, v) in img.data.iter_mut().enumerate() {
            *v = (i * 7 % 251) as u8;
        }
        AnyImage::U8(img)
    }

    #[test]
    fn a_tga_is_read_by_its_extension() {
        let img = picture();
        let bytes = encode_image(&img, Path::new("x.tga")).unwrap();
        let AnyImage::U8(back) = decode_image(&bytes, "dir/x.TGA").unwrap() else {
            panic!("8-bit")
        };
        let AnyImage::U8(img) = img else { panic!() };
        assert_eq!(back.data, img.data);
        // Without the extension there is nothing to tell the format by.
        let e = decode_image(&bytes, "x.bin").unwrap_err();
        assert!(matches!(e, ImageIoError::Decode { .. }), "{e}");
    }

    #[test]
    fn a_truncated_jpeg_is_an_error() {
        let bytes = encode_image(&picture(), Path::new("x.jpg")).unwrap();
        assert!(decode_image(&bytes, "x.jpg").is_ok());
        let e = decode_image(&bytes[..bytes.len() / 2], "half.jpg").unwrap_err();
        assert!(
            e.to_string().contains("half.jpg") && e.to_string().contains("truncated"),
            "{e}"
        );
        // Bytes after the end-of-image marker are harmless.
        let mut padded = bytes.clone();
        padded.extend_from_slice(&[0; 100]);
        assert!(decode_image(&padded, "padded.jpg").is_ok());
    }

    #[test]
    fn images_over_the_limits_are_refused_before_decoding() {
        let bytes = encode_image(&picture(), Path::new("x.png")).unwrap();
        let pixels = ImageLimits {
            max_pixels: 40 * 30 - 1,
            ..ImageLimits::DEFAULT
        };
        let e = decode_image_within(&bytes, "x.png", &pixels).unwrap_err();
        assert!(e.is_over_limit(), "{e}");
        assert!(e.to_string().contains("40 × 30 = 1200 pixels"), "{e}");
        let decoded = ImageLimits {
            max_bytes: 40 * 30 * 3 - 1,
            ..ImageLimits::DEFAULT
        };
        let e = decode_image_within(&bytes, "x.png", &decoded).unwrap_err();
        assert!(
            e.to_string().contains("the decoded image is 3600 bytes"),
            "{e}"
        );
        let exact = ImageLimits {
            max_pixels: 1200,
            max_bytes: 3600,
        };
        assert!(decode_image_within(&bytes, "x.png", &exact).is_ok());
    }
}
