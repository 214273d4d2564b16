//! `face fit` and `face render --fit` on a public-domain portrait (scikit-image's astronaut),
//! with a small synthetic model; and the bad inputs of the fitting issue.

mod common;
use common::*;
use morphkit::raster::io::read_image;
use morphkit::raster::AnyImage;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A model of 12 synthetic faces, one subdivision level (under 2 000 vertices), and the
/// astronaut's 68 iBUG landmarks; made once.
fn setup() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("face_fit_model");
        let o = morphkit(
            &[
                "face",
                "synth",
                "--count",
                "12",
                "--subdivisions",
                "1",
                "-o",
                "faces/",
            ],
            &dir,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let o = morphkit(
            &["face", "build", "faces/", "-o", "model.safetensors"],
            &dir,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let a = portrait("astronaut.png");
        let o = morphkit(
            &["landmarks", &a, "--scheme", "ibug68", "-o", "astronaut.pts"],
            &dir,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let o = morphkit(&["landmarks", &a, "-o", "astronaut.json"], &dir);
        assert!(o.status.success(), "{}", stderr(&o));
        dir
    })
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn a_portrait_is_fitted_and_drawn_again_turned_and_composited() {
    let base = setup();
    let dir = scratch("face_fit_portrait");
    let model = base.join("model.safetensors").display().to_string();
    let a = portrait("astronaut.png");
    let o = morphkit(
        &[
            "face",
            "fit",
            &model,
            &a,
            "-o",
            "fit.json",
            "--mesh",
            "face.ply",
            "--texture",
            "tex.ply",
            "--overlay",
            "overlay.png",
            "--residual",
            "res.png",
            "--plot",
            "loss.svg",
            "--texture-map",
            "map.png",
            "--texture-map-size",
            "256",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("landmark error"), "{}", stdout(&o));
    let fit = json(&dir.join("fit.json"));
    assert_eq!(fit["format"], "morphkit-face-fit");
    assert_eq!(fit["landmark_map"], "mediapipe468");
    assert_eq!(fit["converged"], true);
    let cam = &fit["cameras"][0];
    assert_eq!(
        (cam["width"].as_u64(), cam["height"].as_u64()),
        (Some(512), Some(512))
    );
    // The automatic landmarks are fitted to a few pixels on a face ~100 px wide.
    let rms = cam["landmark_error_px"]["rms"].as_f64().unwrap();
    assert!(rms < 3.0, "landmark error {rms} px");
    // P maps the fitted mesh's nose tip (MediaPipe vertex 4) onto the detected one.
    let found = json(&base.join("astronaut.json"));
    let nose = &found["faces"][0]["points"][4];
    let (nx, ny) = (nose[0].as_f64().unwrap(), nose[1].as_f64().unwrap());
    let mesh = morphkit::mesh::read_mesh(&dir.join("face.ply")).unwrap();
    assert_eq!(
        fit["texture"].as_array().unwrap().len(),
        3 * mesh.positions.len()
    );
    assert_eq!(
        fit["model"]["vertices"].as_u64(),
        Some(mesh.positions.len() as u64)
    );
    let p = &cam["P"];
    let x = mesh.positions[4];
    let h: Vec<f64> = (0..3)
        .map(|i| {
            (0..3)
                .map(|k| p[i][k].as_f64().unwrap() * x[k])
                .sum::<f64>()
                + p[i][3].as_f64().unwrap()
        })
        .collect();
    let (u, v) = (h[0] / h[2], h[1] / h[2]);
    assert!(
        (u - nx).hypot(v - ny) < 4.0,
        "nose at ({u:.1}, {v:.1}), found at ({nx:.1}, {ny:.1})"
    );
    for f in ["overlay.png", "res.png"] {
        assert_eq!(read_image(&dir.join(f)).unwrap().size(), (512, 512));
    }
    // The texture map: square, mostly the face's skin colours, not black.
    let AnyImage::U8(map) = read_image(&dir.join("map.png")).unwrap() else {
        panic!("8-bit map")
    };
    assert_eq!((map.width, map.height, map.channels), (256, 256, 3));
    let lit = map.data.chunks_exact(3).filter(|p| p[0] > 60).count();
    assert!(lit > 256 * 256 / 4, "{lit} texels with colour");
    assert!(std::fs::read_to_string(dir.join("loss.svg"))
        .unwrap()
        .contains("<polyline"));

    // Drawn again: at the fit's pose the face covers the photo where the landmarks are;
    // turned, it differs; composited, the photo is kept away from the face.
    let render = |extra: &[&str], out: &str| {
        let mut args = vec!["face", "render", &model, "--fit", "fit.json", "-o", out];
        args.extend_from_slice(extra);
        let o = morphkit(&args, &dir);
        assert!(o.status.success(), "{}", stderr(&o));
        match read_image(&dir.join(out)).unwrap() {
            AnyImage::U8(i) => i,
            _ => panic!("8-bit"),
        }
    };
    let same = render(&[], "same.png");
    assert_eq!((same.width, same.height), (512, 512));
    let alpha = |img: &morphkit::raster::Image<u8>, x: usize, y: usize| {
        img.data[4 * (y * img.width + x) + 3]
    };
    assert_eq!(alpha(&same, nx.round() as usize, ny.round() as usize), 255);
    assert_eq!(alpha(&same, 20, 500), 0);
    let turned = render(&["--yaw", "30"], "turned.png");
    assert_ne!(same.data, turned.data);
    let comp = render(&["--yaw", "30", "--composite", &a], "comp.png");
    let AnyImage::U8(orig) = read_image(Path::new(&a)).unwrap() else {
        panic!()
    };
    assert_eq!(comp.channels, 3);
    assert_eq!(&comp.data[..3 * 512 * 20], &orig.data[..3 * 512 * 20]); // rows far above the face
                                                                        // FIT.json names the map it wrote, so the default render uses it, as an explicit
                                                                        // --texture-map does; the model's colours cover the same pixels, in other colours.
    assert_eq!(fit["texture_map"], "map.png");
    let mapped = render(&["--texture-map", "map.png"], "mapped.png");
    assert_eq!(mapped.data, same.data);
    let model_colours = render(&["--texture", "model"], "model_colours.png");
    let covered = |img: &morphkit::raster::Image<u8>| {
        img.data.chunks_exact(4).filter(|p| p[3] == 255).count()
    };
    assert_eq!(covered(&model_colours), covered(&same));
    assert_ne!(model_colours.data, same.data);
    let o = morphkit(
        &[
            "face",
            "render",
            &model,
            "--fit",
            "fit.json",
            "--texture-map",
            &portrait("grace_hopper.jpg"),
            "-o",
            "x.png",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("a texture map is square"),
        "{}",
        stderr(&o)
    );
    let small = render(&["--size", "256x256", "--texture", "model"], "small.png");
    assert_eq!((small.width, small.height), (256, 256));
    assert_eq!(alpha(&small, (nx / 2.0) as usize, (ny / 2.0) as usize), 255);
}

#[test]
fn ibug_landmarks_and_several_photos() {
    let base = setup();
    let dir = scratch("face_fit_ibug");
    let model = base.join("model.safetensors").display().to_string();
    let pts = base.join("astronaut.pts").display().to_string();
    let a = portrait("astronaut.png");
    let o = morphkit(
        &[
            "face",
            "fit",
            &model,
            &a,
            "--landmarks",
            &pts,
            "-o",
            "fit.json",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(json(&dir.join("fit.json"))["landmark_map"], "ibug68");
    // Two photos of one face (here the same one twice): one shape, two cameras.
    let o = morphkit(
        &[
            "face",
            "fit",
            &model,
            "--image",
            &a,
            "--landmarks",
            &pts,
            "--image",
            &a,
            "-o",
            "two.json",
            "--camera",
            "perspective",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let two = json(&dir.join("two.json"));
    assert_eq!(two["cameras"].as_array().unwrap().len(), 2);
    assert_eq!(two["cameras"][1]["projection"], "perspective");
}

#[test]
fn bad_fit_inputs_are_errors_and_write_nothing() {
    let base = setup();
    let dir = scratch("face_fit_bad");
    let model = base.join("model.safetensors").display().to_string();
    let a = portrait("astronaut.png");
    let pts = std::fs::read_to_string(base.join("astronaut.pts")).unwrap();
    // A landmark outside the image.
    let outside = pts.replacen(pts.lines().nth(3).unwrap(), "9999 10", 1);
    std::fs::write(dir.join("outside.pts"), outside).unwrap();
    let ten: String = (0..10)
        .map(|i| format!("{} {}\n", 100 + i * 5, 100 + i * 3))
        .collect();
    std::fs::write(dir.join("ten.txt"), ten).unwrap();
    std::fs::write(dir.join("other.json"), r#"{"format": "morphkit-face-fit"}"#).unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["--landmarks", "outside.pts"],
            "(9999.0, 10.0) lies outside the 512×512 image",
        ),
        (
            vec!["--landmarks", "ten.txt"],
            "10 points; without --landmark-map",
        ),
        (
            vec!["--landmarks", "ten.txt", "--landmark-map", "ibug68"],
            "10 landmarks, but the ibug68 map has 68 points",
        ),
        (vec!["--photo-noise", "0"], "--photo-noise 0"),
        (vec!["--samples", "0"], "--samples 0"),
        (
            vec!["--texture-map", "m.png", "--texture-map-size", "0"],
            "--texture-map-size 0",
        ),
        (vec!["--prior", "-1"], "--prior -1"),
        (
            vec!["--landmark-map", "nosuch.json"],
            "--landmark-map nosuch.json",
        ),
    ];
    for (extra, says) in cases {
        let mut args = vec!["face", "fit", &model, &a, "-o", "fit.json"];
        args.extend(extra.iter());
        let o = morphkit(&args, &dir);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{extra:?}: {}", stderr(&o));
        assert!(!dir.join("fit.json").exists());
    }
    // A fit that misses its threshold writes nothing, unless forced.
    let o = morphkit(
        &[
            "face",
            "fit",
            &model,
            &a,
            "--max-error",
            "0.0001",
            "-o",
            "fit.json",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("did not converge"), "{}", stderr(&o));
    assert!(!dir.join("fit.json").exists());
    let o = morphkit(
        &[
            "face",
            "fit",
            &model,
            &a,
            "--max-error",
            "0.0001",
            "--force",
            "-o",
            "fit.json",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(json(&dir.join("fit.json"))["converged"], false);
    // A fit file of another model, and a broken one.
    let o = morphkit(
        &[
            "face",
            "synth",
            "--count",
            "3",
            "--subdivisions",
            "1",
            "-o",
            "f2/",
        ],
        &dir,
    );
    assert!(o.status.success());
    let o = morphkit(&["face", "build", "f2/", "-o", "other.safetensors"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    for (m, fit, says) in [
        (
            "other.safetensors",
            "fit.json",
            "was fitted with another model",
        ),
        (
            model.as_str(),
            "other.json",
            "\"cameras\" must be a non-empty list",
        ),
    ] {
        let o = morphkit(&["face", "render", m, "--fit", fit, "-o", "x.png"], &dir);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(says), "{}", stderr(&o));
        assert!(!dir.join("x.png").exists());
    }
}
