//! End-to-end cases of [`render`] with known answers.

use super::*;

/// A UV sphere of radius `r` about the origin: positions, outward counter-clockwise
/// triangles, exact normals. Pole rows repeat the pole (their degenerate triangles drop out).
type Triangles = Vec<[u32; 3]>;

fn uv_sphere(r: f64, stacks: usize, slices: usize) -> (Vec<[f64; 3]>, Triangles, Vec<[f64; 3]>) {
    let mut pos = vec![];
    let mut nrm = vec![];
    for i in 0..=stacks {
        let th = std::f64::consts::PI * i as f64 / stacks as f64;
        for j in 0..slices {
            let ph = 2.0 * std::f64::consts::PI * j as f64 / slices as f64;
            let n = [th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()];
            nrm.push(n);
            pos.push(n.map(|c| c * r));
        }
    }
    let mut tris = vec![];
    let id = |i: usize, j: usize| (i * slices + j % slices) as u32;
    for i in 0..stacks {
        for j in 0..slices {
            for mut t in [
                [id(i, j), id(i + 1, j), id(i + 1, j + 1)],
                [id(i, j), id(i + 1, j + 1), id(i, j + 1)],
            ] {
                let [a, b, c] = t.map(|k| pos[k as usize]);
                let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
                let cr = [
                    e1[1] * e2[2] - e1[2] * e2[1],
                    e1[2] * e2[0] - e1[0] * e2[2],
                    e1[0] * e2[1] - e1[1] * e2[0],
                ];
                let centroid = [0, 1, 2].map(|k| a[k] + b[k] + c[k]);
                if cr[0] * centroid[0] + cr[1] * centroid[1] + cr[2] * centroid[2] < 0.0 {
                    t.swap(1, 2);
                }
                tris.push(t);
            }
        }
    }
    (pos, tris, nrm)
}

/// An orthographic camera with world x = image u and world y = −v (1 px per unit).
fn pixel_camera() -> Camera {
    let mut cam = Camera::new(
        Projection::Orthographic {
            pixels_per_unit: 1.0,
        },
        Pose::default().with_translation([0.0, 0.0, -10.0]),
    );
    cam.principal_point = Some([0.0, 0.0]);
    cam
}

fn lit_only_by_ambient() -> Illumination {
    Illumination {
        ambient: [1.0; 3],
        lights: vec![],
        ..Illumination::default()
    }
}

fn light(direction: [f64; 3], i: f32) -> DirectedLight {
    DirectedLight {
        direction,
        intensity: [i; 3],
    }
}

fn options(width: usize, height: usize) -> RenderOptions {
    RenderOptions {
        width,
        height,
        ..RenderOptions::default()
    }
}

/// The axis-aligned rectangle [x0, x1] × [y0, y1] at height z, facing +z, as two triangles
/// appended to `pos` / `tris`.
fn rect(
    pos: &mut Vec<[f64; 3]>,
    tris: &mut Vec<[u32; 3]>,
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    z: f64,
) {
    let b = pos.len() as u32;
    pos.extend([[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]]);
    tris.extend([[b, b + 1, b + 2], [b, b + 2, b + 3]]);
}

#[test]
fn orthographic_plane_has_the_lambert_value() {
    let (mut pos, mut tris) = (vec![], vec![]);
    rect(&mut pos, &mut tris, -2.0, 2.0, -2.0, 2.0, 0.0);
    let colors = [[0.5f32, 0.25, 1.0]; 4];
    let mesh = MeshData::new(&pos, &tris).with_colors(&colors);
    let cam = Camera::framing(
        &pos,
        Pose::default(),
        Projection::Orthographic {
            pixels_per_unit: 1.0,
        },
        32,
        32,
        1.0,
    );
    let ill = Illumination {
        ambient: [0.2; 3],
        lights: vec![light([0.0, 1.0, 1.0], 0.8)],
        ..Illumination::default()
    };
    let out = render(&mesh, &cam, &ill, &options(32, 32)).unwrap();
    let k = 0.2 + 0.8 * std::f32::consts::FRAC_1_SQRT_2;
    for i in [16 * 32 + 16, 10 * 32 + 20, 24 * 32 + 12] {
        let c = out.color[i];
        for (ch, a) in [0.5f32, 0.25, 1.0].into_iter().enumerate() {
            assert!((c[ch] - a * k).abs() < 1e-5, "{c:?}");
        }
        assert_eq!(c[3], 1.0);
    }
}

