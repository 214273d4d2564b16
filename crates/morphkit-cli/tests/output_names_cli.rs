//! Outputs that do what their name says, and inputs read for what they are (issue 16, §3):
//! `morph -o` is a folder only when the name says so; a new run into a folder removes the
//! frames of an earlier, longer one; TGA written by morphkit reads back; a truncated JPEG
//! and random bytes named .obj are errors.

mod common;

use common::{assert_input_error, morphkit, picture, save, scratch, stderr, stdout};
use morphkit::raster::{AnyImage, Image};
use std::path::Path;

fn setup(name: &str) -> std::path::PathBuf {
    let dir = scratch(name);
    save(&dir.join("a.png"), &picture(32, 24));
    save(&dir.join("b.png"), &picture(32, 24));
    std::fs::write(dir.join("p.txt"), "4 4\n28 4\n4 20\n28 20\n16 12\n").unwrap();
    dir
}

fn morph(dir: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "morph",
        "a.png",
        "b.png",
        "--points-a",
        "p.txt",
        "--points-b",
        "p.txt",
    ];
    args.extend_from_slice(extra);
    morphkit(&args, dir)
}

fn names(dir: &Path) -> Vec<String> {
    let mut n: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    n.sort();
    n
}

#[test]
fn morph_output_is_a_folder_only_when_its_name_says_so() {
    let dir = setup("morph-out-names");
    for name in ["out.mov", "out.webm", "out.xyz"] {
        let o = morph(&dir, &["--frames", "3", "-o", name]);
        assert_input_error(&o, &format!("output '{name}': morphkit writes no"));
        assert!(
            stderr(&o).contains("expected an animation (OUT.gif, OUT.mp4, OUT.webp)"),
            "{}",
            stderr(&o)
        );
        assert!(!dir.join(name).exists(), "{name} was created");
    }
    let o = morph(&dir, &["--frames", "3", "-o", "x.png"]);
    assert_input_error(&o, "--frames: 'x.png' is one image");
    assert!(!dir.join("x.png").exists());
    let o = morph(&dir, &["--t", "0.5", "-o", "seq/"]);
    assert_input_error(&o, "--t gives one frame, but 'seq/' is a folder");
    // A name ending in '/', an existing folder, a name without extension: folders of PNGs.
    std::fs::create_dir(dir.join("there.png")).unwrap();
    for name in ["seq.d/", "there.png", "plain"] {
        let o = morph(&dir, &["--frames", "2", "-o", name]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        assert_eq!(
            names(&dir.join(name)),
            ["frame_000.png", "frame_001.png"],
            "{name}"
        );
    }
    let o = morph(&dir, &["--frames", "2", "-o", "m.gif"]);
    assert!(
        o.status.success() && dir.join("m.gif").is_file(),
        "{}",
        stderr(&o)
    );
    let o = morph(&dir, &["--t", "1e308", "-o", "one.png"]);
    assert_input_error(&o, "--t 1e308: expected a value in [0, 1]");
}

#[test]
fn a_shorter_run_into_a_folder_removes_the_frames_of_the_longer_one() {
    let dir = setup("morph-stale");
    assert!(morph(&dir, &["--frames", "5", "-o", "seq/"])
        .status
        .success());
    std::fs::write(dir.join("seq/notes.txt"), "mine").unwrap();
    let o = morph(&dir, &["--frames", "3", "-o", "seq/"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("removed 2 frames of an earlier, longer run"),
        "{}",
        stdout(&o)
    );
    assert_eq!(
        names(&dir.join("seq")),
        [
            "frame_000.png",
            "frame_001.png",
            "frame_002.png",
            "notes.txt"
        ]
    );
}

#[test]
fn images_are_read_for_what_they_are() {
    let dir = setup("read-kinds");
    // TGA has no magic bytes: morphkit's own TGA output reads back by its extension.
    let o = morph(&dir, &["--t", "0.5", "-o", "mid.tga"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = morphkit(
        &[
            "warp", "mid.tga", "--from", "p.txt", "--to", "p.txt", "-o", "back.png",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // A JPEG cut in half is an error, not a grey lower half.
    save(&dir.join("whole.jpg"), &picture(64, 48));
    let bytes = std::fs::read(dir.join("whole.jpg")).unwrap();
    std::fs::write(dir.join("half.jpg"), &bytes[..bytes.len() / 2]).unwrap();
    let o = morphkit(
        &[
            "warp", "half.jpg", "--from", "p.txt", "--to", "p.txt", "-o", "o.png",
        ],
        &dir,
    );
    assert_input_error(
        &o,
        "half.jpg: not a supported image (the JPEG data ends before",
    );
    // Random bytes named .obj are not an empty mesh.
    let noise: Vec<u8> = (0..5000u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    std::fs::write(dir.join("noise.obj"), noise).unwrap();
    let o = morphkit(&["mesh", "info", "noise.obj"], &dir);
    assert_input_error(&o, "noise.obj");
    assert!(
        stderr(&o).contains("expected an OBJ file"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn fit_crops_pads_or_stretches_an_image_of_another_aspect_ratio() {
    let dir = setup("fit");
    // 64 × 32: a red band over the 16 left columns, white elsewhere.
    let mut wide = Image::<u8>::new(64, 32, 3);
    for (i, px) in wide.data.chunks_mut(3).enumerate() {
        px.copy_from_slice(if i % 64 < 16 { &[255, 0, 0] } else { &[255; 3] });
    }
    save(&dir.join("wide.png"), &AnyImage::U8(wide));
    std::fs::write(dir.join("w.txt"), "20 6\n44 6\n20 26\n44 26\n32 16\n").unwrap();
    let fitted = |fit: &str| {
        let out = format!("{fit}.png");
        let o = morphkit(
            &[
                "average", "wide.png", "--points", "w.txt", "--size", "32x32", "--fit", fit, "-o",
                &out,
            ],
            &dir,
        );
        assert!(o.status.success(), "{fit}: {}", stderr(&o));
        let AnyImage::U8(img) = morphkit::raster::io::read_image(&dir.join(out)).unwrap() else {
            panic!()
        };
        assert_eq!((img.width, img.height), (32, 32));
        img
    };
    let at = |img: &Image<u8>, x: usize, y: usize| img.pixel(x, y)[..3].to_vec();
    // cover (the default): the centre 32 columns, no red left.
    let cover = fitted("cover");
    assert_eq!(at(&cover, 2, 16), [255, 255, 255]);
    // stretch: the band is squeezed into the 8 left columns.
    let stretch = fitted("stretch");
    assert_eq!(at(&stretch, 2, 16), [255, 0, 0]);
    assert_eq!(at(&stretch, 20, 16), [255, 255, 255]);
    // contain: the whole image in the 16 middle rows, zeros above and below.
    let contain = fitted("contain");
    assert_eq!(at(&contain, 2, 16), [255, 0, 0]);
    assert_eq!(at(&contain, 16, 2)[..3], [0, 0, 0]);
}
