//! Integration tests: the real `morphkit` binary on real files, including every bad-input
//! case and its message.

mod common;

use common::{assert_input_error, morphkit, scratch, stderr, stdout};

const SQUARE: &str = "version: 1\nn_points: 5\n{\n0 0\n10 0\n10 10\n0 10\n5 4\n}\n";

fn orient(p: &[[f64; 2]], [a, b, c]: [usize; 3]) -> f64 {
    (p[b][0] - p[a][0]) * (p[c][1] - p[a][1]) - (p[b][1] - p[a][1]) * (p[c][0] - p[a][0])
}

#[test]
fn triangulate_writes_json_and_svg() {
    let dir = scratch("json-svg");
    std::fs::write(dir.join("sq.pts"), SQUARE).unwrap();
    let o = morphkit(
        &[
            "triangulate",
            "sq.pts",
            "--stats",
            "--color-by-angle",
            "-o",
            "t.json",
            "-o",
            "t.svg",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("triangles: 4") && out.contains("min angle:") && out.contains("time:"),
        "{out}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("t.json")).unwrap()).unwrap();
    let pts: Vec<[f64; 2]> = serde_json::from_value(v["points"].clone()).unwrap();
    let tris: Vec<[usize; 3]> = serde_json::from_value(v["triangles"].clone()).unwrap();
    assert_eq!(tris.len(), 4);
    assert!(
        tris.iter().all(|&t| orient(&pts, t) > 0.0),
        "every triangle positively oriented"
    );
    assert_eq!(v["hull"].as_array().unwrap().len(), 4);
    let svg = std::fs::read_to_string(dir.join("t.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.matches("<polygon").count() == 4);
    // No temporary files are left behind.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 3, "{names:?}");
}

#[test]
fn naive_then_flip_reaches_delaunay() {
    let dir = scratch("flip");
    let csv: String = std::iter::once("x,y".to_string())
        .chain((0..40).map(|i| {
            let t = i as f64 * 0.7;
            format!(
                "{},{}",
                50.0 + 40.0 * t.cos() * (1.0 + 0.1 * (3.0 * t).sin()),
                50.0 + 30.0 * t.sin()
            )
        }))
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(dir.join("p.csv"), csv).unwrap();
    let o = morphkit(
        &[
            "triangulate",
            "p.csv",
            "--method",
            "naive",
            "--order",
            "input",
            "--stats",
            "-o",
            "n.json",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let naive_bad: usize = line_value(&stdout(&o), "non-Delaunay edges:");
    assert!(naive_bad > 0);
    let o = morphkit(
        &[
            "triangulate",
            "n.json",
            "--method",
            "flip",
            "--stats",
            "-o",
            "f.json",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(line_value::<usize>(&out, "flips:") >= naive_bad, "{out}");
    assert_eq!(line_value::<usize>(&out, "non-Delaunay edges:"), 0);
    let o = morphkit(
        &[
            "triangulate",
            "p.csv",
            "--method",
            "naive",
            "--order",
            "shortest",
            "-o",
            "s.json",
            "-o",
            "s.svg",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // Shortest pairs first is the greedy triangulation: every pair of points that is not an
    // edge crosses an edge no longer than itself (it was rejected for that edge).
    let (pts, tris) = read_triangulation(&dir.join("s.json"));
    let (_, delaunay) = read_triangulation(&dir.join("f.json"));
    assert_eq!(
        tris.len(),
        delaunay.len(),
        "a triangulation of the same points"
    );
    assert!(tris.iter().all(|&t| orient(&pts, t) > 0.0));
    let edges: std::collections::HashSet<(usize, usize)> = tris
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    let len = |(a, b): (usize, usize)| (pts[a][0] - pts[b][0]).hypot(pts[a][1] - pts[b][1]);
    let cross = |(a, b): (usize, usize), (c, d): (usize, usize)| {
        let o = |p: usize, q: usize, r: usize| orient(&pts, [p, q, r]);
        o(a, b, c) * o(a, b, d) < 0.0 && o(c, d, a) * o(c, d, b) < 0.0
    };
    for i in 0..pts.len() {
        for j in i + 1..pts.len() {
            let blocked = edges
                .iter()
                .any(|&e| cross((i, j), e) && len(e) <= len((i, j)));
            assert_eq!(
                edges.contains(&(i, j)),
                !blocked,
                "pair ({i}, {j}): an edge exactly when no shorter edge crosses it"
            );
        }
    }
    // The SVG draws each edge once, as one "M… L…" of its path.
    let svg = std::fs::read_to_string(dir.join("s.svg")).unwrap();
    let path = svg.split(" d=\"").nth(1).unwrap();
    assert_eq!(
        path[..path.find('"').unwrap()].matches('M').count(),
        edges.len()
    );
    // compare: the flipped triangulation is better than the naive one, whichever is first.
    for (a, b) in [("n.json", "f.json"), ("f.json", "n.json")] {
        let o = morphkit(&["compare", a, b], &dir);
        assert!(o.status.success(), "{}", stderr(&o));
        let out = stdout(&o);
        assert!(
            out.contains("f.json is better: the angle vectors first differ at angle "),
            "{out}"
        );
        assert!(
            out.contains(&format!("n.json: {} triangles, min angle", tris.len())),
            "{out}"
        );
    }
}

/// The points and triangles of a `morphkit triangulate -o X.json` file.
fn read_triangulation(path: &std::path::Path) -> (Vec<[f64; 2]>, Vec<[usize; 3]>) {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    (
        serde_json::from_value(v["points"].clone()).unwrap(),
        serde_json::from_value(v["triangles"].clone()).unwrap(),
    )
}

fn line_value<T: std::str::FromStr>(out: &str, key: &str) -> T {
    let line = out
        .lines()
        .find(|l| l.starts_with(key))
        .unwrap_or_else(|| panic!("no {key} in {out}"));
    line[key.len()..].trim().parse().ok().unwrap()
}

#[test]
fn duplicates_are_reported() {
    let dir = scratch("dups");
    std::fs::write(dir.join("d.txt"), "0 0\n4 0\n0 4\n4 0\n").unwrap();
    let o = morphkit(&["triangulate", "d.txt", "-o", "d.json"], &dir);
    assert!(o.status.success());
    assert!(
        stderr(&o).contains("warning: d.txt: point 3 duplicates point 1"),
        "{}",
        stderr(&o)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("d.json")).unwrap()).unwrap();
    assert_eq!(v["duplicates"], serde_json::json!([[3, 1]]));
    // Its own output, duplicates and all, reads back for flipping and comparing.
    let o = morphkit(
        &["triangulate", "d.json", "--method", "flip", "-o", "f.json"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = morphkit(&["compare", "d.json", "f.json"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    // Three distinct points: one triangle, the same in both.
    let out = stdout(&o);
    assert!(
        out.contains("d.json: 1 triangles") && out.contains("f.json: 1 triangles"),
        "{out}"
    );
    assert!(out.contains("equal: the angle vectors agree"), "{out}");
    // A string value "triangles" is not a triangles array: flip starts from naive.
    std::fs::write(
        dir.join("note.json"),
        r#"{"points": [[0,0],[1,0],[0,1],[1,1]], "note": "triangles"}"#,
    )
    .unwrap();
    let o = morphkit(
        &[
            "triangulate",
            "note.json",
            "--method",
            "flip",
            "-o",
            "n.json",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn bad_inputs_get_clear_messages_and_exit_2() {
    let dir = scratch("bad");
    let cases: &[(&str, &str, &str)] = &[
        (
            "count.pts",
            "version: 1\nn_points: 3\n{\n1 2\n3 4\n}\n",
            "count.pts:6: found 2 points; n_points says 3",
        ),
        (
            "word.txt",
            "1 2\n3 four\n",
            "word.txt:2: 'four' is not a number",
        ),
        (
            "nan.csv",
            "1,2\nNaN,3\n5,5\n",
            "nan.csv:2: 'NaN' is not finite",
        ),
        ("inf.txt", "1 2\n3 inf\n", "inf.txt:2: 'inf' is not finite"),
        ("empty.txt", "", "empty.txt: no points"),
        ("three.txt", "1 2 3\n", "three.txt:1: found 3 values"),
        ("bad.json", "[[1, 2], [3]]", "bad.json: point 1 is [3]"),
        (
            "broken.json",
            "[[1, 2],\n[3, 4]",
            "broken.json:2: invalid JSON",
        ),
        (
            "line.txt",
            "0 0\n1 1\n2 2\n",
            "all 3 distinct points are collinear",
        ),
        ("two.txt", "0 0\n1 1\n0 0\n", "only 2 distinct point(s)"),
        (
            "points.xyz",
            "0 0\n",
            "points.xyz: unknown point-file extension",
        ),
    ];
    for (file, text, expected) in cases {
        std::fs::write(dir.join(file), text).unwrap();
        let o = morphkit(&["triangulate", file, "-o", "out.json"], &dir);
        assert_input_error(&o, expected);
        assert!(
            !dir.join("out.json").exists(),
            "no output on error ({file})"
        );
    }
    let o = morphkit(&["triangulate", "missing.pts", "-o", "out.json"], &dir);
    assert_input_error(&o, "missing.pts: cannot read");
    std::fs::write(dir.join("ok.txt"), "0 0\n1 0\n0 1\n").unwrap();
    assert_input_error(
        &morphkit(&["triangulate", "ok.txt", "-o", "out.png"], &dir),
        "output 'out.png': unknown extension",
    );
    assert_input_error(
        &morphkit(
            &["triangulate", "ok.txt", "--method", "best", "-o", "o.json"],
            &dir,
        ),
        "invalid value 'best'",
    );
    assert_input_error(&morphkit(&["triangulate", "ok.txt"], &dir), "--output");
    // A triangulation JSON whose triangles do not cover the hull cannot be flipped.
    std::fs::write(
        dir.join("partial.json"),
        r#"{"points": [[0,0],[4,0],[0,4],[4,4]], "triangles": [[0,1,2]]}"#,
    )
    .unwrap();
    assert_input_error(
        &morphkit(
            &[
                "triangulate",
                "partial.json",
                "--method",
                "flip",
                "-o",
                "o.json",
            ],
            &dir,
        ),
        "not a triangulation",
    );
}

#[test]
fn never_writes_over_the_input() {
    let dir = scratch("overwrite");
    std::fs::write(dir.join("p.json"), "[[0, 0], [1, 0], [0, 1]]").unwrap();
    let o = morphkit(&["triangulate", "p.json", "-o", "p.json"], &dir);
    assert_input_error(&o, "output 'p.json' is the input file");
    assert_eq!(
        std::fs::read_to_string(dir.join("p.json")).unwrap(),
        "[[0, 0], [1, 0], [0, 1]]"
    );
    let o = morphkit(&["triangulate", "p.json", "-o", "./p.json"], &dir);
    assert_input_error(&o, "is the input file");
}

#[test]
fn help_shows_examples() {
    let dir = scratch("help");
    for sub in ["triangulate", "compare", "warp", "morph", "average", "demo"] {
        let o = morphkit(&[sub, "--help"], &dir);
        assert!(o.status.success());
        assert!(
            stdout(&o).contains("Example"),
            "{sub} --help has an example"
        );
    }
}

#[test]
fn demo_writes_the_gallery() {
    use morphkit::raster::io::read_image;
    use morphkit::raster::{AnyImage, Image};
    let dir = scratch("demo");
    let o = morphkit(&["demo", "-o", "gallery"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let g = dir.join("gallery");
    // The index shows every picture the demo wrote, and nothing else is in the folder.
    let html = std::fs::read_to_string(g.join("index.html")).unwrap();
    let shown: Vec<&str> = html
        .split("<img src=\"")
        .skip(1)
        .map(|t| &t[..t.find('"').unwrap()])
        .collect();
    let mut on_disk: Vec<String> = std::fs::read_dir(&g)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|f| f != "index.html")
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = shown.iter().map(|s| s.to_string()).collect();
    listed.sort();
    assert_eq!(listed, on_disk);
    for f in [
        "delaunay.svg",
        "naive_input_order.svg",
        "naive_shortest_first.svg",
        "naive_flipped_to_delaunay.svg",
        "face_delaunay.svg",
        "grid_delaunay.svg",
        "warp_affine_vs_tps.png",
        "morph.gif",
        "ffd_image.png",
        "ffd_mesh.png",
        "cage_mesh.png",
        "cage_image.png",
        "faces_sampled.png",
        "faces_attributes.png",
        "faces_poses.png",
        "portraits_landmarks.png",
        "portraits_morph.gif",
        "portrait_fit.png",
    ] {
        assert!(shown.contains(&f), "index.html shows {f}");
        assert!(out.contains(f), "demo names {f}");
    }

    // Triangulation pictures: well-formed SVG, one polygon per triangle, one dot per point.
    let svg = |f: &str| {
        let text = std::fs::read_to_string(g.join(f)).unwrap();
        assert_well_formed(&text, f);
        let tris = polygons(&text);
        assert_eq!(tris.len(), text.matches("<polygon ").count(), "{f}");
        (tris, text.matches("<circle ").count())
    };
    // Every triangulation of the same 120 points has 2n − h − 2 triangles; the flipped naive
    // triangulation is the Delaunay one, triangle for triangle.
    let (delaunay, dots) = svg("delaunay.svg");
    assert_eq!(dots, 120);
    assert!((2 * 120 - 120 - 2..=2 * 120 - 3 - 2).contains(&delaunay.len()));
    for f in ["naive_input_order.svg", "naive_shortest_first.svg"] {
        let (t, dots) = svg(f);
        assert_eq!((t.len(), dots), (delaunay.len(), 120), "{f}");
        assert_ne!(
            t, delaunay,
            "{f}: the naive triangulations are not Delaunay"
        );
    }
    assert_eq!(svg("naive_flipped_to_delaunay.svg").0, delaunay);
    let (face, dots) = svg("face_delaunay.svg");
    assert_eq!(dots, 468);
    assert!(face.len() > 468 && face.len() < 2 * 468, "{}", face.len());
    // A 20 × 20 grid: 19 × 19 squares of two triangles.
    let (grid, dots) = svg("grid_delaunay.svg");
    assert_eq!((grid.len(), dots), (2 * 19 * 19, 400));

    // Raster pictures: decode, the sizes the demo composes, and not blank.
    let rgb = |f: &str| -> Image<u8> {
        match read_image(&g.join(f)).unwrap() {
            AnyImage::U8(i) if i.channels == 3 => i,
            AnyImage::U8(i) => drop_alpha(&i),
            _ => panic!("{f}: 8-bit"),
        }
    };
    for f in [
        "ffd_image.png",
        "ffd_mesh.png",
        "cage_mesh.png",
        "cage_image.png",
        "faces_sampled.png",
        "faces_attributes.png",
        "faces_poses.png",
        "portraits_landmarks.png",
    ] {
        let img = rgb(f);
        assert!(img.width >= 200 && img.height >= 100, "{f}: {}", img.width);
        assert_not_blank(&img, f);
    }
    // Input | affine with its triangulation | affine | TPS | MLS, 480 × 360 each, 12 px apart.
    let strip = rgb("warp_affine_vs_tps.png");
    assert_eq!((strip.width, strip.height), (5 * 480 + 4 * 12, 360));
    let panels: Vec<Image<u8>> = (0..5).map(|k| crop(&strip, k * 492, 480)).collect();
    panels
        .iter()
        .for_each(|p| assert_not_blank(p, "a warp panel"));
    // The warps moved the grid; the triangulation overlay only adds lines to the affine
    // warp; the spline and the affine warp agree at the anchored frame but not inside.
    assert!(mean_difference(&panels[0], &panels[2]) > 2.0);
    assert!(mean_difference(&panels[1], &panels[2]) > 0.5);
    assert!(mean_difference(&panels[2], &panels[3]) > 0.5);
    assert!(mean_difference(&panels[3], &panels[4]) > 0.5);

    // The GIFs: every frame, changing from the first image to the second.
    let frames = |f: &str| -> Vec<Image<u8>> {
        use image::AnimationDecoder;
        let file = std::io::BufReader::new(std::fs::File::open(g.join(f)).unwrap());
        image::codecs::gif::GifDecoder::new(file)
            .unwrap()
            .into_frames()
            .map(|fr| {
                let b = fr.unwrap().into_buffer();
                let (w, h) = (b.width() as usize, b.height() as usize);
                drop_alpha(&Image {
                    width: w,
                    height: h,
                    channels: 4,
                    data: b.into_raw(),
                })
            })
            .collect()
    };
    let morph = frames("morph.gif");
    eprintln!(
        "panels: input/affine {:.2}, overlay {:.2}, affine/tps {:.2}, tps/mls {:.2}",
        mean_difference(&panels[0], &panels[2]),
        mean_difference(&panels[1], &panels[2]),
        mean_difference(&panels[2], &panels[3]),
        mean_difference(&panels[3], &panels[4])
    );
    assert_eq!(morph.len(), 16);
    assert!(morph.iter().all(|f| (f.width, f.height) == (480, 360)));
    // Frame 0 is the grid image (up to the GIF palette), the last one its recoloured warp.
    assert!(mean_difference(&morph[0], &panels[0]) < 6.0);
    assert!(mean_difference(&morph[15], &panels[0]) > 20.0);
    for w in morph.windows(2) {
        assert!(
            mean_difference(&w[0], &w[1]) > 0.1,
            "consecutive frames differ"
        );
    }
    eprintln!(
        "morph.gif: first/input {:.2}, last/input {:.2}, smallest step {:.2}",
        mean_difference(&morph[0], &panels[0]),
        mean_difference(&morph[15], &panels[0]),
        morph
            .windows(2)
            .map(|w| mean_difference(&w[0], &w[1]))
            .fold(f64::MAX, f64::min)
    );
    let portraits = frames("portraits_morph.gif");
    assert_eq!(portraits.len(), 24);
    assert_not_blank(&portraits[12], "portraits_morph.gif");
    assert!(mean_difference(&portraits[0], &portraits[23]) > 5.0);
}

/// Asserts that `text` is well-formed XML as far as an SVG needs: every element closed in
/// order, attributes quoted, no stray `<` or `&` in text.
fn assert_well_formed(text: &str, file: &str) {
    let mut open: Vec<&str> = Vec::new();
    let mut rest = text;
    while let Some(start) = rest.find('<') {
        let between = &rest[..start];
        assert!(
            between
                .split('&')
                .skip(1)
                .all(|t| ["amp;", "lt;", "gt;", "quot;", "#"]
                    .iter()
                    .any(|e| t.starts_with(e))),
            "{file}: a bare & in {between:?}"
        );
        let end = start
            + rest[start..]
                .find('>')
                .unwrap_or_else(|| panic!("{file}: <"));
        let tag = &rest[start + 1..end];
        assert!(!tag.contains('<'), "{file}: <{tag}>");
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(open.pop(), Some(name.trim()), "{file}: </{name}>");
        } else if !tag.starts_with('?') && !tag.starts_with('!') {
            let name = tag.split_whitespace().next().unwrap_or_default();
            assert!(!name.is_empty(), "{file}: <{tag}>");
            assert_eq!(tag.matches('"').count() % 2, 0, "{file}: <{tag}>");
            if !tag.ends_with('/') {
                open.push(name);
            }
        }
        rest = &rest[end + 1..];
    }
    assert!(open.is_empty(), "{file}: unclosed {open:?}");
    assert!(text.starts_with("<svg ") && text.trim_end().ends_with("</svg>"));
}

/// The triangles of an SVG as sets of corners, sorted (so that the same triangulation drawn
/// in another order or orientation compares equal).
fn polygons(svg: &str) -> Vec<[String; 3]> {
    let mut tris: Vec<[String; 3]> = svg
        .split("<polygon points=\"")
        .skip(1)
        .map(|t| {
            let corners: Vec<String> = t[..t.find('"').unwrap()]
                .split(' ')
                .map(String::from)
                .collect();
            let mut c: [String; 3] = corners.try_into().unwrap();
            c.sort();
            c
        })
        .collect();
    tris.sort();
    tris
}

fn drop_alpha(img: &morphkit::raster::Image<u8>) -> morphkit::raster::Image<u8> {
    let c = img.channels;
    let mut out = morphkit::raster::Image::<u8>::new(img.width, img.height, 3);
    for (o, p) in out.data.chunks_exact_mut(3).zip(img.data.chunks_exact(c)) {
        o.copy_from_slice(&p[..3]);
    }
    out
}

/// Columns `x0 .. x0 + w` of an RGB image.
fn crop(img: &morphkit::raster::Image<u8>, x0: usize, w: usize) -> morphkit::raster::Image<u8> {
    let mut out = morphkit::raster::Image::<u8>::new(w, img.height, 3);
    for y in 0..img.height {
        let row = &img.data[(y * img.width + x0) * 3..(y * img.width + x0 + w) * 3];
        out.data[y * w * 3..(y + 1) * w * 3].copy_from_slice(row);
    }
    out
}

/// The mean absolute difference of two RGB images of one size, in levels.
fn mean_difference(a: &morphkit::raster::Image<u8>, b: &morphkit::raster::Image<u8>) -> f64 {
    assert_eq!((a.width, a.height), (b.width, b.height));
    let sum: u64 = a
        .data
        .iter()
        .zip(&b.data)
        .map(|(&x, &y)| u64::from(x.abs_diff(y)))
        .sum();
    sum as f64 / a.data.len() as f64
}

/// Not blank or uniform: many colours, and a good share of the pixels away from the mean.
fn assert_not_blank(img: &morphkit::raster::Image<u8>, what: &str) {
    let colours: std::collections::HashSet<&[u8]> = img.data.chunks_exact(3).collect();
    assert!(colours.len() >= 16, "{what}: {} colours", colours.len());
    let n = (img.width * img.height) as f64;
    let mean: Vec<f64> = (0..3)
        .map(|c| {
            img.data
                .iter()
                .skip(c)
                .step_by(3)
                .map(|&v| f64::from(v))
                .sum::<f64>()
                / n
        })
        .collect();
    let away = img
        .data
        .chunks_exact(3)
        .filter(|p| (0..3).any(|c| (f64::from(p[c]) - mean[c]).abs() > 24.0))
        .count();
    assert!(
        away as f64 > 0.02 * n,
        "{what}: {away} of {n} pixels away from the mean"
    );
}