#[test]
fn sphere_shading_at_centre_and_towards_the_limb() {
    // Light from the camera, no ambient: I = A · n_z, and on the sphere's image at distance ρ
    // from the centre n_z = √(1 − (ρ/R)²).
    let (pos, tris, nrm) = uv_sphere(1.0, 96, 192);
    let ill = Illumination {
        ambient: [0.0; 3],
        lights: vec![light([0.0, 0.0, 1.0], 1.0)],
        ..Illumination::default()
    };
    let size = 201;
    let radius_px = 100.0;
    let cam = Camera::new(
        Projection::Orthographic {
            pixels_per_unit: radius_px,
        },
        Pose::default().with_translation([0.0, 0.0, -3.0]),
    );
    for normals in [Some(&nrm[..]), None] {
        let mesh = MeshData {
            normals,
            ..MeshData::new(&pos, &tris)
        };
        let out = render(&mesh, &cam, &ill, &options(size, size)).unwrap();
        let at = |x: usize, y: usize| out.color[y * size + x][0];
        assert!((at(100, 100) - 0.8).abs() < 1e-3, "centre {}", at(100, 100));
        for rho in [30usize, 60, 90, 97] {
            let expect = 0.8 * (1.0 - (rho as f32 / radius_px as f32).powi(2)).sqrt();
            for (x, y) in [(100 + rho, 100), (100, 100 - rho), (100 - rho, 100)] {
                let got = at(x, y);
                assert!((got - expect).abs() < 0.02, "ρ = {rho}: {got} vs {expect}");
            }
        }
        // Outside the limb: background.
        assert_eq!(out.buffers.triangle[100 * size + 200], NO_TRIANGLE);
        assert_eq!(out.image.pixel(200, 100), &[0, 0, 0, 255]);
        // The depth at the centre is the distance to the front of the sphere.
        assert!((out.buffers.depth[100 * size + 100] - 2.0).abs() < 1e-3);
    }
}

#[test]
fn perspective_sphere_culling_does_not_change_a_closed_mesh() {
    let (pos, tris, _) = uv_sphere(1.0, 24, 48);
    let mesh = MeshData::new(&pos, &tris);
    let cam = Camera::framing(
        &pos,
        Pose::from_euler_deg(30.0, 20.0, 10.0),
        Projection::PerspectiveFov { fov_y_deg: 30.0 },
        64,
        48,
        0.9,
    );
    let mut opts = options(64, 48);
    let culled = render(&mesh, &cam, &Illumination::default(), &opts).unwrap();
    opts.culling = Culling::None;
    let both = render(&mesh, &cam, &Illumination::default(), &opts).unwrap();
    assert_eq!(culled.buffers.triangle, both.buffers.triangle);
    assert_eq!(culled.image, both.image);
    // The sphere fills 90% of the height: the centre is covered, the corners are not.
    assert_ne!(culled.buffers.triangle[24 * 64 + 32], NO_TRIANGLE);
    assert_eq!(culled.buffers.triangle[0], NO_TRIANGLE);
    // Light from the camera: the centre of the disc is brightest.
    assert!(culled.image.pixel(32, 24)[0] >= culled.image.pixel(32, 6)[0]);
}

