//! Tests of the face model on the synthetic population: reconstruction, basis properties,
//! attribute recovery, the model file and bad input.

use super::attributes::attribute_direction;
use super::model_file::{encode_model, parse_model};
use super::synth::Generator;
use super::*;
use crate::mesh::Mesh;
use std::sync::OnceLock;

/// 3 levels (28k vertices), 40 faces, seed 1: shared by the tests below.
fn population() -> &'static (Generator, Vec<synth::SynthFace>) {
    static P: OnceLock<(Generator, Vec<synth::SynthFace>)> = OnceLock::new();
    P.get_or_init(|| {
        let g = Generator::new(3);
        let faces = g.population(1, 40);
        (g, faces)
    })
}

fn meshes() -> Vec<Mesh> {
    population().1.iter().map(|f| f.mesh.clone()).collect()
}

fn model(align: bool) -> &'static FaceModel {
    static A: OnceLock<FaceModel> = OnceLock::new();
    static U: OnceLock<FaceModel> = OnceLock::new();
    let cell = if align { &A } else { &U };
    cell.get_or_init(|| {
        build_model(
            &meshes(),
            &BuildOptions {
                align,
                ..Default::default()
            },
        )
        .unwrap()
    })
}

fn rel_err(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let e: f64 = a
        .iter()
        .zip(b)
        .map(|(p, q)| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>())
        .sum();
    let n: f64 = b.iter().map(|q| q.iter().map(|v| v * v).sum::<f64>()).sum();
    (e / n).sqrt()
}

#[test]
fn every_training_face_is_reconstructed_with_all_components() {
    for align in [false, true] {
        let m = model(align);
        assert!(m.shape.num_components() <= 39);
        eprintln!(
            "align {align}: {} shape, {} colour components, sigma {:?}",
            m.shape.num_components(),
            m.color.num_components(),
            m.shape.sigma
        );
        for f in meshes() {
            let p = m.project(&f, 0.0).unwrap();
            let e = rel_err(&p.reconstruction.positions, &f.positions);
            assert!(e < 1e-5, "align {align}: relative error {e}");
            let c = |v: &[[f32; 3]]| v.iter().map(|c| c.map(|x| x as f64)).collect::<Vec<_>>();
            let ce = rel_err(&c(&p.reconstruction.colors), &c(&f.colors));
            assert!(ce < 1e-5, "align {align}: colour relative error {ce}");
        }
    }
}

#[test]
fn basis_is_orthonormal_and_variances_descend() {
    let m = model(true);
    for p in [&m.shape, &m.color] {
        assert!(p.sigma.windows(2).all(|w| w[0] >= w[1]));
        let k = p.num_components();
        for i in 0..k {
            for j in i..k {
                let dot: f64 = p
                    .component(i)
                    .iter()
                    .zip(p.component(j))
                    .map(|(&a, &b)| a as f64 * b as f64)
                    .sum();
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((dot - want).abs() < 1e-4, "{i}·{j} = {dot}");
            }
        }
    }
}

#[test]
fn attribute_directions_are_recovered() {
    // The population of the issue (200 faces), at 2 levels (7k vertices) to stay fast.
    let g = Generator::new(2);
    let faces = g.population(1, 200);
    let meshes: Vec<Mesh> = faces.iter().map(|f| f.mesh.clone()).collect();
    let model = build_model(
        &meshes,
        &BuildOptions {
            align: false,
            ..Default::default()
        },
    )
    .unwrap();
    let m = &model;
    for (a, name) in synth::ATTRIBUTES.iter().enumerate() {
        let labels: Vec<f64> = faces.iter().map(|f| f.labels[a]).collect();
        let dir = attribute_direction(m, &meshes, &labels, name).unwrap();
        let truth: Vec<f64> = g.shape_direction(a).iter().flatten().copied().collect();
        let dot: f64 = dir.shape.iter().zip(&truth).map(|(a, b)| a * b).sum();
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let cos = dot / (norm(&dir.shape) * norm(&truth));
        eprintln!("{name}: cosine {cos}");
        assert!(cos > 0.9, "{name}: cosine {cos}");
        // +ΔS raises the label: a face moved along it projects further along the truth.
        let base = m.mean_coefficients();
        let (moved, _) = dir.apply(m, &base, 1.0).unwrap();
        let mean = m.instance(&base).unwrap();
        let along: f64 = moved
            .positions
            .iter()
            .zip(&mean.positions)
            .zip(g.shape_direction(a))
            .map(|((p, q), t)| (0..3).map(|k| (p[k] - q[k]) * t[k]).sum::<f64>())
            .sum();
        assert!(along > 0.0);
    }
}

