//! How long operations report progress: a callback the caller passes, called with the number
//! of items (points, vertices, frames) just finished, from any worker thread, so that the
//! calls add up to the total. A front end maps it to its progress bar (the CLI to
//! indicatif, a binding to a Python callback); [`silent`] ignores it.
//!
//! ```
//! use std::sync::atomic::{AtomicUsize, Ordering};
//! let done = AtomicUsize::new(0);
//! let report: &morphkit::progress::Progress = &|n| {
//!     done.fetch_add(n, Ordering::Relaxed);
//! };
//! report(3);
//! report(2);
//! assert_eq!(done.load(Ordering::Relaxed), 5);
//! morphkit::progress::silent(7);
//! ```

/// A progress callback: `progress(n)` says that `n` more items are done.
pub type Progress<'a> = dyn Fn(usize) + Sync + 'a;

/// The callback for callers that do not show progress.
pub fn silent(_done: usize) {}
