//! Helpers shared by the integration tests: scratch folders, running the binary, and
//! checking input-error messages.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A fresh scratch folder per test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("morphkit-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the real `morphkit` binary in `cwd`.
pub fn morphkit(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_morphkit"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Asserts exit code 2 and an `error:` message containing `expected`, without a panic or a
/// backtrace.
pub fn assert_input_error(o: &Output, expected: &str) {
    assert_eq!(o.status.code(), Some(2), "stderr: {}", stderr(o));
    let e = stderr(o);
    assert!(
        e.contains(expected),
        "stderr {e:?} does not contain {expected:?}"
    );
    assert!(
        !e.contains("panicked") && !e.contains("RUST_BACKTRACE"),
        "{e}"
    );
}

/// A public-domain portrait of the library's test data (`astronaut.png`, `grace_hopper.jpg`,
/// `two_faces.png`), as a path.
pub fn portrait(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../morphkit/tests/data/landmarks")
        .join(name)
        .display()
        .to_string()
}

/// A `w` × `h` 8-bit RGB image of a fixed, non-uniform pattern.
pub fn picture(w: usize, h: usize) -> morphkit::raster::AnyImage {
    let mut img = morphkit::raster::Image::<u8>::new(w, h, 3);
    for (i, v) in img.data.iter_mut().enumerate() {
        *v = (i * 7 % 251) as u8;
    }
    morphkit::raster::AnyImage::U8(img)
}

/// Writes `img` to `path` in the format of its extension.
pub fn save(path: &Path, img: &morphkit::raster::AnyImage) {
    std::fs::write(path, morphkit::raster::io::encode_image(img, path).unwrap()).unwrap();
}