#[test]
fn model_file_round_trip_and_corruption() {
    let m = model(true);
    let bytes = encode_model(m);
    let back = parse_model(&bytes, "m.safetensors").unwrap();
    assert_eq!(&back, m);
    // Truncated.
    let e = parse_model(&bytes[..bytes.len() - 10], "m.safetensors")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("m.safetensors") && e.contains("truncated"),
        "{e}"
    );
    let e = parse_model(&bytes[..5], "m.safetensors")
        .unwrap_err()
        .to_string();
    assert!(e.contains("too short"), "{e}");
    // A wrong dtype in the header.
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header = std::str::from_utf8(&bytes[8..8 + n]).unwrap();
    let bad = header.replacen("\"dtype\":\"F64\"", "\"dtype\":\"U8\"", 1);
    assert_eq!(bad.len(), header.len() - 1);
    let mut b2 = ((n - 1) as u64).to_le_bytes().to_vec();
    b2.extend_from_slice(bad.as_bytes());
    b2.extend_from_slice(&bytes[8 + n..]);
    let e = parse_model(&b2, "m.safetensors").unwrap_err().to_string();
    assert!(e.contains("dtype U8"), "{e}");
    // A header length beyond the file.
    let mut b3 = bytes.clone();
    b3[..8].copy_from_slice(&(bytes.len() as u64).to_le_bytes());
    assert!(parse_model(&b3, "m.safetensors")
        .unwrap_err()
        .to_string()
        .contains("header length"));
    // Garbage.
    assert!(parse_model(&[0u8; 64], "m.safetensors").is_err());
}

#[test]
fn mismatched_meshes_are_named() {
    let mut ms = meshes()[..3].to_vec();
    ms[2].positions.push([0.0; 3]);
    ms[2].colors.push([0.0; 3]);
    let opts = BuildOptions {
        names: vec!["a.ply".into(), "b.ply".into(), "c.ply".into()],
        ..Default::default()
    };
    let e = build_model(&ms, &opts).unwrap_err().to_string();
    assert!(
        e.starts_with("c.ply:") && e.contains("vertices") && e.contains("a.ply"),
        "{e}"
    );
    let mut ms = meshes()[..3].to_vec();
    ms[1].face_indices.swap(0, 1);
    let e = build_model(&ms, &opts).unwrap_err().to_string();
    assert!(e.starts_with("b.ply:") && e.contains("face 0"), "{e}");
    let mut ms = meshes()[..3].to_vec();
    ms[1].colors.clear();
    let e = build_model(&ms, &opts).unwrap_err().to_string();
    assert!(e.starts_with("b.ply:") && e.contains("colours"), "{e}");
    assert!(build_model(&meshes()[..1], &opts).is_err());
}

#[test]
fn labels_and_coefficients_files() {
    let l = Labels::parse("file,weight,smile\na.ply,1,0.5\nb.ply,-1,0.25\n", "l.csv").unwrap();
    assert_eq!(l.column("smile").unwrap(), vec![0.5, 0.25]);
    let e = l.column("age").unwrap_err().to_string();
    assert!(
        e.contains("l.csv") && e.contains("\"age\"") && e.contains("weight, smile"),
        "{e}"
    );
    assert!(Labels::parse("file,w\na.ply,x\n", "l.csv")
        .unwrap_err()
        .to_string()
        .contains("line 2"));
    let c = Coefficients {
        shape: vec![1.0, -0.5],
        color: vec![0.25],
        expression: vec![0.5],
    };
    assert_eq!(Coefficients::from_json(&c.to_json(), "c.json").unwrap(), c);
    assert!(Coefficients::from_json("{\"shape\": [1, \"x\"]}", "c.json")
        .unwrap_err()
        .to_string()
        .contains("\"shape\"[1]"));
    let m = model(true);
    let too_many = Coefficients {
        shape: vec![0.0; 100],
        ..Default::default()
    };
    assert!(m.instance(&too_many).is_err());
}

#[test]
fn the_prior_shrinks_projections() {
    let m = model(true);
    let f = &meshes()[0];
    let free = m.project(f, 0.0).unwrap().coefficients;
    let tight = m.project(f, 1e3).unwrap().coefficients;
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>();
    assert!(norm(&tight.shape) < 0.1 * norm(&free.shape));
}

