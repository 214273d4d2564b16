//! `morph` and `average` without point files: the face landmarks are found in each photo
//! (public-domain portraits of the library's test data).

mod common;
use common::*;
use morphkit::raster::io::{encode_image, read_image};
use morphkit::raster::{AnyImage, Image};

#[test]
fn morph_and_average_of_two_portraits_need_no_points() {
    let dir = scratch("auto_points");
    let (a, b) = (portrait("astronaut.png"), portrait("grace_hopper.jpg"));
    // Different sizes (512² and 512 × 600): aligned by the eyes to A's size.
    let o = morphkit(&["morph", &a, &b, "--frames", "3", "-o", "m.gif"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("3 frames"), "{}", stdout(&o));
    let o = morphkit(
        &[
            "morph", &a, &b, "--align", "--size", "96x128", "--t", "0.5", "-o", "mid.png",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let mid = read_image(&dir.join("mid.png")).unwrap();
    assert_eq!(mid.size(), (96, 128));
    let o = morphkit(
        &[
            "average", &a, &b, "--align", "--size", "96x128", "-o", "mean.png",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // Two aligned faces: the average equals the morph frame at t = ½ to a level or two.
    let mean = read_image(&dir.join("mean.png")).unwrap();
    let (AnyImage::U8(mid), AnyImage::U8(mean)) = (mid, mean) else {
        panic!("8-bit outputs expected")
    };
    let worst = mid
        .data
        .iter()
        .zip(&mean.data)
        .map(|(x, y)| x.abs_diff(*y))
        .max()
        .unwrap();
    assert!(worst <= 2, "average vs morph frame at ½: {worst} levels");
}

#[test]
fn no_face_and_hand_points_with_align_are_input_errors() {
    let dir = scratch("auto_points_errors");
    let grey = AnyImage::U8(Image {
        width: 80,
        height: 60,
        channels: 3,
        data: vec![128; 80 * 60 * 3],
    });
    let path = dir.join("grey.png");
    std::fs::write(&path, encode_image(&grey, &path).unwrap()).unwrap();
    let a = portrait("astronaut.png");
    let o = morphkit(&["morph", "grey.png", &a, "-o", "x.gif"], &dir);
    assert_input_error(&o, "no face found in grey.png");
    assert!(stderr(&o).contains("--points-a"), "{}", stderr(&o));
    assert!(!dir.join("x.gif").exists());
    let o = morphkit(&["average", &a, "grey.png", "-o", "x.png"], &dir);
    assert_input_error(&o, "no face found in grey.png");
    std::fs::write(dir.join("p.txt"), "10 10\n50 10\n30 40\n").unwrap();
    let o = morphkit(
        &[
            "morph",
            "grey.png",
            "grey.png",
            "--points-a",
            "p.txt",
            "--points-b",
            "p.txt",
            "--align",
            "-o",
            "y.gif",
        ],
        &dir,
    );
    assert_input_error(&o, "--align places the eyes");
}
