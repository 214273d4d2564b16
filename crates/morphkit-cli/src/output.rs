//! Writing outputs: atomically (temporary file + rename), never over an input file.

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

/// Writes `bytes` to `path` atomically: into a temporary file beside it, then renamed over.
/// Readers never see a half-written file, and a failed write leaves the old file in place.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .with_context(|| format!("output '{}' has no file name", path.display()))?;
    let tmp: PathBuf = dir.join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.with_context(|| format!("cannot write '{}'", path.display()))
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
