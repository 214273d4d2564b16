//! Progress callables, called from any thread.

use super::*;

/// A Python progress callable, called from any thread (taking the GIL for the call) with the
/// number of items just done; its first exception is raised when the call returns.
pub(crate) struct Callback {
    pub(crate) callable: Option<Py<PyAny>>,
    pub(crate) error: Mutex<Option<PyErr>>,
    pub(crate) last: AtomicUsize,
}

impl Callback {
    pub(crate) fn new(callable: Option<Py<PyAny>>) -> Self {
        Callback {
            callable,
            error: Mutex::new(None),
            last: AtomicUsize::new(0),
        }
    }

    /// `n` more items done.
    pub(crate) fn add(&self, n: usize) {
        let Some(cb) = &self.callable else { return };
        Python::with_gil(|py| {
            if let Err(e) = cb.call1(py, (n,)) {
                let mut first = self.error.lock().unwrap();
                if first.is_none() {
                    *first = Some(e);
                }
            }
        });
    }

    /// For library calls that report the running total (in any order from worker threads):
    /// passes on the increase.
    pub(crate) fn total(&self, done: usize) {
        let prev = self.last.fetch_max(done, Ordering::Relaxed);
        if done > prev {
            self.add(done - prev);
        }
    }

    pub(crate) fn finish(self) -> PyResult<()> {
        match self.error.into_inner().unwrap() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}
