//! morphkit's piecewise affine warp on the inputs that `benchmarks/warp.sh` prepares (an
//! upscaled photo and 100 control points, frame anchors included), timed best of 10; the
//! Python peers are timed by `benchmarks/warp_peers.py` on the same files in the same run.
//!
//! `MORPHKIT_BENCH_WARP_DIR=DIR cargo bench -p morphkit-benchmarks --bench warp_peers`
//! reads `DIR/<size>.png`, `DIR/src.txt`, `DIR/dst_<size>.txt` for each size in
//! `DIR/sizes.txt` and writes `DIR/morphkit_times.csv`.

use morphkit::points::read_points;
use morphkit::raster::io::read_image;
use morphkit::raster::{AnyImage, Image, Interpolation};
use morphkit::warp::{ControlPoints, Outside, PiecewiseAffine};
use morphkit_benchmarks::best_of;
use std::path::PathBuf;

fn main() {
    let Some(dir) = std::env::var_os("MORPHKIT_BENCH_WARP_DIR").map(PathBuf::from) else {
        eprintln!("set MORPHKIT_BENCH_WARP_DIR (benchmarks/warp.sh does)");
        return;
    };
    let sizes = std::fs::read_to_string(dir.join("sizes.txt")).expect("sizes.txt");
    let mut csv = String::from("size,setup_ms,warp_ms,warp_alloc_ms\n");
    println!(
        "{:<12} {:>10} {:>12} {:>16}",
        "image", "setup", "warp", "warp + alloc"
    );
    for size in sizes.split_whitespace() {
        let AnyImage::U8(img) = read_image(&dir.join(format!("{size}.png"))).expect("image") else {
            panic!("8-bit")
        };
        let src = read_points(&dir.join(format!("src_{size}.txt"))).expect("src");
        let dst = read_points(&dir.join(format!("dst_{size}.txt"))).expect("dst");
        let (t_setup, warp) = best_of(10, || {
            let cp = ControlPoints::new(&src, &dst, img.width, img.height, Outside::Transparent, 3)
                .unwrap();
            PiecewiseAffine::new(cp).unwrap()
        });
        let mut out = Image::new(img.width, img.height, img.channels);
        let (t_warp, _) = best_of(10, || {
            warp.warp_into(&img, &mut out, Interpolation::Bilinear)
        });
        let (t_alloc, _) = best_of(10, || warp.warp(&img, Interpolation::Bilinear, false));
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        println!(
            "{:<12} {:>7.2} ms {:>9.1} ms {:>13.1} ms",
            format!("{size}²"),
            ms(t_setup),
            ms(t_warp),
            ms(t_alloc)
        );
        csv.push_str(&format!(
            "{size},{:.3},{:.3},{:.3}\n",
            ms(t_setup),
            ms(t_warp),
            ms(t_alloc)
        ));
    }
    std::fs::write(dir.join("morphkit_times.csv"), csv).expect("write times");
}
