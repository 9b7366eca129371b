//! The external stop of a running plan, shared between Python threads and the core.

use pyo3::prelude::*;

use crate::termination::Cancel;

/// A cancel flag: `set()` from any thread stops every plan given it (`plan(..., cancel=)`) within
/// one evaluation; it stays set.
#[pyclass(name = "Cancel", module = "uavpso_rs._core", frozen)]
#[derive(Default)]
pub struct CancelFlag {
    pub(super) inner: Cancel,
}

#[pymethods]
impl CancelFlag {
    #[new]
    fn new() -> Self {
        Self::default()
    }

    /// Stops every plan holding this flag (each returns its best so far, status `cancelled`).
    fn set(&self) {
        self.inner.cancel();
    }

    /// Whether it was set.
    fn is_set(&self) -> bool {
        self.inner.is_cancelled()
    }

    fn __repr__(&self) -> String {
        format!("Cancel(set={})", if self.inner.is_cancelled() { "True" } else { "False" })
    }
}
