//! The `progress=` keyword of the long calls: the core library's progress reports
//! forwarded to a Python callable `(stage: str, done: int, total: int)`, or to tqdm bars
//! (`progress=True`, through `rangefuse._tqdm_progress`).
//!
//! The core reports from worker threads while the GIL is released; each report takes
//! the GIL only to call the callable, at most every 0.1 s per stage (plus the start and
//! the end of every stage), so that progress costs nothing measurable. An exception
//! raised by the callable stops further calls and is raised when the work returns.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use pyo3::prelude::*;
use pyo3::types::PyBool;

use crate::errors;

/// Least time between two calls within a stage.
const INTERVAL: Duration = Duration::from_millis(100);

struct Stage {
    name: String,
    total: u64,
    last: Instant,
}

/// A [`rangefuse::Progress`] that calls a Python callable.
pub struct PyProgress {
    callback: Py<PyAny>,
    stage: Mutex<Stage>,
    done: AtomicU64,
    error: Mutex<Option<PyErr>>,
}

impl PyProgress {
    /// The reporter for the `progress` argument: `None` for `None` or `False`; tqdm bars
    /// for `True`; the callable itself otherwise. Anything else is a `ParameterError`.
    pub fn from_arg(py: Python<'_>, progress: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Self>> {
        let Some(p) = progress.filter(|p| !p.is_none()) else {
            return Ok(None);
        };
        let callback = if let Ok(b) = p.cast::<PyBool>() {
            if !b.is_true() {
                return Ok(None);
            }
            py.import("rangefuse")?.getattr("_tqdm_progress")?.call0()?
        } else if p.is_callable() {
            p.clone()
        } else {
            return Err(errors::parameter_message(
                py,
                format!(
                    "parameter progress = {}: expected True, False, None or a callable (stage, done, total)",
                    p.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into())
                ),
            ));
        };
        Ok(Some(PyProgress {
            callback: callback.unbind(),
            stage: Mutex::new(Stage {
                name: String::new(),
                total: 0,
                last: Instant::now(),
            }),
            done: AtomicU64::new(0),
            error: Mutex::new(None),
        }))
    }

    fn call(&self, stage: &str, done: u64, total: u64) {
        let mut err = self.error.lock().unwrap_or_else(|e| e.into_inner());
        if err.is_some() {
            return;
        }
        Python::attach(|py| {
            if let Err(e) = self.callback.call1(py, (stage, done, total)) {
                *err = Some(e);
            }
        });
    }

    /// The exception the callable raised, if any (to raise once the work is done).
    pub fn take_error(&self) -> Option<PyErr> {
        self.error.lock().unwrap_or_else(|e| e.into_inner()).take()
    }
}

impl rangefuse::Progress for PyProgress {
    fn start(&self, stage: &str, total: u64) {
        self.done.store(0, Ordering::SeqCst);
        if let Ok(mut s) = self.stage.lock() {
            s.name = stage.to_string();
            s.total = total;
            s.last = Instant::now();
        }
        self.call(stage, 0, total);
    }

    fn advance(&self, n: u64) {
        let done = self.done.fetch_add(n, Ordering::SeqCst) + n;
        // Another thread reporting at the same moment is enough: skip, do not wait.
        let Ok(mut s) = self.stage.try_lock() else {
            return;
        };
        if s.last.elapsed() < INTERVAL || done >= s.total {
            return;
        }
        s.last = Instant::now();
        let (name, total) = (s.name.clone(), s.total);
        drop(s);
        self.call(&name, done.min(total), total);
    }

    fn finish(&self) {
        let (name, total) = match self.stage.lock() {
            Ok(s) => (s.name.clone(), s.total),
            Err(_) => return,
        };
        self.call(&name, total, total);
    }
}

/// Runs `f` with the reporter of `progress` (or none), then raises what the callable
/// raised, if anything.
pub fn with_progress<T>(
    progress: &Option<PyProgress>,
    f: impl FnOnce(&dyn rangefuse::Progress) -> T,
) -> PyResult<T> {
    match progress {
        Some(p) => {
            let v = f(p);
            match p.take_error() {
                Some(e) => Err(e),
                None => Ok(v),
            }
        }
        None => Ok(f(&rangefuse::NoProgress)),
    }
}
