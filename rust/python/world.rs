//! The core world as a Python object (threats, bounds, moving obstacles, built and validated
//! once) and the functions that build or check its parts.

use numpy::prelude::*;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use super::convert::{
    MovingRow, check_flight, check_margin, deadline_after, ends_inside, moving_from, points_from, points_to,
};
use super::errors::{guarded, to_py};
use crate::error::{PlanError, number};
use crate::field::DistanceField;
use crate::geometry::Point;
use crate::world::{Bounds, MovingObstacle, Threat};

/// Validates a polygon's vertices (K, 2) as `PolygonThreat` makes it: returns them counter-clockwise
/// without repeats, or raises naming `field`.
#[pyfunction]
pub(super) fn check_polygon<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'_, f64>,
    field: &str,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let pts = points_from(py, &vertices, field)?;
    let shape = crate::polygon::PolygonShape::new(field, &pts).map_err(|e| to_py(py, e))?;
    points_to(py, shape.vertices())
}

/// A validated world: bounds, static threats (rows `[kind, x, y, p1, p2, p3]`, kind 0 a circle with
/// radius p1, kind 1 an ellipse with semi-axes p1, p2 and angle p3) and moving obstacles.
#[pyclass(frozen, module = "uavpso_rs._core")]
pub struct World {
    pub(super) inner: crate::world::World,
}

#[pymethods]
impl World {
    #[new]
    #[pyo3(signature = (bounds, threats, moving, polygons=vec![]))]
    fn new(
        py: Python<'_>,
        bounds: (f64, f64, f64, f64),
        threats: PyReadonlyArray2<'_, f64>,
        moving: Vec<MovingRow<'_>>,
        polygons: Vec<PyReadonlyArray2<'_, f64>>,
    ) -> PyResult<Self> {
        let bounds = Bounds::new(bounds.0, bounds.1, bounds.2, bounds.3).map_err(|e| to_py(py, e))?;
        let rows = threats.as_array();
        if rows.nrows() > 0 && rows.ncols() != 6 {
            return Err(PyValueError::new_err(format!("threats: expected shape (K, 6), got {:?}", rows.shape())));
        }
        let mut list = Vec::with_capacity(rows.nrows());
        for (i, r) in rows.rows().into_iter().enumerate() {
            let threat = match r[0] {
                0.0 => Threat::circle(i, r[1], r[2], r[3]),
                1.0 => Threat::ellipse(i, r[1], r[2], r[3], r[4], r[5]),
                2.0 => match polygons.get(r[1] as usize).filter(|_| r[1] >= 0.0 && r[1].fract() == 0.0) {
                    Some(vertices) => {
                        Threat::polygon(i, &points_from(py, vertices, &format!("threats[{i}].vertices"))?)
                    }
                    None => Err(PlanError::input(format!("threats[{i}].polygon"), r[1], "names no polygon")),
                },
                k => Err(PlanError::input(
                    format!("threats[{i}].kind"),
                    k,
                    "must be 0 (circle), 1 (ellipse) or 2 (polygon)",
                )),
            };
            list.push(threat.map_err(|e| to_py(py, e))?);
        }
        let tracks = moving_from(py, &moving)?;
        Ok(Self { inner: crate::world::World::new(bounds, list, tracks) })
    }

    /// This world's bounds and static threats (shared, not validated or indexed again) with the
    /// moving obstacles `moving` instead of its own: what a re-plan adds to the static world.
    fn with_moving(&self, py: Python<'_>, moving: Vec<MovingRow<'_>>) -> PyResult<Self> {
        let tracks = moving_from(py, &moving)?;
        Ok(Self { inner: self.inner.with_moving(tracks) })
    }

    /// Smallest exact clearance of the polyline flown at `speed` from `start_time` (km, negative
    /// inside a threat or moving obstacle; `inf` in an empty world).
    fn path_clearance(
        &self,
        py: Python<'_>,
        points: PyReadonlyArray2<'_, f64>,
        start_time: f64,
        speed: f64,
    ) -> PyResult<f64> {
        let pts = points_from(py, &points, "points")?;
        check_flight(py, start_time, speed)?;
        guarded(py, || self.inner.path_clearance(&pts, start_time, speed))
    }

