//! Integration tests of `morphkit render`: the real binary on small OBJ and PLY files —
//! known pixel values, transparency, and bad input (exit code 2, a message naming the value,
//! no output written).

mod common;

use common::{assert_input_error, morphkit, scratch, stderr, stdout};
use morphkit::raster::io::read_image;
use morphkit::raster::AnyImage;
use std::path::Path;

/// A unit square in the xy plane facing +z, red at every vertex.
const RED_SQUARE_OBJ: &str =
    "v -1 -1 0 1 0 0\nv 1 -1 0 1 0 0\nv 1 1 0 1 0 0\nv -1 1 0 1 0 0\nf 1 2 3 4\n";

/// A tetrahedron with outward faces and per-vertex colours (all green).
const GREEN_TETRA_PLY: &str = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n\
property float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n\
element face 4\nproperty list uchar int vertex_indices\nend_header\n\
0 0 0 0 255 0\n1 0 0 0 255 0\n0 1 0 0 255 0\n0 0 1 0 255 0\n\
3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

fn image_u8(path: &Path) -> morphkit::raster::Image<u8> {
    match read_image(path).unwrap() {
        AnyImage::U8(i) => i,
        AnyImage::U16(_) => panic!("expected an 8-bit image"),
    }
}

#[test]
fn renders_a_lit_square_with_its_vertex_colour() {
    let dir = scratch("render-square");
    std::fs::write(dir.join("square.obj"), RED_SQUARE_OBJ).unwrap();
    // Light from the camera at full intensity, no ambient: the square shows its albedo.
    let o = morphkit(
        &[
            "render",
            "square.obj",
            "--size",
            "64x48",
            "--ortho",
            "--light",
            "0,0,1:1,1,1",
            "--ambient",
            "0,0,0",
            "-o",
            "square.png",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("rendered 2 triangles at 64×48"),
        "{}",
        stdout(&o)
    );
    let img = image_u8(&dir.join("square.png"));
    assert_eq!((img.width, img.height, img.channels), (64, 48, 3));
    assert_eq!(img.pixel(32, 24), &[255, 0, 0]);
    // The square's bounding circle fills 90% of the height: the image corners are background.
    assert_eq!(img.pixel(0, 0), &[0, 0, 0]);

    // Lit at 60° from the camera with ambient 0.2: 0.2 + cos 60° = 0.7 of red.
    let o = morphkit(
        &[
            "render",
            "square.obj",
            "--size",
            "32x32",
            "--light",
            "0,1.7320508,1:1,1,1",
            "--ambient",
            "0.2,0.2,0.2",
            "--background",
            "0,0,1",
            "-o",
            "tilted.png",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image_u8(&dir.join("tilted.png"));
    assert_eq!(img.pixel(16, 16), &[179, 0, 0]);
    assert_eq!(img.pixel(0, 0), &[0, 0, 255]);
}

#[test]
fn transparent_background_and_a_ply_with_colours() {
    let dir = scratch("render-tetra");
    std::fs::write(dir.join("tetra.ply"), GREEN_TETRA_PLY).unwrap();
    let o = morphkit(
        &[
            "render",
            "tetra.ply",
            "--size",
            "40x40",
            "--yaw",
            "-30",
            "--pitch",
            "20",
            "--shadows",
            "--supersample",
            "2",
            "--background",
            "transparent",
            "-o",
            "tetra.png",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image_u8(&dir.join("tetra.png"));
    assert_eq!(img.channels, 4);
    assert_eq!(img.pixel(0, 0)[3], 0);
    let pixels: Vec<&[u8]> = img.data.chunks_exact(4).collect();
    assert!(pixels.iter().filter(|p| p[3] == 255).count() > 100);
    // Covered pixels are green only (also the half-covered ones: straight alpha).
    for p in pixels.iter().filter(|p| p[3] > 0) {
        assert!(p[1] > 0 && p[0] == 0 && p[2] == 0, "{p:?}");
    }
}

#[test]
fn bad_values_are_input_errors_that_name_the_value() {
    let dir = scratch("render-bad");
    std::fs::write(dir.join("square.obj"), RED_SQUARE_OBJ).unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["--size", "64"], "--size 64"),
        (&["--size", "0x10"], "--size 0x10"),
        (&["--light", "1,2"], "--light 1,2"),
        (&["--light", "0,0,0"], "--light 0,0,0"),
        (&["--light", "0,0,1:1,x,1"], "'x' is not a finite number"),
        (&["--background", "2,0,0"], "--background 2,0,0"),
        (&["--ambient", "0.1,nan,0.1"], "--ambient 0.1,nan,0.1"),
        (&["--supersample", "0"], "--supersample 0"),
        (&["--fov", "180"], "--fov 180"),
        (&["--specular", "-1"], "--specular -1"),
        (&["--ambient", "-0.5,0,0"], "--ambient -0.5,0,0"),
    ];
    for (extra, expected) in cases {
        let mut args = vec!["render", "square.obj", "-o", "out.png"];
        args.extend_from_slice(extra);
        let o = morphkit(&args, &dir);
        assert_input_error(&o, expected);
        assert!(!dir.join("out.png").exists(), "{extra:?} wrote an output");
    }
    // A missing mesh, an unknown output format, a mesh without faces.
    assert_input_error(
        &morphkit(&["render", "nothing.obj", "-o", "out.png"], &dir),
        "nothing.obj",
    );
    assert_input_error(
        &morphkit(&["render", "square.obj", "-o", "out.xyz"], &dir),
        "out.xyz",
    );
    std::fs::write(dir.join("points.obj"), "v 0 0 0\nv 1 0 0\n").unwrap();
    assert_input_error(
        &morphkit(&["render", "points.obj", "-o", "out.png"], &dir),
        "no faces",
    );
    // A face that uses a vertex the file does not have.
    std::fs::write(
        dir.join("broken.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
    )
    .unwrap();
    let o = morphkit(&["render", "broken.obj", "-o", "out.png"], &dir);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("broken.obj"), "{}", stderr(&o));
    assert!(!dir.join("out.png").exists());
}
