//! uavpso_rs: real-time UAV path planning with the improved PSO of Cheng et al. ("Real-time Path
//! Planning Strategy for UAV Based on Improved PSO"): adaptive inertia (eq. 3), adaptive learning
//! factors (eq. 4), logistic-map chaos (eq. 5) and a chain ("variable structure") search over
//! blocks of control points, against static threats and moving obstacles.
//!
//! The crate is plain Rust; the Python binding lives in `python` behind the `python` feature.

pub mod algorithm;
pub mod bspline;
pub mod chain;
pub mod chaos;
pub mod config;
pub mod cost;
pub mod encoding;
pub mod error;
pub mod field;
pub mod fillet;
pub mod geometry;
pub mod guidance;
pub mod immune;
pub mod index;
pub mod lookahead;
pub mod observe;
pub mod polygon;
pub mod restriction;
pub mod scenarios;
pub mod swarm;
pub mod termination;
pub mod terrain;
pub mod terrain_field;
#[cfg(test)]
mod testing;
pub mod vertical;
pub mod visibility;
pub mod world;

#[cfg(feature = "python")]
mod python;

pub use algorithm::Algorithm;
pub use chain::{Outcome, Source, plan, plan_guided, plan_in_frame, plan_restricted, plan_with};
pub use config::{CostToGo, Encoding, PlannerConfig};
pub use cost::{CostTerms, CostWeights, Evaluator, Problem};
pub use encoding::Frame;
pub use error::{PlanError, Result};
pub use geometry::Point;
pub use guidance::Guidance;
pub use restriction::{Side, SideRestriction};
pub use swarm::{BoundaryPolicy, PsoParams};
pub use termination::{Cancel, Status, Termination};
pub use world::{Bounds, MovingObstacle, Threat, World};
