//! Tracks made flyable: the fillet of a polyline to the vehicle's turn radius, and the radius a
//! sampled track asks of its vehicle.

use numpy::{PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;

use super::convert::{points_from, points_to};
use super::errors::{guarded, to_py};
use crate::error::{PlanError, number};
use crate::geometry::Point;

/// `polyline` (K, 2) with every corner replaced by an arc of `radius` tangent to both legs
/// (`crate::fillet::fillet`); None when nothing is left to fly.
#[pyfunction]
#[pyo3(signature = (polyline, radius, start_heading=None))]
pub(super) fn fillet<'py>(
    py: Python<'py>,
    polyline: PyReadonlyArray2<'_, f64>,
    radius: f64,
    start_heading: Option<f64>,
) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
    let pts: Vec<[f64; 2]> = points_from(py, &polyline, "polyline")?.iter().map(|p| [p.x, p.y]).collect();
    crate::error::size("radius", radius).map_err(|e| to_py(py, e))?;
    if let Some(h) = start_heading.filter(|h| !h.is_finite()) {
        return Err(to_py(py, PlanError::input("start_heading", number(h), "must be finite")));
    }
    let path = guarded(py, || crate::fillet::fillet(&pts, radius, start_heading))?;
    path.map(|p| points_to(py, &p.iter().map(|q| Point::new(q[0], q[1])).collect::<Vec<_>>())).transpose()
}

/// The radius (km) `path` (K, 2) asks at every vertex where it turns (`crate::fillet::curvature_radii`).
#[pyfunction]
pub(super) fn curvature_radii<'py>(
    py: Python<'py>,
    path: PyReadonlyArray2<'_, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let pts: Vec<[f64; 2]> = points_from(py, &path, "path")?.iter().map(|p| [p.x, p.y]).collect();
    Ok(PyArray1::from_vec(py, crate::fillet::curvature_radii(&pts)))
}
