//! `morphkit ffd` on real files: init, move, drag, apply to images and point files, and bad
//! input.

mod common;

use common::{assert_input_error, morphkit, scratch, stderr, stdout};
use morphkit::ffd::lattice_file::read_lattice;
use morphkit::ffd::{Ffd, Sequence};
use morphkit::points::read_points;
use morphkit::raster::io::{encode_image, read_image};
use morphkit::raster::{AnyImage, Image};

fn picture(w: usize, h: usize) -> AnyImage {
    let mut img = Image::<u8>::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let px = &mut img.data[(y * w + x) * 3..(y * w + x) * 3 + 3];
            px[0] = (x * 4) as u8;
            px[1] = (y * 4) as u8;
            px[2] = if (x / 8 + y / 8) % 2 == 0 { 255 } else { 0 };
        }
    }
    AnyImage::U8(img)
}

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "stderr: {}", stderr(o));
}

#[test]
fn init_move_apply_an_image_and_its_points() {
    let dir = scratch("ffd-image");
    let img = picture(64, 48);
    std::fs::write(
        dir.join("in.png"),
        encode_image(&img, "in.png".as_ref()).unwrap(),
    )
    .unwrap();
    std::fs::write(dir.join("p.txt"), "20 20\n40 30\n5 40\n").unwrap();
    ok(&morphkit(
        &["ffd", "init", "in.png", "--degree", "3,2", "-o", "lat.json"],
        &dir,
    ));
    let lat = read_lattice(&dir.join("lat.json")).unwrap();
    assert_eq!((lat.dim, lat.divisions), (2, [3, 2, 0]));
    assert!(lat.origin[0] < -0.5 && lat.origin[1] < -0.5);

    // A lattice at rest changes nothing.
    ok(&morphkit(
        &[
            "ffd",
            "apply",
            "in.png",
            "--lattice",
            "lat.json",
            "-o",
            "same.png",
        ],
        &dir,
    ));
    let same = read_image(&dir.join("same.png")).unwrap();
    let (AnyImage::U8(a), AnyImage::U8(b)) = (&img, &same) else {
        panic!("8-bit")
    };
    assert_eq!(a.data, b.data);

    ok(&morphkit(
        &[
            "ffd",
            "move",
            "lat.json",
            "--point",
            "1,1",
            "--by",
            "6,-4",
            "--point",
            "2,1",
            "--by",
            "-3,5",
            "-o",
            "moved.json",
        ],
        &dir,
    ));
    ok(&morphkit(
        &[
            "ffd",
            "apply",
            "in.png",
            "--lattice",
            "moved.json",
            "-o",
            "bent.png",
        ],
        &dir,
    ));
    let bent = read_image(&dir.join("bent.png")).unwrap();
    assert_eq!(bent.size(), (64, 48));
    let AnyImage::U8(bent) = bent else { panic!() };
    assert_ne!(bent.data, a.data);

    // Points move forward through the same map; the image content follows them.
    ok(&morphkit(
        &[
            "ffd",
            "apply",
            "p.txt",
            "--lattice",
            "moved.json",
            "-o",
            "q.txt",
        ],
        &dir,
    ));
    let q = read_points(&dir.join("q.txt")).unwrap();
    let moved = read_lattice(&dir.join("moved.json")).unwrap();
    let seq = Sequence::new(vec![Ffd::new(&moved).unwrap()]);
    let f = seq.deform([20.0, 20.0, 0.0]);
    assert!((q[0].x - f[0]).abs() < 1e-9 && (q[0].y - f[1]).abs() < 1e-9);
    // The source pixel (20, 20) now appears at F(20, 20): compare the red/green gradient.
    let (x, y) = (f[0].round() as usize, f[1].round() as usize);
    let px = &bent.data[(y * 64 + x) * 3..(y * 64 + x) * 3 + 2];
    assert!(
        (px[0] as i32 - 80).abs() <= 8 && (px[1] as i32 - 80).abs() <= 8,
        "{px:?}"
    );
}

