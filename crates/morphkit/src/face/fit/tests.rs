//! Fits of a small synthetic model to faces of known shape and pose.

use super::*;
use crate::face::synth::Generator;
use crate::face::{build_model, BuildOptions, FaceModel};
use crate::geom::Point2;
use crate::render::Pose;
use std::sync::OnceLock;

/// One subdivision level (1 806 vertices), 20 faces, not aligned.
fn model() -> &'static FaceModel {
    static M: OnceLock<FaceModel> = OnceLock::new();
    M.get_or_init(|| {
        let g = Generator::new(1);
        let faces: Vec<_> = g.population(2, 20).into_iter().map(|f| f.mesh).collect();
        let options = BuildOptions {
            align: false,
            landmarks: crate::face::build::landmark_ids(None, g.num_vertices()),
            ..Default::default()
        };
        build_model(&faces, &options).unwrap()
    })
}

/// The landmarks of the face with coefficients `alpha` seen by `camera`.
fn landmarks_of(
    m: &FaceModel,
    alpha: &[f64],
    camera: &FitCamera,
    map: &LandmarkMap,
) -> Vec<Point2> {
    let face = m
        .instance(&crate::face::Coefficients {
            shape: alpha.to_vec(),
            ..Default::default()
        })
        .unwrap();
    map.resolve(m, map.num_points())
        .unwrap()
        .iter()
        .map(|c| {
            let [u, v] = camera.project(face.positions[c.vertex as usize]);
            Point2::new(u, v)
        })
        .collect()
}

fn true_camera(model: CameraModel) -> FitCamera {
    FitCamera {
        rotation: Pose::from_euler_deg(20.0, -8.0, 4.0).rotation,
        translation: match model {
            CameraModel::Orthographic { .. } => [260.0, 240.0, 0.0],
            CameraModel::Perspective { .. } => [0.5, -0.3, -40.0],
        },
        model,
    }
}

#[test]
fn noise_free_landmarks_give_back_the_pose_and_shape() {
    let m = model();
    let alpha: Vec<f64> = m.sample(5, 1.0).shape;
    let truth = true_camera(CameraModel::Orthographic { scale: 25.0 });
    let points = landmarks_of(m, &alpha, &truth, &LandmarkMap::MediaPipe468);
    let corr = LandmarkMap::MediaPipe468.resolve(m, points.len()).unwrap();
    let view = LandmarkView {
        points: &points,
        correspondences: &corr,
        width: 512,
        height: 512,
    };
    let options = LandmarkFitOptions {
        prior: 1e-9,
        rounds: 16,
        ..Default::default()
    };
    let fit = fit_landmarks(m, &[view], &options).unwrap();
    let err = fit.errors[0];
    assert!(err.max_px < 1e-4, "{err:?} {:?}", fit.losses);
    let worst = alpha
        .iter()
        .zip(&fit.shape)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-3, "coefficients off by {worst}");
    let [y, p, r] = fit.cameras[0].euler_deg();
    assert!((y - 20.0).abs() < 1e-4 && (p + 8.0).abs() < 1e-4 && (r - 4.0).abs() < 1e-4);
    match fit.cameras[0].model {
        CameraModel::Orthographic { scale } => assert!((scale - 25.0).abs() < 1e-4),
        other => panic!("{other:?}"),
    }
}

