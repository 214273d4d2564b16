//! `morphkit warp` on real image files: depths, channels, formats, warnings, bad input.

mod common;

use common::{assert_input_error, morphkit, scratch, stderr};
use morphkit::raster::io::{encode_image, read_image};
use morphkit::raster::{AnyImage, Image};
use std::path::Path;

/// A w × h test picture with `channels` channels, as an 8-bit image.
fn picture(w: usize, h: usize, channels: usize) -> Image<u8> {
    let mut img = Image::<u8>::new(w, h, channels);
    for y in 0..h {
        for x in 0..w {
            for c in 0..channels {
                img.data[(y * w + x) * channels + c] = ((x * 7 + y * 3 + c * 50) % 256) as u8;
            }
        }
    }
    img
}

fn save(path: &Path, img: &AnyImage) {
    std::fs::write(path, encode_image(img, path).unwrap()).unwrap();
}

const SRC: &str = "10 10\n50 12\n30 40\n20 30\n";
const DST: &str = "12 9\n48 14\n31 38\n22 31\n";

#[test]
fn identity_warp_returns_the_input_for_every_depth_and_channel_count() {
    let dir = scratch("identity");
    std::fs::write(dir.join("p.txt"), SRC).unwrap();
    for channels in 1..=4 {
        let img8 = picture(64, 48, channels);
        let img16 = Image::<u16> {
            width: 64,
            height: 48,
            channels,
            data: img8.data.iter().map(|&v| u16::from(v) * 257).collect(),
        };
        for (name, img) in [
            ("a8.png", AnyImage::U8(img8)),
            ("a16.png", AnyImage::U16(img16)),
        ] {
            save(&dir.join(name), &img);
            let o = morphkit(
                &[
                    "warp", name, "--from", "p.txt", "--to", "p.txt", "-o", "out.png",
                ],
                &dir,
            );
            assert!(o.status.success(), "{}", stderr(&o));
            let out = read_image(&dir.join("out.png")).unwrap();
            if out != img {
                let (AnyImage::U8(a), AnyImage::U8(b)) = (&out, &img) else {
                    panic!("{name}, {channels}: differs")
                };
                let i = a
                    .data
                    .iter()
                    .zip(&b.data)
                    .position(|(x, y)| x != y)
                    .unwrap();
                panic!(
                    "{name}, {channels} channels: sample {i} (pixel {}) is {} instead of {}",
                    i / channels,
                    a.data[i],
                    b.data[i]
                );
            }
        }
    }
}

