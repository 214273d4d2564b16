//! Helpers shared by the integration tests.

use morphkit::raster::Image;

/// A 16-bit RGB image whose red and green channels are 16·x and 16·y: bilinear sampling of
/// it returns 16 × the source position, so a warped copy shows where each pixel came from.
pub fn coordinate_image(w: usize, h: usize) -> Image<u16> {
    let mut img = Image::<u16>::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) * 3;
            img.data[i] = (16 * x) as u16;
            img.data[i + 1] = (16 * y) as u16;
        }
    }
    img
}