#[test]
fn z_buffer_keeps_the_nearer_of_two_overlapping_triangles() {
    // A red triangle at z = −1 in front of a green one at z = −3 (perspective, looking down
    // −z), in both orders.
    let near = [[-0.5, -0.5, -1.0], [0.5, -0.5, -1.0], [0.0, 0.5, -1.0]];
    let far = [[-3.0, -2.0, -3.0], [3.0, -2.0, -3.0], [0.0, 3.0, -3.0]];
    let ill = lit_only_by_ambient();
    let cam = Camera::new(
        Projection::PerspectiveFov { fov_y_deg: 90.0 },
        Pose::default(),
    );
    for near_first in [true, false] {
        let pos: Vec<[f64; 3]> = if near_first {
            near.iter().chain(&far).copied().collect()
        } else {
            far.iter().chain(&near).copied().collect()
        };
        let colors: Vec<[f32; 3]> = (0..6)
            .map(|i| {
                if (i < 3) == near_first {
                    [1.0, 0.0, 0.0]
                } else {
                    [0.0, 1.0, 0.0]
                }
            })
            .collect();
        let tris = [[0, 1, 2], [3, 4, 5]];
        let mesh = MeshData::new(&pos, &tris).with_colors(&colors);
        let out = render(&mesh, &cam, &ill, &options(64, 64)).unwrap();
        // The image centre sees both; the near one wins.
        assert_eq!(out.image.pixel(32, 32), &[255, 0, 0, 255]);
        assert!((out.buffers.depth[32 * 64 + 32] - 1.0).abs() < 1e-5);
        // Near the top only the far triangle: the near one reaches up to v = 31.5 − 32·0.5.
        assert_eq!(out.image.pixel(32, 5)[..3], [0, 255, 0]);
        assert!((out.buffers.depth[5 * 64 + 32] - 3.0).abs() < 1e-4);
    }
}

#[test]
fn a_known_occluder_casts_its_shadow_on_a_plane() {
    // Ground [−3, 3]² at z = 0, occluder [−0.5, 0.5]² at z = 1, light from direction
    // (1, 0, 1)/√2: the shadow is the occluder moved by −1 in x. Camera from +z, orthographic,
    // 20 px per unit.
    let (mut pos, mut tris) = (vec![], vec![]);
    rect(&mut pos, &mut tris, -3.0, 3.0, -3.0, 3.0, 0.0);
    rect(&mut pos, &mut tris, -0.5, 0.5, -0.5, 0.5, 1.0);
    let mesh = MeshData::new(&pos, &tris);
    let ill = Illumination {
        ambient: [0.25; 3],
        lights: vec![light([1.0, 0.0, 1.0], 1.0)],
        ..Illumination::default()
    };
    let cam = Camera::new(
        Projection::Orthographic {
            pixels_per_unit: 20.0,
        },
        Pose::default().with_translation([0.0, 0.0, -5.0]),
    );
    let size = 120;
    let opts = RenderOptions {
        shadows: true,
        ..options(size, size)
    };
    let out = render(&mesh, &cam, &ill, &opts).unwrap();
    let ambient = 0.25 * 0.8;
    let full = (0.25 + std::f32::consts::FRAC_1_SQRT_2) * 0.8;
    let (mut shadowed, mut lit) = (0, 0);
    for y in 0..size {
        for x in 0..size {
            let (wx, wy) = ((x as f64 - 59.5) / 20.0, (59.5 - y as f64) / 20.0);
            let c = out.color[y * size + x][0];
            let on_occluder = wx.abs() < 0.55 && wy.abs() < 0.55;
            let in_shadow = (wx + 1.0).abs() < 0.4 && wy.abs() < 0.4;
            let near_shadow = (wx + 1.0).abs() < 0.6 && wy.abs() < 0.6;
            let clear = !near_shadow && !on_occluder;
            if in_shadow {
                assert!(
                    (c - ambient).abs() < 1e-5,
                    "({x}, {y}) {c}: expected ambient only"
                );
                shadowed += 1;
            } else if clear {
                assert!((c - full).abs() < 1e-5, "({x}, {y}) {c}: expected lit");
                lit += 1;
            }
        }
    }
    assert!(shadowed > 200 && lit > 10_000, "{shadowed} {lit}");
    // The occluder's top is lit.
    assert!((out.color[60 * size + 60][0] - full).abs() < 1e-5);
    // Without shadows, the same region is lit.
    let plain = render(&mesh, &cam, &ill, &options(size, size)).unwrap();
    assert!((plain.color[60 * size + 40][0] - full).abs() < 1e-5);
    assert!((out.color[60 * size + 40][0] - ambient).abs() < 1e-5);
}

