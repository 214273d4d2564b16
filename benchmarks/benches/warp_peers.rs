//! morphkit's piecewise affine and thin-plate spline warps on the inputs that
//! `benchmarks/warp.sh` prepares (an upscaled photo and 100 control points, frame anchors
//! included), timed best of k; the Python peers are timed by `benchmarks/warp_peers.py` on
//! the same files in the same run.
//!
//! The morph frame column is one piecewise affine morph frame at t = 0.5 (setup and
//! allocation included) and its ratio to one anchored warp timed the same way.
//!
//! `MORPHKIT_BENCH_WARP_DIR=DIR cargo bench -p morphkit-benchmarks --bench warp_peers`
//! reads `DIR/<size>.png`, `DIR/src_<size>.txt`, `DIR/dst_<size>.txt` for each size in
//! `DIR/sizes.txt` and writes `DIR/morphkit_times.csv` (with the thread count).
//!
//! Every timing is the best of `MORPHKIT_BENCH_RUNS` runs (default 3) after one warm-up run:
//! `benchmarks/warp.sh` passes the same count to the Python peers.

use morphkit::morph::{morph_frame, warp_to};
use morphkit::points::read_points;
use morphkit::raster::io::read_image;
use morphkit::raster::{AnyImage, Image, Interpolation};
use morphkit::warp::{ControlPoints, Outside, PiecewiseAffine, ThinPlateSpline};
use morphkit::warp::{Method, WarpSettings};
use morphkit_benchmarks::best_of;
use std::path::PathBuf;

/// The TPS tolerance the benchmark runs at, pixels.
const TOLERANCE: f64 = 0.1;

fn main() {
    let Some(dir) = std::env::var_os("MORPHKIT_BENCH_WARP_DIR").map(PathBuf::from) else {
        eprintln!("set MORPHKIT_BENCH_WARP_DIR (benchmarks/warp.sh does)");
        return;
    };
    let sizes = std::fs::read_to_string(dir.join("sizes.txt")).expect("sizes.txt");
    let runs: usize = std::env::var("MORPHKIT_BENCH_RUNS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(3);
    let threads = rayon::current_num_threads();
    println!("morphkit: {threads} threads (rayon), best of {runs} after a warm-up");
    let mut csv = String::from(
        "size,setup_ms,warp_ms,warp_alloc_ms,morph_frame_ms,tps_ms,tps_max_error_px,threads,runs\n",
    );
    println!(
        "{:<8} {:>9} {:>10} {:>15} {:>19} {:>14} {:>16}",
        "image",
        "setup",
        "affine",
        "affine + alloc",
        "morph frame (×)",
        "tps (0.1 px)",
        "tps worst error"
    );
    for size in sizes.split_whitespace() {
        let AnyImage::U8(img) = read_image(&dir.join(format!("{size}.png"))).expect("image") else {
            panic!("8-bit")
        };
        let src = read_points(&dir.join(format!("src_{size}.txt"))).expect("src");
        let dst = read_points(&dir.join(format!("dst_{size}.txt"))).expect("dst");
        // The point files hold the frame anchors already: nothing is added (the plain maps).
        let cp = ControlPoints::new(&src, &dst, img.width, img.height, Outside::Extend, 3).unwrap();
        let (t_setup, warp) = best_of(runs, || PiecewiseAffine::new(cp.clone()).unwrap());
        let mut out = Image::new(img.width, img.height, img.channels);
        let (t_warp, _) = best_of(runs, || {
            warp.warp_into(&img, &mut out, Interpolation::Bilinear)
        });
        let (t_alloc, _) = best_of(runs, || warp.warp(&img, Interpolation::Bilinear, false));
        // A morph frame (its setup and allocation included, like `t_alloc` plus setup): A's
        // points `src`, B's `dst`, at t = 0.5; B is A mirrored, so both are real photos.
        let mut mirrored = img.clone();
        let row = img.width * img.channels;
        for (out, line) in mirrored.data.chunks_mut(row).zip(img.data.chunks(row)) {
            for (o, px) in out
                .chunks_mut(img.channels)
                .zip(line.chunks(img.channels).rev())
            {
                o.copy_from_slice(px);
            }
        }
        // One warp of the same kind (frame anchors, setup and allocation included).
        let (t_one, _) = best_of(runs, || {
            warp_to(
                &img,
                &src,
                &dst,
                Method::PiecewiseAffine,
                &WarpSettings::default(),
            )
            .unwrap()
        });
        let (t_morph, _) = best_of(runs, || {
            morph_frame(
                &img,
                &mirrored,
                &src,
                &dst,
                0.5,
                Method::PiecewiseAffine,
                &WarpSettings::default(),
            )
            .unwrap()
        });
        // Thin-plate spline, the solve included.
        let (t_tps, tps) = best_of(runs, || {
            let tps = ThinPlateSpline::new(&cp, 0.0).unwrap();
            tps.warp(&img, Interpolation::Bilinear, TOLERANCE);
            tps
        });
        let max_error = tps_max_error(&tps, img.width, img.height);
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        println!(
            "{:<8} {:>6.2} ms {:>7.1} ms {:>12.1} ms {:>8.1} ms ({:.2}×) {:>11.1} ms {:>13.4} px",
            format!("{size}²"),
            ms(t_setup),
            ms(t_warp),
            ms(t_alloc),
            ms(t_morph),
            ms(t_morph) / ms(t_one),
            ms(t_tps),
            max_error
        );
        csv.push_str(&format!(
            "{size},{:.3},{:.3},{:.3},{:.3},{:.3},{max_error:.4},{threads},{runs}\n",
            ms(t_setup),
            ms(t_warp),
            ms(t_alloc),
            ms(t_morph),
            ms(t_tps)
        ));
    }
    std::fs::write(dir.join("morphkit_times.csv"), csv).expect("write times");
}

/// The largest distance, over every 7th row and column, between the source position the
/// fast TPS warp used and the exact spline: measured on a 16-bit image whose channels encode
/// each pixel's own coordinates (×16), so the warped copy shows where each pixel came from.
fn tps_max_error(tps: &ThinPlateSpline, w: usize, h: usize) -> f64 {
    let mut coords = Image::<u16>::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) * 3;
            coords.data[i] = (16 * x).min(65535) as u16;
            coords.data[i + 1] = (16 * y).min(65535) as u16;
        }
    }
    let (out, _) = tps.warp(&coords, Interpolation::Bilinear, TOLERANCE);
    let mut worst = 0.0f64;
    for y in (0..h).step_by(7) {
        for x in (0..w).step_by(7) {
            let [ex, ey] = tps.source_at(x as f64, y as f64);
            let limit = ((w.min(4096) - 1) as f64).min((h.min(4096) - 1) as f64);
            if ex < 0.0 || ey < 0.0 || ex > limit || ey > limit {
                continue; // clamped at the border, or beyond what 16-bit ×16 can encode
            }
            let px = out.pixel(x, y);
            worst = worst.max((f64::from(px[0]) / 16.0 - ex).hypot(f64::from(px[1]) / 16.0 - ey));
        }
    }
    worst
}
