//! The picture that shows how well a fit matches its photo: the photo, the re-rendered face
//! over it at 60 % opacity, and per landmark a small cross where the photo has it (green)
//! and where the fitted face puts it (red). O(pixels of the photo + landmarks).

use super::face_fit::ViewFit;
use super::landmark_map::Correspondence;
use super::rerender::{composite, with_opacity};
use crate::face::FaceError;
use crate::geom::Point2;
use crate::mesh::Mesh;
use crate::raster::draw::draw_line;
use crate::raster::image::Image;

/// `photo` (RGB or RGBA) with `drawn` (the face re-rendered for `view`, e.g. by
/// [`rerender`](super::rerender())) over it and the landmarks `points` of `correspondences`
/// as green crosses, the fitted face's `face` vertices of `view.landmark_vertices`
/// projected by `view.camera` as red ones. Crosses are 1/400 of the longer side across
/// (at least 1.5 px).
pub fn fit_overlay(
    photo: &Image<u8>,
    drawn: &Image<u8>,
    view: &ViewFit,
    face: &Mesh,
    points: &[Point2],
    correspondences: &[Correspondence],
) -> Result<Image<u8>, FaceError> {
    let mut img = composite(photo, &with_opacity(drawn, 0.6), 0.0)?;
    let r = (img.width.max(img.height) as f64 / 400.0).max(1.5);
    let mut cross = |p: Point2, colour: &[f32]| {
        draw_line(
            &mut img,
            Point2::new(p.x - r, p.y),
            Point2::new(p.x + r, p.y),
            colour,
        );
        draw_line(
            &mut img,
            Point2::new(p.x, p.y - r),
            Point2::new(p.x, p.y + r),
            colour,
        );
    };
    for (c, &v) in correspondences.iter().zip(&view.landmark_vertices) {
        cross(points[c.point], &[0.0, 255.0, 0.0]);
        let [u, w] = view.camera.project(face.positions[v as usize]);
        cross(Point2::new(u, w), &[255.0, 0.0, 0.0]);
    }
    Ok(img)
}
