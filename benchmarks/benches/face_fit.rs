//! Fitting the face model to photos, against ground truth: 50 faces sampled from a model of
//! synthetic faces, each rendered with a random pose (yaw ±40°, pitch ±15°, roll ±5°) and a
//! random light over a real photo (matplotlib's Grace Hopper portrait, public domain), its 468
//! landmarks projected with 1.5 px Gaussian noise; then `face::fit::fit_face` from those
//! landmarks — once with the landmark stage only (`--stage landmarks`: landmarks, then light
//! and colour) and once in full (analysis-by-synthesis after it). Run: `benchmarks/face_fit.sh`
//! (or `cargo bench -p morphkit-benchmarks --bench face_fit`).
//!
//! Reported (means over the faces): vertex error after similarity alignment to the truth
//! (model units, cm, and % of the outer-eye-corner distance) for the mean face and for the fit;
//! landmark reprojection error (px, against the noisy landmarks); rotation error (degrees);
//! PSNR over the face region (the pixels the true face covers) of the model-colour re-render
//! and of the extracted-texture re-render; times of the landmark stage, the light-and-colour
//! stage and the texture extraction at 1280 × 1024.

use morphkit::face::fit::rerender::composite;
use morphkit::face::fit::texture::extract_texture;
use morphkit::face::fit::visibility::vertex_views;
use morphkit::face::fit::{
    fit_face, rerender, CameraModel, FitCamera, FitInput, FitOptions, LandmarkMap, Photo, Rerender,
    ViewFit,
};
use morphkit::face::procrustes::similarity_fit;
use morphkit::face::synth::Generator;
use morphkit::face::{build_model, BuildOptions, Coefficients, FaceModel};
use morphkit::geom::Point2;
use morphkit::mesh::vertex_normals::vertex_normals;
use morphkit::random::Rng;
use morphkit::raster::io::decode_image;
use morphkit::raster::resize::resize;
use morphkit::raster::{AnyImage, Image, Interpolation};
use morphkit::render::{DirectedLight, Illumination, Pose, NO_TRIANGLE};
use std::time::Instant;

const HOPPER: &[u8] = include_bytes!("../../crates/morphkit/tests/data/landmarks/grace_hopper.jpg");
const SIZE: usize = 512;
const FACES: usize = 50;

