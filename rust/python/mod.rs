//! The Python binding: converts numpy arrays and Python values into owned core types, runs the core
//! with the GIL released, and maps core errors to the package's exception classes. No algorithm here.
//!
//! One concept a module: `errors` (the exception classes and the panic guard), `convert` (values in
//! and out), `world`, `config`, `vertical` (terrain and the band), `termination` (the cancel flag),
//! `observe` (a Python callable watching a search), `problem` (the planning query and its entry
//! points) and `track` (the fillet to a turn radius, the B-spline track); this one only registers
//! them.

use pyo3::prelude::*;

mod config;
mod convert;
mod errors;
mod observe;
mod problem;
mod termination;
mod track;
mod vertical;
mod world;

use config::{CoreConfig, config_choices, default_config};
#[cfg(feature = "panic-probe")]
use errors::guarded;
use problem::{CoreGuidance, CoreOutcome, CoreProblem};
pub use termination::CancelFlag;
pub use vertical::{Terrain, VerticalLimits};
pub use world::World;
use world::{check_polygon, moving_positions, paper_threats, scattered_threats};

/// Panics on purpose, through the same guard as every entry point: proves the guard works. Built only
/// with the `panic-probe` feature (the test build), never in a released wheel.
#[cfg(feature = "panic-probe")]
#[pyfunction]
fn _panic_probe(py: Python<'_>) -> PyResult<()> {
    guarded(py, || panic!("deliberate panic from the probe"))
}

#[pymodule(gil_used = false)]
#[pyo3(name = "_core")]
fn core_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<World>()?;
    m.add_class::<CoreProblem>()?;
    m.add_class::<CoreConfig>()?;
    m.add_class::<observe::Observed>()?;
    m.add_class::<CoreOutcome>()?;
    m.add_class::<CoreGuidance>()?;
    m.add_class::<Terrain>()?;
    m.add_class::<VerticalLimits>()?;
    m.add_class::<CancelFlag>()?;
    m.add_function(wrap_pyfunction!(default_config, m)?)?;
    m.add_function(wrap_pyfunction!(config_choices, m)?)?;
    m.add_function(wrap_pyfunction!(moving_positions, m)?)?;
    m.add_function(wrap_pyfunction!(paper_threats, m)?)?;
    m.add_function(wrap_pyfunction!(check_polygon, m)?)?;
    m.add_function(wrap_pyfunction!(scattered_threats, m)?)?;
    m.add_function(wrap_pyfunction!(track::fillet, m)?)?;
    m.add_function(wrap_pyfunction!(track::curvature_radii, m)?)?;
    m.add_function(wrap_pyfunction!(track::bspline_track, m)?)?;
    m.add("STRAIGHT_RAD", crate::fillet::STRAIGHT_RAD)?;
    m.add("MAX_CURVE_TURN_RAD", crate::fillet::MAX_CURVE_TURN_RAD)?;
    m.add("FILLET_ARC_STEP_RAD", crate::fillet::ARC_STEP_RAD)?;
    m.add("FILLET_SPACING_KM", crate::fillet::SPACING_KM)?;
    #[cfg(feature = "panic-probe")]
    m.add_function(wrap_pyfunction!(_panic_probe, m)?)?;
    Ok(())
}
