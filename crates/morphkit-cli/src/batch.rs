//! `morphkit batch`: the warp jobs of a manifest, on all cores, with one progress bar; each
//! job is written, skipped (its output exists) or fails on its own, and the failures are
//! reported together at the end.

use crate::failure::bad_input;
use crate::output::check_writable_folder;
use anyhow::Result;
use morphkit::batch::{read_manifest, run_job, Summary};
use rayon::prelude::*;
use std::path::PathBuf;

/// Run the warp jobs of a manifest (JSON lines, or CSV) on all cores.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit batch examples/data/batch.jsonl --output-dir warped
  morphkit batch examples/data/batch.jsonl --output-dir warped

The manifest has one job a line, a JSON object:
  {\"image\": \"grace_hopper.jpg\", \"from\": \"grace_hopper.pts\", \"to\": \"grace_hopper_smile.pts\", \"output\": \"smile.png\", \"method\": \"tps\"}
(method is optional: affine, the default, tps, mls-affine, mls-similarity, mls-rigid; each
method with its default outside, as `morphkit warp`). A manifest named *.csv is CSV instead:
a header naming the columns (image,from,to,output and optionally method, in any order), then
one job a row; fields may be double-quoted. Blank lines and lines starting with # are
skipped. Relative paths are relative to the manifest's folder; outputs to --output-dir
when given (created if missing).

A job whose output exists is skipped, so running the same manifest again (the second
example) does only what is left — after a failure, an interruption, or on another machine
sharing the folder; split the manifest into parts to share it out with any job runner.
Outputs are written atomically and never over a job's inputs. A job that fails (a missing
file, points that do not match, a bad line) does not stop the others: every failure is
listed on stderr as MANIFEST line N: message, and the exit code is then 2. The last line on
stdout is the tally: N written, N skipped (output exists), N failed.")]
pub struct Args {
    /// The manifest: JSON lines, one job a line (or CSV with a header, for a *.csv file).
    manifest: PathBuf,
    /// Folder for relative outputs (default: the manifest's folder).
    #[arg(long, value_name = "DIR")]
    output_dir: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<()> {
    if let Some(dir) = &args.output_dir {
        check_writable_folder(dir)?;
        std::fs::create_dir_all(dir).map_err(|e| {
            bad_input(format!(
                "--output-dir '{}': cannot create it: {e}",
                dir.display()
            ))
        })?;
    }
    let jobs = read_manifest(&args.manifest, args.output_dir.as_deref())?;
    let name = args.manifest.display().to_string();
    let bar = crate::progress::bar(jobs.len(), 2, "jobs");
    let results: Vec<_> = jobs
        .par_iter()
        .map(|job| {
            let r = match job {
                Ok(j) => run_job(j, &name),
                Err(e) => Err(e.clone()),
            };
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    let summary = Summary::of(&results);
    for f in &summary.failures {
        eprintln!("error: {f}");
    }
    say!("{}", summary.line());
    if summary.failures.is_empty() {
        Ok(())
    } else {
        Err(bad_input(format!(
            "{} of {} jobs failed (listed above)",
            summary.failures.len(),
            jobs.len()
        )))
    }
}