fn main() {
    let t = Instant::now();
    let g = Generator::new(3);
    let meshes: Vec<_> = g.population(31, 80).into_iter().map(|f| f.mesh).collect();
    let options = BuildOptions {
        landmarks: morphkit::face::build::landmark_ids(None, g.num_vertices()),
        ..BuildOptions::default()
    };
    let model = build_model(&meshes, &options).unwrap();
    eprintln!(
        "model: 80 synthetic faces, {} vertices, {} shape / {} colour components, built in {:.1} s",
        model.num_vertices(),
        model.shape.num_components(),
        model.color.num_components(),
        t.elapsed().as_secs_f64()
    );
    let background = background();
    let corr = LandmarkMap::MediaPipe468.resolve(&model, 468).unwrap();
    let mean = model.instance(&Coefficients::default()).unwrap();
    let mut rng = Rng::new(2026);
    let mut rows = Vec::new();
    for k in 0..FACES {
        rows.push(one_face(
            &model,
            &mean,
            &background,
            &corr,
            &mut rng,
            k as u64,
        ));
    }
    let avg = |f: &dyn Fn(&Row) -> f64| rows.iter().map(f).sum::<f64>() / rows.len() as f64;
    let median = |f: &dyn Fn(&Row) -> f64| {
        let mut v: Vec<f64> = rows.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let mean_err = avg(&|r| r.mean_vertex_err);
    let iod = avg(&|r| r.iod);
    println!("| {FACES} faces, 512², 1.5 px landmark noise | landmark stage | full fit |");
    println!("|---|---|---|");
    println!(
        "| vertex error, mean face (aligned) | {mean_err:.3} cm ({:.1} % of the eye-corner distance) | |",
        100.0 * mean_err / iod
    );
    let (e1, e2) = (avg(&|r| r.stage1.vertex_err), avg(&|r| r.full.vertex_err));
    println!(
        "| vertex error (aligned) | {e1:.3} cm ({:.1} %), {:.0} % lower than the mean face | {e2:.3} cm ({:.1} %), {:.0} % lower than the landmark stage |",
        100.0 * e1 / iod,
        100.0 * (1.0 - e1 / mean_err),
        100.0 * e2 / iod,
        100.0 * (1.0 - e2 / e1)
    );
    let both = |name: &str, unit: &str, f: &dyn Fn(&Outcome) -> f64| {
        println!(
            "| {name} | {:.2}{unit} | {:.2}{unit} |",
            avg(&|r| f(&r.stage1)),
            avg(&|r| f(&r.full))
        );
    };
    both("landmark reprojection error (RMS)", " px", &|o| {
        o.landmark_rms
    });
    println!(
        "| rotation error | {:.2}° mean, {:.2}° median, {:.2}° worst | {:.2}° mean, {:.2}° median, {:.2}° worst |",
        avg(&|r| r.stage1.rotation_deg),
        median(&|r| r.stage1.rotation_deg),
        rows.iter().map(|r| r.stage1.rotation_deg).fold(0.0, f64::max),
        avg(&|r| r.full.rotation_deg),
        median(&|r| r.full.rotation_deg),
        rows.iter().map(|r| r.full.rotation_deg).fold(0.0, f64::max)
    );
    both("PSNR over the face, model colours", " dB", &|o| {
        o.psnr_model
    });
    both("PSNR over the face, extracted texture", " dB", &|o| {
        o.psnr_texture
    });
    println!(
        "| fit time | {:.0} ms median | {:.2} s median, {:.2} s worst |",
        1e3 * median(&|r| r.stage1.seconds),
        median(&|r| r.full.seconds),
        rows.iter().map(|r| r.full.seconds).fold(0.0, f64::max)
    );
    println!(
        "| landmark stage (468 landmarks, {} vertices) | {:.1} ms median |",
        model.num_vertices(),
        1e3 * median(&|r| r.landmark_s)
    );
    println!(
        "| light and colour stage | {:.1} ms median |",
        1e3 * median(&|r| r.light_s)
    );
    println!(
        "| texture extraction at 1280×1024 | {:.1} ms |",
        1e3 * texture_at_1280(&model, &mean)
    );
    real_photos(&model, &corr);
}

/// The public-domain portraits of the landmark tests, with MediaPipe's own 468 landmarks
/// (`tests/data/landmarks/reference.json`): landmark error and PSNR over the pixels the fitted
/// face covers, for the landmark stage and the full fit.
fn real_photos(model: &FaceModel, corr: &[morphkit::face::fit::Correspondence]) {
    const REFERENCE: &str =
        include_str!("../../crates/morphkit/tests/data/landmarks/reference.json");
    const ASTRONAUT: &[u8] =
        include_bytes!("../../crates/morphkit/tests/data/landmarks/astronaut.png");
    let reference: serde_json::Value = serde_json::from_str(REFERENCE).unwrap();
    println!();
    println!("| real photo (MediaPipe's landmarks) | stage | landmark error (RMS) | PSNR, model colours | PSNR, extracted texture | time |");
    println!("|---|---|---|---|---|---|");
    for (name, bytes) in [("astronaut.png", ASTRONAUT), ("grace_hopper.jpg", HOPPER)] {
        let AnyImage::U8(img) = decode_image(bytes, name).unwrap() else {
            panic!("8-bit photo")
        };
        let img = morphkit::landmarks::Rgb8::from_image(&AnyImage::U8(img));
        let photo8 = Image {
            width: img.width,
            height: img.height,
            channels: 3,
            data: img.data,
        };
        let photo = Photo::from_image(&AnyImage::U8(photo8.clone()));
        let points: Vec<Point2> = reference[name]["mesh"][0]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| Point2::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
            .collect();
        let input = FitInput {
            photo: &photo,
            points: &points,
            correspondences: corr,
        };
        for (stage, image) in [("landmarks", None), ("full", FitOptions::default().image)] {
            let t = Instant::now();
            let fit = fit_face(
                model,
                &[input],
                &FitOptions {
                    image,
                    ..FitOptions::default()
                },
            )
            .unwrap();
            let seconds = t.elapsed().as_secs_f64();
            let fitted = model.instance(&fit.coefficients).unwrap();
            let mut textured = fitted.clone();
            textured.colors = fit.texture.colors.clone();
            let psnr = |mesh: &morphkit::mesh::Mesh| {
                let img = rerender(mesh, &fit.views[0], &Rerender::default())
                    .unwrap()
                    .image;
                let (mut se, mut n) = (0.0, 0usize);
                for i in 0..photo8.width * photo8.height {
                    if img.data[4 * i + 3] == 255 {
                        for ch in 0..3 {
                            let d = img.data[4 * i + ch] as f64 - photo8.data[3 * i + ch] as f64;
                            se += d * d;
                            n += 1;
                        }
                    }
                }
                10.0 * (255.0f64.powi(2) / (se / n.max(1) as f64)).log10()
            };
            println!(
                "| {name} | {stage} | {:.2} px | {:.1} dB | {:.1} dB | {:.2} s |",
                fit.views[0].landmark_error.rms_px,
                psnr(&fitted),
                psnr(&textured),
                seconds
            );
        }
    }
}

struct Row {
    mean_vertex_err: f64,
    iod: f64,
    stage1: Outcome,
    full: Outcome,
    landmark_s: f64,
    light_s: f64,
}

/// How one fit of one face came out.
struct Outcome {
    vertex_err: f64,
    landmark_rms: f64,
    rotation_deg: f64,
    psnr_model: f64,
    psnr_texture: f64,
    seconds: f64,
}

fn background() -> Image<u8> {
    let AnyImage::U8(img) = decode_image(HOPPER, "grace_hopper.jpg").unwrap() else {
        panic!("8-bit photo")
    };
    resize(&img, SIZE, SIZE, Interpolation::Bilinear)
}

fn aligned_error(a: &[[f64; 3]], truth: &[[f64; 3]]) -> f64 {
    let s = similarity_fit(a, truth);
    a.iter()
        .zip(truth)
        .map(|(p, q)| {
            let p = s.apply(*p);
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        })
        .sum::<f64>()
        / a.len() as f64
}

fn one_face(
    model: &FaceModel,
    mean: &morphkit::mesh::Mesh,
    background: &Image<u8>,
    corr: &[morphkit::face::fit::Correspondence],
    rng: &mut Rng,
    seed: u64,
) -> Row {
    let c = model.sample(1000 + seed, 1.0);
    let truth = model.instance(&c).unwrap();
    let u = |rng: &mut Rng, a: f64| a * (2.0 * rng.uniform() - 1.0);
    let (yaw, pitch, roll) = (u(rng, 40.0), u(rng, 15.0), u(rng, 5.0));
    let camera = FitCamera {
        rotation: Pose::from_euler_deg(yaw, pitch, roll).rotation,
        translation: [255.5 + u(rng, 20.0), 255.5 + u(rng, 20.0), 0.0],
        model: CameraModel::Orthographic {
            scale: 16.0 + u(rng, 2.0),
        },
    };
    let dir = [u(rng, 0.8), u(rng, 0.6), 1.0];
    let light = Illumination {
        ambient: [0.3 + 0.2 * rng.uniform() as f32; 3],
        lights: vec![DirectedLight {
            direction: morphkit::geom::vec3::normalize(dir),
            intensity: [0.5 + 0.2 * rng.uniform() as f32; 3],
        }],
        ..Illumination::default()
    };
    let view = ViewFit {
        width: SIZE,
        height: SIZE,
        camera,
        illumination: light,
        landmark_error: Default::default(),
        photometric_rms: 0.0,
        landmark_vertices: Vec::new(),
    };
    let drawn = rerender(&truth, &view, &Rerender::default()).unwrap();
    let photo8 = composite(background, &drawn.image, 0.0).unwrap();
    let covered: Vec<bool> = drawn
        .buffers
        .triangle
        .iter()
        .map(|&t| t != NO_TRIANGLE)
        .collect();
    let photo = Photo::from_image(&AnyImage::U8(photo8.clone()));
    let points: Vec<Point2> = corr
        .iter()
        .map(|c| {
            let [x, y] = camera.project(truth.positions[c.vertex as usize]);
            Point2::new(x + 1.5 * rng.normal(), y + 1.5 * rng.normal())
        })
        .collect();
    let input = FitInput {
        photo: &photo,
        points: &points,
        correspondences: corr,
    };
    let outcome = |options: &FitOptions| {
        let t = Instant::now();
        let fit = fit_face(model, &[input], options).unwrap();
        let seconds = t.elapsed().as_secs_f64();
        let fitted = model.instance(&fit.coefficients).unwrap();
        let r = &fit.views[0].camera.rotation;
        let rt = &camera.rotation;
        // The angle of R_fit · R_trueᵀ.
        let trace: f64 = (0..3)
            .map(|i| (0..3).map(|k| r[i][k] * rt[i][k]).sum::<f64>())
            .sum();
        let rotation_deg = ((trace - 1.0) / 2.0).clamp(-1.0, 1.0).acos().to_degrees();
        let psnr = |mesh: &morphkit::mesh::Mesh| {
            let img = rerender(mesh, &fit.views[0], &Rerender::default())
                .unwrap()
                .image;
            let (mut se, mut n) = (0.0, 0usize);
            for (i, _) in covered.iter().enumerate().filter(|(_, &c)| c) {
                for ch in 0..3 {
                    let d = if img.data[4 * i + 3] > 0 {
                        img.data[4 * i + ch] as f64 - photo8.data[3 * i + ch] as f64
                    } else {
                        255.0
                    };
                    se += d * d;
                    n += 1;
                }
            }
            10.0 * (255.0f64.powi(2) / (se / n as f64)).log10()
        };
        let mut textured = fitted.clone();
        textured.colors = fit.texture.colors.clone();
        let out = Outcome {
            vertex_err: aligned_error(&fitted.positions, &truth.positions),
            landmark_rms: fit.views[0].landmark_error.rms_px,
            rotation_deg,
            psnr_model: psnr(&fitted),
            psnr_texture: psnr(&textured),
            seconds,
        };
        (out, fit)
    };
    let landmarks_only = FitOptions {
        image: None,
        ..FitOptions::default()
    };
    let (stage1, fit1) = outcome(&landmarks_only);
    let (full, _) = outcome(&FitOptions::default());
    eprintln!(
        "face {seed}: vertex error {:.4} → {:.4} cm, landmarks {:.2} → {:.2} px, PSNR {:.1} → {:.1} dB, rotation {:.2}° → {:.2}°, {:.2} s",
        stage1.vertex_err,
        full.vertex_err,
        stage1.landmark_rms,
        full.landmark_rms,
        stage1.psnr_model,
        full.psnr_model,
        stage1.rotation_deg,
        full.rotation_deg,
        full.seconds
    );
    let [a, b] = [truth.positions[33], truth.positions[263]];
    Row {
        mean_vertex_err: aligned_error(&mean.positions, &truth.positions),
        iod: ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt(),
        stage1,
        full,
        landmark_s: fit1.stages[0].seconds,
        light_s: fit1.stages[1].seconds,
    }
}

/// The time of a texture extraction from a 1280 × 1024 photo (the face at 40 px/cm).
fn texture_at_1280(model: &FaceModel, mean: &morphkit::mesh::Mesh) -> f64 {
    let camera = FitCamera {
        rotation: Pose::from_euler_deg(10.0, 0.0, 0.0).rotation,
        translation: [640.0, 512.0, 0.0],
        model: CameraModel::Orthographic { scale: 40.0 },
    };
    let photo = Photo {
        width: 1280,
        height: 1024,
        rgb: vec![[0.6, 0.5, 0.4]; 1280 * 1024],
    };
    let normals = vertex_normals(mean);
    let light = ([0.4; 3], [0.6; 3], [0.0, 0.0, 1.0]);
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        let seen = vertex_views(
            &mean.positions,
            &normals,
            &model.triangles,
            &camera,
            1280,
            1024,
        );
        let tex = extract_texture(&seen, &mean.colors, &photo, light);
        std::hint::black_box(tex);
        best = best.min(t.elapsed().as_secs_f64());
    }
    best
}
