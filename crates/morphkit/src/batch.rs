//! Batch warps from a manifest: one job a line — an image, its source and destination point
//! files, an output — parsed and run here so that every front end (`morphkit batch`, the
//! Python binding, a Dask script) reads the same manifest and reports the same failures.
//!
//! The manifest is JSON lines: one object a line,
//! `{"image": "a.jpg", "from": "a.pts", "to": "b.pts", "output": "out/a.png"}`, with an
//! optional `"method"` (`affine`, the default, `tps`, `mls-affine`, `mls-similarity`,
//! `mls-rigid`) — or, for a manifest named `*.csv`, CSV: a header naming the columns
//! (`image,from,to,output` and optionally `method`, in any order), then one job a row;
//! fields may be double-quoted (`"a, b.jpg"`, `""` for a quote inside), an empty `method` is
//! the default. Blank lines and lines starting with `#` are skipped. Relative input paths
//! are relative to the manifest's folder; relative outputs too, or to an output folder
//! given with the manifest (so that one manifest can be run into several places, or kept
//! in a read-only folder). A line that cannot be parsed is that job's failure, not the
//! whole manifest's.
//!
//! [`run_job`] skips a job whose output already exists (re-running a batch after a failure
//! or an interruption does only what is left), writes its output atomically (a temporary
//! file beside it, renamed when complete: [`crate::atomic_write`]) and never over one of the
//! job's inputs.
//!
//! ```
//! use morphkit::batch::parse_manifest;
//! let text = "# a comment\n{\"image\": \"a.png\", \"from\": \"a.pts\", \"to\": \"b.pts\", \"output\": \"o.png\"}\n{\"image\": 3}\n";
//! let jobs = parse_manifest(text, "jobs.jsonl", std::path::Path::new("/data"), None);
//! assert_eq!(jobs.len(), 2);
//! let first = jobs[0].as_ref().unwrap();
//! assert_eq!((first.line, first.image.to_str().unwrap()), (2, "/data/a.png"));
//! assert!(jobs[1].as_ref().unwrap_err().to_string().starts_with("jobs.jsonl line 3: "));
//! ```

use crate::atomic_write::write_atomic;
use crate::points::read_points;
use crate::raster::image_warp::{Warp, WarpSettings};
use crate::raster::io::{encode_image, output_format, read_image};
use crate::warp::{ControlPoints, Method};
use std::path::{Path, PathBuf};

/// One warp job of a manifest.
#[derive(Clone, Debug, PartialEq)]
pub struct Job {
    /// The manifest line it came from (1-based).
    pub line: usize,
    pub image: PathBuf,
    /// Source control points: where content is in the image.
    pub from: PathBuf,
    /// Destination control points: where that content goes.
    pub to: PathBuf,
    pub output: PathBuf,
    /// The warp method (its default outside: the frame anchored for affine, extended for
    /// the smooth warps).
    pub method: Method,
}

/// Why a job (or its manifest line) failed: the manifest, its line and the message
/// ("MANIFEST line N: message"; line 0, "MANIFEST: message", is the manifest as a whole).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{manifest}{}: {message}", if *.line > 0 { format!(" line {}", .line) } else { String::new() })]
pub struct BatchError {
    pub manifest: String,
    pub line: usize,
    pub message: String,
}

/// What [`run_job`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The output was written.
    Done,
    /// The output existed already; nothing was done.
    Skipped,
}

/// The jobs of manifest text `text` (named `file` in errors; CSV if `file` ends in `.csv`,
/// else JSON lines), relative paths relative to `base` (outputs to `outputs` if given), in
/// line order; a line that is not a valid job is an error in its place (a CSV manifest
/// whose header is wrong is that one error).
pub fn parse_manifest(
    text: &str,
    file: &str,
    base: &Path,
    outputs: Option<&Path>,
) -> Vec<Result<Job, BatchError>> {
    let outputs = outputs.unwrap_or(base);
    // A byte-order mark (spreadsheets' "CSV UTF-8") is not part of the first line.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let err = |line: usize, message: String| BatchError {
        manifest: file.to_string(),
        line,
        message,
    };
    if !file.to_ascii_lowercase().ends_with(".csv") {
        return lines
            .map(|(n, l)| {
                json_fields(l)
                    .and_then(|f| job_of(&f, n, base, outputs))
                    .map_err(|m| err(n, m))
            })
            .collect();
    }
    let Some((header_line, header)) = lines.next() else {
        return Vec::new();
    };
    let columns = match csv_header(header) {
        Ok(c) => c,
        Err(m) => return vec![Err(err(header_line, m))],
    };
    lines
        .map(|(n, l)| {
            csv_fields(l, &columns)
                .and_then(|f| job_of(&f, n, base, outputs))
                .map_err(|m| err(n, m))
        })
        .collect()
}

