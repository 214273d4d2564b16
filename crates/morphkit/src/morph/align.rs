//! Aligning faces before a morph or an average, as face-morphing tools do: a similarity
//! transform (rotation, uniform scale, translation) that puts the two eye centres at fixed
//! positions of a `width × height` output — the left eye (on the image's left) at
//! (0.35·W, 0.42·H), the right one at (0.65·W, 0.42·H) — so portraits of different framing,
//! size and tilt line up before their points are interpolated.
//!
//! The output samples the input bilinearly through the inverse similarity (clamped to the
//! edge outside the input), drawn as two affine triangles over the output frame; the points
//! are mapped forward by the same transform. O(W·H). Fails only for coincident eyes (no
//! scale to fit), an error.
//!
//! ```
//! use morphkit::geom::Point2;
//! use morphkit::morph::align::{align_to_eyes, eye_targets};
//! use morphkit::raster::{AnyImage, Image};
//! let img = AnyImage::U8(Image::new(300, 400, 3));
//! let eyes = [Point2::new(110.0, 150.0), Point2::new(190.0, 160.0)];
//! let (out, pts) = align_to_eyes(&img, &eyes, eyes, (256, 256)).unwrap();
//! assert_eq!(out.size(), (256, 256));
//! let want = eye_targets((256, 256));
//! assert!((pts[0].x - want[0].x).abs() < 1e-9 && (pts[1].y - want[1].y).abs() < 1e-9);
//! ```

use super::frame::MorphError;
use crate::geom::Point2;
use crate::raster::affine_triangles::AffineTriangles;
use crate::raster::{AnyImage, Image, Interpolation};

/// Where the eyes go in a `size` = (W, H) output: (0.35·W, 0.42·H) and (0.65·W, 0.42·H).
pub fn eye_targets(size: (usize, usize)) -> [Point2; 2] {
    let (w, h) = (size.0 as f64, size.1 as f64);
    [
        Point2::new(0.35 * w - 0.5, 0.42 * h - 0.5),
        Point2::new(0.65 * w - 0.5, 0.42 * h - 0.5),
    ]
}

/// The similarity taking `eyes` onto `targets`: p ↦ (a·x − b·y + tx, b·x + a·y + ty), as
/// `[a, b, tx, ty]`; `None` for coincident eyes.
fn similarity(eyes: [Point2; 2], targets: [Point2; 2]) -> Option<[f64; 4]> {
    let (ex, ey) = (eyes[1].x - eyes[0].x, eyes[1].y - eyes[0].y);
    let (tx, ty) = (targets[1].x - targets[0].x, targets[1].y - targets[0].y);
    let d = ex * ex + ey * ey;
    if !(d > 0.0 && d.is_finite()) {
        return None;
    }
    // (a + ib)·e = t in complex numbers.
    let (a, b) = ((tx * ex + ty * ey) / d, (ty * ex - tx * ey) / d);
    Some([
        a,
        b,
        targets[0].x - (a * eyes[0].x - b * eyes[0].y),
        targets[0].y - (b * eyes[0].x + a * eyes[0].y),
    ])
}

/// `img` and its `points` moved by the similarity that puts `eyes` (the image's left eye
/// first) at [`eye_targets`] of a `size` output; [`MorphError::CoincidentEyes`] when the
/// eyes coincide.
pub fn align_to_eyes(
    img: &AnyImage,
    points: &[Point2],
    eyes: [Point2; 2],
    size: (usize, usize),
) -> Result<(AnyImage, Vec<Point2>), MorphError> {
    let [a, b, tx, ty] = similarity(eyes, eye_targets(size)).ok_or(MorphError::CoincidentEyes)?;
    let forward = |p: Point2| Point2::new(a * p.x - b * p.y + tx, b * p.x + a * p.y + ty);
    let n = a * a + b * b;
    let inverse = |q: Point2| {
        let (x, y) = (q.x - tx, q.y - ty);
        Point2::new((a * x + b * y) / n, (-b * x + a * y) / n)
    };
    // The output frame [−½, W − ½] × [−½, H − ½] as two triangles, each sampling the input
    // at the inverse similarity of its corners.
    let (w, h) = (size.0 as f64 - 0.5, size.1 as f64 - 0.5);
    let c = [
        Point2::new(-0.5, -0.5),
        Point2::new(w, -0.5),
        Point2::new(w, h),
        Point2::new(-0.5, h),
    ];
    let mut drawing = AffineTriangles::default();
    for t in [[c[0], c[1], c[2]], [c[0], c[2], c[3]]] {
        drawing.push(t, t.map(inverse));
    }
    let out = crate::map_image!(img, i => {
        let mut out = Image::new(size.0, size.1, i.channels);
        drawing.draw_into(i, &mut out, Interpolation::Bilinear, false);
        out
    });
    Ok((out, points.iter().map(|&p| forward(p)).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eyes_land_on_their_targets_and_content_follows() {
        // A bright pixel at each eye of a tilted, off-centre face.
        let mut img = Image::<u8>::new(200, 150, 1);
        let eyes = [Point2::new(60.0, 80.0), Point2::new(120.0, 60.0)];
        for e in eyes {
            img.data[e.y as usize * 200 + e.x as usize] = 255;
        }
        let size = (128, 160);
        let (out, pts) = align_to_eyes(&AnyImage::U8(img), &eyes, eyes, size).unwrap();
        let targets = eye_targets(size);
        for (p, t) in pts.iter().zip(targets) {
            assert!(
                (p.x - t.x).abs() < 1e-9 && (p.y - t.y).abs() < 1e-9,
                "{p:?} vs {t:?}"
            );
        }
        let AnyImage::U8(out) = out else { panic!() };
        // The brightest output pixel near each target.
        for t in targets {
            let (x, y) = (t.x.round() as usize, t.y.round() as usize);
            let near = (y - 2..=y + 2)
                .flat_map(|yy| (x - 2..=x + 2).map(move |xx| (xx, yy)))
                .map(|(xx, yy)| out.pixel(xx, yy)[0])
                .max()
                .unwrap();
            assert!(near > 60, "no eye content near {t:?}: {near}");
        }
        let same = [Point2::new(5.0, 5.0); 2];
        assert_eq!(
            align_to_eyes(&AnyImage::U8(Image::new(8, 8, 1)), &[], same, size).unwrap_err(),
            MorphError::CoincidentEyes
        );
    }
}