#[test]
fn drag_moves_a_point_to_its_target() {
    let dir = scratch("ffd-drag");
    std::fs::write(dir.join("p.txt"), "0 0\n100 0\n100 80\n0 80\n").unwrap();
    ok(&morphkit(&["ffd", "init", "p.txt", "-o", "lat.json"], &dir));
    let o = morphkit(
        &[
            "ffd",
            "drag",
            "lat.json",
            "--from",
            "50,40",
            "--to",
            "58,35",
            "--keep-boundary",
            "-o",
            "d.json",
        ],
        &dir,
    );
    ok(&o);
    std::fs::write(dir.join("c.txt"), "50 40\n").unwrap();
    ok(&morphkit(
        &[
            "ffd",
            "apply",
            "c.txt",
            "--lattice",
            "d.json",
            "-o",
            "c2.txt",
        ],
        &dir,
    ));
    let c = read_points(&dir.join("c2.txt")).unwrap();
    assert!(
        (c[0].x - 58.0).abs() < 1e-9 && (c[0].y - 35.0).abs() < 1e-9,
        "{c:?}"
    );
    assert!(stdout(&o).is_empty());
}

#[test]
fn move_takes_wildcards_and_ranges() {
    let dir = scratch("ffd-move-select");
    std::fs::write(dir.join("p.txt"), "0 0\n10 0\n10 8\n").unwrap();
    ok(&morphkit(&["ffd", "init", "p.txt", "-o", "lat.json"], &dir));
    let rest = read_lattice(&dir.join("lat.json")).unwrap();
    let o = morphkit(
        &[
            "ffd",
            "move",
            "lat.json",
            "--point",
            "*,3",
            "--by",
            "0,2",
            "--point",
            "1..2,0..1",
            "--by",
            "1,0",
            "--point",
            "2..,1",
            "--by",
            "0.5,0",
            "-o",
            "m.json",
        ],
        &dir,
    );
    ok(&o);
    // 4 + 4 + 2 selections: the point (2, 1) is chosen twice and moves by both.
    assert!(
        stdout(&o).contains("moved 10 control points"),
        "{}",
        stdout(&o)
    );
    let m = read_lattice(&dir.join("m.json")).unwrap();
    for i in 0..4 {
        for j in 0..4 {
            let mut want = rest.control_points[rest.index(i, j, 0)];
            if j == 3 {
                want[1] += 2.0;
            }
            if (1..=2).contains(&i) && j <= 1 {
                want[0] += 1.0;
            }
            if i >= 2 && j == 1 {
                want[0] += 0.5;
            }
            assert_eq!(m.control_points[m.index(i, j, 0)], want, "({i}, {j})");
        }
    }
}

