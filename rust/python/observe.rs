//! A Python callable as an observer of a plan's search (`crate::observe`): called with an
//! `Observation`, the GIL taken back for the call; `False` stops the search, as a cancel does, and an
//! exception stops it and is raised from the plan.

use std::ops::ControlFlow;

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyString};

use super::errors::to_py;
use crate::error::PlanError;
use crate::observe::{Every, Observation, Observer};

/// What a Python observer is told: `kind` is `"init"` (a block's search begins), `"iteration"` or
/// `"final"` (it ended, with `status`); `best_cost` is the block's best estimate of the whole path's
/// cost (inf at `"init"`), `evaluations` the plan's so far.
#[pyclass(frozen, get_all, module = "uavpso_rs._core", name = "Observation")]
pub struct Observed {
    kind: &'static str,
    block: usize,
    iteration: Option<usize>,
    best_cost: f64,
    evaluations: u64,
    dimensions: Option<usize>,
    status: Option<&'static str>,
}

#[pymethods]
impl Observed {
    fn __repr__(&self) -> String {
        let quoted = |s: Option<&str>| s.map_or_else(|| "None".to_string(), |s| format!("'{s}'"));
        let iteration = self.iteration.map_or_else(|| "None".to_string(), |k| k.to_string());
        let cost = if self.best_cost.is_finite() { self.best_cost.to_string() } else { "inf".to_string() };
        format!(
            "Observation(kind='{}', block={}, iteration={iteration}, best_cost={cost}, evaluations={}, status={})",
            self.kind,
            self.block,
            self.evaluations,
            quoted(self.status)
        )
    }
}

impl From<&Observation> for Observed {
    fn from(o: &Observation) -> Self {
        let base = Self {
            kind: "",
            block: 0,
            iteration: None,
            best_cost: f64::INFINITY,
            evaluations: 0,
            dimensions: None,
            status: None,
        };
        match *o {
            Observation::Init { block, dimensions, evaluations } => {
                Self { kind: "init", block, dimensions: Some(dimensions), evaluations, ..base }
            }
            Observation::Iteration { block, iteration, best_cost, evaluations } => {
                Self { kind: "iteration", block, iteration: Some(iteration), best_cost, evaluations, ..base }
            }
            Observation::Final { block, status, best_cost, evaluations } => {
                Self { kind: "final", block, best_cost, evaluations, status: Some(status.as_str()), ..base }
            }
        }
    }
}

/// A Python callable observing a plan; the first exception it raises is kept for the plan to raise.
pub(super) struct PyObserver {
    callback: Py<PyAny>,
    pub(super) error: Option<PyErr>,
}

impl PyObserver {
    pub(super) fn new(callback: Py<PyAny>) -> Self {
        Self { callback, error: None }
    }
}

impl Observer for PyObserver {
    fn observe(&mut self, observation: &Observation) -> ControlFlow<()> {
        if self.error.is_some() {
            return ControlFlow::Break(());
        }
        Python::attach(|py| {
            let answer = Py::new(py, Observed::from(observation)).and_then(|o| self.callback.call1(py, (o,)));
            match answer {
                Ok(value) if value.bind(py).is(PyBool::new(py, false).as_any()) => ControlFlow::Break(()),
                Ok(_) => ControlFlow::Continue(()),
                Err(e) => {
                    self.error = Some(e);
                    ControlFlow::Break(())
                }
            }
        })
    }
}

/// Which iterations an observer asked for: a count n >= 1 (every n-th) or `"new_best"`.
pub(super) fn every_from(py: Python<'_>, observe: &Bound<'_, PyAny>) -> PyResult<Every> {
    if let Ok(name) = observe.cast::<PyString>() {
        return match name.to_str()? {
            "new_best" => Ok(Every::NewBest),
            other => Err(to_py(py, PlanError::config("observe", other, "must be a count >= 1 or 'new_best'"))),
        };
    }
    match observe.extract::<i64>() {
        Ok(n) if n >= 1 && !observe.is_instance_of::<PyBool>() => {
            Ok(Every::Nth(usize::try_from(n).unwrap_or(usize::MAX)))
        }
        _ => {
            let shown = observe.repr().map_or_else(|_| "?".into(), |r| r.to_string());
            Err(to_py(py, PlanError::config("observe", shown, "must be a count >= 1 or 'new_best'")))
        }
    }
}