#[test]
fn attributes_reach_the_expression_basis() {
    // Identity from the faces with their smile taken out, plus a one-component expression
    // basis: the generator's smile (as a Basel Face Model keeps neutral identity apart).
    let (g, faces) = population();
    let smile3 = g.shape_direction(2);
    let neutral: Vec<Mesh> = faces
        .iter()
        .map(|f| {
            let mut m = f.mesh.clone();
            for (p, d) in m.positions.iter_mut().zip(smile3) {
                for k in 0..3 {
                    p[k] -= f.labels[2] * d[k];
                }
            }
            m
        })
        .collect();
    let options = BuildOptions {
        align: false,
        ..Default::default()
    };
    let mut m = build_model(&neutral, &options).unwrap();
    let alone = m.clone();
    let smile: Vec<f64> = smile3.iter().flatten().copied().collect();
    let norm = smile.iter().map(|x| x * x).sum::<f64>().sqrt();
    m.expression = Pca {
        mean: vec![0.0; smile.len()],
        basis: smile.iter().map(|x| (x / norm) as f32).collect(),
        sigma: vec![0.3 * norm],
        total_variance: (0.3 * norm).powi(2),
    };
    let meshes = meshes();
    let labels: Vec<f64> = population().1.iter().map(|f| f.labels[2]).collect();
    let dir = attribute_direction(&m, &meshes, &labels, "smile").unwrap();
    assert_eq!(dir.expression_coefficients.len(), 1);
    // ΔS ≈ the smile direction D (label units), so δγ ≈ 1 / 0.3 standard deviations.
    assert!(
        (dir.expression_coefficients[0] - 1.0 / 0.3).abs() < 0.5,
        "{:?}",
        dir.expression_coefficients
    );
    // The joint least squares fits ΔS at least as well as identity alone.
    let residual = |alpha: &[f64], gamma: &[f64]| {
        let fit = m.shape_vector(alpha, gamma);
        let mean = m.shape_vector(&[], &[]);
        fit.iter()
            .zip(&mean)
            .zip(&dir.shape)
            .map(|((f, m0), d)| (f - m0 - d).powi(2))
            .sum::<f64>()
    };
    let identity_only = attribute_direction(&alone, &meshes, &labels, "smile").unwrap();
    assert!(
        residual(&dir.shape_coefficients, &dir.expression_coefficients)
            <= residual(&identity_only.shape_coefficients, &[]) * (1.0 + 1e-9)
    );
    // The file keeps δγ; applying moves γ by amount · δγ.
    let back = super::attributes::AttributeDirection::from_json(&dir.to_json(), "d.json").unwrap();
    assert_eq!(back.expression_coefficients, dir.expression_coefficients);
    let (_, c) = dir.apply(&m, &m.mean_coefficients(), 2.0).unwrap();
    assert!((c.expression[0] - 2.0 * dir.expression_coefficients[0]).abs() < 1e-12);
}