/// Reads the manifest at `path` (relative paths in it are relative to its folder; outputs
/// to `outputs` if given).
pub fn read_manifest(
    path: &Path,
    outputs: Option<&Path>,
) -> Result<Vec<Result<Job, BatchError>>, BatchError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| BatchError {
        manifest: file.clone(),
        line: 0,
        message: format!("cannot read the manifest: {e}"),
    })?;
    // A manifest in the current folder has the empty parent: its paths stay as written.
    let base = path.parent().unwrap_or(Path::new(""));
    Ok(parse_manifest(&text, &file, base, outputs))
}

/// The keys a job has; the first four are required.
const KEYS: [&str; 5] = ["image", "from", "to", "output", "method"];

/// A job's fields by key, from either manifest format.
type Fields = Vec<(String, String)>;

/// The fields of one JSON line: an object whose values are strings.
fn json_fields(text: &str) -> Result<Fields, String> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let obj = value.as_object().ok_or_else(|| {
        r#"expected an object {"image": …, "from": …, "to": …, "output": …}"#.to_string()
    })?;
    obj.iter()
        .map(|(key, v)| {
            check_key(key)?;
            match v {
                serde_json::Value::String(s) => Ok((key.clone(), s.clone())),
                other if key == "method" => {
                    Err(format!("\"method\" must be a string, not {other}"))
                }
                other => Err(format!(
                    "\"{key}\" must be a file name (a non-empty string), not {other}"
                )),
            }
        })
        .collect()
}

fn check_key(key: &str) -> Result<(), String> {
    if KEYS.contains(&key) {
        Ok(())
    } else {
        Err(format!(
            "unknown key \"{}\"; expected image, from, to, output and optionally method",
            crate::number_text::shorten(key)
        ))
    }
}

/// The column names of a CSV manifest's header: known, none twice, the required ones there.
fn csv_header(text: &str) -> Result<Vec<String>, String> {
    let columns = split_csv(text).map_err(|m| format!("header: {m}"))?;
    for (k, c) in columns.iter().enumerate() {
        check_key(c).map_err(|m| format!("header: {m}"))?;
        if columns[..k].contains(c) {
            return Err(format!("header: column \"{c}\" appears twice"));
        }
    }
    if let Some(missing) = KEYS[..4].iter().find(|k| !columns.iter().any(|c| c == *k)) {
        return Err(format!(
            "header: no \"{missing}\" column; expected the columns image,from,to,output and optionally method"
        ));
    }
    Ok(columns)
}

/// One CSV row as fields named by the header's `columns` (an empty method is left out).
fn csv_fields(text: &str, columns: &[String]) -> Result<Fields, String> {
    let values = split_csv(text)?;
    if values.len() != columns.len() {
        return Err(format!(
            "{} fields; the header has {} columns ({})",
            values.len(),
            columns.len(),
            columns.join(",")
        ));
    }
    Ok(columns
        .iter()
        .cloned()
        .zip(values)
        .filter(|(c, v)| !(c == "method" && v.is_empty()))
        .collect())
}

/// The fields of one CSV line: split at commas outside double quotes; a quoted field may
/// hold commas and doubled quotes (`""` is one `"`). Spaces around fields are kept.
fn split_csv(text: &str) -> Result<Vec<String>, String> {
    let mut fields = vec![String::new()];
    let mut chars = text.trim_end_matches('\r').chars().peekable();
    let mut quoted = false;
    while let Some(c) = chars.next() {
        let field = fields.last_mut().expect("starts with one field");
        match (c, quoted) {
            ('"', false) if field.is_empty() => quoted = true,
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                field.push('"');
            }
            ('"', true) => {
                quoted = false;
                if !matches!(chars.peek(), None | Some(',')) {
                    return Err("a closing quote must end its field".into());
                }
            }
            (',', false) => fields.push(String::new()),
            (c, _) => field.push(c),
        }
    }
    if quoted {
        return Err("a quoted field is not closed".into());
    }
    Ok(fields)
}

/// The job of `fields` (from manifest line `line`).
fn job_of(fields: &Fields, line: usize, base: &Path, outputs: &Path) -> Result<Job, String> {
    let get = |key: &str| {
        fields
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    };
    let path = |key: &str| -> Result<PathBuf, String> {
        let base = if key == "output" { outputs } else { base };
        match get(key) {
            Some("") => Err(format!("\"{key}\" must be a file name, not empty")),
            Some(s) => Ok(base.join(s)),
            None => Err(format!("\"{key}\" is missing")),
        }
    };
    let method = match get("method") {
        None => Method::PiecewiseAffine,
        Some(name) => Method::from_name(name, 0.0).ok_or_else(|| {
            format!(
                "method \"{}\": expected affine, tps, mls-affine, mls-similarity or mls-rigid",
                crate::number_text::shorten(name)
            )
        })?,
    };
    Ok(Job {
        line,
        image: path("image")?,
        from: path("from")?,
        to: path("to")?,
        output: path("output")?,
        method,
    })
}

