//! Stop conditions (in the spirit of OMPL's termination conditions and argmin's termination reasons)
//! and the status every result carries.

use std::time::{Duration, Instant};

/// Why a search stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Status {
    /// The cost reached `target_cost`.
    TargetCost,
    /// The best cost stopped improving for `stall_iterations` iterations.
    Stalled,
    /// `iterations` were done.
    MaxIterations,
    /// The evaluation budget ran out; the result is the best found so far.
    EvaluationBudget,
    /// The wall-clock deadline passed; the result is the best found so far.
    Deadline,
}

impl Status {
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::TargetCost => "target_cost",
            Self::Stalled => "stalled",
            Self::MaxIterations => "max_iterations",
            Self::EvaluationBudget => "evaluation_budget",
            Self::Deadline => "deadline",
        }
    }

    /// True when a budget, not the search itself, ended it.
    pub fn is_budget(&self) -> bool {
        matches!(self, Self::EvaluationBudget | Self::Deadline)
    }
}

/// Limits on one plan. Iteration and stall limits apply to each chain block; the deadline and the
/// evaluation budget apply to the whole plan and are shared out among the blocks still to search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Termination {
    pub iterations: usize,
    /// Stop a block after this many iterations without a relative improvement above `stall_tolerance`.
    pub stall_iterations: Option<usize>,
    pub stall_tolerance: f64,
    /// Stop a block once its estimate of the whole path's cost is at or below this.
    pub target_cost: Option<f64>,
    pub deadline: Option<Duration>,
    pub max_evaluations: Option<u64>,
}

impl Default for Termination {
    fn default() -> Self {
        Self {
            iterations: 50,
            stall_iterations: Some(10),
            stall_tolerance: 1e-9,
            target_cost: None,
            deadline: None,
            max_evaluations: None,
        }
    }
}

/// The share of the plan's budgets one block may spend.
#[derive(Clone, Copy, Debug)]
pub struct BlockBudget {
    pub deadline: Option<Instant>,
    pub max_evaluations: Option<u64>,
}

impl BlockBudget {
    /// Splits what is left of the plan's budgets evenly over `blocks_left` blocks.
    pub fn share(
        plan_deadline: Option<Instant>,
        evaluations_left: Option<u64>,
        blocks_left: usize,
        now: Instant,
    ) -> Self {
        let k = blocks_left.max(1) as u32;
        let deadline = plan_deadline.map(|d| now + d.saturating_duration_since(now) / k);
        let max_evaluations = evaluations_left.map(|e| e / u64::from(k));
        Self { deadline, max_evaluations }
    }

    /// Whether a budget ran out after `evaluations`; reads the clock only when there is a deadline.
    #[inline]
    pub fn expired(&self, evaluations: u64) -> Option<Status> {
        self.expired_at(Instant::now, evaluations)
    }

    /// As `expired`, with the clock given (`now` is called only when there is a deadline).
    pub fn expired_at(&self, now: impl FnOnce() -> Instant, evaluations: u64) -> Option<Status> {
        if self.deadline.is_some_and(|d| now() >= d) {
            Some(Status::Deadline)
        } else if self.max_evaluations.is_some_and(|m| evaluations >= m) {
            Some(Status::EvaluationBudget)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn budgets_are_shared_evenly() {
        let now = Instant::now();
        let b = BlockBudget::share(Some(now + Duration::from_millis(90)), Some(900), 3, now);
        assert_eq!(b.max_evaluations, Some(300));
        assert_eq!(b.deadline.map(|d| d - now), Some(Duration::from_millis(30)));
        assert_eq!(b.expired_at(|| now, 299), None);
        assert_eq!(b.expired_at(|| now, 300), Some(Status::EvaluationBudget));
        assert_eq!(b.expired_at(|| now + Duration::from_millis(31), 0), Some(Status::Deadline));
    }
}