#[test]
fn buffers_reproduce_the_interpolation_of_vertex_positions() {
    // A slanted quad seen in perspective: Σ λᵢ Xᵢ over the visible triangle's vertices
    // projects to the pixel centre, and its view depth is the depth buffer.
    let pos = [
        [-1.0, -1.0, -1.0],
        [1.5, -0.8, -2.5],
        [1.2, 1.0, -3.0],
        [-0.9, 1.3, -1.5],
    ];
    let tris = [[0, 1, 2], [0, 2, 3]];
    let cam = Camera::new(
        Projection::Perspective { focal_px: 40.0 },
        Pose::from_euler_deg(10.0, -5.0, 3.0).with_translation([0.1, 0.0, -1.0]),
    );
    let (w, h) = (80, 60);
    let proj = cam.projector(w, h, 1).unwrap();
    for supersample in [1, 3] {
        let opts = RenderOptions {
            supersample,
            ..options(w, h)
        };
        let out = render(
            &MeshData::new(&pos, &tris),
            &cam,
            &Illumination::default(),
            &opts,
        )
        .unwrap();
        let b = &out.buffers;
        let mut covered = 0;
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                let t = b.triangle[i];
                if t == NO_TRIANGLE {
                    assert_eq!(b.depth[i], f32::INFINITY);
                    continue;
                }
                covered += 1;
                let l = b.bary[i];
                assert!(
                    l.iter().all(|&c| c >= -1e-6) && (l.iter().sum::<f32>() - 1.0).abs() < 1e-5
                );
                let tri = tris[t as usize];
                let p = [0, 1, 2].map(|k| {
                    (0..3)
                        .map(|v| f64::from(l[v]) * pos[tri[v] as usize][k])
                        .sum::<f64>()
                });
                let [u, v, d] = proj.project(cam.pose.transform_point(p));
                assert!(
                    (u - x as f64).abs() < 1e-3 && (v - y as f64).abs() < 1e-3,
                    "({x}, {y}): ({u}, {v})"
                );
                assert!((d - f64::from(b.depth[i])).abs() < 1e-4);
            }
        }
        assert!(covered > 500, "{covered}");
    }
}

#[test]
fn supersampling_a_half_covered_pixel_gives_half() {
    // A white rectangle whose right edge runs through the centres of column 10.
    let (mut pos, mut tris) = (vec![], vec![]);
    rect(&mut pos, &mut tris, -5.0, 10.0, -20.0, 5.0, 0.0);
    let mesh = MeshData::new(&pos, &tris).with_colors(&[[1.0; 3]; 4]);
    for background in [Background::Color([0.0; 3]), Background::Transparent] {
        let opts = RenderOptions {
            supersample: 4,
            background,
            ..options(16, 16)
        };
        let out = render(&mesh, &pixel_camera(), &lit_only_by_ambient(), &opts).unwrap();
        let px = |x: usize| out.color[8 * 16 + x];
        match background {
            Background::Color(_) => {
                assert_eq!(px(9), [1.0, 1.0, 1.0, 1.0]);
                assert!((px(10)[0] - 0.5).abs() < 1e-6 && px(10)[3] == 1.0);
                assert_eq!(px(11), [0.0, 0.0, 0.0, 1.0]);
                assert_eq!(out.image.pixel(10, 8), &[128, 128, 128, 255]);
            }
            Background::Transparent => {
                assert_eq!(px(9), [1.0, 1.0, 1.0, 1.0]);
                // Colour stays white, coverage goes into alpha.
                assert_eq!(px(10), [1.0, 1.0, 1.0, 0.5]);
                assert_eq!(px(11), [0.0; 4]);
                assert_eq!(out.image.pixel(10, 8), &[255, 255, 255, 128]);
            }
        }
        // The buffers describe pixel centres: column 10 lies on the right edge, which the
        // top-left rule leaves out.
        assert_eq!(out.buffers.triangle[8 * 16 + 9], 0);
        assert_eq!(out.buffers.triangle[8 * 16 + 10], NO_TRIANGLE);
    }
}

