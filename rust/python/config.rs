//! The planner's settings across the boundary: one key table that refuses any key it does not
//! know, the defaults, names and limits from the core.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::{get, milliseconds};
use super::errors::to_py;
use crate::algorithm::Algorithm;
use crate::config::{COST_TO_GO_NAMES, CostToGo, ENCODING_NAMES, Encoding, PlannerConfig};
use crate::cost::CostWeights;
use crate::error::PlanError;
use crate::swarm::BoundaryPolicy;

/// The planner settings that cross from Python as plain values, each named once: `config_from`
/// reads them, `default_config` writes them, and any other key is refused.
macro_rules! plain_keys {
    ($m:ident) => {
        $m!(
            "particles" => pso.particles, "inertia" => pso.inertia, "w_max" => pso.w_max, "w_min" => pso.w_min,
            "lambda" => pso.lambda, "c1_max" => pso.c1_max, "c1_min" => pso.c1_min, "c2_max" => pso.c2_max,
            "c2_min" => pso.c2_min, "c_standard" => pso.c_standard, "velocity_fraction" => pso.velocity_fraction,
            "adaptive_inertia" => pso.adaptive_inertia, "adaptive_learning" => pso.adaptive_learning,
            "chaos" => pso.chaos, "chaos_candidates" => pso.chaos_candidates, "chaos_radius" => pso.chaos_radius,
            "mu" => pso.mu, "control_points" => control_points, "block_size" => block_size, "chain" => chain,
            "iterations" => termination.iterations, "stall_tolerance" => termination.stall_tolerance,
            "seed_guess" => seed_guess,
        )
    };
}

/// The settings with a representation of their own (names, optional limits, variants with data).
pub(super) const SPECIAL_KEYS: [&str; 10] = [
    "algorithm",
    "boundary",
    "stall_iterations",
    "target_cost",
    "max_evaluations",
    "deadline_ms",
    "cost_to_go",
    "field_cells",
    "encoding",
    "corridor",
];

pub(super) fn config_from(py: Python<'_>, d: &Bound<'_, PyDict>) -> PyResult<PlannerConfig> {
    let mut c = PlannerConfig::default();
    let err = |e: PlanError| to_py(py, e);
    macro_rules! names {
        ($($key:literal => $($field:ident).+),* $(,)?) => { [$($key),*] };
    }
    let plain = plain_keys!(names);
    for key in d.keys() {
        let name: String = key.extract().unwrap_or_default();
        if !plain.contains(&name.as_str()) && !SPECIAL_KEYS.contains(&name.as_str()) {
            let shown = key.repr().map_or_else(|_| "?".into(), |r| r.to_string());
            return Err(err(PlanError::config("config", shown, "is not a planner setting")));
        }
    }
    if let Some(a) = get::<String>(d, "algorithm")? {
        c.algorithm = Algorithm::parse(&a).map_err(err)?;
    }
    if let Some(b) = get::<String>(d, "boundary")? {
        c.pso.boundary = BoundaryPolicy::parse(&b).map_err(err)?;
    }
    macro_rules! set {
        ($($key:literal => $($field:ident).+),* $(,)?) => { $( if let Some(v) = get(d, $key)? { c.$($field).+ = v; } )* };
    }
    plain_keys!(set);
    // Keys that may be explicitly None mean "no limit".
    c.termination.stall_iterations = get(d, "stall_iterations")?;
    c.termination.target_cost = get(d, "target_cost")?;
    c.termination.max_evaluations = get(d, "max_evaluations")?;
    if let Some(ms) = get::<f64>(d, "deadline_ms")? {
        c.termination.deadline = Some(milliseconds("deadline_ms", ms).map_err(err)?);
    }
    let cost_to_go = get::<String>(d, "cost_to_go")?;
    c.cost_to_go = CostToGo::parse(cost_to_go.as_deref().unwrap_or("field"), get(d, "field_cells")?).map_err(err)?;
    let encoding = get::<String>(d, "encoding")?;
    c.encoding = Encoding::parse(encoding.as_deref().unwrap_or("guide"), get(d, "corridor")?).map_err(err)?;
    c.validate().map_err(err)?;
    Ok(c)
}

