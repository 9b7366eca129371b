//! The binding of the 3-D part: the ground grid and the vertical constraints, built and validated
//! once per scenario, and their exact check and altitude profile.

use std::sync::Arc;

use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use super::convert::{points_from, points_to};
use super::errors::{guarded, to_py};
use super::world::World;
use crate::error::PlanError;
use crate::terrain::Ground;
use crate::vertical::{HeightPreference, Vertical, Volume, end_floor};

/// A validated ground grid: origin (x0, y0) km of its south-west corner, cell size (dx, dy) km, and
/// each cell's highest and lowest ground (m AMSL, rows from the south; NaN in both: unknown).
#[pyclass(frozen, module = "uavpso_rs._core")]
pub struct Terrain {
    pub(crate) inner: Arc<Ground>,
}

#[pymethods]
impl Terrain {
    #[new]
    fn new(
        py: Python<'_>,
        origin: (f64, f64),
        cell_size: (f64, f64),
        top: PyReadonlyArray2<'_, f64>,
        bottom: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Self> {
        let (t, b) = (top.as_array(), bottom.as_array());
        if t.shape() != b.shape() {
            return Err(PyValueError::new_err(format!(
                "terrain: top {:?} and bottom {:?} differ in shape",
                t.shape(),
                b.shape()
            )));
        }
        let (rows, cols) = (t.nrows(), t.ncols());
        let ground = Ground::new(
            origin.0,
            origin.1,
            cell_size.0,
            cell_size.1,
            rows,
            cols,
            t.iter().copied().collect(),
            b.iter().copied().collect(),
        )
        .map_err(|e| to_py(py, e))?;
        Ok(Self { inner: Arc::new(ground) })
    }

    /// (xmin, xmax, ymin, ymax) of the grid, km.
    fn extent(&self) -> (f64, f64, f64, f64) {
        self.inner.extent()
    }

    /// The default altitude (m) of a path's end at each point (N, 2): the highest ground of the
    /// cells it touches plus `low`, and a millimetre more on a cell's edge (see
    /// `crate::vertical::end_floor`; NaN off the grid).
    fn end_floor<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'_, f64>,
        low: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let pts = points_from(py, &points, "points")?;
        Ok(PyArray1::from_vec(py, pts.iter().map(|p| end_floor(&self.inner, p, low)).collect()))
    }

    /// The highest ground (m) over the cells holding each point (N, 2) (NaN off the grid or over
    /// unknown ground).
    fn ground_at<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let pts = points_from(py, &points, "points")?;
        Ok(PyArray1::from_vec(py, pts.iter().map(|p| self.inner.at(p).0).collect()))
    }
}

/// The vertical part of a 3-D problem (`crate::vertical::Vertical`), validated: the band, climb and
/// descent limits (degrees), the ends' altitudes, the vertical margin, the climb's weight, and the
/// bounded volumes (`volumes`: a world of their footprints; `floors`, `ceilings` one each, m AMSL,
/// -inf / inf where they have none).
#[pyclass(frozen, module = "uavpso_rs._core")]
pub struct VerticalLimits {
    pub(crate) inner: Arc<Vertical>,
}