#[test]
fn transparent_background_has_alpha_zero() {
    let (mut pos, mut tris) = (vec![], vec![]);
    rect(&mut pos, &mut tris, 2.0, 6.0, -6.0, -2.0, 0.0);
    let opts = RenderOptions {
        background: Background::Transparent,
        ..options(10, 10)
    };
    let out = render(
        &MeshData::new(&pos, &tris),
        &pixel_camera(),
        &lit_only_by_ambient(),
        &opts,
    )
    .unwrap();
    assert_eq!(out.image.channels, 4);
    for y in 0..10 {
        for x in 0..10 {
            let inside = (2..6).contains(&x) && (2..6).contains(&y);
            let a = out.image.pixel(x, y)[3];
            assert_eq!(a, if inside { 255 } else { 0 }, "({x}, {y})");
        }
    }
    // Any image size, also 1 × 1 and very wide.
    for (w, h) in [(1, 1), (300, 2)] {
        let out = render(
            &MeshData::new(&pos, &tris),
            &pixel_camera(),
            &lit_only_by_ambient(),
            &RenderOptions {
                width: w,
                height: h,
                ..opts.clone()
            },
        )
        .unwrap();
        assert_eq!(
            (
                out.image.width,
                out.image.height,
                out.buffers.triangle.len()
            ),
            (w, h, w * h)
        );
    }
}

#[test]
fn bad_input_is_an_error_that_names_the_value() {
    let (mut pos, mut tris) = (vec![], vec![]);
    rect(&mut pos, &mut tris, 0.0, 4.0, -4.0, 0.0, 0.0);
    let cam = pixel_camera();
    let ill = Illumination::default();
    let ok = options(8, 8);
    let msg = |r: Result<Rendered, RenderError>| r.unwrap_err().to_string();

    let bad_tris = [[0, 1, 7]];
    let e = render(&MeshData::new(&pos, &bad_tris), &cam, &ill, &ok).unwrap_err();
    assert_eq!(
        e,
        RenderError::IndexOutOfRange {
            triangle: 0,
            index: 7,
            vertices: 4
        }
    );
    assert!(e.to_string().contains("vertex 7"));

    let mut nan = pos.clone();
    nan[2][1] = f64::NAN;
    let m = msg(render(&MeshData::new(&nan, &tris), &cam, &ill, &ok));
    assert!(m.contains("vertex 2") && m.contains("NaN"), "{m}");

    let m = msg(render(
        &MeshData::new(&pos, &tris),
        &cam,
        &ill,
        &options(0, 8),
    ));
    assert!(m.contains("0×8"), "{m}");

    let colors = [[0.5f32; 3]; 3];
    let m = msg(render(
        &MeshData::new(&pos, &tris).with_colors(&colors),
        &cam,
        &ill,
        &ok,
    ));
    assert!(m.contains("3 vertex colours for 4 vertices"), "{m}");

    let normals = [[0.0, 0.0, 1.0]; 5];
    let e = render(
        &MeshData::new(&pos, &tris).with_normals(&normals),
        &cam,
        &ill,
        &ok,
    )
    .unwrap_err();
    assert!(matches!(
        e,
        RenderError::NormalCountMismatch {
            normals: 5,
            vertices: 4
        }
    ));

    let e = render(
        &MeshData::new(&pos, &tris),
        &cam,
        &ill,
        &RenderOptions {
            supersample: 0,
            ..ok.clone()
        },
    )
    .unwrap_err();
    assert_eq!(e, RenderError::Supersample(0));
    let e = render(
        &MeshData::new(&pos, &tris),
        &cam,
        &ill,
        &RenderOptions {
            width: 1 << 20,
            ..ok.clone()
        },
    )
    .unwrap_err();
    assert!(matches!(e, RenderError::ImageTooLarge { .. }));

    // Converts into the crate's error.
    let e: crate::Error = RenderError::Supersample(0).into();
    assert!(e.to_string().contains("supersampling factor 0"));
}

#[test]
fn triangles_behind_a_perspective_camera_are_dropped() {
    let pos = [[-1.0, -1.0, 1.0], [1.0, -1.0, 1.0], [0.0, 1.0, 1.0]];
    let cam = Camera::new(
        Projection::PerspectiveFov { fov_y_deg: 60.0 },
        Pose::default(),
    );
    let out = render(
        &MeshData::new(&pos, &[[0, 1, 2]]),
        &cam,
        &Illumination::default(),
        &options(16, 16),
    )
    .unwrap();
    assert!(out.buffers.triangle.iter().all(|&t| t == NO_TRIANGLE));
}