#[test]
fn landmarks_default_to_mediapipes_on_the_synthetic_faces() {
    use super::build::{landmark_ids, MEDIAPIPE_LANDMARKS};
    let n = population().0.num_vertices();
    assert!(n > 468);
    let ids = landmark_ids(None, n);
    assert_eq!(ids, (0..468).collect::<Vec<u32>>());
    assert_eq!(landmark_ids(None, MEDIAPIPE_LANDMARKS as usize).len(), 468);
    assert!(landmark_ids(None, 467).is_empty(), "too few vertices: none");
    assert!(landmark_ids(Some(0), n).is_empty(), "0: none");
    assert_eq!(
        landmark_ids(Some(5), 3),
        [0, 1, 2, 3, 4],
        "not checked here"
    );
    // The default on the population, and the vertices are MediaPipe's canonical ones.
    let m = build_model(
        &meshes()[..4],
        &BuildOptions {
            landmarks: ids,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(m.landmarks.len(), 468);
    // The canonical vertices, on the smooth refined surface (within millimetres).
    let (canonical, _) = synth::canonical_face();
    for (a, b) in population().0.base_positions()[..468]
        .iter()
        .zip(&canonical)
    {
        assert!(crate::geom::vec3::norm(crate::geom::vec3::sub(*a, *b)) < 0.5);
    }
    // Too many for the meshes: the builder says so.
    let e = build_model(
        &meshes()[..2],
        &BuildOptions {
            landmarks: landmark_ids(Some(n as u32 + 1), n),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("out of range"), "{e}");
}

/// The residual of the normal equations of min ‖S̄ + Σ cᵢbᵢ − x‖² + λ‖c‖² (bᵢ the scaled
/// components σᵢsᵢ of `bases`, one after another): per coefficient bᵢ·(fit − x) + λcᵢ, which
/// is 0 at the minimiser. Returned with the size of the right-hand side bᵢ·(x − S̄), to
/// compare against.
fn normal_equation_residual(
    bases: &[(&Pca, &[f64])],
    fit: &[f64],
    x: &[f64],
    prior: f64,
) -> (f64, f64) {
    let (mut residual, mut rhs) = (0.0f64, 0.0f64);
    let mean: Vec<f64> = bases[0].0.mean.iter().map(|&m| m as f64).collect();
    for (p, c) in bases {
        for (i, ci) in c.iter().enumerate() {
            let (mut g, mut r) = (0.0, 0.0);
            for (((&b, f), x), m) in p.component(i).iter().zip(fit).zip(x).zip(&mean) {
                g += b as f64 * (f - x);
                r += b as f64 * (x - m);
            }
            residual = residual.max((p.sigma[i] * g + prior * ci).abs());
            rhs = rhs.max((p.sigma[i] * r).abs());
        }
    }
    (residual, rhs)
}

#[test]
fn projection_with_a_prior_is_the_stated_closed_form() {
    // README and `model` docs: projection minimises ‖S(α) − S‖² + λ‖α‖², with the closed
    // form αᵢ = σᵢ sᵢ·(S − S̄)/(σᵢ² + λ) after the similarity fit of an aligned model; the
    // same for colours. A face the model was not built from, so the fit is not exact.
    let face = population().0.population(7, 1).remove(0).mesh;
    let colors: Vec<f64> = face.colors.iter().flatten().map(|&c| c as f64).collect();
    for align in [false, true] {
        let m = model(align);
        let a = m.alignment_of(&face);
        assert_eq!(a == super::procrustes::Similarity::IDENTITY, !align);
        let s: Vec<f64> = face.positions.iter().flat_map(|p| a.apply(*p)).collect();
        let mut previous: Option<Coefficients> = None;
        for prior in [0.0, 0.05, 1.0, 30.0, 1e4, 1e8] {
            let c = m.project(&face, prior).unwrap().coefficients;
            for (p, x, got) in [(&m.shape, &s, &c.shape), (&m.color, &colors, &c.color)] {
                assert_eq!(got.len(), p.num_components());
                for (i, &g) in got.iter().enumerate() {
                    let dot: f64 = p
                        .component(i)
                        .iter()
                        .zip(x.iter().zip(&p.mean))
                        .map(|(&b, (x, &m))| b as f64 * (x - m as f64))
                        .sum();
                    let sigma = p.sigma[i];
                    let want = sigma * dot / (sigma * sigma + prior);
                    assert!(
                        (g - want).abs() <= 1e-9 * (1.0 + want.abs()),
                        "align {align}, λ {prior}, component {i}: {g} vs {want}"
                    );
                }
                // The closed form is the minimiser: the normal equations hold (to the f32
                // basis' orthonormality, 1e-4), which a wrong formula would not.
                let fit = p.reconstruct(got);
                let (residual, rhs) = normal_equation_residual(&[(p, got)], &fit, x, prior);
                assert!(
                    residual <= 1e-3 * rhs,
                    "align {align}, λ {prior}: {residual} vs {rhs}"
                );
            }
            // A larger λ shrinks every coefficient towards 0 (the prior's mean).
            if let Some(prev) = previous {
                for (now, before) in [(&c.shape, &prev.shape), (&c.color, &prev.color)] {
                    assert!(now.iter().zip(before).all(|(n, b)| n.abs() <= b.abs()));
                }
            }
            previous = Some(c);
        }
    }
}

#[test]
fn projection_with_an_expression_basis_solves_the_joint_normal_equations() {
    // With an expression basis the projection is the joint regularised least squares
    // (BᵀB + λI)c = Bᵀ(S − S̄), B = [σᵢsᵢ | τⱼeⱼ] (model docs): check its normal equations
    // on a model whose expression direction (the generator's smile) overlaps the identity.
    let (g, _) = population();
    let mut m = model(false).clone();
    let smile: Vec<f64> = g.shape_direction(2).iter().flatten().copied().collect();
    let norm = smile.iter().map(|x| x * x).sum::<f64>().sqrt();
    m.expression = Pca {
        mean: vec![0.0; smile.len()],
        basis: smile.iter().map(|x| (x / norm) as f32).collect(),
        sigma: vec![0.3 * norm],
        total_variance: (0.3 * norm).powi(2),
    };
    let face = g.population(7, 1).remove(0).mesh;
    let s: Vec<f64> = face.positions.iter().flatten().copied().collect();
    for prior in [0.0, 1.0, 30.0] {
        let c = m.project(&face, prior).unwrap().coefficients;
        assert_eq!(c.expression.len(), 1);
        let fit = m.shape_vector(&c.shape, &c.expression);
        let (residual, rhs) = normal_equation_residual(
            &[(&m.shape, &c.shape), (&m.expression, &c.expression)],
            &fit,
            &s,
            prior,
        );
        assert!(residual <= 1e-3 * rhs, "λ {prior}: {residual} vs {rhs}");
    }
}
