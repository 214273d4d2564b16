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

/// A w × h image's pixels of exactly `color`.
fn count(img: &morphkit::raster::Image<u8>, color: [u8; 3]) -> usize {
    img.data
        .chunks_exact(img.channels)
        .filter(|p| p[..3] == color)
        .count()
}

#[test]
fn lattice_cage_wireframe_ground_and_shared_cameras() {
    use morphkit::mesh::primitives::{cuboid, icosphere};
    use morphkit::mesh::write_mesh;
    let dir = scratch("render-scene");
    let sphere = icosphere(2, 1.0).unwrap();
    write_mesh(&sphere, &dir.join("s.obj")).unwrap();
    write_mesh(&cuboid([-1.2; 3], [1.2; 3]).unwrap(), &dir.join("cage.obj")).unwrap();
    let mut big = sphere.clone();
    for p in &mut big.positions {
        *p = p.map(|c| 2.0 * c);
    }
    write_mesh(&big, &dir.join("big.obj")).unwrap();
    let run = |args: &[&str]| {
        let mut all = vec!["render", "s.obj", "--size", "120x90"];
        all.extend_from_slice(args);
        let o = morphkit(&all, &dir);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        o
    };
    let magenta = [200, 30, 160];
    run(&["-o", "plain.png"]);
    let plain = image_u8(&dir.join("plain.png"));
    assert_eq!(count(&plain, magenta), 0);
    // A lattice: its 8 corner points (5 × 5 squares) and 12 edges in magenta.
    let o = morphkit(
        &["ffd", "init", "s.obj", "--degree", "1,1,1", "-o", "l.json"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    run(&["--lattice", "l.json", "-o", "lattice.png"]);
    let lattice = image_u8(&dir.join("lattice.png"));
    assert!(
        count(&lattice, magenta) > 8 * 20,
        "{}",
        count(&lattice, magenta)
    );
    // A cage: blue edges (anti-aliased, so counted by hue: clearly blue, not grey or black).
    run(&["--cage", "cage.obj", "-o", "cage.png"]);
    let cage = image_u8(&dir.join("cage.png"));
    let bluish = |img: &morphkit::raster::Image<u8>| {
        img.data
            .chunks_exact(3)
            .filter(|p| p[2] > 100 && u16::from(p[2]) > u16::from(p[0]) + 60)
            .count()
    };
    assert_eq!(bluish(&plain), 0);
    assert!(bluish(&cage) > 100, "{}", bluish(&cage));
    // The wireframe darkens the visible sphere only: the background stays black, the lit
    // sphere gets dark edges.
    run(&["--wireframe", "-o", "wire.png"]);
    let wire = image_u8(&dir.join("wire.png"));
    let dark = |img: &morphkit::raster::Image<u8>| {
        img.data
            .chunks_exact(3)
            .filter(|p| p.iter().all(|&v| (1..60).contains(&v)))
            .count()
    };
    assert!(
        dark(&wire) > dark(&plain) + 200,
        "{} vs {}",
        dark(&wire),
        dark(&plain)
    );
    // A ground under a z-up model seen from above: the lower rows turn from black to the
    // off-white ground.
    run(&[
        "--up",
        "z",
        "--pitch",
        "-30",
        "--ground",
        "-o",
        "ground.png",
    ]);
    let ground = image_u8(&dir.join("ground.png"));
    assert_eq!(plain.pixel(60, 88), [0, 0, 0]);
    assert!(
        ground.pixel(60, 88).iter().all(|&v| v > 100),
        "{:?}",
        ground.pixel(60, 88)
    );
    // --camera-from another mesh frames on it: the sphere framed on one twice as large
    // covers about a quarter of its own framing's pixels.
    let covered = |o: &std::process::Output| -> f64 {
        let s = stdout(o);
        let before = s.split(" pixels covered").next().unwrap();
        before.rsplit(' ').next().unwrap().parse().unwrap()
    };
    let own = covered(&run(&["-o", "own.png"]));
    let framed = covered(&run(&["--camera-from", "big.obj", "-o", "framed.png"]));
    assert!((0.2..0.3).contains(&(framed / own)), "{framed} / {own}");
    // A saved camera gives the same picture again, whatever the view flags say.
    run(&["--yaw", "40", "--save-camera", "cam.json", "-o", "a.png"]);
    run(&["--camera-from", "cam.json", "-o", "b.png"]);
    assert_eq!(image_u8(&dir.join("a.png")), image_u8(&dir.join("b.png")));
    assert_ne!(image_u8(&dir.join("a.png")), plain);
}

#[test]
fn bad_scene_inputs_are_input_errors() {
    let dir = scratch("render-scene-bad");
    std::fs::write(dir.join("square.obj"), RED_SQUARE_OBJ).unwrap();
    std::fs::write(dir.join("p.txt"), "0 0\n10 0\n10 8\n").unwrap();
    let o = morphkit(&["ffd", "init", "p.txt", "-o", "flat.json"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(dir.join("points.obj"), "v 0 0 0\nv 1 0 0\n").unwrap();
    std::fs::write(dir.join("cam.json"), "{\"width\": 64}").unwrap();
    let o = morphkit(
        &[
            "render",
            "square.obj",
            "--size",
            "30x20",
            "--save-camera",
            "c30.json",
            "-o",
            "x.png",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let cases: &[(&[&str], &str)] = &[
        (
            &["--lattice", "flat.json"],
            "--lattice flat.json: a 2D lattice (for images and point files); a mesh needs a 3D lattice",
        ),
        (&["--lattice", "missing.json"], "missing.json: cannot read"),
        (&["--cage", "points.obj"], "--cage points.obj: the cage has no faces"),
        (&["--camera-from", "cam.json"], "cam.json: \"height\""),
        (
            &["--camera-from", "c30.json"],
            "the camera was saved for 30×20 images, this render is 512×512; give --size 30x20",
        ),
        (&["--camera-from", "nothing.obj"], "nothing.obj: cannot read"),
        (&["--save-camera", "cam.txt"], "--save-camera 'cam.txt': a camera file is .json"),
        (&["--up", "x"], "invalid value 'x'"),
    ];
    for (args, expected) in cases {
        let mut all = vec!["render", "square.obj"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["-o", "out.png"]);
        assert_input_error(&morphkit(&all, &dir), expected);
        assert!(!dir.join("out.png").exists(), "{args:?}");
    }
}