/// Runs one job (see the module docs): skipped if its output exists, else the image warped
/// from its source to its destination points with default settings and written atomically.
/// `manifest` names the manifest in the error.
pub fn run_job(job: &Job, manifest: &str) -> Result<Outcome, BatchError> {
    let err = |message: String| BatchError {
        manifest: manifest.to_string(),
        line: job.line,
        message,
    };
    if job.output.exists() {
        let inputs = [&job.image, &job.from, &job.to];
        let out = job.output.canonicalize().ok();
        if inputs.iter().any(|i| i.canonicalize().ok() == out) {
            return Err(err(format!(
                "output '{}' is one of the job's inputs; choose another output name",
                job.output.display()
            )));
        }
        return Ok(Outcome::Skipped);
    }
    output_format(&job.output).map_err(|e| err(format!("output: {e}")))?;
    let image = read_image(&job.image).map_err(|e| err(e.to_string()))?;
    let src = read_points(&job.from).map_err(|e| err(e.to_string()))?;
    let dst = read_points(&job.to).map_err(|e| err(e.to_string()))?;
    let (w, h) = image.size();
    let names = format!("{} → {}", job.from.display(), job.to.display());
    let points = ControlPoints::new(&src, &dst, w, h, job.method.default_outside(), 3)
        .map_err(|e| err(format!("{names}: {e}")))?;
    let warp = job
        .method
        .prepare(&points)
        .map_err(|e| err(format!("{names}: {e}")))?;
    let (out, _) = warp.warp_any(&image, &WarpSettings::default());
    let bytes = encode_image(&out, &job.output).map_err(|e| err(e.to_string()))?;
    write_atomic(&job.output, &bytes).map_err(|e| err(e.to_string()))?;
    Ok(Outcome::Done)
}

/// The tally of a batch: outputs written, skipped, and the failures in manifest order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summary {
    pub done: usize,
    pub skipped: usize,
    pub failures: Vec<BatchError>,
}