#[pymethods]
impl VerticalLimits {
    #[new]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        terrain: &Terrain,
        agl_limits: (f64, f64),
        max_climb_deg: f64,
        max_descent_deg: f64,
        start_altitude: f64,
        goal_altitude: f64,
        vertical_margin: f64,
        climb_weight: f64,
        volumes: &World,
        floors: PyReadonlyArray1<'_, f64>,
        ceilings: PyReadonlyArray1<'_, f64>,
        preferred_agl: Option<f64>,
        height_weight: f64,
    ) -> PyResult<Self> {
        let gradient = |field: &str, deg: f64| -> PyResult<f64> {
            if !(deg > 0.0 && deg <= MAX_ANGLE_DEG) {
                return Err(to_py(
                    py,
                    PlanError::input(field, deg, format!("must be in (0, {MAX_ANGLE_DEG}] degrees")),
                ));
            }
            Ok(deg.to_radians().tan())
        };
        let (floors, ceilings) = (floors.as_array(), ceilings.as_array());
        let threats = volumes.inner.threats();
        if floors.len() != threats.len() || ceilings.len() != threats.len() {
            return Err(PyValueError::new_err(format!(
                "volumes: {} footprints, {} floors, {} ceilings",
                threats.len(),
                floors.len(),
                ceilings.len()
            )));
        }
        let vertical = Vertical {
            ground: Arc::clone(&terrain.inner),
            agl_low: agl_limits.0,
            agl_high: agl_limits.1,
            climb: gradient("max_climb_deg", max_climb_deg)?,
            descent: gradient("max_descent_deg", max_descent_deg)?,
            start_altitude,
            goal_altitude,
            vertical_margin,
            volumes: threats
                .iter()
                .zip(floors.iter().zip(ceilings.iter()))
                .map(|(t, (&floor, &ceiling))| Volume { threat: t.clone(), floor, ceiling })
                .collect(),
            climb_weight,
            preferred: preferred_agl.map(|agl| HeightPreference { agl, weight: height_weight }),
        };
        vertical.validate().map_err(|e| to_py(py, e))?;
        Ok(Self { inner: Arc::new(vertical) })
    }

    /// The exact check of `points` (N, 2) flown at `altitudes` (N,): `(band clearance m, steepest
    /// climb deg, steepest descent deg, volume clearance km beyond `margin`, first failing segment
    /// or None)`.
    fn check(
        &self,
        py: Python<'_>,
        points: PyReadonlyArray2<'_, f64>,
        altitudes: PyReadonlyArray1<'_, f64>,
        margin: f64,
    ) -> PyResult<(f64, f64, f64, f64, Option<usize>)> {
        let pts = points_from(py, &points, "points")?;
        let z = altitudes_from(py, &altitudes, pts.len())?;
        let v = Arc::clone(&self.inner);
        let c = guarded(py, move || v.check(&pts, &z, margin))?;
        Ok((c.band_clearance, c.max_climb_deg, c.max_descent_deg, c.volume_clearance, c.first_failure))
    }

    /// The altitude profile of the horizontal polyline `points` (N, 2) from `start_altitude`, to
    /// `end_altitude` when given, tracking `targets` (N,) m above the ground: `(knots (K, 2),
    /// altitudes (K,), 3-D length km, climb km, violation km)`; a violation of 0 is feasible.
    #[allow(clippy::type_complexity)]
    fn profile<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'_, f64>,
        start_altitude: f64,
        end_altitude: Option<f64>,
        targets: PyReadonlyArray1<'_, f64>,
        margin: f64,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>, f64, f64, f64)> {
        let pts = points_from(py, &points, "points")?;
        let targets = altitudes_from(py, &targets, pts.len())?;
        if !start_altitude.is_finite() || end_altitude.is_some_and(|z| !z.is_finite()) {
            return Err(to_py(py, PlanError::input("start_altitude", start_altitude, "must be finite")));
        }
        let v = Arc::clone(&self.inner);
        let p = guarded(py, move || v.profile(&pts, start_altitude, end_altitude, &targets, margin))?;
        Ok((
            points_to(py, &p.points)?,
            PyArray1::from_vec(py, p.altitudes),
            p.terms.length,
            p.terms.climb,
            p.terms.violation,
        ))
    }
}

/// Steepest climb or descent limit accepted, degrees.
const MAX_ANGLE_DEG: f64 = 89.0;

fn altitudes_from(py: Python<'_>, values: &PyReadonlyArray1<'_, f64>, count: usize) -> PyResult<Vec<f64>> {
    let v: Vec<f64> = values.as_array().iter().copied().collect();
    if v.len() != count {
        return Err(PyValueError::new_err(format!("altitudes: {} values for {count} points", v.len())));
    }
    if let Some(k) = v.iter().position(|z| !z.is_finite()) {
        return Err(to_py(py, PlanError::input(format!("altitudes[{k}]"), v[k], "must be finite")));
    }
    Ok(v)
}