#[test]
fn bad_input_is_reported() {
    let dir = scratch("ffd-bad");
    std::fs::write(dir.join("p.txt"), "0 0\n10 0\n10 8\n").unwrap();
    ok(&morphkit(&["ffd", "init", "p.txt", "-o", "lat.json"], &dir));
    std::fs::write(dir.join("broken.json"), "{\"basis\": \"bernstein\",").unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &["ffd", "init", "p.txt", "--degree", "3,0", "-o", "x.json"],
            "--degree 3,0: '0' is not an integer ≥ 1",
        ),
        (
            &["ffd", "init", "p.txt", "--degree", "3,3,3", "-o", "x.json"],
            "a 2D input needs 2",
        ),
        (
            &["ffd", "init", "p.txt", "-o", "x.txt"],
            "a lattice file is .json",
        ),
        (
            &[
                "ffd", "move", "lat.json", "--point", "4,0", "--by", "1,1", "-o", "x.json",
            ],
            "index i = 4 is out of range",
        ),
        (
            &[
                "ffd", "move", "lat.json", "--point", "1,1", "--by", "1,x", "-o", "x.json",
            ],
            "'x' is not a finite number",
        ),
        (
            &["ffd", "move", "lat.json", "--point", "1,1", "-o", "x.json"],
            "--by",
        ),
        (
            &[
                "ffd", "move", "lat.json", "--point", "*,1..9", "--by", "1,1", "-o", "x.json",
            ],
            "--point *,1..9: index j = 9 is out of range; the lattice has 4 control points",
        ),
        (
            &[
                "ffd", "move", "lat.json", "--point", "2..1,*", "--by", "1,1", "-o", "x.json",
            ],
            "--point 2..1,*: i = '2..1': the range is empty (2 > 1)",
        ),
        (
            &[
                "ffd", "move", "lat.json", "--point", "a,*", "--by", "1,1", "-o", "x.json",
            ],
            "--point a,*: i = 'a': expected an index",
        ),
        (
            &[
                "ffd", "move", "lat.json", "--point", "*,*,*", "--by", "1,1", "-o", "x.json",
            ],
            "expected 2 comma-separated indices",
        ),
        (
            &[
                "ffd", "drag", "lat.json", "--from", "50,50", "--to", "1,1", "-o", "x.json",
            ],
            "outside the lattice",
        ),
        (
            &[
                "ffd",
                "apply",
                "p.txt",
                "--lattice",
                "broken.json",
                "-o",
                "x.txt",
            ],
            "broken.json: line 1, column 22: EOF while parsing a value",
        ),
        (
            &[
                "ffd",
                "apply",
                "p.txt",
                "--lattice",
                "lat.json",
                "-o",
                "x.png",
            ],
            "different kinds of file",
        ),
        (
            &[
                "ffd",
                "apply",
                "p.txt",
                "--lattice",
                "lat.json",
                "-o",
                "p.txt",
            ],
            "is the input file",
        ),
        (
            &[
                "ffd",
                "apply",
                "p.txt",
                "--lattice",
                "nothere.json",
                "-o",
                "y.txt",
            ],
            "nothere.json: cannot read",
        ),
    ];
    for (args, expect) in cases {
        let o = morphkit(args, &dir);
        assert_input_error(&o, expect);
    }
    for leftover in ["x.json", "x.txt", "x.png", "y.txt"] {
        assert!(!dir.join(leftover).exists(), "{leftover} left behind");
    }
}

