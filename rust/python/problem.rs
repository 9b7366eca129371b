//! The planner's entry points: a problem from its parts, its guidance, a plan, a path's cost,
//! and what a plan returns.

use numpy::{PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::time::Instant;

use super::config::config_from;
use super::convert::{milliseconds, points_from, points_to};
use super::errors::{guarded, to_py};
use super::termination::CancelFlag;
use super::vertical::VerticalLimits;
use super::world::World;
use crate::chain::Source;
use crate::cost::{CostWeights, Evaluator, Problem};
use crate::error::PlanError;
use crate::geometry::Point;
use crate::restriction::{Side, SideRestriction};
use crate::termination::Status;

#[allow(clippy::too_many_arguments)]
pub(super) fn problem_from(
    py: Python<'_>,
    world: &World,
    start: (f64, f64),
    goal: (f64, f64),
    start_time: f64,
    speed: f64,
    margin: f64,
    weights: (f64, f64, f64, f64, f64),
) -> PyResult<Problem> {
    let weights = CostWeights {
        length: weights.0,
        threat: weights.1,
        turn: weights.2,
        danger_band: weights.3,
        penalty_slope: weights.4,
    };
    Problem::new(
        world.inner.clone(),
        Point::new(start.0, start.1),
        Point::new(goal.0, goal.1),
        start_time,
        speed,
        margin,
        weights,
    )
    .map_err(|e| to_py(py, e))
}

/// Checks start, goal, start time and speed against a world, and in 3-D the ends' altitudes and the
/// map against `vertical` (raises the package's error if unusable).
#[pyfunction]
#[pyo3(signature = (world, start, goal, start_time, speed, vertical=None))]
pub(super) fn check_problem(
    py: Python<'_>,
    world: &World,
    start: (f64, f64),
    goal: (f64, f64),
    start_time: f64,
    speed: f64,
    vertical: Option<PyRef<'_, VerticalLimits>>,
) -> PyResult<()> {
    let w = CostWeights::default();
    let problem = problem_from(
        py,
        world,
        start,
        goal,
        start_time,
        speed,
        0.0,
        (w.length, w.threat, w.turn, w.danger_band, w.penalty_slope),
    )?;
    with_vertical(py, problem, vertical)?;
    Ok(())
}

/// The guidance (distance field and guide route) of a plan, built once for the attempts of one
/// re-plan (`plan(..., guidance=)`): it depends on the static threats, the ends, the margin, the danger
/// band and the guidance settings, never on moving obstacles.
#[pyclass(frozen, module = "uavpso_rs._core")]
pub struct CoreGuidance {
    inner: std::sync::Arc<crate::guidance::Guidance>,
}

#[pymethods]
impl CoreGuidance {
    /// Whether the distance field was finished within the deadline.
    #[getter]
    fn has_field(&self) -> bool {
        self.inner.has_field()
    }

    /// How many tangent graphs the build made: 2 under the core's disc limit, 1 where past it the
    /// field found no route and the exact graph decided, else 0.
    #[getter]
    fn tangent_graphs(&self) -> u8 {
        self.inner.tangent_graphs()
    }
}

/// Builds the guidance of a plan of this problem (see `CoreGuidance`); `deadline_ms` bounds the
/// distance field (a plan without a finished field uses the straight-line cost-to-go).
#[pyfunction]
#[pyo3(signature = (world, start, goal, start_time, speed, safety_margin, weights, config, deadline_ms=None, vertical=None))]
#[allow(clippy::too_many_arguments)]
pub(super) fn guidance(
    py: Python<'_>,
    world: &World,
    start: (f64, f64),
    goal: (f64, f64),
    start_time: f64,
    speed: f64,
    safety_margin: f64,
    weights: (f64, f64, f64, f64, f64),
    config: &Bound<'_, PyDict>,
    deadline_ms: Option<f64>,
    vertical: Option<PyRef<'_, VerticalLimits>>,
) -> PyResult<CoreGuidance> {
    let problem = problem_from(py, world, start, goal, start_time, speed, safety_margin, weights)?;
    let problem = with_vertical(py, problem, vertical)?;
    let config = config_from(py, config)?;
    let deadline = match deadline_ms {
        Some(ms) => Some(Instant::now() + milliseconds("deadline_ms", ms).map_err(|e| to_py(py, e))?),
        None => None,
    };
    let built = guarded(py, move || crate::guidance::Guidance::build(&problem, &config, deadline))?;
    Ok(CoreGuidance { inner: std::sync::Arc::new(built) })
}

/// Plans a path; returns a dict of plain values and numpy arrays (the Python layer wraps it).
/// `guidance` (from `guidance(...)` for the same problem) skips building it.
#[pyfunction]
#[pyo3(signature = (world, start, goal, start_time, speed, safety_margin, weights, config, seed=None, restrictions=vec![], guidance=None, vertical=None, cancel=None))]
#[allow(clippy::too_many_arguments)]
pub(super) fn plan<'py>(
    py: Python<'py>,
    world: &World,
    start: (f64, f64),
    goal: (f64, f64),
    start_time: f64,
    speed: f64,
    safety_margin: f64,
    weights: (f64, f64, f64, f64, f64),
    config: &Bound<'py, PyDict>,
    seed: Option<u64>,
    restrictions: Vec<(usize, String, f64)>,
    guidance: Option<PyRef<'py, CoreGuidance>>,
    vertical: Option<PyRef<'py, VerticalLimits>>,
    cancel: Option<PyRef<'py, CancelFlag>>,
) -> PyResult<CoreOutcome> {
    let problem = problem_from(py, world, start, goal, start_time, speed, safety_margin, weights)?;
    let problem = with_vertical(py, problem, vertical)?;
    let config = config_from(py, config)?;
    let mut sides = Vec::with_capacity(restrictions.len());
    for (k, (obstacle, side, extra)) in restrictions.into_iter().enumerate() {
        let side = match side.as_str() {
            "left" => Side::Left,
            "right" => Side::Right,
            other => {
                return Err(to_py(
                    py,
                    PlanError::config(format!("restrictions[{k}].side"), other, "must be left or right"),
                ));
            }
        };
        sides.push(SideRestriction { obstacle, side, extra });
    }
    let prebuilt = guidance.map(|g| std::sync::Arc::clone(&g.inner));
    let stop = cancel.map(|c| c.inner.clone());
    let out = guarded(py, move || {
        crate::chain::plan_with(&problem, &config, seed, &sides, prebuilt.as_deref(), stop.as_ref())
    })?
    .map_err(|e| to_py(py, e))?;
    Ok(CoreOutcome {
        control_points: points_to(py, &out.control_points)?.unbind(),
        offsets: PyArray1::from_vec(py, out.offsets).unbind(),
        cost: out.cost,
        length: out.terms.length,
        exposure: out.terms.exposure,
        turn: out.terms.turn,
        violation: out.terms.violation,
        min_clearance: out.min_clearance,
        bounds_margin: out.bounds_margin,
        feasible: out.feasible,
        evaluations: out.evaluations,
        iterations: out.iterations,
        elapsed_ms: out.elapsed.as_secs_f64() * 1e3,
        convergence: PyArray1::from_vec(py, out.convergence).unbind(),
        status: out.status.as_str(),
        block_status: out.block_status.iter().map(Status::as_str).collect(),
        seed: out.seed,
        source: match out.source {
            Source::Swarm => "swarm",
            Source::Guide => "guide",
            Source::GuideFallback => "guide_fallback",
        },
        guide: out.guide.as_deref().map(|g| points_to(py, g).map(Bound::unbind)).transpose()?,
        profile_points: out.profile.as_ref().map(|p| points_to(py, &p.points).map(Bound::unbind)).transpose()?,
        profile_altitudes: out.profile.as_ref().map(|p| PyArray1::from_vec(py, p.altitudes.clone()).unbind()),
        control_altitudes: out
            .profile
            .as_ref()
            .map(|p| PyArray1::from_vec(py, p.vertex_knots.iter().map(|&k| p.altitudes[k]).collect()).unbind()),
        control_targets: out.profile.is_some().then(|| PyArray1::from_vec(py, out.control_targets.clone()).unbind()),
    })
}

