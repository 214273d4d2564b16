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
            "s.svg",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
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
    let dir = scratch("demo");
    let o = morphkit(&["demo", "-o", "gallery"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    for f in [
        "delaunay.svg",
        "naive_input_order.svg",
        "naive_flipped_to_delaunay.svg",
        "face_delaunay.svg",
        "warp_affine_vs_tps.png",
        "morph.gif",
        "portraits_landmarks.png",
        "portraits_morph.gif",
        "portrait_fit.png",
        "index.html",
    ] {
        let p = dir.join("gallery").join(f);
        assert!(
            p.exists() && std::fs::metadata(&p).unwrap().len() > 100,
            "{f}"
        );
        assert!(out.contains(f), "demo names {f}");
    }
    let html = std::fs::read_to_string(dir.join("gallery/index.html")).unwrap();
    assert!(html.contains("<img src=\"face_delaunay.svg\""));
}
