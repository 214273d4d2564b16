//! Reading and writing images through the `image` crate: PNG, JPEG, TIFF, WebP, GIF, BMP,
//! PNM, TGA. 8- and 16-bit grey, grey + alpha, RGB and RGBA are kept as they are; 32-bit
//! float images are converted to 16-bit.

use super::image::{AnyImage, Image};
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
}

/// Decodes an image file (format from its contents).
pub fn read_image(path: &Path) -> Result<AnyImage, ImageIoError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| ImageIoError::Read {
        file: file.clone(),
        source,
    })?;
    decode_image(&bytes, &file)
}

/// Decodes an image file's bytes (format from its contents); `file` names it in errors.
pub fn decode_image(bytes: &[u8], file: &str) -> Result<AnyImage, ImageIoError> {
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
    reader.no_limits();
    Ok(from_dynamic(reader.decode().map_err(decode)?))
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

/// Encodes frames as a looping animated GIF, `delay_ms` per frame. Each frame is quantised to
/// its own 256-colour palette (NeuQuant, the `image` crate's GIF encoder).
pub fn encode_gif(frames: &[AnyImage], delay_ms: u32, file: &str) -> Result<Vec<u8>, ImageIoError> {
    use ::image::codecs::gif::{GifEncoder, Repeat};
    use ::image::{Delay, Frame};
    let err = |e: ::image::ImageError| ImageIoError::Encode {
        file: file.to_string(),
        message: e.to_string(),
    };
    let mut bytes = Vec::new();
    {
        let mut encoder = GifEncoder::new_with_speed(&mut bytes, 10);
        encoder.set_repeat(Repeat::Infinite).map_err(err)?;
        for f in frames {
            let rgba = to_dynamic(f).into_rgba8();
            encoder
                .encode_frame(Frame::from_parts(
                    rgba,
                    0,
                    0,
                    Delay::from_numer_denom_ms(delay_ms, 1),
                ))
                .map_err(err)?;
        }
    }
    Ok(bytes)
}
