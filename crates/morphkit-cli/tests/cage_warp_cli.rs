//! `morphkit warp --cage … --to-cage …` on real image files: identity, a bend, fold-overs,
//! bad input.

mod common;

use common::{assert_input_error, morphkit, scratch, stderr, stdout};
use morphkit::raster::io::{encode_image, read_image};
use morphkit::raster::{AnyImage, Image};
use std::path::Path;

fn picture(w: usize, h: usize, channels: usize) -> Image<u8> {
    let mut img = Image::<u8>::new(w, h, channels);
    for (i, v) in img.data.iter_mut().enumerate() {
        let (x, y, c) = ((i / channels) % w, i / channels / w, i % channels);
        *v = ((x * 7 + y * 3 + c * 50) % 256) as u8;
    }
    img
}

fn save(path: &Path, img: &AnyImage) {
    std::fs::write(path, encode_image(img, path).unwrap()).unwrap();
}

const REST: &str = "10 10\n32 10\n54 10\n54 38\n32 38\n10 38\n";
const BENT: &str = "10 10\n32 18\n54 10\n54 38\n32 46\n10 38\n";

fn setup(name: &str) -> std::path::PathBuf {
    let dir = scratch(name);
    save(&dir.join("in.png"), &AnyImage::U8(picture(64, 48, 3)));
    std::fs::write(dir.join("rest.txt"), REST).unwrap();
    std::fs::write(dir.join("bent.txt"), BENT).unwrap();
    dir
}

fn max_difference(a: &[u8], b: &[u8]) -> u8 {
    a.iter().zip(b).map(|(&x, &y)| x.abs_diff(y)).max().unwrap()
}

