//! The planner's entry points: `Problem`, one planning query validated once (the world, the ends,
//! the start time, the speed, the margin, the weights and, in 3-D, the vertical part), with its
//! methods (guidance, plan, cost, the exact track check, the same query among moving obstacles or
//! from another point); the core's settings validated once (`config::CoreConfig`); and what a plan
//! returns.

use numpy::{PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use std::sync::Arc;

use super::config::CoreConfig;
use super::convert::{MovingRow, check_margin, deadline_after, moving_from, points_from, points_to};
use super::errors::{guarded, to_py};
use super::observe::{PyObserver, every_from};
use super::termination::CancelFlag;
use super::vertical::VerticalLimits;
use super::world::World;
use crate::chain::Source;
use crate::cost::{CostWeights, Evaluator, Problem};
use crate::error::{PlanError, number};
use crate::geometry::Point;
use crate::observe::{Every, Observer};
use crate::restriction::{Side, SideRestriction};
use crate::termination::{Cancel, Status, Until};

type Weights = (f64, f64, f64, f64, f64);

/// One planning query, validated once where it is made and frozen: every plan, guidance, cost and
/// check of it reads the same values without taking them apart again.
#[pyclass(frozen, module = "uavpso_rs._core", name = "Problem")]
pub struct CoreProblem {
    inner: Arc<Problem>,
    world: Py<World>,
    vertical: Option<Py<VerticalLimits>>,
}

#[pymethods]
impl CoreProblem {
    /// `world` (static threats and any moving obstacles), the UAV at `start` at `start_time` (s)
    /// flying at `speed` (km/s) to `goal`, keeping `safety_margin` (km), costed with `weights`
    /// (length, threat, turn, danger band, penalty slope; the core's defaults when None), in 3-D
    /// with `vertical`. Raises the package's error naming the field that is unusable.
    #[new]
    #[pyo3(signature = (world, start, goal, start_time, speed, safety_margin=0.0, weights=None, vertical=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        world: Py<World>,
        start: (f64, f64),
        goal: (f64, f64),
        start_time: f64,
        speed: f64,
        safety_margin: f64,
        weights: Option<Weights>,
        vertical: Option<Py<VerticalLimits>>,
    ) -> PyResult<Self> {
        let w = weights.map_or_else(CostWeights::default, |w| CostWeights {
            length: w.0,
            threat: w.1,
            turn: w.2,
            danger_band: w.3,
            penalty_slope: w.4,
        });
        let start = Point::new(start.0, start.1);
        let goal = Point::new(goal.0, goal.1);
        let problem = Problem::new(world.get().inner.clone(), start, goal, start_time, speed, safety_margin, w)
            .map_err(|e| to_py(py, e))?;
        let problem = match &vertical {
            Some(v) => problem.with_shared_vertical(Arc::clone(&v.get().inner)).map_err(|e| to_py(py, e))?,
            None => problem,
        };
        Ok(Self { inner: Arc::new(problem), world, vertical })
    }

    #[getter]
    fn world(&self, py: Python<'_>) -> Py<World> {
        self.world.clone_ref(py)
    }

    #[getter]
    fn start(&self) -> (f64, f64) {
        (self.inner.start.x, self.inner.start.y)
    }

    #[getter]
    fn goal(&self) -> (f64, f64) {
        (self.inner.goal.x, self.inner.goal.y)
    }

    #[getter]
    fn start_time(&self) -> f64 {
        self.inner.start_time
    }

    #[getter]
    fn speed(&self) -> f64 {
        self.inner.speed
    }

    #[getter]
    fn safety_margin(&self) -> f64 {
        self.inner.safety_margin
    }

    #[getter]
    fn weights(&self) -> Weights {
        let w = &self.inner.weights;
        (w.length, w.threat, w.turn, w.danger_band, w.penalty_slope)
    }

    #[getter]
    fn vertical(&self, py: Python<'_>) -> Option<Py<VerticalLimits>> {
        self.vertical.as_ref().map(|v| v.clone_ref(py))
    }

    /// The same query in the static world plus `moving` (rows of positions (K, 2) sampled every
    /// `dt` s from `t0`, radius, `t0`, `dt`): what a re-plan searches. Nothing but the obstacles is
    /// validated again.
    fn with_moving(&self, py: Python<'_>, moving: Vec<MovingRow<'_>>) -> PyResult<Self> {
        let tracks = moving_from(py, &moving)?;
        let world = self.inner.world.with_moving(tracks);
        let problem = Problem { world: world.clone(), ..(*self.inner).clone() };
        Ok(Self {
            inner: Arc::new(problem),
            world: Py::new(py, World { inner: world })?,
            vertical: self.vertical.as_ref().map(|v| v.clone_ref(py)),
        })
    }

    /// The same query from `position` at time `t` (s): the goal, world, speed, margin and weights
    /// kept, the new start validated as the first was. A 3-D problem's start altitude is part of it,
    /// so it is refused here (a re-plan in 3-D makes its problem from the scenario).
    #[pyo3(name = "from_here")]
    fn starting_at(&self, py: Python<'_>, position: (f64, f64), t: f64) -> PyResult<Self> {
        if self.vertical.is_some() {
            return Err(to_py(
                py,
                PlanError::input(
                    "position",
                    format!("({}, {})", number(position.0), number(position.1)),
                    "a 3-D problem is re-made from its scenario, with the start's altitude",
                ),
            ));
        }
        let p = &self.inner;
        let problem = Problem::new(
            p.world.clone(),
            Point::new(position.0, position.1),
            p.goal,
            t,
            p.speed,
            p.safety_margin,
            p.weights,
        )
        .map_err(|e| to_py(py, e))?;
        Ok(Self { inner: Arc::new(problem), world: self.world.clone_ref(py), vertical: None })
    }

    /// The guidance of a plan of this problem with `config` (see `CoreGuidance`); `deadline_ms` and
    /// `cancel` stop building the fields (a plan without a finished field uses the straight-line
    /// cost-to-go). `reuse`: an earlier guidance whose distance field this one keeps where it was
    /// built among the same static threats (this problem's, shared by `from_here` and
    /// `with_moving`) for the same goal, margin, band and settings, from any start: a re-plan then
    /// builds only the tangent graphs and the guide (`CoreGuidance.reused_field`).
    #[pyo3(signature = (config, deadline_ms=None, cancel=None, reuse=None))]
    fn guidance(
        &self,
        py: Python<'_>,
        config: &CoreConfig,
        deadline_ms: Option<f64>,
        cancel: Option<PyRef<'_, CancelFlag>>,
        reuse: Option<PyRef<'_, CoreGuidance>>,
    ) -> PyResult<CoreGuidance> {
        let deadline = deadline_after(py, "deadline_ms", deadline_ms)?;
        let (problem, config) = (Arc::clone(&self.inner), config.inner);
        let stop = cancel.map(|c| c.inner.clone());
        let previous = reuse.map(|g| Arc::clone(&g.inner));
        let built = guarded(py, move || {
            let until = Until { deadline, cancel: stop.as_ref().map(Cancel::flag) };
            crate::guidance::Guidance::build_reusing(&problem, &config, until, previous.as_deref())
        })?;
        Ok(CoreGuidance { inner: Arc::new(built) })
    }

    /// Plans a path with `config`; `guidance` (from `guidance` of this problem) skips building it;
    /// `restrictions` are avoidance manoeuvres `(moving obstacle index, "left" | "right", extra km)`;
    /// `cancel` stops the search from another thread.
    #[pyo3(signature = (config, seed=None, restrictions=vec![], guidance=None, cancel=None, observer=None, observe=None))]
    #[allow(clippy::too_many_arguments)]
    fn plan<'py>(
        &self,
        py: Python<'py>,
        config: &CoreConfig,
        seed: Option<u64>,
        restrictions: Vec<(usize, String, f64)>,
        guidance: Option<PyRef<'py, CoreGuidance>>,
        cancel: Option<PyRef<'py, CancelFlag>>,
        observer: Option<Py<PyAny>>,
        observe: Option<Bound<'py, PyAny>>,
    ) -> PyResult<CoreOutcome> {
        let every = match &observe {
            Some(o) => every_from(py, o)?,
            None => Every::Nth(1),
        };
        if let Some(o) = &observer
            && !o.bind(py).is_callable()
        {
            let shown = o.bind(py).repr().map_or_else(|_| "?".into(), |r| r.to_string());
            return Err(to_py(py, PlanError::config("observer", shown, "must be callable")));
        }
        let mut watcher = observer.map(PyObserver::new);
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
        let prebuilt = guidance.map(|g| Arc::clone(&g.inner));
        let stop = cancel.map(|c| c.inner.clone());
        let (problem, config) = (Arc::clone(&self.inner), config.inner);
        let out = guarded(py, || {
            let observer = watcher.as_mut().map(|w| (w as &mut dyn Observer, every));
            crate::chain::plan_with(&problem, &config, seed, &sides, prebuilt.as_deref(), stop.as_ref(), observer)
        })?;
        if let Some(e) = watcher.and_then(|w| w.error) {
            return Err(e);
        }
        let out = out.map_err(|e| to_py(py, e))?;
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
            control_targets: out
                .profile
                .is_some()
                .then(|| PyArray1::from_vec(py, out.control_targets.clone()).unbind()),
        })
    }

    /// Cost terms of the polyline `points` flown from the start time: `(length, exposure, turn,
    /// violation, cost)`.
    fn cost(&self, py: Python<'_>, points: PyReadonlyArray2<'_, f64>) -> PyResult<(f64, f64, f64, f64, f64)> {
        let pts = points_from(py, &points, "points")?;
        let problem = &self.inner;
        guarded(py, || {
            let ev = Evaluator::new(problem, pts.len().saturating_sub(1), 0.0);
            let t = ev.terms(&pts, problem.start_time, None);
            (t.length, t.exposure, t.turn, t.violation, ev.total(&t, 0.0))
        })
    }

    /// The exact check of `track` flown from the start time at the speed, against the margin (or
    /// `margin` when given): `(clearance, violating segment indices)`, or None when `budget_ms` ran
    /// out first (see `World.check_track`).
    #[pyo3(signature = (track, budget_ms=None, margin=None))]
    fn check_track<'py>(
        &self,
        py: Python<'py>,
        track: PyReadonlyArray2<'_, f64>,
        budget_ms: Option<f64>,
        margin: Option<f64>,
    ) -> PyResult<Option<(f64, Bound<'py, PyArray1<usize>>)>> {
        let pts = points_from(py, &track, "track")?;
        let margin = margin.unwrap_or(self.inner.safety_margin);
        check_margin(py, "margin", margin)?;
        let deadline = deadline_after(py, "budget_ms", budget_ms)?;
        let p = &self.inner;
        let out = guarded(py, || p.world.check_track(&pts, p.start_time, p.speed, margin, deadline))?;
        Ok(out.map(|(clearance, violating)| (clearance, PyArray1::from_vec(py, violating))))
    }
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

    /// Whether the distance field was kept from the guidance passed as `reuse`, not built.
    #[getter]
    fn reused_field(&self) -> bool {
        self.inner.reused_field()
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
