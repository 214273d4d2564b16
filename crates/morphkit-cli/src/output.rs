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

/// Writes to `path` atomically through `write` (for outputs too big to hold in memory): into
/// a temporary file beside it, renamed over `path` only when `write` succeeds.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> Result<()>,
) -> Result<()> {
    let tmp = temporary_beside(path)?;
    let result = (|| -> Result<()> {
        let file = std::fs::File::create(&tmp)
            .with_context(|| format!("cannot write '{}'", path.display()))?;
        let mut out = std::io::BufWriter::with_capacity(1 << 20, file);
        write(&mut out)?;
        let file = out
            .into_inner()
            .map_err(|e| e.into_error())
            .with_context(|| format!("cannot write '{}'", path.display()))?;
        file.sync_all()
            .and_then(|()| std::fs::rename(&tmp, path))
            .with_context(|| format!("cannot write '{}'", path.display()))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes `bytes` to `path` atomically: into a temporary file beside it, then renamed over.
/// Readers never see a half-written file, and a failed write leaves the old file in place.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, |out| {
        out.write_all(bytes)
            .with_context(|| format!("cannot write '{}'", path.display()))
    })
}

/// The temporary file name beside `path` that [`write_atomic_with`] writes first.
fn temporary_beside(path: &Path) -> Result<PathBuf> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .with_context(|| format!("output '{}' has no file name", path.display()))?;
    Ok(dir.join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    )))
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
