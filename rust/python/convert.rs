//! Python values into owned core types and back: durations, flights, margins, points, moving
//! obstacles, the ends of a problem and keys of a settings dict; each error names its field.

use numpy::prelude::*;
use numpy::{PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::time::{Duration, Instant};

use super::errors::to_py;
use crate::config::MAX_DEADLINE;
use crate::error::{PlanError, coordinate, number};
use crate::geometry::Point;
use crate::world::{Bounds, MovingObstacle};

/// A time budget in milliseconds as a `Duration`: finite, >= 0 and at most `MAX_DEADLINE` (beyond,
/// the conversion itself would panic).
pub(super) fn milliseconds(field: &str, ms: f64) -> Result<Duration, PlanError> {
    let max_ms = MAX_DEADLINE.as_secs_f64() * 1e3;
    if ms.is_finite() && (0.0..=max_ms).contains(&ms) {
        Ok(Duration::from_secs_f64(ms / 1e3))
    } else {
        Err(PlanError::config(field, number(ms), format!("must be >= 0 and <= {max_ms} ms")))
    }
}

/// The instant `ms` milliseconds from now (see `milliseconds`), or None without a budget.
pub(super) fn deadline_after(py: Python<'_>, field: &str, ms: Option<f64>) -> PyResult<Option<Instant>> {
    ms.map(|ms| milliseconds(field, ms).map(|d| Instant::now() + d).map_err(|e| to_py(py, e))).transpose()
}

/// A flight's start time (finite) and speed (finite, > 0).
pub(super) fn check_flight(py: Python<'_>, start_time: f64, speed: f64) -> PyResult<()> {
    if !start_time.is_finite() {
        return Err(to_py(py, PlanError::input("start_time", number(start_time), "must be finite")));
    }
    crate::error::speed("speed", speed).map_err(|e| to_py(py, e))?;
    Ok(())
}

/// A clearance margin (see `error::margin`).
pub(super) fn check_margin(py: Python<'_>, field: &str, value: f64) -> PyResult<()> {
    crate::error::margin(field, value).map(|_| ()).map_err(|e| to_py(py, e))
}

/// Rows of a (K, 2) array as points, each coordinate finite and within range: a NaN would slip
/// through every comparison of the geometry and read as clear.
pub(super) fn points_from(py: Python<'_>, array: &PyReadonlyArray2<'_, f64>, field: &str) -> PyResult<Vec<Point>> {
    let view = array.as_array();
    if view.ncols() != 2 {
        return Err(to_py(py, PlanError::input(field, format!("shape {:?}", view.shape()), "must have shape (K, 2)")));
    }
    let mut out = Vec::with_capacity(view.nrows());
    for (k, r) in view.rows().into_iter().enumerate() {
        for (d, v) in [r[0], r[1]].into_iter().enumerate() {
            // The field name is built only for a bad value: formatting it for every coordinate was
            // most of the cost of checking a smoothed track.
            if !(v.is_finite() && v.abs() <= crate::error::MAX_COORDINATE) {
                coordinate(&format!("{field}[{k}][{d}]"), v).map_err(|e| to_py(py, e))?;
            }
        }
        out.push(Point::new(r[0], r[1]));
    }
    Ok(out)
}

pub(super) fn points_to<'py>(py: Python<'py>, points: &[Point]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = points.iter().flat_map(|p| [p.x, p.y]).collect();
    PyArray1::from_vec(py, flat).reshape([points.len(), 2])
}

/// A moving obstacle as it crosses the boundary: positions (K, 2), radius, t0, dt.
pub(super) type MovingRow<'py> = (PyReadonlyArray2<'py, f64>, f64, f64, f64);

pub(super) fn moving_from(py: Python<'_>, moving: &[MovingRow<'_>]) -> PyResult<Vec<MovingObstacle>> {
    let mut tracks = Vec::with_capacity(moving.len());
    for (i, (positions, radius, t0, dt)) in moving.iter().enumerate() {
        let pts = points_from(py, positions, &format!("moving[{i}].positions"))?;
        tracks.push(MovingObstacle::new(i, pts, *radius, *t0, *dt).map_err(|e| to_py(py, e))?);
    }
    Ok(tracks)
}

/// Start and goal as points, refused (naming which) when outside the map.
pub(super) fn ends_inside(
    py: Python<'_>,
    bounds: &Bounds,
    start: (f64, f64),
    goal: (f64, f64),
) -> PyResult<(Point, Point)> {
    let (s, g) = (Point::new(start.0, start.1), Point::new(goal.0, goal.1));
    for (name, p) in [("start", s), ("goal", g)] {
        if !bounds.contains(&p) {
            return Err(to_py(
                py,
                PlanError::input(name, format!("({}, {})", p.x, p.y), "lies outside the map bounds"),
            ));
        }
    }
    Ok((s, g))
}

pub(super) fn get<'py, T: for<'a> FromPyObject<'a, 'py>>(dict: &Bound<'py, PyDict>, key: &str) -> PyResult<Option<T>> {
    match dict.get_item(key)? {
        Some(v) if !v.is_none() => v.extract::<T>().map(Some).map_err(|_| {
            let shown = v.repr().map_or_else(|_| "?".into(), |r| r.to_string());
            to_py(dict.py(), PlanError::config(key, shown, "has the wrong type or is out of range"))
        }),
        _ => Ok(None),
    }
}