#[test]
fn an_unmoved_cage_gives_the_input_back() {
    let dir = setup("cage-identity");
    let input = read_image(&dir.join("in.png")).unwrap();
    let AnyImage::U8(original) = &input else {
        panic!()
    };
    for (coords, outside) in [("mvc", "keep"), ("mvc", "extend"), ("green", "keep")] {
        let o = morphkit(
            &[
                "warp",
                "in.png",
                "--cage",
                "rest.txt",
                "--to-cage",
                "rest.txt",
                "--coords",
                coords,
                "--outside",
                outside,
                "-o",
                "out.png",
            ],
            &dir,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let AnyImage::U8(out) = read_image(&dir.join("out.png")).unwrap() else {
            panic!("8-bit in, 8-bit out")
        };
        let rgb: Vec<u8> = if out.channels == 4 {
            assert!(
                out.data.chunks(4).all(|p| p[3] == 255),
                "{coords} {outside}: opaque"
            );
            out.data.chunks(4).flat_map(|p| p[..3].to_vec()).collect()
        } else {
            out.data.clone()
        };
        assert!(
            max_difference(&rgb, &original.data) <= 1,
            "{coords} {outside}"
        );
    }
}

#[test]
fn a_bent_cage_moves_the_content_and_keeps_the_outside() {
    let dir = setup("cage-bend");
    let o = morphkit(
        &[
            "warp",
            "in.png",
            "--cage",
            "rest.txt",
            "--to-cage",
            "bent.txt",
            "--outside",
            "keep",
            "--interp",
            "bicubic",
            "--stats",
            "-o",
            "out.png",
            "--overlay",
            "overlay.png",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("largest deviation"), "{}", stdout(&o));
    let AnyImage::U8(input) = read_image(&dir.join("in.png")).unwrap() else {
        panic!()
    };
    let AnyImage::U8(out) = read_image(&dir.join("out.png")).unwrap() else {
        panic!()
    };
    assert_eq!((out.width, out.height, out.channels), (64, 48, 3));
    // Far from the cage the input is kept; at the top midpoint's new place the content came
    // from above it.
    assert_eq!(out.pixel(2, 2), input.pixel(2, 2));
    assert_eq!(out.pixel(60, 45), input.pixel(60, 45));
    assert_ne!(out.pixel(32, 20), input.pixel(32, 20));
    assert!(dir.join("overlay.png").exists());
    // Green coordinates, 16-bit grey.
    let grey = Image::<u16> {
        width: 64,
        height: 48,
        channels: 1,
        data: picture(64, 48, 1)
            .data
            .iter()
            .map(|&v| u16::from(v) * 257)
            .collect(),
    };
    save(&dir.join("grey16.png"), &AnyImage::U16(grey));
    let o = morphkit(
        &[
            "warp",
            "grey16.png",
            "--cage",
            "rest.txt",
            "--to-cage",
            "bent.txt",
            "--coords",
            "green",
            "-o",
            "g.png",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let AnyImage::U16(g) = read_image(&dir.join("g.png")).unwrap() else {
        panic!("16 bit kept")
    };
    assert_eq!(g.channels, 2, "transparent outside: an alpha channel added");
    assert_eq!(g.pixel(2, 2)[1], 0, "outside the cage is transparent");
    assert_eq!(g.pixel(32, 28)[1], u16::MAX, "inside is drawn");
}

#[test]
fn fold_overs_are_warned_about() {
    let dir = setup("cage-fold");
    std::fs::write(
        dir.join("folded.txt"),
        "10 10\n32 45\n54 10\n54 38\n32 38\n10 38\n",
    )
    .unwrap();
    let o = morphkit(
        &[
            "warp",
            "in.png",
            "--cage",
            "rest.txt",
            "--to-cage",
            "folded.txt",
            "-o",
            "out.png",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("warning: fold-over"), "{}", stderr(&o));
    assert!(stderr(&o).contains("folded.txt"), "{}", stderr(&o));
}

#[test]
fn bad_input_is_rejected_with_a_message() {
    let dir = setup("cage-bad");
    std::fs::write(dir.join("five.txt"), "10 10\n32 10\n54 10\n54 38\n32 38\n").unwrap();
    std::fs::write(dir.join("bowtie.txt"), "10 10\n54 38\n54 10\n10 38\n").unwrap();
    std::fs::write(dir.join("bowtie2.txt"), "10 10\n54 38\n54 10\n12 38\n").unwrap();
    std::fs::write(dir.join("dup.txt"), "10 10\n32 10\n32 10\n54 38\n").unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &["--cage", "rest.txt", "--to-cage", "five.txt"],
            "five.txt: 5 points but the cage rest.txt has 6",
        ),
        (
            &["--cage", "bowtie.txt", "--to-cage", "bowtie2.txt"],
            "bowtie.txt: cage edges 0 (vertices 0–1) and 2 (vertices 2–3) intersect",
        ),
        (
            &[
                "--cage",
                "dup.txt",
                "--to-cage",
                "dup.txt",
                "--coords",
                "green",
            ],
            "dup.txt: cage vertex 2 (32, 10) repeats vertex 1",
        ),
        (
            &[
                "--cage",
                "rest.txt",
                "--to-cage",
                "bent.txt",
                "--from",
                "rest.txt",
                "--to",
                "bent.txt",
            ],
            "two different warps",
        ),
        (&["--cage", "rest.txt"], "--cage needs --to-cage"),
        (&["--to-cage", "rest.txt"], "--to-cage needs --cage"),
        (&[], "give --from and --to"),
        (
            &[
                "--cage",
                "rest.txt",
                "--to-cage",
                "bent.txt",
                "--coords",
                "green",
                "--outside",
                "extend",
            ],
            "defined only inside the cage",
        ),
        (
            &[
                "--cage",
                "rest.txt",
                "--to-cage",
                "bent.txt",
                "--outside",
                "anchor",
            ],
            "--outside anchor is for control points",
        ),
        (
            &[
                "--cage",
                "rest.txt",
                "--to-cage",
                "bent.txt",
                "--method",
                "tps",
            ],
            "--method chooses a control-point warp",
        ),
        (
            &["--from", "rest.txt", "--to", "bent.txt", "--coords", "mvc"],
            "--coords chooses cage coordinates",
        ),
        (
            &[
                "--from",
                "rest.txt",
                "--to",
                "bent.txt",
                "--outside",
                "keep",
            ],
            "--outside keep: for control points",
        ),
        (
            &[
                "--cage",
                "rest.txt",
                "--to-cage",
                "bent.txt",
                "--tolerance",
                "0",
            ],
            "--tolerance 0",
        ),
    ];
    for (args, expected) in cases {
        let mut all = vec!["warp", "in.png"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["-o", "out.png"]);
        assert_input_error(&morphkit(&all, &dir), expected);
        assert!(!dir.join("out.png").exists(), "no output for {args:?}");
    }
    // An output that would overwrite an input.
    let o = morphkit(
        &[
            "warp",
            "in.png",
            "--cage",
            "rest.txt",
            "--to-cage",
            "bent.txt",
            "-o",
            "in.png",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}
