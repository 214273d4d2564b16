//! Writing outputs: atomically (temporary file + rename, [`morphkit::atomic_write`]),
//! never over an input file, into a place checked before the work starts.
//!
//! The library keeps the temporary files being written in a registry, so that an
//! interrupted run removes them (`interrupt` calls
//! [`remove_temporaries`](morphkit::atomic_write::remove_temporaries) on SIGINT/SIGTERM).

use crate::failure::bad_input;
use anyhow::{Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The output kinds a command writes, chosen by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Json,
    Svg,
}

/// The kind of `path` by its extension, or an input error listing the accepted ones.
pub fn kind_of(path: &Path, accepted: &[Kind]) -> Result<Kind> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let kind = match ext.as_deref() {
        Some("json") => Some(Kind::Json),
        Some("svg") => Some(Kind::Svg),
        _ => None,
    };
    kind.filter(|k| accepted.contains(k)).ok_or_else(|| {
        let names: Vec<&str> = accepted
            .iter()
            .map(|k| if *k == Kind::Json { ".json" } else { ".svg" })
            .collect();
        bad_input(format!(
            "output '{}': unknown extension; expected {}",
            path.display(),
            names.join(" or ")
        ))
    })
}

/// [`check_not_input`] and [`check_writable`]: what every command checks of each output
/// file before it starts the work.
pub fn check_output(output: &Path, inputs: &[&Path]) -> Result<()> {
    check_not_input(output, inputs)?;
    check_writable(output)
}

/// Fails (an input error, exit 2) when `output` cannot be written as a file: its folder is
/// missing or is a file, the path is a folder, or the folder takes no new file (read-only,
/// `/proc`). Checked by creating and removing the temporary file the write will use.
pub fn check_writable(output: &Path) -> Result<()> {
    let shown = output.display();
    if output.is_dir() {
        return Err(bad_input(format!(
            "output '{shown}' is a folder; expected a file name"
        )));
    }
    let dir = folder_of(output);
    if !dir.is_dir() {
        let why = if dir.exists() {
            "is a file, not a folder"
        } else {
            "does not exist"
        };
        return Err(bad_input(format!(
            "output '{shown}': the folder '{}' {why}; expected an existing folder",
            dir.display()
        )));
    }
    // A name of its own (not a write's temporary), beside the output.
    let name = output
        .file_name()
        .ok_or_else(|| bad_input(format!("output '{shown}' has no file name")))?;
    let tmp = dir.join(format!(
        ".{}.{}.probe.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    probe(&tmp, output)
}

/// Fails (an input error) when files cannot be written into folder `dir`: it is a file, or
/// the folder it would be created in (its nearest existing ancestor) or the folder itself
/// takes no new file.
pub fn check_writable_folder(dir: &Path) -> Result<()> {
    let shown = dir.display();
    // Without a trailing slash: "file/" names the file "file", which stat would not find.
    let plain: PathBuf = dir.components().collect();
    let mut existing = plain.as_path();
    while !existing.exists() {
        match existing.parent() {
            Some(p) if !p.as_os_str().is_empty() => existing = p,
            _ => {
                existing = Path::new(".");
                break;
            }
        }
    }
    if !existing.is_dir() {
        return Err(bad_input(format!(
            "output folder '{shown}': '{}' is a file, not a folder",
            existing.display()
        )));
    }
    probe(
        &existing.join(format!(".morphkit-probe.{}.tmp", std::process::id())),
        dir,
    )
}

/// Creates and removes `tmp`: an input error naming `output` when that fails.
fn probe(tmp: &Path, output: &Path) -> Result<()> {
    match std::fs::File::create(tmp) {
        Ok(_) => {
            let _ = std::fs::remove_file(tmp);
            Ok(())
        }
        Err(e) => Err(bad_input(format!(
            "output '{}': cannot write in '{}': {e}",
            output.display(),
            tmp.parent().unwrap_or(Path::new(".")).display()
        ))),
    }
}

/// The folder `path` is in ("." for a bare file name).
fn folder_of(path: &Path) -> &Path {
    path.parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Fails when `output` names the same file as one of `inputs`.
pub fn check_not_input(output: &Path, inputs: &[&Path]) -> Result<()> {
    let Ok(out) = output.canonicalize() else {
        return Ok(());
    }; // does not exist yet
    for input in inputs {
        if input.canonicalize().is_ok_and(|i| i == out) {
            return Err(bad_input(format!(
                "output '{}' is the input file; choose another output name",
                output.display()
            )));
        }
    }
    Ok(())
}

/// Writes to `path` atomically through `write` (for outputs too big to hold in memory): into
/// a temporary file beside it, renamed over `path` only when `write` succeeds.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> Result<()>,
) -> Result<()> {
    write_atomic_file(path, |out| write(out))
}

/// [`write_atomic_with`] for writers that also seek (an MP4's or WebP's header is completed
/// at the end): `write` gets the buffered temporary file, opened for reading as well
/// (`get_mut` gives the file itself, for a writer that reads back and buffers itself).
pub fn write_atomic_file(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> Result<()>,
) -> Result<()> {
    morphkit::atomic_write::write_atomic_file(path, write)
}

/// Writes `bytes` to `path` atomically: into a temporary file beside it, then renamed over.
/// Readers never see a half-written file, and a failed write leaves the old file in place.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    Ok(morphkit::atomic_write::write_atomic(path, bytes)?)
}

/// Removes from `dir` the files an earlier, longer run left: the names `prefix` + k + `suffix`
/// that `name_of(k)` gives with k ≥ `count` (so they do not mix two populations or
/// sequences). Returns how many were removed.
pub fn remove_stale(
    dir: &Path,
    count: usize,
    (prefix, suffix): (&str, &str),
    name_of: impl Fn(usize) -> String,
) -> Result<usize> {
    let mut removed = 0;
    let entries =
        std::fs::read_dir(dir).with_context(|| format!("cannot list '{}'", dir.display()))?;
    for entry in entries.flatten() {
        let name = entry.file_name();
        let index = name
            .to_str()
            .and_then(|n| n.strip_prefix(prefix)?.strip_suffix(suffix))
            .filter(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()))
            .and_then(|k| k.parse::<usize>().ok());
        if index.is_some_and(|k| k >= count && name.to_str() == Some(&name_of(k))) {
            std::fs::remove_file(entry.path())
                .with_context(|| format!("cannot remove '{}'", entry.path().display()))?;
            removed += 1;
        }
    }
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("morphkit-out-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.svg");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        assert!(check_not_input(&p, &[&p]).is_err());
        assert!(check_not_input(&dir.join("b.svg"), &[&p]).is_ok());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