    /// Exact clearance of each segment from the static threats alone.
    fn segment_clearances<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let pts = points_from(py, &points, "points")?;
        let out: Vec<f64> =
            guarded(py, || pts.windows(2).map(|w| self.inner.static_clearance(&w[0], &w[1])).collect())?;
        Ok(PyArray1::from_vec(py, out))
    }

    /// Exact check of a track flown at `speed` from `start_time`: `(smallest clearance, indices of the
    /// segments closer than margin)`, or `None` when `budget_ms` ran out first.
    #[allow(clippy::type_complexity)]
    fn check_track<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'_, f64>,
        start_time: f64,
        speed: f64,
        margin: f64,
        budget_ms: Option<f64>,
    ) -> PyResult<Option<(f64, Bound<'py, PyArray1<usize>>)>> {
        let pts = points_from(py, &points, "points")?;
        check_flight(py, start_time, speed)?;
        check_margin(py, "margin", margin)?;
        let deadline = deadline_after(py, "budget_ms", budget_ms)?;
        let out = guarded(py, || self.inner.check_track(&pts, start_time, speed, margin, deadline))?;
        Ok(out.map(|(clearance, violating)| (clearance, PyArray1::from_vec(py, violating))))
    }

    /// The size of the tangent graph's problem: circles, polygons' convex vertices, and four per
    /// ellipse (its cost grows with the square; past the graph's limit the field alone guides).
    fn disc_count(&self) -> usize {
        crate::visibility::disc_count(&self.inner)
    }

    /// Whether the world has moving obstacles.
    fn has_moving(&self) -> bool {
        !self.inner.moving.is_empty()
    }

    /// Exact clearance of each segment from the moving obstacles, the UAV at `points[k]` at
    /// `times[k]` (`inf` without moving obstacles).
    fn moving_segment_clearances<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'_, f64>,
        times: numpy::PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let pts = points_from(py, &points, "points")?;
        let t = times.as_array();
        if t.len() != pts.len() {
            return Err(PyValueError::new_err(format!("times: {} values for {} points", t.len(), pts.len())));
        }
        let t = t.to_vec();
        if let Some(k) = t.iter().position(|v| !v.is_finite()) {
            return Err(to_py(py, PlanError::input(format!("times[{k}]"), number(t[k]), "must be finite")));
        }
        let out: Vec<f64> = guarded(py, || {
            (1..pts.len()).map(|k| self.inner.moving_clearance(&pts[k - 1], t[k - 1], &pts[k], t[k])).collect()
        })?;
        Ok(PyArray1::from_vec(py, out))
    }

    /// Smallest margin of the polyline's vertices inside the map (negative outside).
    fn bounds_margin(&self, py: Python<'_>, points: PyReadonlyArray2<'_, f64>) -> PyResult<f64> {
        let pts = points_from(py, &points, "points")?;
        guarded(py, || self.inner.path_bounds_margin(&pts))
    }

    /// Length of the shortest route from `start` to `goal` around the threats inflated by `inflation`
    /// (the tangent visibility graph: exact for circles, polygons and ellipses; `inf` when there is
    /// none). Map bounds are obstacles here.
    fn shortest_distance(&self, py: Python<'_>, start: (f64, f64), goal: (f64, f64), inflation: f64) -> PyResult<f64> {
        check_margin(py, "inflation", inflation)?;
        let (s, g) = ends_inside(py, &self.inner.bounds, start, goal)?;
        guarded(py, || crate::visibility::TangentGraph::build(&self.inner, inflation, s, g).start_distance())
    }

    /// The shortest route itself (`None` when there is none): straight tangent segments and arcs
    /// along the inflated threats, sampled on them at most `max_step` rad apart (tangent points
    /// included), so three consecutive samples of a circle's arc measure its radius.
    fn shortest_route<'py>(
        &self,
        py: Python<'py>,
        start: (f64, f64),
        goal: (f64, f64),
        inflation: f64,
        max_step: f64,
    ) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        check_margin(py, "inflation", inflation)?;
        if !(max_step.is_finite() && max_step > 0.0 && max_step <= 1.0) {
            return Err(to_py(py, PlanError::config("max_step", max_step, "must be in (0, 1] rad")));
        }
        let (s, g) = ends_inside(py, &self.inner.bounds, start, goal)?;
        let route = guarded(py, || {
            crate::visibility::TangentGraph::build(&self.inner, inflation, s, g).route_on_discs(max_step)
        })?;
        route.map(|r| points_to(py, &r)).transpose()
    }

    /// Values of the obstacle-aware distance-to-goal field at `points`, and the field's guide route
    /// from `start` (`None` when the goal cannot be reached).
    #[allow(clippy::type_complexity)]
    fn distance_field<'py>(
        &self,
        py: Python<'py>,
        goal: (f64, f64),
        margin: f64,
        cells: usize,
        points: PyReadonlyArray2<'_, f64>,
        start: (f64, f64),
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Option<Bound<'py, PyArray2<f64>>>)> {
        if !(2..=4096).contains(&cells) {
            return Err(to_py(py, PlanError::config("field_cells", cells, "must be between 2 and 4096")));
        }
        check_margin(py, "margin", margin)?;
        let query = points_from(py, &points, "points")?;
        let world = self.inner.clone();
        let (values, guide) = guarded(py, move || {
            let f = DistanceField::build(&world, Point::new(goal.0, goal.1), margin, cells);
            let values: Vec<f64> = query.iter().map(|p| f.value(p)).collect();
            (values, f.guide(&world, Point::new(start.0, start.1), margin))
        })?;
        let guide = guide.map(|g| points_to(py, &g)).transpose()?;
        Ok((PyArray1::from_vec(py, values), guide))
    }
}