#[test]
fn perspective_landmarks_are_fitted_by_a_perspective_camera() {
    let m = model();
    let alpha: Vec<f64> = m.sample(8, 1.0).shape;
    let truth = true_camera(CameraModel::Perspective {
        focal_px: 900.0,
        principal: [255.5, 255.5],
    });
    let points = landmarks_of(m, &alpha, &truth, &LandmarkMap::MediaPipe468);
    let corr = LandmarkMap::MediaPipe468.resolve(m, points.len()).unwrap();
    let view = LandmarkView {
        points: &points,
        correspondences: &corr,
        width: 512,
        height: 512,
    };
    let fit = |camera| {
        let options = LandmarkFitOptions {
            prior: 1e-9,
            rounds: 16,
            camera,
            ..Default::default()
        };
        fit_landmarks(m, &[view], &options).unwrap()
    };
    let persp = fit(CameraKind::Perspective {
        focal_px: Some(900.0),
    });
    assert!(persp.errors[0].max_px < 1e-3, "{:?}", persp.errors[0]);
    let [y, _, _] = persp.cameras[0].euler_deg();
    assert!((y - 20.0).abs() < 1e-3);
    // The orthographic camera can only approximate it.
    let ortho = fit(CameraKind::Orthographic);
    assert!(ortho.errors[0].rms_px > 10.0 * persp.errors[0].rms_px);
}

#[test]
fn ibug_contour_landmarks_slide_to_the_silhouette() {
    let m = model();
    let alpha: Vec<f64> = m.sample(11, 1.0).shape;
    let truth = true_camera(CameraModel::Orthographic { scale: 25.0 });
    // The jaw line as a user's annotation has it: the outline of the turned face, here the
    // silhouette vertex nearest to where the fixed vertex lands.
    let face = m
        .instance(&crate::face::Coefficients {
            shape: alpha.clone(),
            ..Default::default()
        })
        .unwrap();
    let outline = contour::Outline::new(&m.triangles);
    let sil = outline.silhouette(&face.positions, &m.triangles, &truth);
    let projected: Vec<[f64; 2]> = sil
        .iter()
        .map(|&v| truth.project(face.positions[v as usize]))
        .collect();
    let mut points = landmarks_of(m, &alpha, &truth, &LandmarkMap::Ibug68);
    for p in points.iter_mut().take(17) {
        let v = contour::nearest(&sil, &projected, *p).unwrap();
        let [u, w] = truth.project(face.positions[v as usize]);
        *p = Point2::new(u, w);
    }
    let corr = LandmarkMap::Ibug68.resolve(m, 68).unwrap();
    assert_eq!(corr.iter().filter(|c| c.contour).count(), 17);
    let view = LandmarkView {
        points: &points,
        correspondences: &corr,
        width: 512,
        height: 512,
    };
    let fit = fit_landmarks(m, &[view], &LandmarkFitOptions::default()).unwrap();
    // Contour points were re-assigned to outline vertices, and the fit explains them better
    // than with the jaw points held to fixed vertices.
    assert!(fit.vertices[0][..17]
        .iter()
        .zip(&corr)
        .any(|(v, c)| *v != c.vertex));
    let fixed: Vec<Correspondence> = corr
        .iter()
        .map(|c| Correspondence {
            contour: false,
            ..*c
        })
        .collect();
    let held = fit_landmarks(
        m,
        &[LandmarkView {
            correspondences: &fixed,
            ..view
        }],
        &LandmarkFitOptions::default(),
    )
    .unwrap();
    let (slid, held) = (fit.errors[0].rms_px, held.errors[0].rms_px);
    assert!(
        slid < 2.0 && slid < 0.5 * held,
        "sliding {slid} px, fixed {held} px"
    );
}

#[test]
fn bad_landmarks_are_errors_that_say_which() {
    let m = model();
    let corr = LandmarkMap::MediaPipe468.resolve(m, 468).unwrap();
    let good = landmarks_of(
        m,
        &[],
        &true_camera(CameraModel::Orthographic { scale: 25.0 }),
        &LandmarkMap::MediaPipe468,
    );
    let mut outside = good.clone();
    outside[7] = Point2::new(900.0, 10.0);
    let mut nan = good.clone();
    nan[3] = Point2::new(f64::NAN, 1.0);
    let line: Vec<Point2> = (0..468)
        .map(|i| Point2::new(i as f64 % 400.0, 100.0))
        .collect();
    for (points, says) in [
        (
            &outside,
            "landmark 7 (900.0, 10.0) lies outside the 512×512 image",
        ),
        (&nan, "landmark 3 (NaN, 1) is not finite"),
        (&line, "do not determine a camera"),
    ] {
        let view = LandmarkView {
            points,
            correspondences: &corr,
            width: 512,
            height: 512,
        };
        let e = fit_landmarks(m, &[view], &LandmarkFitOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains(says), "{e}");
    }
    let e = LandmarkMap::Ibug68.resolve(m, 70).unwrap_err().to_string();
    assert!(
        e.contains("70 landmarks, but the ibug68 map has 68 points"),
        "{e}"
    );
}