/// `problem` in 3-D when `vertical` is given (its ends' altitudes and the map checked against it).
pub(super) fn with_vertical(
    py: Python<'_>,
    problem: Problem,
    vertical: Option<PyRef<'_, VerticalLimits>>,
) -> PyResult<Problem> {
    match vertical {
        Some(v) => problem.with_shared_vertical(std::sync::Arc::clone(&v.inner)).map_err(|e| to_py(py, e)),
        None => Ok(problem),
    }
}

/// What the core's planner returns, typed: the control points and their cost terms, the exact
/// clearance and bounds margin of the control polygon, the effort spent, the convergence curve,
/// why the search stopped (`status`, and per block), which path came back (`source`: `swarm`,
/// `guide` or `guide_fallback`) and the guide route (None when none was found or looked for).
#[pyclass(frozen, get_all, module = "uavpso_rs._core")]
pub struct CoreOutcome {
    control_points: Py<PyArray2<f64>>,
    offsets: Py<PyArray1<f64>>,
    cost: f64,
    length: f64,
    exposure: f64,
    turn: f64,
    violation: f64,
    min_clearance: f64,
    bounds_margin: f64,
    feasible: bool,
    evaluations: u64,
    iterations: usize,
    elapsed_ms: f64,
    convergence: Py<PyArray1<f64>>,
    status: &'static str,
    block_status: Vec<&'static str>,
    seed: u64,
    source: &'static str,
    guide: Option<Py<PyArray2<f64>>>,
    /// In 3-D: the control polygon's altitude profile (knots (K, 2) and altitudes (K,) m AMSL), the
    /// altitude at each control point, and each control point's target above the ground (m).
    profile_points: Option<Py<PyArray2<f64>>>,
    profile_altitudes: Option<Py<PyArray1<f64>>>,
    control_altitudes: Option<Py<PyArray1<f64>>>,
    control_targets: Option<Py<PyArray1<f64>>>,
}

/// Cost terms of a given polyline: `(length, exposure, turn, violation, cost)`.
#[pyfunction]
#[pyo3(signature = (world, start, goal, start_time, speed, safety_margin, weights, points))]
#[allow(clippy::too_many_arguments)]
pub(super) fn path_cost(
    py: Python<'_>,
    world: &World,
    start: (f64, f64),
    goal: (f64, f64),
    start_time: f64,
    speed: f64,
    safety_margin: f64,
    weights: (f64, f64, f64, f64, f64),
    points: PyReadonlyArray2<'_, f64>,
) -> PyResult<(f64, f64, f64, f64, f64)> {
    let problem = problem_from(py, world, start, goal, start_time, speed, safety_margin, weights)?;
    let pts = points_from(py, &points, "points")?;
    guarded(py, || {
        let ev = Evaluator::new(&problem, pts.len().saturating_sub(1), 0.0);
        let t = ev.terms(&pts, start_time, None);
        (t.length, t.exposure, t.turn, t.violation, ev.total(&t, 0.0))
    })
}
