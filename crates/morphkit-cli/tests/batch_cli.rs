//! `morphkit batch` on real files: every job written, a re-run skipping them all, bad jobs
//! reported with their manifest line without stopping the others, exit codes.

mod common;

use common::{assert_input_error, morphkit, picture, save, scratch, stderr, stdout};
use morphkit::raster::io::read_image;

const SRC: &str = "10 10\n50 12\n30 40\n20 30\n";
const DST: &str = "12 9\n48 14\n31 38\n22 31\n";

fn manifest(lines: &[&str]) -> String {
    lines.join("\n") + "\n"
}

#[test]
fn batch_writes_every_job_skips_on_rerun_and_matches_warp() {
    let dir = scratch("batch");
    save(&dir.join("in.png"), &picture(64, 48));
    std::fs::write(dir.join("a.txt"), SRC).unwrap();
    std::fs::write(dir.join("b.txt"), DST).unwrap();
    let methods = ["affine", "tps", "mls-affine", "mls-similarity", "mls-rigid"];
    let lines: Vec<String> = (0..10)
        .map(|k| {
            format!(
                r#"{{"image": "in.png", "from": "a.txt", "to": "b.txt", "output": "o{k}.png", "method": "{}"}}"#,
                methods[k % 5]
            )
        })
        .collect();
    let text = manifest(&lines.iter().map(String::as_str).collect::<Vec<_>>());
    std::fs::write(dir.join("jobs.jsonl"), text).unwrap();
    let o = morphkit(&["batch", "jobs.jsonl", "--output-dir", "out"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        stdout(&o).trim(),
        "10 written, 0 skipped (output exists), 0 failed"
    );
    // Each output is what `morphkit warp` writes for the same job.
    for (k, m) in methods.iter().enumerate() {
        let w = morphkit(
            &[
                "warp", "in.png", "--from", "a.txt", "--to", "b.txt", "--method", m, "-o", "w.png",
            ],
            &dir,
        );
        assert!(w.status.success(), "{}", stderr(&w));
        let want = read_image(&dir.join("w.png")).unwrap();
        assert_eq!(
            read_image(&dir.join(format!("out/o{k}.png"))).unwrap(),
            want,
            "{m}"
        );
    }
    let again = morphkit(&["batch", "jobs.jsonl", "--output-dir", "out"], &dir);
    assert!(again.status.success(), "{}", stderr(&again));
    assert_eq!(
        stdout(&again).trim(),
        "0 written, 10 skipped (output exists), 0 failed"
    );
    // Without --output-dir the outputs go beside the manifest.
    let here = morphkit(&["batch", "jobs.jsonl"], &dir);
    assert!(here.status.success(), "{}", stderr(&here));
    assert!(dir.join("o9.png").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_csv_manifest_runs_the_same_jobs() {
    let dir = scratch("batch-csv");
    save(&dir.join("in.png"), &picture(64, 48));
    std::fs::write(dir.join("a.txt"), SRC).unwrap();
    std::fs::write(dir.join("b.txt"), DST).unwrap();
    let csv = "method,image,from,to,output\n\
               tps,in.png,a.txt,b.txt,\"tps, smooth.png\"\n\
               ,in.png,a.txt,b.txt,affine.png\n\
               rigid,in.png,a.txt,b.txt,bad.png\n";
    std::fs::write(dir.join("jobs.csv"), csv).unwrap();
    let o = morphkit(&["batch", "jobs.csv"], &dir);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(
        stdout(&o).trim(),
        "2 written, 0 skipped (output exists), 1 failed"
    );
    assert!(
        stderr(&o).contains("error: jobs.csv line 4: method \"rigid\""),
        "{}",
        stderr(&o)
    );
    for (file, method) in [("tps, smooth.png", "tps"), ("affine.png", "affine")] {
        let w = morphkit(
            &[
                "warp", "in.png", "--from", "a.txt", "--to", "b.txt", "--method", method, "-o",
                "w.png",
            ],
            &dir,
        );
        assert!(w.status.success(), "{}", stderr(&w));
        assert_eq!(
            read_image(&dir.join(file)).unwrap(),
            read_image(&dir.join("w.png")).unwrap(),
            "{method}"
        );
    }
    std::fs::write(dir.join("bad.csv"), "image,from,to\nin.png,a.txt,b.txt\n").unwrap();
    let o = morphkit(&["batch", "bad.csv"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("error: bad.csv line 1: header: no \"output\" column"),
        "{}",
        stderr(&o)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_jobs_are_reported_by_line_and_the_rest_still_run() {
    let dir = scratch("batch-bad");
    save(&dir.join("in.png"), &picture(64, 48));
    std::fs::write(dir.join("a.txt"), SRC).unwrap();
    std::fs::write(dir.join("b.txt"), DST).unwrap();
    std::fs::write(dir.join("three.txt"), "1 1\n5 5\n9 1\n").unwrap();
    let text = manifest(&[
        r#"{"image": "in.png", "from": "a.txt", "to": "b.txt", "output": "ok1.png"}"#,
        r#"{"image": "nope.png", "from": "a.txt", "to": "b.txt", "output": "x2.png"}"#,
        "# a comment",
        r#"{"image": "in.png", "from": "a.txt", "to": "three.txt", "output": "x4.png"}"#,
        r#"{"image": "in.png", "from": "a.txt", "to": "b.txt", "output": "x5.png", "method": "spline"}"#,
        r#"{"image": "in.png", "from": "a.txt", "to": "b.txt""#,
        r#"{"image": "in.png", "from": "a.txt", "to": "b.txt", "output": "in.png"}"#,
        r#"{"image": "in.png", "from": "a.txt", "to": "b.txt", "output": "x8.bogus"}"#,
        r#"{"image": "in.png", "from": "a.txt", "to": "b.txt", "output": "ok9.png", "method": "tps"}"#,
    ]);
    std::fs::write(dir.join("m.jsonl"), text).unwrap();
    let o = morphkit(&["batch", "m.jsonl"], &dir);
    assert_input_error(&o, "6 of 8 jobs failed (listed above)");
    let e = stderr(&o);
    for want in [
        "error: m.jsonl line 2: ",
        "nope.png",
        "error: m.jsonl line 4: a.txt → three.txt: 4 source points but 3 destination points",
        "error: m.jsonl line 5: method \"spline\"",
        "error: m.jsonl line 6: not JSON",
        "error: m.jsonl line 7: output 'in.png' is one of the job's inputs",
        "error: m.jsonl line 8: output: ",
    ] {
        assert!(e.contains(want), "{want:?} not in {e}");
    }
    // In line order.
    let lines: Vec<usize> = e
        .lines()
        .filter_map(|l| l.strip_prefix("error: m.jsonl line "))
        .map(|l| l.split(':').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(lines, [2, 4, 5, 6, 7, 8]);
    assert_eq!(
        stdout(&o).trim(),
        "2 written, 0 skipped (output exists), 6 failed"
    );
    assert!(dir.join("ok1.png").exists() && dir.join("ok9.png").exists());
    assert_eq!(read_image(&dir.join("in.png")).unwrap(), picture(64, 48));
    // A missing manifest is a plain input error.
    assert_input_error(
        &morphkit(&["batch", "missing.jsonl"], &dir),
        "missing.jsonl",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
