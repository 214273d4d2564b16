//! The library call that `morphkit.warp` (Python) makes, timed from Rust in one warm process:
//! the baseline of `benchmarks/python_overhead.py`.
//!
//!     cargo run -p morphkit-benchmarks --example warp_call -- IMAGE SRC DST METHOD RUNS
//!
//! Reads the image (into memory on huge pages, like numpy's) and the two point files, then warps `RUNS` + 1 times (the first is a
//! warm-up: the thread pool, the code and the allocator's first use) and prints the time of
//! each of the others in milliseconds, one line: `ms: t1 t2 …`. A warp is what the binding's
//! call does inside its released GIL: control points, `Method::prepare`, `warp_image` into
//! a new image (default settings, the method's default outside).

use morphkit::points::read_points;
use morphkit::raster::image_warp::{Warp, WarpSettings};
use morphkit::raster::io::read_image;
use morphkit::warp::{ControlPoints, Method};
use std::path::Path;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [image, src, dst, method, runs] = &args[..] else {
        return Err("usage: warp_call IMAGE SRC DST METHOD RUNS".into());
    };
    let mut image = read_image(Path::new(image))?;
    // On transparent huge pages, as numpy allocates the binding's input (arrays ≥ 4 MiB).
    morphkit::map_image!(&mut image, i => i.data = morphkit::buffer::copy_of(&i.data); plain);
    let (src, dst) = (read_points(Path::new(src))?, read_points(Path::new(dst))?);
    let method = Method::from_name(method, 0.0).ok_or("method: expected affine, tps, mls-…")?;
    let runs: usize = runs.parse()?;
    let (w, h) = image.size();
    let settings = WarpSettings::default();
    let mut times = Vec::with_capacity(runs);
    for k in 0..=runs {
        let start = Instant::now();
        let points = ControlPoints::new(&src, &dst, w, h, method.default_outside(), 3)?;
        let warp = method.prepare(&points)?;
        let (out, _) = warp.warp_any(&image, &settings);
        let ms = start.elapsed().as_secs_f64() * 1e3;
        drop(out);
        if k > 0 {
            times.push(format!("{ms:.3}"));
        }
    }
    println!("ms: {}", times.join(" "));
    Ok(())
}