/// Validates a moving obstacle as `MovingObstacle` makes it (naming fields `moving[0].*`), and
/// returns its centre at each of `times`: the one motion model, shared with the planner.
#[pyfunction]
pub(super) fn moving_positions<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'_, f64>,
    radius: f64,
    t0: f64,
    dt: f64,
    times: PyReadonlyArray1<'_, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let pts = points_from(py, &positions, "moving[0].positions")?;
    let obstacle = MovingObstacle::new(0, pts, radius, t0, dt).map_err(|e| to_py(py, e))?;
    let at: Vec<Point> = times.as_array().iter().map(|&t| obstacle.position_at(t)).collect();
    points_to(py, &at)
}

/// The paper's eight circular threats, rows `(x, y, r)` km: the one copy of the paper's map.
#[pyfunction]
pub(super) fn paper_threats(py: Python<'_>) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let flat: Vec<f64> = crate::scenarios::PAPER_THREATS.iter().flat_map(|&(x, y, r)| [x, y, r]).collect();
    PyArray1::from_vec(py, flat).reshape([crate::scenarios::PAPER_THREATS.len(), 3])
}

/// The benchmarks' scale family (see `scenarios::scattered_threats`) as rows `(x, y, r)`.
#[pyfunction]
pub(super) fn scattered_threats<'py>(
    py: Python<'py>,
    count: usize,
    coverage: f64,
    seed: u64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    if count > 1_000_000 {
        return Err(to_py(py, PlanError::input("count", count, "must be <= 1000000")));
    }
    let threats = crate::scenarios::scattered_threats(count, coverage, seed).map_err(|e| to_py(py, e))?;
    let rows: Vec<Vec<f64>> = threats.iter().map(|t| vec![t.center().x, t.center().y, t.bounding_radius()]).collect();
    PyArray2::from_vec2(py, &rows).map_err(|e| PyValueError::new_err(e.to_string()))
}