/// The core's planner settings, read and validated once where they are made (`PlannerConfig`
/// makes one), then handed to every plan and guidance of a `Problem` as they are.
#[pyclass(frozen, module = "uavpso_rs._core")]
pub struct CoreConfig {
    pub(super) inner: PlannerConfig,
}

#[pymethods]
impl CoreConfig {
    /// The settings of `config` (a dict of the keys `default_config` lists; any other is refused).
    #[new]
    fn new(py: Python<'_>, config: &Bound<'_, PyDict>) -> PyResult<Self> {
        Ok(Self { inner: config_from(py, config)? })
    }

    /// The same settings with the search's deadline `deadline_ms` (None: none).
    #[pyo3(signature = (deadline_ms))]
    fn with_deadline_ms(&self, py: Python<'_>, deadline_ms: Option<f64>) -> PyResult<Self> {
        let mut inner = self.inner;
        inner.termination.deadline = match deadline_ms {
            Some(ms) => Some(milliseconds("deadline_ms", ms).map_err(|e| to_py(py, e))?),
            None => None,
        };
        inner.validate().map_err(|e| to_py(py, e))?;
        Ok(Self { inner })
    }

    /// The search's deadline, ms (None: none).
    #[getter]
    fn deadline_ms(&self) -> Option<f64> {
        self.inner.termination.deadline.map(|d| d.as_secs_f64() * 1e3)
    }
}

/// The core's defaults, every setting `config_from` reads (so the Python layer keeps no copy); with
/// `paper`, those of the paper's mode (`PlannerConfig::paper`).
#[pyfunction]
#[pyo3(signature = (paper = false))]
pub(super) fn default_config(py: Python<'_>, paper: bool) -> PyResult<Bound<'_, PyDict>> {
    let c = if paper { PlannerConfig::paper() } else { PlannerConfig::default() };
    let w = CostWeights::default();
    let d = PyDict::new(py);
    macro_rules! put {
        ($($key:literal => $($field:ident).+),* $(,)?) => { $( d.set_item($key, c.$($field).+)?; )* };
    }
    plain_keys!(put);
    d.set_item("algorithm", c.algorithm.as_str())?;
    d.set_item("boundary", c.pso.boundary.as_str())?;
    d.set_item("stall_iterations", c.termination.stall_iterations)?;
    d.set_item("target_cost", c.termination.target_cost)?;
    d.set_item("max_evaluations", c.termination.max_evaluations)?;
    d.set_item("deadline_ms", c.termination.deadline.map(|t| t.as_secs_f64() * 1e3))?;
    let (cost_to_go, cells) = c.cost_to_go.as_parts();
    d.set_item("cost_to_go", cost_to_go)?;
    d.set_item("field_cells", cells)?;
    let (encoding, corridor) = c.encoding.as_parts();
    d.set_item("encoding", encoding)?;
    d.set_item("corridor", corridor)?;
    d.set_item("weight_length", w.length)?;
    d.set_item("weight_threat", w.threat)?;
    d.set_item("weight_turn", w.turn)?;
    d.set_item("danger_band", w.danger_band)?;
    d.set_item("penalty_slope", w.penalty_slope)?;
    Ok(d)
}

/// The allowed names of every enumerated setting, and the core's limits, for the Python layer.
#[pyfunction]
pub(super) fn config_choices(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("algorithm", crate::algorithm::ALGORITHM_NAMES.to_vec())?;
    d.set_item("boundary", crate::swarm::BOUNDARY_NAMES.to_vec())?;
    d.set_item("cost_to_go", COST_TO_GO_NAMES.to_vec())?;
    d.set_item("encoding", ENCODING_NAMES.to_vec())?;
    d.set_item("max_deadline_ms", crate::config::MAX_DEADLINE.as_secs_f64() * 1e3)?;
    d.set_item("max_control_points", crate::config::MAX_CONTROL_POINTS)?;
    d.set_item("max_particles", crate::swarm::MAX_PARTICLES)?;
    Ok(d)
}