#[test]
fn light_colour_and_texture_of_a_rendered_face_are_recovered() {
    use crate::render::{DirectedLight, Illumination};
    let m = model();
    let truth_c = m.sample(21, 1.0);
    let camera = true_camera(CameraModel::Orthographic { scale: 25.0 });
    let light = Illumination {
        ambient: [0.35, 0.3, 0.3],
        lights: vec![DirectedLight {
            direction: crate::geom::vec3::normalize([0.4, 0.3, 1.0]),
            intensity: [0.6, 0.65, 0.7],
        }],
        ..Illumination::default()
    };
    let face = m.instance(&truth_c).unwrap();
    let view = ViewFit {
        width: 512,
        height: 512,
        camera,
        illumination: light.clone(),
        landmark_error: Default::default(),
        photometric_rms: 0.0,
        landmark_vertices: Vec::new(),
    };
    let how = Rerender {
        supersample: 1,
        ..Rerender::default()
    };
    let drawn = rerender(&face, &view, &how).unwrap();
    let photo = Photo::from_image(&crate::raster::AnyImage::U8(drawn.image));
    let points = landmarks_of(m, &truth_c.shape, &camera, &LandmarkMap::MediaPipe468);
    let corr = LandmarkMap::MediaPipe468.resolve(m, 468).unwrap();
    let input = FitInput {
        photo: &photo,
        points: &points,
        correspondences: &corr,
    };
    let mut options = FitOptions::default();
    options.landmarks.prior = 1e-9;
    let fit = fit_face(m, &[input], &options).unwrap();
    let got = &fit.views[0].illumination;
    let dir = got.lights[0].direction;
    let cos = crate::geom::vec3::dot(dir, light.lights[0].direction);
    assert!(
        cos > 3f64.to_radians().cos(),
        "light direction off by {:.1}°",
        cos.acos().to_degrees()
    );
    // Albedo and light are only known up to a common scale (a brighter skin under a dimmer
    // light looks the same); the prior picks one. Their ratio is determined.
    for c in 0..3 {
        let (a, b) = (
            got.ambient[c] / got.lights[0].intensity[c],
            light.ambient[c] / light.lights[0].intensity[c],
        );
        assert!((a / b - 1.0).abs() < 0.05, "ambient/directed {a} vs {b}");
    }

    // With the true light, extraction gives back the albedo where the face is seen square on.
    let normals = crate::mesh::vertex_normals::vertex_normals(&face);
    let seen = visibility::vertex_views(&face.positions, &normals, &m.triangles, &camera, 512, 512);
    let mean = m.instance(&Default::default()).unwrap().colors;
    let tex = texture::extract_texture(&seen, &mean, &photo, face_fit::light_of(&light));
    // The fit explains the photo nearly as well as the truth does (whose residual comes from
    // pixels at the face's edges, which mix in the background).
    let mut r2 = Vec::new();
    for i in 0..seen.visible.len() {
        if seen.visible[i] && seen.cos_view[i] > light_fit::MIN_COS_VIEW {
            let s = light_fit::shading(seen.normal[i], face_fit::light_of(&light));
            let o = photo.sample(seen.pixel[i][0], seen.pixel[i][1]).unwrap();
            r2.extend((0..3).map(|c| (face.colors[i][c] as f64 * s[c] - o[c] as f64).powi(2)));
        }
    }
    let floor = (r2.iter().sum::<f64>() / r2.len() as f64).sqrt();
    let rms = fit.views[0].photometric_rms;
    assert!(rms < 1.6 * floor && rms < 0.03, "fit {rms}, truth {floor}");
    let mut errs: Vec<f32> = tex
        .colors
        .iter()
        .zip(&face.colors)
        .zip(&tex.from_photo)
        .filter(|(_, &w)| w > 0.99)
        .map(|((a, b), _)| (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f32::max))
        .collect();
    assert!(errs.len() > 300, "{} vertices seen", errs.len());
    errs.sort_by(f32::total_cmp);
    let median = errs[errs.len() / 2];
    assert!(median < 0.01, "median texture error {median}");
    // Hidden vertices keep the model's colour.
    let hidden = seen.visible.iter().position(|v| !v).unwrap();
    assert_eq!(tex.colors[hidden], mean[hidden]);
}