#[test]
fn meshes_deform_with_jacobian_volume_and_streaming() {
    use morphkit::mesh::primitives::torus;
    use morphkit::mesh::read_mesh;
    use morphkit::mesh::vertex_normals::set_vertex_normals;
    use morphkit::mesh::volume::signed_volume;
    let dir = scratch("ffd-mesh");
    let mut mesh = torus(1.0, 0.4, 32, 16).unwrap();
    set_vertex_normals(&mut mesh);
    let ply =
        morphkit::mesh::ply::write_ply(&mesh, morphkit::mesh::ply::PlyEncoding::BinaryLittleEndian)
            .unwrap();
    std::fs::write(dir.join("t.ply"), ply.bytes).unwrap();
    let obj = morphkit::mesh::obj::write_obj(&mesh).unwrap();
    std::fs::write(dir.join("t.obj"), obj.bytes).unwrap();
    ok(&morphkit(
        &["ffd", "init", "t.obj", "--degree", "3,2,2", "-o", "l.json"],
        &dir,
    ));
    let lat = read_lattice(&dir.join("l.json")).unwrap();
    assert_eq!((lat.dim, lat.divisions), (3, [3, 2, 2]));

    // At rest: every vertex where it was.
    ok(&morphkit(
        &[
            "ffd",
            "apply",
            "t.obj",
            "--lattice",
            "l.json",
            "-o",
            "same.obj",
        ],
        &dir,
    ));
    assert_eq!(
        read_mesh(&dir.join("same.obj")).unwrap().positions,
        mesh.positions
    );

    ok(&morphkit(
        &[
            "ffd",
            "move",
            "l.json",
            "--point",
            "1,1,2",
            "--by",
            "0,0,0.5",
            "--point",
            "2,1,2",
            "--by",
            "0.2,0,0.5",
            "-o",
            "m.json",
        ],
        &dir,
    ));
    // In memory (OBJ) and streamed (binary PLY → PLY) agree.
    let o = morphkit(
        &[
            "ffd",
            "apply",
            "t.obj",
            "--lattice",
            "m.json",
            "--jacobian",
            "-o",
            "j.ply",
        ],
        &dir,
    );
    ok(&o);
    assert!(stdout(&o).contains("det J from"), "{}", stdout(&o));
    assert!(stdout(&o).contains("enclosed volume"), "{}", stdout(&o));
    // Streamed in chunks of 100 vertices (the torus has several), then in one chunk: the
    // streaming path ran (it says so) and the chunking does not change a byte.
    let o = morphkit(
        &[
            "ffd",
            "apply",
            "t.ply",
            "--lattice",
            "m.json",
            "--chunk",
            "100",
            "-o",
            "s.ply",
        ],
        &dir,
    );
    ok(&o);
    let n = mesh.positions.len();
    assert!(n > 300, "{n} vertices: too few for several chunks");
    let said = format!("streamed {n} vertices in {} chunks", n.div_ceil(100));
    assert!(stdout(&o).contains(&said), "{}", stdout(&o));
    ok(&morphkit(
        &[
            "ffd",
            "apply",
            "t.ply",
            "--lattice",
            "m.json",
            "-o",
            "s1.ply",
        ],
        &dir,
    ));
    assert_eq!(
        std::fs::read(dir.join("s.ply")).unwrap(),
        std::fs::read(dir.join("s1.ply")).unwrap()
    );
    let (j, s) = (
        read_mesh(&dir.join("j.ply")).unwrap(),
        read_mesh(&dir.join("s.ply")).unwrap(),
    );
    assert_eq!(j.colors.len(), mesh.positions.len());
    assert!(j.colors.iter().any(|c| c != &[1.0, 1.0, 1.0]));
    for (a, b) in j.positions.iter().zip(&s.positions) {
        for c in 0..3 {
            assert!((a[c] - b[c]).abs() < 1e-5, "{a:?} {b:?}");
        }
    }
    assert_eq!(s.face_indices, mesh.face_indices);
    // Normals were transformed (not copied) in the streamed file.
    assert_ne!(s.normals, mesh.normals);
    let v0 = signed_volume(&mesh);
    assert!(
        (signed_volume(&s) - v0).abs() > 0.01 * v0,
        "the edit changes the volume"
    );

    // --preserve-volume keeps it to 0.01 % (the README's promise).
    let o = morphkit(
        &[
            "ffd",
            "apply",
            "t.obj",
            "--lattice",
            "m.json",
            "--preserve-volume",
            "-o",
            "v.obj",
        ],
        &dir,
    );
    ok(&o);
    let v = read_mesh(&dir.join("v.obj")).unwrap();
    assert!((signed_volume(&v) - v0).abs() <= 1e-4 * v0);

    // Bad input.
    std::fs::write(
        dir.join("open.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\n",
    )
    .unwrap();
    ok(&morphkit(
        &["ffd", "init", "open.obj", "-o", "lo.json"],
        &dir,
    ));
    assert_input_error(
        &morphkit(
            &[
                "ffd",
                "apply",
                "open.obj",
                "--lattice",
                "lo.json",
                "--preserve-volume",
                "-o",
                "x.obj",
            ],
            &dir,
        ),
        "--preserve-volume needs a closed mesh",
    );
    std::fs::write(dir.join("p.txt"), "0 0\n10 0\n10 8\n").unwrap();
    ok(&morphkit(&["ffd", "init", "p.txt", "-o", "l2.json"], &dir));
    assert_input_error(
        &morphkit(
            &[
                "ffd",
                "apply",
                "t.obj",
                "--lattice",
                "l2.json",
                "-o",
                "x.obj",
            ],
            &dir,
        ),
        "a 2D lattice; a mesh needs a 3D lattice",
    );
    assert_input_error(
        &morphkit(
            &[
                "ffd",
                "apply",
                "p.txt",
                "--lattice",
                "l2.json",
                "--jacobian",
                "-o",
                "x.txt",
            ],
            &dir,
        ),
        "apply to meshes",
    );
    assert!(!dir.join("x.obj").exists() && !dir.join("x.txt").exists());
}
