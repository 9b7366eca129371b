//! Observers of a plan's search, in argmin's manner: told when a block's search starts, after its
//! iterations (every one, every n-th, or those that found a new best) and when it ends. The plan's
//! convergence curve is one of them (`Convergence`); a caller may add its own (a progress display,
//! a live plot), and an observer may stop the search, as a cancel does.

use std::ops::ControlFlow;

use crate::termination::Status;

/// What an observer is told.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Observation {
    /// Block `block`'s search begins, over `dimensions` variables, the plan's evaluations so far.
    Init { block: usize, dimensions: usize, evaluations: u64 },
    /// Iteration `iteration` (from 1) of block `block` is done: the block's best estimate of the
    /// whole path's cost, and the plan's evaluations so far.
    Iteration { block: usize, iteration: usize, best_cost: f64, evaluations: u64 },
    /// Block `block`'s search ended, with `status`, at `best_cost`.
    Final { block: usize, status: Status, best_cost: f64, evaluations: u64 },
}

/// Which iterations an observer is told of (it is always told of `Init` and `Final`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Every {
    /// Every n-th iteration of a block (n >= 1; 1 is every iteration).
    Nth(usize),
    /// The iterations that lowered the block's best cost.
    NewBest,
}

/// A watcher of the search. `Break` stops the search where it is, as a cancel does (status
/// `Cancelled`); what was found so far is returned and checked like any plan.
pub trait Observer {
    fn observe(&mut self, observation: &Observation) -> ControlFlow<()>;
}

/// The best cost after every iteration of every block, in order: the plan's convergence curve.
#[derive(Clone, Debug, Default)]
pub struct Convergence(pub Vec<f64>);

impl Observer for Convergence {
    fn observe(&mut self, observation: &Observation) -> ControlFlow<()> {
        if let Observation::Iteration { best_cost, .. } = observation {
            self.0.push(*best_cost);
        }
        ControlFlow::Continue(())
    }
}

/// The observers of one plan, each with the iterations it asked for, and where the plan is: the
/// block being searched and the evaluations spent before it.
pub struct Observers<'a> {
    list: Vec<(&'a mut (dyn Observer + 'a), Every)>,
    block: usize,
    evaluations_before: u64,
    block_best: f64,
}

impl<'a> Observers<'a> {
    pub fn new() -> Self {
        Self { list: Vec::new(), block: 0, evaluations_before: 0, block_best: f64::INFINITY }
    }

    /// Adds `observer`, told of the iterations `every` selects.
    pub fn add(&mut self, observer: &'a mut (dyn Observer + 'a), every: Every) {
        self.list.push((observer, every));
    }

    /// Block `block`'s search over `dimensions` variables begins, `evaluations_before` spent so far.
    pub fn begin(&mut self, block: usize, dimensions: usize, evaluations_before: u64) {
        (self.block, self.evaluations_before, self.block_best) = (block, evaluations_before, f64::INFINITY);
        self.tell(Observation::Init { block, dimensions, evaluations: evaluations_before }, false);
    }

    /// Iteration `iteration` (from 1) of the block is done at `best_cost`, `evaluations` spent in
    /// the block; true when an observer stops the search.
    pub fn iteration(&mut self, iteration: usize, best_cost: f64, evaluations: u64) -> bool {
        let new_best = best_cost < self.block_best;
        self.block_best = self.block_best.min(best_cost);
        let evaluations = self.evaluations_before + evaluations;
        self.tell(Observation::Iteration { block: self.block, iteration, best_cost, evaluations }, new_best)
    }

    /// The block's search ended with `status` at `best_cost`, `evaluations` spent in the block.
    pub fn finish(&mut self, status: Status, best_cost: f64, evaluations: u64) {
        let evaluations = self.evaluations_before + evaluations;
        self.tell(Observation::Final { block: self.block, status, best_cost, evaluations }, false);
    }

    fn tell(&mut self, observation: Observation, new_best: bool) -> bool {
        let mut stop = false;
        for (observer, every) in &mut self.list {
            let wanted = match (observation, *every) {
                (Observation::Iteration { iteration, .. }, Every::Nth(n)) => iteration.is_multiple_of(n.max(1)),
                (Observation::Iteration { .. }, Every::NewBest) => new_best,
                _ => true,
            };
            if wanted && observer.observe(&observation).is_break() {
                stop = true;
            }
        }
        stop
    }
}

impl Default for Observers<'_> {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Log(Vec<Observation>, Option<usize>);

    impl Observer for Log {
        fn observe(&mut self, observation: &Observation) -> ControlFlow<()> {
            self.0.push(*observation);
            match (observation, self.1) {
                (Observation::Iteration { iteration, .. }, Some(at)) if *iteration == at => ControlFlow::Break(()),
                _ => ControlFlow::Continue(()),
            }
        }
    }

    #[test]
    fn each_observer_is_told_what_it_asked_for() {
        let (mut all, mut third, mut best) = (Log(vec![], None), Log(vec![], None), Log(vec![], None));
        let mut curve = Convergence::default();
        let mut observers = Observers::new();
        observers.add(&mut all, Every::Nth(1));
        observers.add(&mut third, Every::Nth(3));
        observers.add(&mut best, Every::NewBest);
        observers.add(&mut curve, Every::Nth(1));
        let costs = [5.0, 4.0, 4.0, 3.0, 3.0, 3.0];
        observers.begin(0, 5, 100);
        for (k, &c) in costs.iter().enumerate() {
            assert!(!observers.iteration(k + 1, c, 10 * (k as u64 + 1)));
        }
        observers.finish(Status::Stalled, 3.0, 65);
        drop(observers);
        assert_eq!(all.0.len(), 2 + costs.len());
        assert_eq!(all.0[1], Observation::Iteration { block: 0, iteration: 1, best_cost: 5.0, evaluations: 110 });
        assert_eq!(
            all.0.last(),
            Some(&Observation::Final { block: 0, status: Status::Stalled, best_cost: 3.0, evaluations: 165 })
        );
        let at = |log: &Log| -> Vec<usize> {
            log.0
                .iter()
                .filter_map(|o| match o {
                    Observation::Iteration { iteration, .. } => Some(*iteration),
                    _ => None,
                })
                .collect()
        };
        assert_eq!(at(&third), vec![3, 6]);
        assert_eq!(at(&best), vec![1, 2, 4]); // 5, then 4, then 3: each a new best
        assert_eq!(curve.0, costs.to_vec());
    }

    #[test]
    fn an_observer_may_stop_the_search_and_a_new_block_starts_its_best_afresh() {
        let mut stopper = Log(vec![], Some(2));
        let mut best = Log(vec![], None);
        let mut observers = Observers::new();
        observers.add(&mut stopper, Every::Nth(1));
        observers.add(&mut best, Every::NewBest);
        observers.begin(0, 2, 0);
        assert!(!observers.iteration(1, 2.0, 5));
        assert!(observers.iteration(2, 1.0, 10));
        observers.begin(1, 2, 10);
        observers.iteration(1, 9.0, 5); // higher than block 0's best, but block 1's first
        drop(observers);
        assert_eq!(best.0.len(), 5); // two inits and three new bests
    }
}