#[test]
fn fit_file_round_trips_and_names_what_is_wrong() {
    let m = model();
    let alpha = m.sample(3, 1.0).shape;
    let camera = true_camera(CameraModel::Orthographic { scale: 25.0 });
    let points = landmarks_of(m, &alpha, &camera, &LandmarkMap::MediaPipe468);
    let corr = LandmarkMap::MediaPipe468.resolve(m, 468).unwrap();
    let photo = Photo {
        width: 512,
        height: 512,
        rgb: vec![[0.5; 3]; 512 * 512],
    };
    let fit = fit_face(
        m,
        &[FitInput {
            photo: &photo,
            points: &points,
            correspondences: &corr,
        }],
        &FitOptions::default(),
    )
    .unwrap();
    let provenance = FitProvenance {
        model_file: "m.safetensors".into(),
        model_sha256: "ab".into(),
        model_vertices: m.num_vertices(),
        landmark_map: "mediapipe468".into(),
        images: vec!["a.png".into()],
        converged: true,
        forced: false,
        texture_map: Some("map.png".into()),
    };
    let text = fit_to_json(&fit, &provenance);
    let back = fit_from_json(&text, "fit.json").unwrap();
    assert_eq!(back.provenance, provenance);
    assert_eq!(back.coefficients, fit.coefficients);
    let (a, b) = (&back.views[0].camera, &fit.views[0].camera);
    assert_eq!(
        (a.rotation, a.translation, a.model),
        (b.rotation, b.translation, b.model)
    );
    assert_eq!(back.views[0].illumination, fit.views[0].illumination);
    assert_eq!(back.texture.unwrap().colors.len(), m.num_vertices());
    // P projects a vertex where the camera does.
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let p = &v["cameras"][0]["P"];
    let x = m.instance(&fit.coefficients).unwrap().positions[10];
    let row = |i: usize| -> f64 {
        (0..3)
            .map(|k| p[i][k].as_f64().unwrap() * x[k])
            .sum::<f64>()
            + p[i][3].as_f64().unwrap()
    };
    let uv = b.project(x);
    assert!((row(0) / row(2) - uv[0]).abs() < 1e-9 && (row(1) / row(2) - uv[1]).abs() < 1e-9);
    for (edit, says) in [
        (r#""format":"morphkit-face-fit""#, "not a morphkit fit file"),
        (r#""projection":"orthographic""#, "\"projection\" must be"),
    ] {
        let broken = text.replacen(edit, r#""x":0"#, 1);
        let e = fit_from_json(&broken, "fit.json").unwrap_err().to_string();
        assert!(e.contains("fit.json") && e.contains(says), "{e}");
    }
}

/// A face drawn under `light` by `camera` (the photo), with its landmarks (noise `noise` px).
fn photo_of(
    m: &FaceModel,
    c: &crate::face::Coefficients,
    camera: FitCamera,
    light: light_fit::Light,
    noise: f64,
) -> (Photo, Vec<Point2>) {
    let face = m.instance(c).unwrap();
    let view = ViewFit {
        width: 512,
        height: 512,
        camera,
        illumination: light_fit::illumination_of(light),
        landmark_error: Default::default(),
        photometric_rms: 0.0,
        landmark_vertices: Vec::new(),
    };
    let drawn = rerender(&face, &view, &Rerender::default()).unwrap();
    let photo = Photo::from_image(&crate::raster::AnyImage::U8(drawn.image));
    let mut rng = crate::random::Rng::new(7);
    let points = landmarks_of(m, &c.shape, &camera, &LandmarkMap::MediaPipe468)
        .into_iter()
        .map(|p| Point2::new(p.x + noise * rng.normal(), p.y + noise * rng.normal()))
        .collect();
    (photo, points)
}

#[test]
fn image_fit_gradients_match_finite_differences() {
    let m = model();
    let truth = m.sample(31, 1.0);
    let light = (
        [0.3, 0.32, 0.35],
        [0.6, 0.55, 0.5],
        crate::geom::vec3::normalize([0.5, 0.4, 1.0]),
    );
    for model in [
        CameraModel::Orthographic { scale: 25.0 },
        CameraModel::Perspective {
            focal_px: 900.0,
            principal: [255.5, 255.5],
        },
    ] {
        let camera = true_camera(model);
        let (photo, points) = photo_of(m, &truth, camera, light, 0.0);
        let ids: Vec<u32> = (0..points.len() as u32).collect();
        let view = LandmarkedPhoto {
            photo: &photo,
            points: &points,
            landmark_vertices: &ids,
            sigma_px: 2.0,
        };
        // Away from the truth, so that residuals and all derivatives are non-zero.
        let state = FitState {
            shape: truth.shape.iter().map(|a| 0.7 * a + 0.1).collect(),
            expression: Vec::new(),
            // The first component far out, so that some albedos leave [0, 1].
            color: (truth.color.iter().enumerate())
                .map(|(i, b)| 0.5 * b - 0.2 + if i == 0 { 6.0 } else { 0.0 })
                .collect(),
            cameras: vec![camera.stepped(&[0.02, -0.01, 0.03, 0.01, 0.4, -0.3])],
            lights: vec![(
                [0.25, 0.3, 0.3],
                [0.7, 0.6, 0.55],
                crate::geom::vec3::normalize([0.3, 0.5, 1.0]),
            )],
        };
        let (worst, bound_rows) = image_fit::check::worst_gradient_error(m, &[view], &state, 200);
        assert!(
            bound_rows > 20,
            "{model:?}: {bound_rows} albedo-bound rows active"
        );
        assert!(
            worst < 1e-4,
            "{model:?}: worst relative gradient error {worst:.2e}"
        );
    }
}

/// The fit of `photo` with the landmark stage only, and in full.
fn both_fits(
    m: &FaceModel,
    photo: &Photo,
    points: &[Point2],
    corr: &[crate::face::fit::landmark_map::Correspondence],
) -> (FaceFit, FaceFit) {
    let input = FitInput {
        photo,
        points,
        correspondences: corr,
    };
    let landmarks_only = FitOptions {
        image: None,
        ..FitOptions::default()
    };
    (
        fit_face(m, &[input], &landmarks_only).unwrap(),
        fit_face(m, &[input], &FitOptions::default()).unwrap(),
    )
}

/// Mean distance between the fit's vertices and the truth's after a similarity alignment.
fn vertex_error(m: &FaceModel, fit: &FaceFit, truth: &crate::mesh::Mesh) -> f64 {
    let mesh = m.instance(&fit.coefficients).unwrap();
    let s = crate::face::procrustes::similarity_fit(&mesh.positions, &truth.positions);
    mesh.positions
        .iter()
        .zip(&truth.positions)
        .map(|(p, q)| crate::geom::vec3::norm(crate::geom::vec3::sub(s.apply(*p), *q)))
        .sum::<f64>()
        / mesh.positions.len() as f64
}

/// The RMS colour difference (0–1) between the fit drawn with its camera and light and the
/// photo, over the pixels the true face covers seen by its `camera`.
fn rerender_rms(
    m: &FaceModel,
    fit: &FaceFit,
    photo: &Photo,
    truth: &crate::mesh::Mesh,
    camera: FitCamera,
) -> f64 {
    let view = ViewFit {
        camera,
        ..fit.views[0].clone()
    };
    let covered = rerender(truth, &view, &Rerender::default())
        .unwrap()
        .buffers
        .triangle;
    let face = m.instance(&fit.coefficients).unwrap();
    let drawn = rerender(&face, &fit.views[0], &Rerender::default())
        .unwrap()
        .image;
    let (mut sum, mut n) = (0.0, 0usize);
    for (i, &t) in covered.iter().enumerate() {
        if t == crate::render::NO_TRIANGLE {
            continue;
        }
        let (x, y) = (i % photo.width, i / photo.width);
        let o = photo.sample(x as f64, y as f64).unwrap();
        for c in 0..3 {
            let d = drawn.data[drawn.channels * i + c] as f64 / 255.0 - o[c] as f64;
            sum += d * d;
        }
        n += 3;
    }
    (sum / n as f64).sqrt()
}

#[test]
fn analysis_by_synthesis_improves_on_the_landmark_fit() {
    let m = model();
    let truth = m.sample(41, 1.0);
    let camera = true_camera(CameraModel::Orthographic { scale: 25.0 });
    let light = (
        [0.35, 0.3, 0.3],
        [0.6, 0.65, 0.7],
        crate::geom::vec3::normalize([-0.4, 0.3, 1.0]),
    );
    let (photo, points) = photo_of(m, &truth, camera, light, 1.5);
    let corr = LandmarkMap::MediaPipe468.resolve(m, 468).unwrap();
    let (stage1, full) = both_fits(m, &photo, &points, &corr);
    assert_eq!(full.stages.len(), 3);
    assert_eq!(full.stages[2].name, "analysis-by-synthesis");
    let truth_mesh = m.instance(&truth).unwrap();
    let (e1, e2) = (
        vertex_error(m, &stage1, &truth_mesh),
        vertex_error(m, &full, &truth_mesh),
    );
    // Not the fits' own photometric_rms: each is over the vertices its own fit shows.
    let (r1, r2) = (
        rerender_rms(m, &stage1, &photo, &truth_mesh, camera),
        rerender_rms(m, &full, &photo, &truth_mesh, camera),
    );
    eprintln!(
        "vertex error {e1:.4} → {e2:.4}; re-render RMS {r1:.4} → {r2:.4}; landmarks {:.2} → {:.2} px; losses {:?}",
        stage1.views[0].landmark_error.rms_px, full.views[0].landmark_error.rms_px, full.stages[2].losses
    );
    assert!(e2 < 0.8 * e1, "vertex error {e1} → {e2}");
    assert!(r2 < 0.9 * r1, "re-render RMS {r1} → {r2}");
    assert!(full.views[0].landmark_error.rms_px < 3.0);
}

#[test]
fn texture_map_inverts_a_known_illumination() {
    let m = model();
    assert_eq!(
        m.uvs.len(),
        m.num_vertices(),
        "built on the canonical topology"
    );
    let truth = m.sample(23, 1.0);
    let camera = true_camera(CameraModel::Orthographic { scale: 25.0 });
    let light = (
        [0.35, 0.3, 0.3],
        [0.6, 0.65, 0.7],
        crate::geom::vec3::normalize([0.4, 0.3, 1.0]),
    );
    let (photo, _) = photo_of(m, &truth, camera, light, 0.0);
    let face = m.instance(&truth).unwrap();
    let mean = m.instance(&Default::default()).unwrap();
    let normals = crate::mesh::vertex_normals::vertex_normals(&face);
    let mapped = |colors| texture_map::MappedFace {
        positions: &face.positions,
        normals: &normals,
        colors,
        triangles: &m.triangles,
        uvs: &m.uvs,
    };
    // Nothing of a 1 × 1 photo shows the face: the map is the colours interpolated.
    let dark = Photo {
        width: 1,
        height: 1,
        rgb: vec![[0.0; 3]],
    };
    let albedo = texture_map::extract_texture_map(mapped(&face.colors), &camera, light, &dark, 256);
    assert!(albedo.from_photo.iter().all(|&w| w <= 0.0));
    // From the photo, with the mean face's colours where it is not seen.
    let map = texture_map::extract_texture_map(mapped(&mean.colors), &camera, light, &photo, 256);
    let covered = map.from_photo.iter().filter(|&&w| w >= 0.0).count();
    assert!(covered > 256 * 256 / 4, "{covered} texels covered");
    let mut errs: Vec<f32> = (0..map.rgb.len())
        .filter(|&t| map.from_photo[t] > 0.99)
        .map(|t| {
            (0..3)
                .map(|c| (map.rgb[t][c] - albedo.rgb[t][c]).abs())
                .fold(0.0, f32::max)
        })
        .collect();
    assert!(errs.len() > 5000, "{} texels from the photo", errs.len());
    errs.sort_by(f32::total_cmp);
    let median = errs[errs.len() / 2];
    assert!(median < 0.015, "median texel error {median}");
    // Texels the photo does not show keep the mean face's colours.
    let mean_map =
        texture_map::extract_texture_map(mapped(&mean.colors), &camera, light, &dark, 256);
    let hidden = (0..map.rgb.len())
        .find(|&t| map.from_photo[t] == 0.0 && mean_map.from_photo[t] == 0.0)
        .expect("a hidden texel");
    assert_eq!(map.rgb[hidden], mean_map.rgb[hidden]);
}

#[test]
fn analysis_by_synthesis_recovers_ten_faces_in_different_poses_and_lights() {
    let m = model();
    let corr = LandmarkMap::MediaPipe468.resolve(m, 468).unwrap();
    let (mut before, mut after) = ([0.0; 2], [0.0; 2]);
    for k in 0..10 {
        let truth = m.sample(100 + k, 1.0);
        let f = k as f64;
        let mut camera = true_camera(CameraModel::Orthographic { scale: 22.0 });
        camera.rotation = Pose::from_euler_deg(-30.0 + 6.0 * f, 10.0 - 2.0 * f, 3.0).rotation;
        let light = (
            [0.2 + 0.03 * f, 0.3, 0.3],
            [0.6, 0.65, 0.7 - 0.02 * f],
            crate::geom::vec3::normalize([-0.4 + 0.1 * f, 0.3, 1.0]),
        );
        let (photo, points) = photo_of(m, &truth, camera, light, 1.5);
        let (stage1, full) = both_fits(m, &photo, &points, &corr);
        let truth_mesh = m.instance(&truth).unwrap();
        let (e1, e2) = (
            vertex_error(m, &stage1, &truth_mesh),
            vertex_error(m, &full, &truth_mesh),
        );
        let (r1, r2) = (
            rerender_rms(m, &stage1, &photo, &truth_mesh, camera),
            rerender_rms(m, &full, &photo, &truth_mesh, camera),
        );
        eprintln!("face {k}: vertex error {e1:.4} → {e2:.4}, re-render RMS {r1:.4} → {r2:.4}");
        assert!(e2 < 0.7 * e1, "face {k}: vertex error {e1} → {e2}");
        // A face the landmarks already fit well may end a little worse in colour.
        assert!(r2 < 1.1 * r1, "face {k}: re-render RMS {r1} → {r2}");
        before = [before[0] + e1, before[1] + r1];
        after = [after[0] + e2, after[1] + r2];
    }
    assert!(
        after[0] < 0.3 * before[0],
        "vertex error {before:?} → {after:?} (× 10)"
    );
    assert!(
        after[1] < 0.6 * before[1],
        "re-render RMS {before:?} → {after:?} (× 10)"
    );
}

#[test]
fn vertex_areas_add_up_to_the_pixels_the_face_covers() {
    let m = model();
    let face = m.instance(&m.sample(5, 1.0)).unwrap();
    let normals = crate::mesh::vertex_normals::vertex_normals(&face);
    for yaw in [0.0, 35.0] {
        let mut camera = true_camera(CameraModel::Orthographic { scale: 25.0 });
        camera.rotation = Pose::from_euler_deg(yaw, 0.0, 0.0).rotation;
        let seen =
            visibility::vertex_views(&face.positions, &normals, &m.triangles, &camera, 512, 512);
        let sum: f64 = seen.area.iter().sum();
        let ratio = sum / seen.covered as f64;
        // Triangles at the silhouette with a hidden corner count in part only.
        assert!(
            (0.9..1.05).contains(&ratio),
            "yaw {yaw}: Σ area / covered = {ratio}"
        );
        assert!(seen
            .area
            .iter()
            .zip(&seen.visible)
            .all(|(&a, &v)| v || a == 0.0));
    }
}

/// The structured normal equations of an orthographic view (Gram blocks, with a contour
/// landmark moved to another vertex by rank-one updates) equal JᵀJ and Jᵀr formed densely.
#[test]
fn landmark_normal_equations_equal_the_dense_ones() {
    use super::landmark_fit::Basis;
    use super::landmark_system::{dense_normal_equations, normal_equations, Gathered, ViewTerms};
    let m = model();
    let k = m.shape.num_components();
    let basis = Basis { model: m, k };
    let mut ids: Vec<u32> = (0..468).collect();
    let mut gathered = Gathered::new(&basis, &ids, k, true);
    // A contour landmark re-assigned twice, as the silhouette moves.
    for id in [900, 1200] {
        ids[10] = id;
        gathered.set(&basis, 10, id);
    }
    let fresh = Gathered::new(&basis, &ids, k, true);
    let coefficients: Vec<f64> = m.sample(3, 1.0).shape;
    let cameras = [
        true_camera(CameraModel::Orthographic { scale: 25.0 }),
        FitCamera {
            rotation: Pose::from_euler_deg(-30.0, 12.0, -5.0).rotation,
            ..true_camera(CameraModel::Orthographic { scale: 19.0 })
        },
    ];
    let points: Vec<Point2> = (0..468)
        .map(|l| Point2::new(200.0 + (l % 23) as f64 * 3.1, 180.0 + (l % 17) as f64 * 4.3))
        .collect();
    for g in [&gathered, &fresh] {
        let views: Vec<ViewTerms> = cameras
            .iter()
            .enumerate()
            .map(|(v, camera)| ViewTerms {
                camera,
                sigma: 1.5 + v as f64,
                gathered: g,
                points: points.clone(),
            })
            .collect();
        for (pose, shape) in [(true, false), (false, true), (true, true)] {
            let (h, g) = normal_equations(&views, &coefficients, pose, shape);
            let (hd, gd) = dense_normal_equations(&views, &coefficients, pose, shape);
            let scale = (0..hd.nrows())
                .map(|i| hd[(i, i)].abs())
                .fold(0.0, f64::max);
            let gscale = (0..gd.nrows())
                .map(|i| gd[(i, 0)].abs())
                .fold(0.0, f64::max);
            for i in 0..hd.nrows() {
                assert!(
                    (g[(i, 0)] - gd[(i, 0)]).abs() <= 1e-10 * gscale,
                    "g[{i}] {pose} {shape}"
                );
                for j in 0..hd.ncols() {
                    let d = (h[(i, j)] - hd[(i, j)]).abs();
                    assert!(
                        d <= 1e-10 * scale,
                        "H[{i},{j}] {pose} {shape}: {d:e} of {scale:e}"
                    );
                }
            }
        }
    }
}
