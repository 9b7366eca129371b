//! The planner's configuration: the algorithm and its parameters, the encoding, the cost-to-go,
//! termination, and the limits every value is checked against.

use std::time::Duration;

use crate::algorithm::Algorithm;
use crate::error::{MAX_COORDINATE, PlanError, Result};
use crate::swarm::PsoParams;
use crate::termination::{PAPER_STALL_ITERATIONS, PAPER_STALL_TOLERANCE, Termination};

/// Most control points a plan accepts (far beyond any useful path; bounds the allocations).
pub const MAX_CONTROL_POINTS: usize = 10_000;

/// Most iterations per block a plan accepts.
pub const MAX_ITERATIONS: usize = 10_000_000;

/// Longest deadline a plan accepts: a day (a longer one is a unit mistake, and `Instant + Duration`
/// must not overflow).
pub const MAX_DEADLINE: Duration = Duration::from_secs(86_400);

/// The names of the cost-to-go settings (`CostToGo::parse`), and its field's default resolution.
pub const COST_TO_GO_NAMES: [&str; 2] = ["field", "straight"];
pub const DEFAULT_FIELD_CELLS: usize = 64;

/// The names of the encodings (`Encoding::parse`), and the guide's default corridor (km).
pub const ENCODING_NAMES: [&str; 2] = ["guide", "straight"];
pub const DEFAULT_CORRIDOR_KM: f64 = 15.0;

/// How a chain block values the route beyond its last point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CostToGo {
    StraightLine,
    /// A distance field with about `cells` cells along the map's longer side.
    Field {
        cells: usize,
    },
}

impl CostToGo {
    /// The setting called `name` (`"field"`, with `cells` or the default, or `"straight"`).
    pub fn parse(name: &str, cells: Option<usize>) -> Result<Self> {
        match name {
            "field" => Ok(Self::Field { cells: cells.unwrap_or(DEFAULT_FIELD_CELLS) }),
            "straight" => Ok(Self::StraightLine),
            other => {
                Err(PlanError::config("cost_to_go", other, format!("must be one of {}", COST_TO_GO_NAMES.join(", "))))
            }
        }
    }

    /// Its name and its field's resolution (the default where it has no field).
    pub fn as_parts(&self) -> (&'static str, usize) {
        match self {
            Self::Field { cells } => ("field", *cells),
            Self::StraightLine => ("straight", DEFAULT_FIELD_CELLS),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannerConfig {
    pub algorithm: Algorithm,
    pub pso: PsoParams,
    /// n: control points between start and goal.
    pub control_points: usize,
    /// N: control points per chain block (ignored when `chain` is off).
    pub block_size: usize,
    /// Off: one block of all n points (the ablation of the chain structure).
    pub chain: bool,
    pub termination: Termination,
    pub cost_to_go: CostToGo,
    /// Put the guide's offsets and the straight route from the block's start to the goal into each
    /// block's initial swarm (and half the other particles around the guide).
    pub seed_guess: bool,
    pub encoding: Encoding,
}

/// The axis the control points are spread along.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Encoding {
    /// The paper's: the straight start-goal segment, offsets bounded by the map.
    Straight,
    /// The field's guide route (a curvilinear frame), offsets within `corridor` km of it; falls
    /// back to `Straight` when no guide is found.
    Guide { corridor: f64 },
}

impl Encoding {
    /// The encoding called `name` (`"guide"`, with `corridor` km or the default, or `"straight"`).
    pub fn parse(name: &str, corridor: Option<f64>) -> Result<Self> {
        match name {
            "guide" => Ok(Self::Guide { corridor: corridor.unwrap_or(DEFAULT_CORRIDOR_KM) }),
            "straight" => Ok(Self::Straight),
            other => Err(PlanError::config("encoding", other, format!("must be one of {}", ENCODING_NAMES.join(", ")))),
        }
    }

    /// Its name and its corridor (the default where it has none).
    pub fn as_parts(&self) -> (&'static str, f64) {
        match self {
            Self::Guide { corridor } => ("guide", *corridor),
            Self::Straight => ("straight", DEFAULT_CORRIDOR_KM),
        }
    }
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            algorithm: Algorithm::Improved,
            pso: PsoParams::default(),
            control_points: 20,
            block_size: 5,
            chain: true,
            termination: Termination::default(),
            cost_to_go: CostToGo::Field { cells: 64 },
            seed_guess: true,
            encoding: Encoding::Guide { corridor: 15.0 },
        }
    }
}

