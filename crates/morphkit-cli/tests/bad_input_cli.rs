//! Inputs that used to abort, hang or take unbounded memory (issue 16, §4), run through the
//! real binary on real files: each gives exit 2 and a message naming the file or value and
//! what was expected, before the work starts, within seconds and under a memory limit (a run
//! that tried to allocate what the input asks for would abort or time out instead).

mod common;

use common::{assert_input_error, morphkit, picture, save, scratch, stderr};
use morphkit::raster::{AnyImage, Image};
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The address space a bounded run may use (KiB for `ulimit -v`): 4 GiB, far below what the
/// inputs here ask for.
const MEMORY_KIB: u64 = 4 << 20;
/// The time a bounded run may take.
const SECONDS: u64 = 60;

/// Runs morphkit in `cwd` with `env` set, under [`MEMORY_KIB`] of address space, killed after
/// [`SECONDS`] (a failure: the input hung it).
fn bounded(args: &[&str], cwd: &Path, env: &[(&str, &str)]) -> Output {
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {MEMORY_KIB}; exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_morphkit"))
        .args(args)
        .envs(env.iter().copied())
        .current_dir(cwd)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(SECONDS) {
            let _ = child.kill();
            panic!("morphkit {args:?} took more than {SECONDS} s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// CRC-32 (ISO-HDLC, as PNG chunks use).
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// A valid PNG header claiming `w` × `h` RGB pixels, with a little image data: a
/// decompression bomb of a few hundred bytes.
fn bomb_png(w: u32, h: u32) -> Vec<u8> {
    let chunk = |kind: &[u8], data: &[u8]| {
        let mut c = (data.len() as u32).to_be_bytes().to_vec();
        c.extend_from_slice(kind);
        c.extend_from_slice(data);
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        c.extend_from_slice(&crc32(&body).to_be_bytes());
        c
    };
    let mut ihdr = w.to_be_bytes().to_vec();
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    // A stored (uncompressed) zlib block of 16 zero bytes.
    let mut idat = vec![0x78, 0x01, 0x01, 16, 0, !16, 0xFF];
    idat.extend_from_slice(&[0; 16]);
    idat.extend_from_slice(&[0, 0, 0, 0]);
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    png.extend(chunk(b"IHDR", &ihdr));
    png.extend(chunk(b"IDAT", &idat));
    png.extend(chunk(b"IEND", b""));
    png
}

const POINTS: &str = "4 4\n28 4\n4 20\n28 20\n16 12\n";

fn setup(name: &str) -> std::path::PathBuf {
    let dir = scratch(name);
    std::fs::write(dir.join("bomb.png"), bomb_png(100_000, 100_000)).unwrap();
    std::fs::write(
        dir.join("bomb.ppm"),
        b"P6\n100000 100000\n255\n\x01\x02\x03",
    )
    .unwrap();
    save(&dir.join("a.png"), &picture(32, 24));
    save(&dir.join("b.png"), &picture(32, 24));
    std::fs::write(dir.join("p.txt"), POINTS).unwrap();
    dir
}

#[test]
fn decompression_bombs_are_refused_by_every_command_that_reads_images() {
    let dir = setup("bombs");
    let points = ["--from", "p.txt", "--to", "p.txt"];
    let commands: Vec<Vec<&str>> = vec![
        [&["warp", "bomb.png"][..], &points, &["-o", "o.png"]].concat(),
        vec![
            "warp", "bomb.ppm", "--from", "p.txt", "--to", "p.txt", "-o", "o.png",
        ],
        vec![
            "average", "bomb.png", "a.png", "--points", "p.txt", "p.txt", "-o", "o.png",
        ],
        vec![
            "morph",
            "a.png",
            "bomb.png",
            "--points-a",
            "p.txt",
            "--points-b",
            "p.txt",
            "--t",
            "0.5",
            "-o",
            "o.png",
        ],
        vec!["ffd", "init", "bomb.png", "-o", "l.json"],
    ];
    for args in &commands {
        let o = bounded(args, &dir, &[]);
        assert_input_error(&o, "100000 × 100000 = 10000000000 pixels");
        assert!(stderr(&o).contains("bomb.p"), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("limit of 268435456 pixels")
                && stderr(&o).contains("MORPHKIT_MAX_IMAGE_PIXELS"),
            "{args:?}: {}",
            stderr(&o)
        );
    }
    // ffd apply reads the image after the lattice.
    assert!(morphkit(&["ffd", "init", "a.png", "-o", "l.json"], &dir)
        .status
        .success());
    let o = bounded(
        &[
            "ffd",
            "apply",
            "bomb.png",
            "--lattice",
            "l.json",
            "-o",
            "o.png",
        ],
        &dir,
        &[],
    );
    assert_input_error(&o, "bomb.png: 100000 × 100000");
}

#[test]
fn the_image_limits_can_be_lowered_and_raised_from_the_environment() {
    let dir = setup("limits-env");
    let warp = [
        "warp", "a.png", "--from", "p.txt", "--to", "p.txt", "-o", "o.png",
    ];
    let o = bounded(&warp, &dir, &[("MORPHKIT_MAX_IMAGE_PIXELS", "100")]);
    assert_input_error(
        &o,
        "a.png: 32 × 24 = 768 pixels, more than the limit of 100 pixels",
    );
    let o = bounded(&warp, &dir, &[("MORPHKIT_MAX_IMAGE_BYTES", "1000")]);
    assert_input_error(
        &o,
        "a.png: the file is 2396 bytes, more than the limit of 1000 bytes",
    );
    // A flat image compresses well: its file is small, its pixels are not.
    save(&dir.join("flat.png"), &AnyImage::U8(Image::new(64, 64, 3)));
    let flat = [
        "warp", "flat.png", "--from", "p.txt", "--to", "p.txt", "-o", "o.png",
    ];
    let o = bounded(&flat, &dir, &[("MORPHKIT_MAX_IMAGE_BYTES", "5000")]);
    assert_input_error(&o, "flat.png: the decoded image is 12288 bytes");
    let o = bounded(&warp, &dir, &[("MORPHKIT_MAX_IMAGE_PIXELS", "768")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = bounded(&warp, &dir, &[("MORPHKIT_MAX_IMAGE_PIXELS", "lots")]);
    assert_input_error(
        &o,
        "MORPHKIT_MAX_IMAGE_PIXELS=lots: expected a whole number",
    );
}

#[test]
fn sizes_and_counts_are_capped_by_the_memory_they_need() {
    let dir = setup("memory-caps");
    let morph = |size: &str| {
        bounded(
            &[
                "morph",
                "a.png",
                "b.png",
                "--points-a",
                "p.txt",
                "--points-b",
                "p.txt",
                "--frames",
                "30",
                "--size",
                size,
                "-o",
                "m.gif",
            ],
            &dir,
            &[],
        )
    };
    for size in ["65536x65536", "100000x100000"] {
        let o = morph(size);
        assert_input_error(&o, &format!("the morph at {size} ("));
        assert_input_error(&o, "frames held for the animation) needs about");
        assert!(stderr(&o).contains("MORPHKIT_MAX_MEMORY"), "{}", stderr(&o));
    }
    // An animation is coded while it is made: what it needs does not grow with --frames.
    let needs: Vec<String> = ["2", "100000"]
        .iter()
        .map(|n| {
            let o = bounded(
                &[
                    "morph",
                    "a.png",
                    "b.png",
                    "--points-a",
                    "p.txt",
                    "--points-b",
                    "p.txt",
                    "--frames",
                    n,
                    "--size",
                    "4000x4000",
                    "-o",
                    "m.mp4",
                ],
                &dir,
                &[("MORPHKIT_MAX_MEMORY", "100000000")],
            );
            assert_input_error(&o, "frames held for the animation) needs about");
            stderr(&o)
        })
        .collect();
    assert_eq!(needs[0], needs[1]);
    // The budget is what decides: a small one refuses a small morph.
    let o = bounded(
        &[
            "morph",
            "a.png",
            "b.png",
            "--points-a",
            "p.txt",
            "--points-b",
            "p.txt",
            "--t",
            "0.5",
            "-o",
            "m.png",
        ],
        &dir,
        &[("MORPHKIT_MAX_MEMORY", "1000")],
    );
    assert_input_error(&o, "more than the limit of 1000 bytes");
    let o = bounded(
        &[
            "average",
            "a.png",
            "b.png",
            "--points",
            "p.txt",
            "p.txt",
            "--size",
            "65536x65536",
            "-o",
            "avg.png",
        ],
        &dir,
        &[],
    );
    assert_input_error(&o, "the average of 2 images at 65536x65536 needs about");
    let o = bounded(
        &["face", "synth", "--count", "10000000000", "-o", "faces"],
        &dir,
        &[],
    );
    assert_input_error(&o, "--count 10000000000 needs about");
    assert!(!dir.join("faces").exists());
}

#[test]
fn a_cage_vertex_dragged_far_away_is_bounded_and_warns() {
    let dir = setup("cage-far");
    std::fs::write(dir.join("rest.txt"), "6 4\n26 4\n26 20\n6 20\n").unwrap();
    for x in ["1e4", "1e9"] {
        std::fs::write(dir.join("far.txt"), format!("6 4\n{x} 4\n26 20\n6 20\n")).unwrap();
        let o = bounded(
            &[
                "warp",
                "a.png",
                "--cage",
                "rest.txt",
                "--to-cage",
                "far.txt",
                "-o",
                "o.png",
            ],
            &dir,
            &[],
        );
        assert!(o.status.success(), "{x}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("warning: the warped image is within")
                && stderr(&o).contains("not within --tolerance 0.05 px"),
            "{x}: {}",
            stderr(&o)
        );
    }
    std::fs::write(dir.join("bent.txt"), "6 4\n27 5\n26 20\n6 20\n").unwrap();
    let o = bounded(
        &[
            "warp",
            "a.png",
            "--cage",
            "rest.txt",
            "--to-cage",
            "bent.txt",
            "-o",
            "o.png",
        ],
        &dir,
        &[],
    );
    assert!(
        o.status.success() && !stderr(&o).contains("warning"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn quoted_input_is_cut_to_a_few_dozen_characters() {
    let dir = setup("quoted");
    let token = "7".repeat(10_000_000);
    std::fs::write(dir.join("long.txt"), format!("1 2\n{token}x 3\n")).unwrap();
    let o = bounded(
        &[
            "warp", "a.png", "--from", "long.txt", "--to", "long.txt", "-o", "o.png",
        ],
        &dir,
        &[],
    );
    assert_input_error(&o, "long.txt");
    assert!(stderr(&o).contains("is not a number"), "{}", stderr(&o));
    assert!(
        stderr(&o).len() < 300,
        "{} bytes of message",
        stderr(&o).len()
    );
}

#[test]
fn stl_refuses_coordinates_beyond_f32() {
    let dir = setup("stl-f32");
    std::fs::write(
        dir.join("big.obj"),
        "v 0 0 0\nv 1e39 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let o = bounded(&["mesh", "convert", "big.obj", "-o", "big.stl"], &dir, &[]);
    assert_input_error(&o, "vertex 1: coordinate 1e39 does not fit binary STL");
    assert!(!dir.join("big.stl").exists());
    // ASCII STL writes doubles: it holds them.
    let o = bounded(
        &["mesh", "convert", "big.obj", "-o", "big.stl", "--ascii"],
        &dir,
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn unusable_output_paths_are_refused_before_the_work() {
    let dir = setup("outputs");
    std::fs::write(dir.join("file"), "not a folder").unwrap();
    std::fs::create_dir(dir.join("x.png")).unwrap();
    let warp = |out: &str| {
        bounded(
            &[
                "warp", "a.png", "--from", "p.txt", "--to", "p.txt", "-o", out,
            ],
            &dir,
            &[],
        )
    };
    assert_input_error(
        &warp("missing/o.png"),
        "the folder 'missing' does not exist",
    );
    assert_input_error(
        &warp("file/o.png"),
        "the folder 'file' is a file, not a folder",
    );
    assert_input_error(
        &warp("x.png"),
        "output 'x.png' is a folder; expected a file name",
    );
    assert_input_error(
        &warp("/proc/o.png"),
        "output '/proc/o.png': cannot write in '/proc'",
    );
    // A morph into folder 'file/frames' is refused before any frame is made.
    let o = bounded(
        &[
            "morph",
            "a.png",
            "b.png",
            "--points-a",
            "p.txt",
            "--points-b",
            "p.txt",
            "--frames",
            "3",
            "-o",
            "file/frames/",
        ],
        &dir,
        &[],
    );
    assert_input_error(
        &o,
        "output folder 'file/frames/': 'file' is a file, not a folder",
    );
    // Nothing was left behind.
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn a_binding_refuses_another_mesh_with_the_same_vertex_count() {
    let dir = setup("binding-mesh");
    let run = |args: &[&str]| {
        let o = morphkit(args, &dir);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    };
    run(&[
        "mesh",
        "primitive",
        "icosphere",
        "--subdivisions",
        "1",
        "-o",
        "a.obj",
    ]);
    run(&[
        "mesh",
        "primitive",
        "icosphere",
        "--subdivisions",
        "1",
        "--radius",
        "1.1",
        "-o",
        "b.obj",
    ]);
    run(&["cage", "make", "b.obj", "--box", "2", "-o", "cage.obj"]);
    run(&[
        "cage",
        "bind",
        "a.obj",
        "--cage",
        "cage.obj",
        "-o",
        "a.binding",
    ]);
    let deform = |mesh: &str| {
        bounded(
            &[
                "cage",
                "deform",
                mesh,
                "--binding",
                "a.binding",
                "--deformed",
                "cage.obj",
                "-o",
                "out.obj",
            ],
            &dir,
            &[],
        )
    };
    assert!(deform("a.obj").status.success());
    let o = deform("b.obj");
    assert_input_error(
        &o,
        "b.obj with a.binding: the binding is for another mesh of 42 vertices",
    );
    run(&[
        "mesh",
        "primitive",
        "icosphere",
        "--subdivisions",
        "2",
        "-o",
        "c.obj",
    ]);
    assert_input_error(
        &deform("c.obj"),
        "c.obj with a.binding: the binding is for a mesh of 42 vertices, not 162",
    );
}

#[test]
fn an_interrupted_write_leaves_no_temporary_file() {
    let dir = setup("interrupt");
    // A streamed FFD of a 2M-vertex binary PLY: long enough to be interrupted while its
    // output is being written.
    let run = |args: &[&str]| {
        let o = morphkit(args, &dir);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    };
    run(&[
        "mesh",
        "primitive",
        "torus",
        "--nu",
        "2048",
        "--nv",
        "1024",
        "-o",
        "t.ply",
    ]);
    run(&["ffd", "init", "t.ply", "-o", "l.json"]);
    for signal in ["INT", "TERM"] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_morphkit"))
            .args([
                "ffd",
                "apply",
                "t.ply",
                "--lattice",
                "l.json",
                "--chunk",
                "20000",
                "-o",
                "out.ply",
            ])
            .current_dir(&dir)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // The temporary: `.out.ply.PID.N.tmp` (N counts the process's writes).
        let prefix = format!(".out.ply.{}.", child.id());
        let temporary = || {
            std::fs::read_dir(&dir)
                .unwrap()
                .map(|e| e.unwrap().path())
                .find(|p| {
                    let name = p.file_name().unwrap().to_string_lossy().into_owned();
                    name.strip_prefix(&prefix)
                        .and_then(|rest| rest.strip_suffix(".tmp"))
                        .is_some_and(|n| n.parse::<u64>().is_ok())
                })
        };
        let start = Instant::now();
        let tmp = loop {
            if let Some(tmp) = temporary() {
                break tmp;
            }
            assert!(
                child.try_wait().unwrap().is_none(),
                "the run ended before its output was being written"
            );
            assert!(
                start.elapsed() < Duration::from_secs(SECONDS),
                "no {prefix}N.tmp"
            );
            std::thread::sleep(Duration::from_millis(5));
        };
        let killed = Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(130), "SIG{signal}: {}", stderr(&o));
        assert!(!tmp.exists(), "SIG{signal} left {tmp:?}");
        assert!(!dir.join("out.ply").exists(), "SIG{signal}");
    }
}
