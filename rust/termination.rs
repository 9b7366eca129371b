//! Stop conditions (in the spirit of OMPL's termination conditions and argmin's termination reasons)
//! and the status every result carries.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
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
    /// Cancelled from outside (`Cancel::cancel`); the result is the best found so far.
    Cancelled,
    /// Not searched: the blocks before it already fixed a path into a threat, and a feasible
    /// guide is returned in its place.
    InfeasiblePrefix,
}

impl Status {
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::TargetCost => "target_cost",
            Self::Stalled => "stalled",
            Self::MaxIterations => "max_iterations",
            Self::EvaluationBudget => "evaluation_budget",
            Self::Deadline => "deadline",
            Self::Cancelled => "cancelled",
            Self::InfeasiblePrefix => "infeasible_prefix",
        }
    }

    /// True when a budget or a cancel, not the search itself, ended it.
    pub fn is_budget(&self) -> bool {
        matches!(self, Self::EvaluationBudget | Self::Deadline | Self::Cancelled)
    }
}

/// The default stall rule: a block whose best improved by less than 0.1% an iteration for 12
/// iterations in a row stops (147 m an iteration on the paper's 147 km route). Measured in
/// docs/benchmarks.md ("Stopping a settled block"): against 1e-9 over 10 iterations it halves the
/// evaluations on every map family at the same gaps (past that point the guide-seeded swarm only
/// polishes), and the longer patience keeps the jumps to a better gap of a maze.
pub const DEFAULT_STALL_TOLERANCE: f64 = 1e-3;
pub const DEFAULT_STALL_ITERATIONS: usize = 12;

/// The paper's mode's stall rule: a block stops only when its swarm found nothing at all for 10
/// iterations (the paper runs its iterations out; this keeps its results).
pub const PAPER_STALL_TOLERANCE: f64 = 1e-9;
pub const PAPER_STALL_ITERATIONS: usize = 10;

/// Limits on one plan. Iteration and stall limits apply to each chain block; the deadline and the
/// evaluation budget apply to the whole plan and are shared out among the blocks still to search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Termination {
    pub iterations: usize,
    /// Stop a block after this many iterations in a row without a relative improvement above
    /// `stall_tolerance` (of its best cost) while its best is feasible: a block still in collision
    /// searches on.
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
            stall_iterations: Some(DEFAULT_STALL_ITERATIONS),
            stall_tolerance: DEFAULT_STALL_TOLERANCE,
            target_cost: None,
            deadline: None,
            max_evaluations: None,
        }
    }
}

/// An external stop for a running plan, shared with the thread that may set it: the search reads it
/// before every evaluation (a relaxed atomic load, no clock), so a plan stops within one
/// evaluation of it being set.
#[derive(Clone, Debug, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks every plan holding this to stop (it returns its best so far, status `Cancelled`).
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// The flag itself, for the budgets of one plan.
    pub fn flag(&self) -> &AtomicBool {
        &self.0
    }
}

/// When work that spends no evaluations (the guidance: the distance field, the tangent graph, the
/// terrain field) gives up: at a deadline or on a cancel, whichever comes first. The clock is read
/// only when there is a deadline.
#[derive(Clone, Copy, Debug, Default)]
pub struct Until<'a> {
    pub deadline: Option<Instant>,
    pub cancel: Option<&'a AtomicBool>,
}

impl Until<'_> {
    /// Work that never gives up.
    pub const NEVER: Until<'static> = Until { deadline: None, cancel: None };

    /// Whether the work should stop now.
    #[inline]
    pub fn reached(&self) -> bool {
        self.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) || self.deadline.is_some_and(|d| Instant::now() >= d)
    }
}

/// The share of the plan's budgets one block may spend, and the plan's external stop.
#[derive(Clone, Copy, Debug)]
pub struct BlockBudget<'a> {
    pub deadline: Option<Instant>,
    pub max_evaluations: Option<u64>,
    pub cancel: Option<&'a AtomicBool>,
}

impl<'a> BlockBudget<'a> {
    /// Splits what is left of the plan's budgets evenly over `blocks_left` blocks.
    pub fn share(
        plan_deadline: Option<Instant>,
        evaluations_left: Option<u64>,
        blocks_left: usize,
        now: Instant,
        cancel: Option<&'a AtomicBool>,
    ) -> Self {
        let k = blocks_left.max(1) as u32;
        let deadline = plan_deadline.map(|d| now + d.saturating_duration_since(now) / k);
        let max_evaluations = evaluations_left.map(|e| e / u64::from(k));
        Self { deadline, max_evaluations, cancel }
    }

    /// Whether a budget ran out after `evaluations`; reads the clock only when there is a deadline.
    #[inline]
    pub fn expired(&self, evaluations: u64) -> Option<Status> {
        self.expired_at(Instant::now, evaluations)
    }

    /// As `expired`, with the clock given (`now` is called only when there is a deadline).
    pub fn expired_at(&self, now: impl FnOnce() -> Instant, evaluations: u64) -> Option<Status> {
        if self.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            Some(Status::Cancelled)
        } else if self.deadline.is_some_and(|d| now() >= d) {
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
        let b = BlockBudget::share(Some(now + Duration::from_millis(90)), Some(900), 3, now, None);
        assert_eq!(b.max_evaluations, Some(300));
        assert_eq!(b.deadline.map(|d| d - now), Some(Duration::from_millis(30)));
        assert_eq!(b.expired_at(|| now, 299), None);
        assert_eq!(b.expired_at(|| now, 300), Some(Status::EvaluationBudget));
        assert_eq!(b.expired_at(|| now + Duration::from_millis(31), 0), Some(Status::Deadline));
    }

    #[test]
    fn a_cancel_stops_before_any_other_budget() {
        let now = Instant::now();
        let cancel = Cancel::new();
        let b = BlockBudget::share(Some(now + Duration::from_secs(9)), Some(900), 1, now, Some(cancel.flag()));
        assert_eq!(b.expired_at(|| now, 0), None);
        cancel.clone().cancel(); // a clone shares the flag
        assert!(cancel.is_cancelled());
        assert_eq!(b.expired_at(|| now, 0), Some(Status::Cancelled));
        assert!(Status::Cancelled.is_budget());
    }

    #[test]
    fn work_gives_up_at_its_deadline_or_on_a_cancel() {
        let cancel = Cancel::new();
        let later = Instant::now() + Duration::from_secs(60);
        assert!(!Until::NEVER.reached());
        assert!(!Until { deadline: Some(later), cancel: Some(cancel.flag()) }.reached());
        assert!(Until { deadline: Some(Instant::now()), cancel: None }.reached());
        cancel.cancel();
        assert!(Until { deadline: Some(later), cancel: Some(cancel.flag()) }.reached());
    }
}
