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
    let pts = pairs_from(py, &polyline, "polyline")?;
    crate::error::size("radius", radius).map_err(|e| to_py(py, e))?;
    if let Some(h) = start_heading.filter(|h| !h.is_finite()) {
        return Err(to_py(py, PlanError::input("start_heading", number(h), "must be finite")));
    }
    let path = guarded(py, || crate::fillet::fillet(&pts, radius, start_heading))?;
    path.map(|p| pairs_to(py, &p)).transpose()
}

/// The radius (km) `path` (K, 2) asks at every vertex where it turns (`crate::fillet::curvature_radii`).
#[pyfunction]
pub(super) fn curvature_radii<'py>(
    py: Python<'py>,
    path: PyReadonlyArray2<'_, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let pts = pairs_from(py, &path, "path")?;
    Ok(PyArray1::from_vec(py, crate::fillet::curvature_radii(&pts)))
}

/// Samples, about `spacing_km` apart, of the clamped cubic B-spline with control polygon `control`
/// (K, 2), vertex `i` repeated `multiplicity[i]` times (`crate::bspline::clamped_cubic_track`).
#[pyfunction]
#[pyo3(signature = (control, spacing_km, multiplicity=None))]
pub(super) fn bspline_track<'py>(
    py: Python<'py>,
    control: PyReadonlyArray2<'_, f64>,
    spacing_km: f64,
    multiplicity: Option<Vec<i64>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let pts = pairs_from(py, &control, "control")?;
    let repeats = match multiplicity {
        Some(m) => Some(
            m.iter()
                .enumerate()
                .map(|(i, &k)| {
                    usize::try_from(k)
                        .map_err(|_| to_py(py, PlanError::input(format!("multiplicity[{i}]"), k, "must be >= 0")))
                })
                .collect::<PyResult<Vec<usize>>>()?,
        ),
        None => None,
    };
    let track = guarded(py, || crate::bspline::clamped_cubic_track(&pts, spacing_km, repeats.as_deref()))?
        .map_err(|e| to_py(py, e))?;
    pairs_to(py, &track)
}

/// Rows of a (K, 2) array as the `[x, y]` pairs the track code works in (checked as `points_from`).
fn pairs_from(py: Python<'_>, array: &PyReadonlyArray2<'_, f64>, field: &str) -> PyResult<Vec<[f64; 2]>> {
    Ok(points_from(py, array, field)?.iter().map(|p| [p.x, p.y]).collect())
}

/// `[x, y]` pairs as a (K, 2) array.
fn pairs_to<'py>(py: Python<'py>, pairs: &[[f64; 2]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    points_to(py, &pairs.iter().map(|q| Point::new(q[0], q[1])).collect::<Vec<_>>())
}
