//! Running core code from Python: GIL released, Ctrl-C honoured, panics contained.

use crate::errors;
use ewfc_core::Error;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

/// How often a long computation re-takes the GIL to look for a pending signal.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Runs `work` with the GIL released. `work` receives a `should_stop` closure for the
/// core's long loops: it returns true once Python has a pending signal (Ctrl-C), and the
/// signal's exception is raised instead of the core's `Interrupted`. A panic (a bug:
/// user input is validated before it can cause one) becomes a `RuntimeError` instead of
/// unwinding into Python.
pub fn detached<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&mut dyn FnMut() -> bool) -> Result<T, Error> + Send,
) -> PyResult<T> {
    let mut pending: Option<PyErr> = None;
    let outcome = py.detach(|| {
        let mut last = Instant::now();
        let mut should_stop = || {
            if last.elapsed() < SIGNAL_POLL {
                return false;
            }
            last = Instant::now();
            match Python::attach(|py| py.check_signals()) {
                Ok(()) => false,
                Err(e) => {
                    pending = Some(e);
                    true
                }
            }
        };
        catch_unwind(AssertUnwindSafe(|| work(&mut should_stop)))
    });
    match outcome {
        Ok(Ok(value)) => Ok(value),
        Ok(Err(err)) => Err(match (pending, &err) {
            (Some(signal), Error::Interrupted { .. }) => signal,
            _ => errors::to_py(py, err),
        }),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            Err(PyRuntimeError::new_err(format!("internal error in ewfc core (please report it): {what}")))
        }
    }
}
