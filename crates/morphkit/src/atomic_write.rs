//! Writing files atomically: into a temporary file beside the target
//! (`.NAME.PID.N.tmp`), flushed to disk, then renamed over the target. Readers — and a
//! re-run's "output exists, skip it" test — never see a half-written file, and a failed
//! write leaves the old file in place.
//!
//! The temporary files being written are kept in a registry, so that a front end that is
//! interrupted (Ctrl-C, SIGTERM) removes them with [`remove_temporaries`] before it exits:
//! `morphkit`'s signal handler does, for every command including `batch`.
//!
//! ```
//! use morphkit::atomic_write::write_atomic;
//! let path = std::env::temp_dir().join(format!("morphkit-doc-{}.txt", std::process::id()));
//! write_atomic(&path, b"hello").unwrap();
//! assert_eq!(std::fs::read(&path).unwrap(), b"hello");
//! std::fs::remove_file(&path).unwrap();
//! ```

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard};

/// The temporary files being written now.
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// The registry, also after a panic elsewhere (it holds plain paths).
fn temporaries() -> MutexGuard<'static, Vec<PathBuf>> {
    TEMPORARIES.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes every temporary file being written: for an interrupted run. The registry stays
/// locked while the guard lives, so no write can register (or rename) another one before
/// the caller exits.
pub fn remove_temporaries() -> MutexGuard<'static, Vec<PathBuf>> {
    let mut live = temporaries();
    for tmp in live.drain(..) {
        let _ = std::fs::remove_file(tmp);
    }
    live
}

/// A fresh temporary file name beside `path`: `.NAME.PID.N.tmp`, N counting the process's
/// writes (two threads writing one name at once do not share a temporary).
///
/// # Errors
/// When `path` has no file name (`..`, `/`).
pub fn temporary_beside(path: &Path) -> io::Result<PathBuf> {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let name = path.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("output '{}' has no file name", path.display()),
        )
    })?;
    Ok(path.with_file_name(format!(
        ".{}.{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    )))
}

/// The error `e` of writing `path`, naming it.
fn cannot_write(path: &Path, e: io::Error) -> io::Error {
    io::Error::new(e.kind(), format!("cannot write '{}': {e}", path.display()))
}

/// Writes `path` atomically through `write`, for outputs too big to hold in memory: `write`
/// gets the temporary file, buffered and opened for reading as well (an MP4 writer reads its
/// media data back; `get_mut` gives the file itself). Renamed over `path` only when `write`
/// succeeds; removed otherwise.
///
/// # Errors
/// `write`'s error, or an I/O error (converted into `E`) naming `path`.
pub fn write_atomic_file<E: From<io::Error>>(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<(), E>,
) -> Result<(), E> {
    let tmp = temporary_beside(path)?;
    // Created and registered with the registry locked: an interruption either comes before
    // (no file yet) or finds it registered.
    let opened = {
        let mut live = temporaries();
        let opened = File::options()
            .read(true)
            .write(true)
            .create(true)
            .truncate(true)
            .open(&tmp);
        if opened.is_ok() {
            live.push(tmp.clone());
        }
        opened
    };
    let result = (|| -> Result<(), E> {
        let file = opened.map_err(|e| cannot_write(path, e))?;
        let mut out = BufWriter::with_capacity(1 << 20, file);
        write(&mut out)?;
        let file = out
            .into_inner()
            .map_err(|e| cannot_write(path, e.into_error()))?;
        file.sync_all().map_err(|e| cannot_write(path, e))?;
        // Renamed with the registry locked: an interruption either removes the temporary
        // before, or finds it renamed and gone from the registry after.
        let mut live = temporaries();
        live.retain(|t| *t != tmp);
        std::fs::rename(&tmp, path).map_err(|e| cannot_write(path, e))?;
        Ok(())
    })();
    temporaries().retain(|t| *t != tmp);
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes `bytes` to `path` atomically (see the module docs).
///
/// # Errors
/// An I/O error naming `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic_file(path, |out| {
        out.write_all(bytes).map_err(|e| cannot_write(path, e))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("morphkit-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn leftovers(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".tmp"))
            .collect()
    }

    #[test]
    fn a_failed_write_keeps_the_old_file_and_leaves_no_temporary() {
        let dir = scratch("atomic");
        let path = dir.join("out.txt");
        write_atomic(&path, b"old").unwrap();
        let failed: Result<(), io::Error> = write_atomic_file(&path, |out| {
            out.write_all(b"half")?;
            Err(io::Error::other("the encoder failed"))
        });
        assert_eq!(failed.unwrap_err().to_string(), "the encoder failed");
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert!(leftovers(&dir).is_empty());
        assert!(temporaries().iter().all(|t| !t.starts_with(&dir)));
        let missing = dir.join("no/such/folder/out.txt");
        let e = write_atomic(&missing, b"x").unwrap_err();
        assert!(
            e.to_string()
                .starts_with(&format!("cannot write '{}': ", missing.display())),
            "{e}"
        );
        assert!(write_atomic(Path::new("/"), b"x").is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_write_in_progress_is_registered_until_it_ends() {
        // (Removing them is left to the CLI's signal test: draining the registry here would
        // break the other tests' writes running beside this one.)
        let dir = scratch("atomic-registry");
        let path = dir.join("big.bin");
        let names = [
            temporary_beside(&path).unwrap(),
            temporary_beside(&path).unwrap(),
        ];
        assert_ne!(names[0], names[1], "one temporary per write");
        let mine = || -> Vec<PathBuf> {
            temporaries()
                .iter()
                .filter(|t| t.starts_with(&dir))
                .cloned()
                .collect()
        };
        write_atomic_file(&path, |out| -> io::Result<()> {
            out.write_all(b"partial")?;
            out.flush()?;
            let live = mine();
            assert_eq!(live.len(), 1);
            assert!(live[0].exists() && !path.exists());
            Ok(())
        })
        .unwrap();
        assert!(mine().is_empty());
        assert_eq!(std::fs::read(&path).unwrap(), b"partial");
        assert!(leftovers(&dir).is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
