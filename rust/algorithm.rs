//! Which PSO the planner runs: a coefficient schedule for the swarm (`swarm::Schedule`) and, for the
//! immune variant, the operator it applies to the swarm after each iteration (`immune`). The swarm
//! knows neither: this module puts them together.

use crate::error::{PlanError, Result};
use crate::immune::{ImmuneOperator, ImmuneParams};
use crate::swarm::{MAX_PARTICLES, NoOperator, Schedule, SwarmOperator};

/// Which PSO the planner runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Algorithm {
    /// Constant inertia `inertia`, c1 = c2 = `c_standard`: the paper's baseline.
    Standard,
    /// Inertia falling linearly from `w_max` to `w_min` (the paper's ref. [2]), c1 = c2 = `c_standard`.
    Linear,
    /// The paper's improved PSO: eq. 3 inertia, eq. 4 learning factors, eq. 5 chaos; each switchable.
    Improved,
    /// Linear inertia plus immune memory, vaccination and concentration-based selection (`immune`).
    Immune(ImmuneParams),
}

/// The names `parse` accepts, in one place for the binding's messages.
pub const ALGORITHM_NAMES: [&str; 4] = ["standard", "linear", "improved", "immune"];

impl Algorithm {
    /// The algorithm of a name (the immune variant with its default operators).
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "standard" => Ok(Self::Standard),
            "linear" => Ok(Self::Linear),
            "improved" => Ok(Self::Improved),
            "immune" => Ok(Self::Immune(ImmuneParams::default())),
            other => {
                Err(PlanError::config("algorithm", other, format!("must be one of {}", ALGORITHM_NAMES.join(", "))))
            }
        }
    }

    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Standard => "standard",
            Self::Linear => "linear",
            Self::Improved => "improved",
            Self::Immune(_) => "immune",
        }
    }

    /// The swarm's coefficient schedule.
    pub fn schedule(&self) -> Schedule {
        match self {
            Self::Standard => Schedule::Constant,
            Self::Linear | Self::Immune(_) => Schedule::Linear,
            Self::Improved => Schedule::Adaptive,
        }
    }

    /// A fresh operator for one block's search (the immune memory lives as long as the block).
    pub fn operator(&self) -> Box<dyn SwarmOperator> {
        match self {
            Self::Immune(params) => Box::new(ImmuneOperator::new(*params)),
            _ => Box::new(NoOperator),
        }
    }

    pub fn validate(&self) -> Result<()> {
        if let Self::Immune(p) = self {
            if p.memory > MAX_PARTICLES {
                return Err(PlanError::config("immune.memory", p.memory, format!("must be <= {MAX_PARTICLES}")));
            }
            for (name, v) in [
                ("immune.vaccination", p.vaccination),
                ("immune.new_fraction", p.new_fraction),
                ("immune.alpha", p.alpha),
            ] {
                if !(0.0..=1.0).contains(&v) {
                    return Err(PlanError::config(name, v, "must be in [0, 1]"));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        for name in ALGORITHM_NAMES {
            assert_eq!(Algorithm::parse(name).map(|a| a.as_str()).ok(), Some(name));
        }
        assert!(Algorithm::parse("genetic").is_err());
        let bad = Algorithm::Immune(ImmuneParams { alpha: 1.5, ..ImmuneParams::default() });
        assert!(bad.validate().is_err());
        assert_eq!(Algorithm::Immune(ImmuneParams::default()).schedule(), Schedule::Linear);
    }
}