#[test]
fn warps_move_content_and_write_overlays_and_other_formats() {
    let dir = scratch("move");
    save(&dir.join("in.png"), &AnyImage::U8(picture(64, 48, 3)));
    std::fs::write(dir.join("a.txt"), SRC).unwrap();
    std::fs::write(dir.join("b.txt"), DST).unwrap();
    let o = morphkit(
        &[
            "warp",
            "in.png",
            "--from",
            "a.txt",
            "--to",
            "b.txt",
            "--interp",
            "bicubic",
            "-o",
            "out.png",
            "--overlay",
            "ov.png",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = read_image(&dir.join("out.png")).unwrap();
    let input = read_image(&dir.join("in.png")).unwrap();
    assert_ne!(out, input);
    let (AnyImage::U8(out), AnyImage::U8(input)) = (out, input) else {
        panic!("8-bit")
    };
    // The destination point (22, 31) shows what was at source point (20, 30).
    assert_eq!(out.pixel(22, 31), input.pixel(20, 30));
    assert!(dir.join("ov.png").exists());
    // Transparent outside: RGBA PNG; JPEG gets black there.
    let o = morphkit(
        &[
            "warp",
            "in.png",
            "--from",
            "a.txt",
            "--to",
            "b.txt",
            "--outside",
            "transparent",
            "-o",
            "t.png",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let AnyImage::U8(t) = read_image(&dir.join("t.png")).unwrap() else {
        panic!()
    };
    assert_eq!((t.channels, t.pixel(0, 0)), (4, &[0u8, 0, 0, 0][..]));
    assert_eq!(t.pixel(30, 20)[3], 255);
    let o = morphkit(
        &[
            "warp",
            "in.png",
            "--from",
            "a.txt",
            "--to",
            "b.txt",
            "--outside",
            "transparent",
            "-o",
            "t.jpg",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let AnyImage::U8(jpg) = read_image(&dir.join("t.jpg")).unwrap() else {
        panic!("8-bit")
    };
    assert_eq!((jpg.width, jpg.height, jpg.channels), (64, 48, 3));
    // Black where t.png is transparent, t.png's colours (up to JPEG's loss) where opaque.
    let (mut opaque, mut clear) = ((0u64, 0usize), (0u64, 0usize));
    for (p, q) in t.data.chunks_exact(4).zip(jpg.data.chunks_exact(3)) {
        let d: u64 = (0..3).map(|c| u64::from(p[c].abs_diff(q[c]))).sum();
        match p[3] {
            255 => opaque = (opaque.0 + d, opaque.1 + 3),
            0 => {
                clear = (
                    clear.0 + q.iter().map(|&v| u64::from(v)).sum::<u64>(),
                    clear.1 + 3,
                )
            }
            _ => {}
        }
    }
    assert!(opaque.1 > 1000 && clear.1 > 3000, "{opaque:?} {clear:?}");
    let (opaque, clear) = (
        opaque.0 as f64 / opaque.1 as f64,
        clear.0 as f64 / clear.1 as f64,
    );
    assert!(
        opaque < 12.0 && clear < 12.0,
        "mean error {opaque}, black level {clear}"
    );
    // The thin-plate spline: exact at the control points too, and smooth.
    let o = morphkit(
        &[
            "warp", "in.png", "--from", "a.txt", "--to", "b.txt", "--method", "tps", "--stats",
            "-o", "tps.png",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("deviation from the exact map"));
    let AnyImage::U8(tps) = read_image(&dir.join("tps.png")).unwrap() else {
        panic!()
    };
    assert_eq!(tps.pixel(22, 31), input.pixel(20, 30));
    for method in ["mls-affine", "mls-similarity", "mls-rigid"] {
        let o = morphkit(
            &[
                "warp", "in.png", "--from", "a.txt", "--to", "b.txt", "--method", method, "-o",
                "mls.png",
            ],
            &dir,
        );
        assert!(o.status.success(), "{method}: {}", stderr(&o));
        let AnyImage::U8(mls) = read_image(&dir.join("mls.png")).unwrap() else {
            panic!()
        };
        assert_eq!(
            mls.pixel(22, 31),
            input.pixel(20, 30),
            "{method} is exact at a control point"
        );
    }
    // The lossless formats hold exactly the pixels of the PNG.
    for ext in ["png", "tif", "webp", "bmp"] {
        let name = format!("o.{ext}");
        let o = morphkit(
            &[
                "warp", "in.png", "--from", "a.txt", "--to", "b.txt", "-o", &name,
            ],
            &dir,
        );
        assert!(o.status.success(), "{ext}: {}", stderr(&o));
        let AnyImage::U8(img) = read_image(&dir.join(&name)).unwrap() else {
            panic!("{ext}: 8-bit")
        };
        let AnyImage::U8(png) = read_image(&dir.join("o.png")).unwrap() else {
            panic!()
        };
        assert_eq!((img.width, img.height), (64, 48), "{ext}");
        let rgb = |i: &Image<u8>| -> Vec<u8> {
            i.data
                .chunks_exact(i.channels)
                .flat_map(|p| p[..3].to_vec())
                .collect()
        };
        assert_eq!(rgb(&img), rgb(&png), "{ext}: the pixels of o.png");
        assert_ne!(rgb(&img), rgb(&input), "{ext}: warped");
    }
}

#[test]
fn warnings_for_fold_overs_and_points_outside() {
    let dir = scratch("warn");
    save(&dir.join("in.png"), &AnyImage::U8(picture(64, 48, 3)));
    std::fs::write(dir.join("a.txt"), "10 10\n50 10\n30 40\n").unwrap();
    std::fs::write(dir.join("b.txt"), "50 10\n10 10\n30 40\n").unwrap();
    let o = morphkit(
        &[
            "warp", "in.png", "--from", "a.txt", "--to", "b.txt", "-o", "out.png",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("warning: fold-over"), "{}", stderr(&o));
    std::fs::write(dir.join("c.txt"), "10 10\n50 10\n300 40\n").unwrap();
    let o = morphkit(
        &[
            "warp", "in.png", "--from", "c.txt", "--to", "a.txt", "-o", "out.png",
        ],
        &dir,
    );
    assert!(
        stderr(&o).contains("c.txt: source point 2 (300, 40) is outside the image"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn bad_input_is_rejected_without_output() {
    let dir = scratch("bad");
    save(&dir.join("in.png"), &AnyImage::U8(picture(32, 32, 3)));
    std::fs::write(dir.join("a.txt"), "1 1\n20 2\n10 20\n").unwrap();
    std::fs::write(dir.join("two.txt"), "1 1\n20 2\n").unwrap();
    std::fs::write(dir.join("dup.txt"), "1 1\n20 2\n1 1\n").unwrap();
    std::fs::write(dir.join("line.txt"), "1 1\n2 2\n3 3\n").unwrap();
    std::fs::write(dir.join("nan.txt"), "1 1\n2 nan\n3 3\n").unwrap();
    std::fs::write(dir.join("fake.png"), "not an image").unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &["in.png", "--from", "a.txt", "--to", "two.txt"],
            "3 source points but 2 destination points",
        ),
        (
            &["in.png", "--from", "a.txt", "--to", "dup.txt"],
            "destination point 2 (1, 1) repeats destination point 0",
        ),
        (
            &["in.png", "--from", "two.txt", "--to", "two.txt"],
            "2 control point(s); a warp needs at least 3",
        ),
        (
            &[
                "in.png",
                "--from",
                "line.txt",
                "--to",
                "line.txt",
                "--outside",
                "transparent",
            ],
            "collinear",
        ),
        (
            &["in.png", "--from", "nan.txt", "--to", "a.txt"],
            "nan.txt:2: 'nan' is not finite",
        ),
        (
            &["fake.png", "--from", "a.txt", "--to", "a.txt"],
            "fake.png: not a supported image",
        ),
        (
            &["missing.png", "--from", "a.txt", "--to", "a.txt"],
            "missing.png: cannot read",
        ),
        (
            &[
                "in.png", "--from", "a.txt", "--to", "a.txt", "--method", "bogus",
            ],
            "invalid value 'bogus'",
        ),
        (
            &[
                "in.png",
                "--from",
                "line.txt",
                "--to",
                "line.txt",
                "--method",
                "tps",
                "--outside",
                "transparent",
            ],
            "collinear",
        ),
        (
            &[
                "in.png",
                "--from",
                "a.txt",
                "--to",
                "a.txt",
                "--method",
                "tps",
                "--tolerance",
                "0",
            ],
            "--tolerance 0: expected a positive number",
        ),
    ];
    for (args, expected) in cases {
        let mut all = vec!["warp"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["-o", "out.png"]);
        assert_input_error(&morphkit(&all, &dir), expected);
        assert!(!dir.join("out.png").exists(), "no output for {args:?}");
    }
    assert_input_error(
        &morphkit(
            &[
                "warp", "in.png", "--from", "a.txt", "--to", "a.txt", "-o", "out.xyz",
            ],
            &dir,
        ),
        "unknown image extension",
    );
    assert_input_error(
        &morphkit(
            &[
                "warp", "in.png", "--from", "a.txt", "--to", "a.txt", "-o", "in.png",
            ],
            &dir,
        ),
        "is the input file",
    );
}

#[test]
fn morph_writes_frames_gifs_and_rejects_bad_input() {
    let dir = scratch("morph");
    save(&dir.join("a.png"), &AnyImage::U8(picture(64, 48, 3)));
    let mut other = picture(64, 48, 3);
    other.data.iter_mut().for_each(|v| *v = 255 - *v);
    save(&dir.join("b.png"), &AnyImage::U8(other));
    std::fs::write(dir.join("a.txt"), SRC).unwrap();
    std::fs::write(dir.join("b.txt"), DST).unwrap();
    let base = [
        "morph",
        "a.png",
        "b.png",
        "--points-a",
        "a.txt",
        "--points-b",
        "b.txt",
    ];
    let run = |extra: &[&str]| morphkit(&[&base[..], extra].concat(), &dir);
    // t = 0 is image A itself.
    let o = run(&["--t", "0", "-o", "t0.png"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(read_image(&dir.join("t0.png")).unwrap() == read_image(&dir.join("a.png")).unwrap());
    let o = run(&["--frames", "5", "--method", "tps", "-o", "m.gif"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let gif = std::fs::read(dir.join("m.gif")).unwrap();
    assert!(
        gif.starts_with(b"GIF89a") && gif.windows(3).filter(|w| w == b"\x21\xf9\x04").count() == 5,
        "5 frames"
    );
    let o = run(&["--frames", "3", "-o", "frames"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for k in 0..3 {
        assert!(dir.join(format!("frames/frame_{k:03}.png")).exists());
    }
    assert_input_error(
        &run(&["--frames", "1", "-o", "x.gif"]),
        "--frames 1: expected at least 2",
    );
    assert_input_error(
        &run(&["--t", "2", "-o", "x.png"]),
        "--t 2: expected a value in [0, 1]",
    );
    assert_input_error(&run(&["-o", "x.png"]), "give --t T");
    std::fs::write(dir.join("short.txt"), "1 1\n5 5\n9 1\n").unwrap();
    let o = morphkit(
        &[
            "morph",
            "a.png",
            "b.png",
            "--points-a",
            "a.txt",
            "--points-b",
            "short.txt",
            "--t",
            "0.5",
            "-o",
            "x.png",
        ],
        &dir,
    );
    assert_input_error(&o, "a.txt has 4 points but short.txt has 3");
    save(&dir.join("small.png"), &AnyImage::U8(picture(20, 20, 3)));
    let o = morphkit(
        &[
            "morph",
            "a.png",
            "small.png",
            "--points-a",
            "a.txt",
            "--points-b",
            "b.txt",
            "--t",
            "0.5",
            "-o",
            "x.png",
        ],
        &dir,
    );
    assert_input_error(&o, "a.png is 64x48 but small.png is 20x20; give --size WxH");
    let o = morphkit(
        &[
            "morph",
            "a.png",
            "small.png",
            "--points-a",
            "a.txt",
            "--points-b",
            "b.txt",
            "--t",
            "0.5",
            "--size",
            "32x24",
            "-o",
            "s.png",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(read_image(&dir.join("s.png")).unwrap().size(), (32, 24));
    std::fs::remove_file(dir.join("s.png")).unwrap();
    assert_input_error(
        &run(&["--t", "0.5", "--size", "12", "-o", "x.png"]),
        "'12' is not a size",
    );
    assert!(!dir.join("x.png").exists() && !dir.join("x.gif").exists());
}

#[test]
fn average_of_images() {
    let dir = scratch("average");
    save(&dir.join("a.png"), &AnyImage::U8(picture(64, 48, 3)));
    let mut other = picture(64, 48, 3);
    other.data.iter_mut().for_each(|v| *v = 255 - *v);
    save(&dir.join("b.png"), &AnyImage::U8(other));
    std::fs::write(dir.join("a.txt"), SRC).unwrap();
    std::fs::write(dir.join("b.txt"), DST).unwrap();
    let o = morphkit(
        &[
            "average",
            "a.png",
            "b.png",
            "--points",
            "a.txt",
            "b.txt",
            "-o",
            "avg.png",
            "--save-shape",
            "mean.pts",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("avg.png").exists());
    let mean = morphkit::points::read_points(&dir.join("mean.pts")).unwrap();
    assert_eq!(mean[0], morphkit::geom::Point2::new(11.0, 9.5));
    // The average of two images equals the morph frame at t = ½.
    let o = morphkit(
        &[
            "morph",
            "a.png",
            "b.png",
            "--points-a",
            "a.txt",
            "--points-b",
            "b.txt",
            "--t",
            "0.5",
            "-o",
            "mid.png",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // Equal up to rounding: the fused frame blends before rounding, the average after
    // rounding each warp.
    let (AnyImage::U8(avg), AnyImage::U8(mid)) = (
        read_image(&dir.join("avg.png")).unwrap(),
        read_image(&dir.join("mid.png")).unwrap(),
    ) else {
        panic!("8-bit images")
    };
    assert_eq!((avg.width, avg.height), (mid.width, mid.height));
    assert!(avg
        .data
        .iter()
        .zip(&mid.data)
        .all(|(a, m)| a.abs_diff(*m) <= 1));
    assert_input_error(
        &morphkit(
            &[
                "average", "a.png", "b.png", "--points", "a.txt", "-o", "x.png",
            ],
            &dir,
        ),
        "2 images but 1 point files",
    );
}

#[path = "../../morphkit/tests/common/mod.rs"]
mod library_common;

#[test]
fn tps_regularization_gives_the_librarys_smoothing_spline() {
    use morphkit::geom::Point2;
    use morphkit::warp::{ControlPoints, Outside, ThinPlateSpline};
    let dir = scratch("tps-regularization");
    let (w, h) = (80, 60);
    save(
        &dir.join("c.png"),
        &AnyImage::U16(library_common::coordinate_image(w, h)),
    );
    let src = [
        (24.0, 18.0),
        (56.0, 12.0),
        (40.0, 36.0),
        (17.0, 44.0),
        (62.0, 48.0),
    ];
    let dst = [
        (20.0, 15.0),
        (60.0, 15.0),
        (40.0, 30.0),
        (20.0, 45.0),
        (60.0, 45.0),
    ];
    let text = |v: &[(f64, f64)]| {
        v.iter()
            .map(|(x, y)| format!("{x} {y}\n"))
            .collect::<String>()
    };
    std::fs::write(dir.join("a.txt"), text(&src)).unwrap();
    std::fs::write(dir.join("b.txt"), text(&dst)).unwrap();
    let pts = |v: &[(f64, f64)]| {
        v.iter()
            .map(|&(x, y)| Point2::new(x, y))
            .collect::<Vec<_>>()
    };
    // The CLI's default for tps: the plain spline through the given points (no frame
    // anchors, as scikit-image and OpenCV compute it); --outside anchor pins the frame.
    let mut missed = vec![];
    for (flag, outside) in [(None, Outside::Extend), (Some("anchor"), Outside::Anchor)] {
        let cp = ControlPoints::new(&pts(&src), &pts(&dst), w, h, outside, 3).unwrap();
        for lambda in ["0", "0.5"] {
            let name = format!("tps-{lambda}-{}.png", flag.unwrap_or("default"));
            let mut args = vec![
                "warp",
                "c.png",
                "--from",
                "a.txt",
                "--to",
                "b.txt",
                "--method",
                "tps",
                "--regularization",
                lambda,
                "--tolerance",
                "0.01",
                "-o",
                &name,
            ];
            if let Some(f) = flag {
                args.extend(["--outside", f]);
            }
            let o = morphkit(&args, &dir);
            assert!(o.status.success(), "{}", stderr(&o));
            let AnyImage::U16(out) = read_image(&dir.join(&name)).unwrap() else {
                panic!("16-bit")
            };
            let spline = ThinPlateSpline::new(&cp, lambda.parse().unwrap()).unwrap();
            let came_from = |x: usize, y: usize| {
                let p = out.pixel(x, y);
                Point2::new(f64::from(p[0]) / 16.0, f64::from(p[1]) / 16.0)
            };
            // Every pixel whose source is inside the image came from the library's spline
            // for this λ and these points (within the tolerance and the 16-bit quantisation).
            for y in 0..h {
                for x in 0..w {
                    let e = spline.source_of(Point2::new(x as f64, y as f64));
                    if e.x < 0.0 || e.y < 0.0 || e.x > (w - 1) as f64 || e.y > (h - 1) as f64 {
                        continue;
                    }
                    let d = came_from(x, y).distance_squared(e).sqrt();
                    assert!(
                        d < 0.06,
                        "{flag:?}, λ {lambda}, ({x}, {y}): {d} px from the spline"
                    );
                }
            }
            let worst = dst
                .iter()
                .zip(&src)
                .map(|(&(x, y), &(sx, sy))| {
                    came_from(x as usize, y as usize)
                        .distance_squared(Point2::new(sx, sy))
                        .sqrt()
                })
                .fold(0.0, f64::max);
            missed.push(worst);
        }
    }
    // The two splines differ away from the points: the anchored one keeps the frame.
    let plain = ThinPlateSpline::new(
        &ControlPoints::new(&pts(&src), &pts(&dst), w, h, Outside::Extend, 3).unwrap(),
        0.0,
    )
    .unwrap();
    let corner = plain.source_of(Point2::new(-0.5, -0.5));
    assert!(
        corner.distance_squared(Point2::new(-0.5, -0.5)).sqrt() > 1.0,
        "the plain spline moves the frame's corner: {corner:?}"
    );
    // λ = 0 interpolates the control points; λ > 0 smooths and misses them.
    assert!(
        missed[0] < 0.06 && missed[1] > 0.5 && missed[2] < 0.06 && missed[3] > 0.5,
        "{missed:?}"
    );
}

#[test]
fn smooth_warps_extend_by_default_and_transparent_clears_outside_the_hull() {
    use morphkit::geom::convex_hull::{convex_hull, hull_contains};
    use morphkit::geom::Point2;
    let dir = scratch("smooth-outside");
    save(&dir.join("in.png"), &AnyImage::U8(picture(64, 48, 3)));
    std::fs::write(dir.join("a.txt"), SRC).unwrap();
    std::fs::write(dir.join("b.txt"), DST).unwrap();
    let warp = |extra: &[&str], out: &str| {
        let mut args = vec!["warp", "in.png", "--from", "a.txt", "--to", "b.txt"];
        args.extend_from_slice(extra);
        args.extend(["-o", out]);
        let o = morphkit(&args, &dir);
        assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
        let AnyImage::U8(img) = read_image(&dir.join(out)).unwrap() else {
            panic!("8-bit")
        };
        img
    };
    let hull = convex_hull(
        &DST.lines()
            .map(|l| {
                let v: Vec<f64> = l.split(' ').map(|t| t.parse().unwrap()).collect();
                Point2::new(v[0], v[1])
            })
            .collect::<Vec<_>>(),
    );
    for method in ["tps", "mls-rigid"] {
        // Default and `extend` are the same plain map; `anchor` differs near the frame.
        let plain = warp(&["--method", method], "plain.png");
        let extend = warp(&["--method", method, "--outside", "extend"], "extend.png");
        let anchored = warp(&["--method", method, "--outside", "anchor"], "anchored.png");
        assert_eq!(plain, extend, "{method}: the default is extend");
        assert_eq!(plain.channels, 3);
        assert_ne!(plain, anchored, "{method}: anchoring changes the map");
        // Transparent: RGBA, opaque exactly at the pixel centres inside the hull, where it
        // is the plain map (within a level: RGB and RGBA outputs round on different paths).
        let t = warp(&["--method", method, "--outside", "transparent"], "t.png");
        assert_eq!(t.channels, 4, "{method}");
        for y in 0..48 {
            for x in 0..64 {
                let inside = hull_contains(&hull, Point2::new(x as f64, y as f64));
                let px = t.pixel(x, y);
                if inside {
                    assert_eq!(px[3], 255, "{method} ({x}, {y})");
                    let plain = plain.pixel(x, y);
                    assert!(
                        (0..3).all(|c| px[c].abs_diff(plain[c]) <= 1),
                        "{method} ({x}, {y}): {px:?} vs {plain:?}"
                    );
                } else {
                    assert_eq!(px, &[0, 0, 0, 0], "{method} ({x}, {y})");
                }
            }
        }
    }
    // One meaning per value: extend is the smooth warps', keep the cages'.
    for (args, expected) in [
        (
            &["--outside", "extend"][..],
            "--outside extend: the piecewise affine warp has no map outside",
        ),
        (
            &["--method", "tps", "--outside", "keep"][..],
            "--outside keep: for control points, expected anchor, extend (smooth methods) or transparent",
        ),
    ] {
        let mut all = vec!["warp", "in.png", "--from", "a.txt", "--to", "b.txt"];
        all.extend_from_slice(args);
        all.extend(["-o", "bad.png"]);
        assert_input_error(&morphkit(&all, &dir), expected);
        assert!(!dir.join("bad.png").exists());
    }
}

#[test]
fn the_overlay_labels_the_destination_points_with_their_indices() {
    let dir = scratch("overlay-labels");
    // A flat grey picture, so that everything drawn stands out.
    let mut grey = Image::<u8>::new(64, 48, 3);
    grey.data.fill(128);
    save(&dir.join("in.png"), &AnyImage::U8(grey));
    std::fs::write(dir.join("a.txt"), SRC).unwrap();
    std::fs::write(dir.join("b.txt"), DST).unwrap();
    let o = morphkit(
        &[
            "warp",
            "in.png",
            "--from",
            "a.txt",
            "--to",
            "b.txt",
            "--method",
            "tps",
            "-o",
            "out.png",
            "--overlay",
            "ov.png",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let AnyImage::U8(ov) = read_image(&dir.join("ov.png")).unwrap() else {
        panic!("8-bit")
    };
    let yellow = [255u8, 217, 0];
    // A dot on each destination point, and its index up and to the right: point 1 at
    // (48, 14) has the digit '1' at x 50…52, y 7…11 (its stem at x = 51).
    for (x, y) in [(12, 9), (48, 14), (31, 38), (22, 31)] {
        assert_eq!(ov.pixel(x, y), yellow, "dot at ({x}, {y})");
    }
    for y in 7..=11 {
        assert_eq!(ov.pixel(51, y), yellow, "the stem of '1' at (51, {y})");
    }
    assert_eq!(ov.pixel(50, 10), [0, 0, 0], "outline beside the stem");
    // Cage overlays label the cage's vertices.
    std::fs::write(dir.join("cage.txt"), "8 8\n56 8\n56 40\n8 40\n").unwrap();
    std::fs::write(dir.join("moved.txt"), "8 8\n56 4\n58 42\n8 40\n").unwrap();
    let o = morphkit(
        &[
            "warp",
            "in.png",
            "--cage",
            "cage.txt",
            "--to-cage",
            "moved.txt",
            "-o",
            "c.png",
            "--overlay",
            "cov.png",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let AnyImage::U8(cov) = read_image(&dir.join("cov.png")).unwrap() else {
        panic!("8-bit")
    };
    assert_eq!(&cov.pixel(58, 42)[..3], yellow, "the dot on cage vertex 2");
}
