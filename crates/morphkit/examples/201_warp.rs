//! Piecewise affine warp of an image file, timed.
//!
//! `cargo run --release -p morphkit --example 201_warp -- IMAGE SRC_POINTS DST_POINTS [OUT.png]`

use morphkit::points::read_points;
use morphkit::raster::io::{encode_image, read_image};
use morphkit::raster::{AnyImage, Image, Interpolation};
use morphkit::warp::{ControlPoints, Outside, PiecewiseAffine};
use std::time::Instant;

fn main() -> Result<(), morphkit::Error> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        eprintln!("usage: 201_warp IMAGE SRC_POINTS DST_POINTS [OUT.png]");
        std::process::exit(2);
    }
    let AnyImage::U8(img) = read_image(args[1].as_ref())? else {
        eprintln!("this example takes 8-bit images");
        std::process::exit(2);
    };
    let (src, dst) = (
        read_points(args[2].as_ref())?,
        read_points(args[3].as_ref())?,
    );
    let start = Instant::now();
    let cp = ControlPoints::new(&src, &dst, img.width, img.height, Outside::Anchor, 3)?;
    let warp = PiecewiseAffine::new(cp)?;
    let setup = start.elapsed();
    let mut out = Image::new(img.width, img.height, img.channels);
    let mut best = f64::INFINITY;
    for _ in 0..10 {
        let t = Instant::now();
        warp.warp_into(&img, &mut out, Interpolation::Bilinear);
        best = best.min(t.elapsed().as_secs_f64());
    }
    println!(
        "{} × {}, {} triangles: setup {:.2} ms, warp {:.1} ms (best of 10)",
        img.width,
        img.height,
        warp.triangulation.len(),
        setup.as_secs_f64() * 1e3,
        best * 1e3
    );
    if let Some(path) = args.get(4) {
        std::fs::write(path, encode_image(&AnyImage::U8(out), path.as_ref())?).expect("write");
    }
    Ok(())
}