impl PlannerConfig {
    /// The paper's algorithm as written: control points on the straight start-goal axis, blocks
    /// scored by their polyline plus the straight-line distance to the goal, swarms started at
    /// random, iterations run out unless the swarm finds nothing at all (`PAPER_STALL_TOLERANCE`).
    pub fn paper() -> Self {
        let mut c = Self {
            cost_to_go: CostToGo::StraightLine,
            encoding: Encoding::Straight,
            seed_guess: false,
            ..Self::default()
        };
        c.termination.stall_tolerance = PAPER_STALL_TOLERANCE;
        c.termination.stall_iterations = Some(PAPER_STALL_ITERATIONS);
        c
    }

    pub fn validate(&self) -> Result<()> {
        self.pso.validate()?;
        self.algorithm.validate()?;
        if !(1..=MAX_CONTROL_POINTS).contains(&self.control_points) {
            return Err(PlanError::config(
                "control_points",
                self.control_points,
                format!("must be between 1 and {MAX_CONTROL_POINTS}"),
            ));
        }
        if self.termination.iterations > MAX_ITERATIONS {
            return Err(PlanError::config(
                "iterations",
                self.termination.iterations,
                format!("must be <= {MAX_ITERATIONS}"),
            ));
        }
        if let Some(d) = self.termination.deadline
            && d > MAX_DEADLINE
        {
            return Err(PlanError::config(
                "deadline_ms",
                d.as_secs_f64() * 1e3,
                format!("must be <= {} ms", MAX_DEADLINE.as_millis()),
            ));
        }
        if self.chain && (self.block_size == 0 || self.block_size > self.control_points) {
            return Err(PlanError::config(
                "block_size",
                self.block_size,
                format!("must be between 1 and control_points = {}", self.control_points),
            ));
        }
        if self.termination.iterations == 0 {
            return Err(PlanError::config("iterations", 0, "must be >= 1"));
        }
        if self.termination.stall_iterations == Some(0) {
            return Err(PlanError::config("stall_iterations", 0, "must be >= 1 (or None)"));
        }
        if !(self.termination.stall_tolerance.is_finite() && self.termination.stall_tolerance >= 0.0) {
            return Err(PlanError::config(
                "stall_tolerance",
                self.termination.stall_tolerance,
                "must be finite and >= 0",
            ));
        }
        if let Some(t) = self.termination.target_cost
            && t.is_nan()
        {
            return Err(PlanError::config("target_cost", t, "must not be NaN"));
        }
        if let CostToGo::Field { cells } = self.cost_to_go
            && !(2..=4096).contains(&cells)
        {
            return Err(PlanError::config("field_cells", cells, "must be between 2 and 4096"));
        }
        if let Encoding::Guide { corridor } = self.encoding
            && !(corridor.is_finite() && corridor > 0.0 && corridor <= MAX_COORDINATE)
        {
            return Err(PlanError::config("corridor", corridor, format!("must be > 0 and <= {MAX_COORDINATE} km")));
        }
        if self.termination.max_evaluations == Some(0) {
            return Err(PlanError::config("max_evaluations", 0, "must be >= 1 (or None)"));
        }
        Ok(())
    }

    pub(crate) fn effective_block_size(&self) -> usize {
        if self.chain { self.block_size } else { self.control_points }
    }
}