impl Summary {
    /// The summary of each job's result, in any order (failures are sorted by line).
    pub fn of<'a>(results: impl IntoIterator<Item = &'a Result<Outcome, BatchError>>) -> Self {
        let mut s = Summary::default();
        for r in results {
            match r {
                Ok(Outcome::Done) => s.done += 1,
                Ok(Outcome::Skipped) => s.skipped += 1,
                Err(e) => s.failures.push(e.clone()),
            }
        }
        s.failures.sort_by_key(|e| e.line);
        s
    }

    /// The one-line tally: "3 written, 1 skipped (output exists), 2 failed".
    pub fn line(&self) -> String {
        format!(
            "{} written, {} skipped (output exists), {} failed",
            self.done,
            self.skipped,
            self.failures.len()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::{AnyImage, Image};

    #[test]
    fn csv_manifests_name_their_columns_in_a_header() {
        let base = Path::new("/d");
        let text = "# jobs\r\noutput,image,to,from,method\r\no1.png,a.jpg,b.pts,a.pts,\r\n\
                    \"out/x, y.png\",\"say \"\"hi\"\".jpg\",b.pts,a.pts,tps\r\n\
                    o3.png,a.jpg,b.pts\n\
                    o4.png,a.jpg,b.pts,a.pts,bogus\n\
                    o5.png,\"a.jpg\"x,b.pts,a.pts,\n\
                    o6.png,,b.pts,a.pts,\n";
        let jobs = parse_manifest(text, "jobs.CSV", base, Some(Path::new("/out")));
        assert_eq!(jobs.len(), 6);
        let first = jobs[0].as_ref().unwrap();
        assert_eq!(first.line, 3);
        assert_eq!(first.image, Path::new("/d/a.jpg"));
        assert_eq!(
            (first.from.as_path(), first.to.as_path()),
            (Path::new("/d/a.pts"), Path::new("/d/b.pts"))
        );
        assert_eq!(first.output, Path::new("/out/o1.png"));
        assert_eq!(first.method, Method::PiecewiseAffine);
        let second = jobs[1].as_ref().unwrap();
        assert_eq!(second.output, Path::new("/out/out/x, y.png"));
        assert_eq!(second.image, Path::new("/d/say \"hi\".jpg"));
        assert_eq!(second.method.name(), "tps");
        let message = |k: usize| jobs[k].as_ref().unwrap_err().to_string();
        assert_eq!(
            message(2),
            "jobs.CSV line 5: 3 fields; the header has 5 columns (output,image,to,from,method)"
        );
        assert!(
            message(3).starts_with("jobs.CSV line 6: method \"bogus\""),
            "{}",
            message(3)
        );
        assert_eq!(
            message(4),
            "jobs.CSV line 7: a closing quote must end its field"
        );
        assert_eq!(
            message(5),
            "jobs.CSV line 8: \"image\" must be a file name, not empty"
        );
        for (header, want) in [
            ("image,from,to", "no \"output\" column"),
            (
                "image,from,to,output,image",
                "column \"image\" appears twice",
            ),
            ("image,from,to,output,size", "unknown key \"size\""),
            ("\"image,from,to,output", "a quoted field is not closed"),
        ] {
            let jobs = parse_manifest(&format!("{header}\na,b,c,d\n"), "m.csv", base, None);
            assert_eq!(jobs.len(), 1, "{header}");
            let e = jobs[0].as_ref().unwrap_err();
            assert_eq!(e.line, 1);
            assert!(
                e.message.starts_with("header: ") && e.message.contains(want),
                "{e}"
            );
        }
        assert!(parse_manifest("# nothing\n", "m.csv", base, None).is_empty());
        // A byte-order mark before the header (a spreadsheet's "CSV UTF-8") is not a column.
        let bom = "\u{feff}image,from,to,output\na.jpg,a.pts,b.pts,o.png\n";
        assert!(parse_manifest(bom, "m.csv", base, None)[0].is_ok());
        // The same jobs in either format.
        let jsonl = r#"{"image": "a.jpg", "from": "a.pts", "to": "b.pts", "output": "o.png", "method": "mls-rigid"}"#;
        let csv = "image,from,to,output,method\na.jpg,a.pts,b.pts,o.png,mls-rigid\n";
        let a = parse_manifest(jsonl, "m.jsonl", base, None)
            .remove(0)
            .unwrap();
        let b = parse_manifest(csv, "m.csv", base, None).remove(0).unwrap();
        assert_eq!((a.line, b.line), (1, 2));
        assert_eq!(Job { line: 2, ..a }, b);
    }

    #[test]
    fn bad_lines_fail_in_place_and_jobs_run_skip_and_fail() {
        let dir = std::env::temp_dir().join(format!("morphkit-batch-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let mut img = Image::<u8>::new(32, 24, 3);
        for (i, v) in img.data.iter_mut().enumerate() {
            *v = (i * 7 % 251) as u8;
        }
        let png = encode_image(&AnyImage::U8(img), Path::new("a.png")).unwrap();
        std::fs::write(dir.join("a.png"), png).unwrap();
        std::fs::write(dir.join("a.txt"), "5 5\n20 6\n12 18\n").unwrap();
        std::fs::write(dir.join("b.txt"), "6 5\n21 7\n12 17\n").unwrap();
        std::fs::write(dir.join("two.txt"), "6 5\n21 7\n").unwrap();
        let text = [
            r#"{"image": "a.png", "from": "a.txt", "to": "b.txt", "output": "o1.png"}"#,
            "",
            r#"{"image": "a.png", "from": "a.txt", "to": "two.txt", "output": "o2.png"}"#,
            r#"{"image": "a.png", "from": "a.txt", "to": "b.txt", "output": "o3.png", "method": "bogus"}"#,
            r#"{"image": "a.png", "from": "a.txt", "to": "b.txt", "output": "o4.png", "method": "tps"}"#,
            "[1, 2]",
        ]
        .join("\n");
        let jobs = parse_manifest(&text, "m.jsonl", &dir, None);
        assert_eq!(jobs.len(), 5);
        assert!(jobs[2].as_ref().unwrap_err().message.contains("bogus"));
        assert_eq!(jobs[4].as_ref().unwrap_err().line, 6);
        let run = |j: &Result<Job, BatchError>| match j {
            Ok(j) => run_job(j, "m.jsonl"),
            Err(e) => Err(e.clone()),
        };
        let first: Vec<_> = jobs.iter().map(run).collect();
        assert_eq!(first[0], Ok(Outcome::Done));
        let e = first[1].as_ref().unwrap_err();
        assert_eq!(e.line, 3);
        assert!(
            e.message.contains("3 source points but 2 destination"),
            "{e}"
        );
        assert_eq!(first[3], Ok(Outcome::Done));
        let s = Summary::of(&first);
        assert_eq!((s.done, s.skipped, s.failures.len()), (2, 0, 3));
        assert!(read_image(&dir.join("o1.png")).is_ok());
        let again = Summary::of(&jobs.iter().map(run).collect::<Vec<_>>());
        assert_eq!((again.done, again.skipped, again.failures.len()), (0, 2, 3));
        assert_eq!(
            again.line(),
            "0 written, 2 skipped (output exists), 3 failed"
        );
        let leftovers = std::fs::read_dir(&dir)
            .unwrap()
            .filter(|e| e.as_ref().unwrap().path().extension() == Some("tmp".as_ref()))
            .count();
        assert_eq!(leftovers, 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
