//! Particle swarm state and its update rules: velocity and position (paper eq. 1-2), the inertia and
//! learning-factor schedules (eq. 3-4), and the hook (`SwarmOperator`) through which a variant
//! operates on the swarm after each iteration. Which schedule and operator an algorithm uses is
//! `algorithm`'s business.

use rand::RngExt;
use rand::rngs::Xoshiro256PlusPlus;

use crate::chaos::LogisticMap;
use crate::error::{PlanError, Result};
use crate::observe::Observers;
use crate::termination::{BlockBudget, Status, Termination};

/// How inertia and learning factors change over a block's iterations.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Schedule {
    /// Constant inertia `inertia`, c1 = c2 = `c_standard`.
    Constant,
    /// Inertia falling linearly from `w_max` to `w_min`, c1 = c2 = `c_standard`.
    Linear,
    /// The paper's eq. 3 inertia, eq. 4 learning factors and eq. 5 chaos, each switchable.
    Adaptive,
}

/// An operator applied to the whole swarm after each iteration, on top of the velocity update (the
/// immune algorithm's vaccination and selection): it may evaluate, within the block's budget.
pub trait SwarmOperator {
    /// Applies the operator (the search gives the box and the budget); returns the budget's status
    /// if a budget ran out midway.
    fn after_iteration(
        &mut self,
        search: &BlockSearch<'_>,
        swarm: &mut Swarm,
        objective: &mut dyn FnMut(&[f64]) -> f64,
        rng: &mut Xoshiro256PlusPlus,
        evaluations: &mut u64,
    ) -> Option<Status>;
}

/// No operator: plain PSO.
pub struct NoOperator;

impl SwarmOperator for NoOperator {
    fn after_iteration(
        &mut self,
        _search: &BlockSearch<'_>,
        _swarm: &mut Swarm,
        _objective: &mut dyn FnMut(&[f64]) -> f64,
        _rng: &mut Xoshiro256PlusPlus,
        _evaluations: &mut u64,
    ) -> Option<Status> {
        None
    }
}

/// What happens to a particle that steps outside the search box.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BoundaryPolicy {
    /// Put it on the bound and zero that velocity component.
    Clamp,
    /// Mirror it back inside and reverse that velocity component.
    Reflect,
    /// Redraw that coordinate uniformly inside the bounds.
    Random,
}

/// The names `BoundaryPolicy::parse` accepts.
pub const BOUNDARY_NAMES: [&str; 3] = ["clamp", "reflect", "random"];

impl BoundaryPolicy {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "clamp" => Ok(Self::Clamp),
            "reflect" => Ok(Self::Reflect),
            "random" => Ok(Self::Random),
            other => Err(PlanError::config("boundary", other, format!("must be one of {}", BOUNDARY_NAMES.join(", ")))),
        }
    }

    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Clamp => "clamp",
            Self::Reflect => "reflect",
            Self::Random => "random",
        }
    }
}

/// Most particles per swarm (and chaos candidates, immune memory entries) a plan accepts.
pub const MAX_PARTICLES: usize = 100_000;

/// Swarm parameters. Defaults follow the paper where it gives values and the usual literature values
/// where it does not (time-varying acceleration coefficients 2.5 -> 0.5 and 0.5 -> 2.5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PsoParams {
    pub particles: usize,
    /// Inertia of the `standard` algorithm ("can be seen as 1" in the paper).
    pub inertia: f64,
    pub w_max: f64,
    pub w_min: f64,
    /// Eq. 3 smoothing factor.
    pub lambda: f64,
    pub c1_max: f64,
    pub c1_min: f64,
    pub c2_max: f64,
    pub c2_min: f64,
    /// Learning factors of `standard`, `linear` and of `improved` without adaptive learning.
    pub c_standard: f64,
    /// Velocity clamp as a fraction of each dimension's range.
    pub velocity_fraction: f64,
    pub boundary: BoundaryPolicy,
    /// `improved` only: eq. 3 inertia; off means the linear schedule.
    pub adaptive_inertia: bool,
    /// `improved` only: eq. 4 learning factors; off means c1 = c2 = `c_standard`.
    pub adaptive_learning: bool,
    /// `improved` only: logistic-map perturbation of the global best (see `chaos`).
    pub chaos: bool,
    pub chaos_candidates: usize,
    /// Initial chaos radius as a fraction of each dimension's range.
    pub chaos_radius: f64,
    /// Logistic map control parameter (eq. 5).
    pub mu: f64,
    /// With seeds, this fraction of the random particles starts near the first seed (the rest span
    /// the whole box), within `init_spread` of each dimension's range.
    pub local_fraction: f64,
    pub init_spread: f64,
}

impl Default for PsoParams {
    fn default() -> Self {
        Self {
            particles: 20,
            inertia: 1.0,
            w_max: 0.9,
            w_min: 0.4,
            lambda: 3.0,
            c1_max: 2.5,
            c1_min: 0.5,
            c2_max: 2.5,
            c2_min: 0.5,
            c_standard: 2.0,
            velocity_fraction: 0.2,
            boundary: BoundaryPolicy::Clamp,
            adaptive_inertia: true,
            adaptive_learning: true,
            chaos: true,
            chaos_candidates: 2,
            chaos_radius: 0.1,
            mu: 4.0,
            local_fraction: 0.5,
            init_spread: 0.05,
        }
    }
}

impl PsoParams {
    pub fn validate(&self) -> Result<()> {
        // Upper limits keep every allocation and loop of a plan bounded: an absurd count is an error,
        // not an out-of-memory abort or a hang.
        for (name, v, max) in
            [("particles", self.particles, MAX_PARTICLES), ("chaos_candidates", self.chaos_candidates, MAX_PARTICLES)]
        {
            if v > max {
                return Err(PlanError::config(name, v, format!("must be <= {max}")));
            }
        }
        if self.particles == 0 {
            return Err(PlanError::config("particles", self.particles, "must be >= 1"));
        }
        for (name, v) in [
            ("inertia", self.inertia),
            ("w_max", self.w_max),
            ("w_min", self.w_min),
            ("lambda", self.lambda),
            ("c1_max", self.c1_max),
            ("c1_min", self.c1_min),
            ("c2_max", self.c2_max),
            ("c2_min", self.c2_min),
            ("c_standard", self.c_standard),
            ("chaos_radius", self.chaos_radius),
            ("init_spread", self.init_spread),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(PlanError::config(name, v, "must be finite and >= 0"));
            }
        }
        if !(0.0..=1.0).contains(&self.local_fraction) {
            return Err(PlanError::config("local_fraction", self.local_fraction, "must be in [0, 1]"));
        }
        if self.w_min > self.w_max {
            return Err(PlanError::config("w_min", self.w_min, format!("must not exceed w_max = {}", self.w_max)));
        }
        if !(self.velocity_fraction.is_finite() && self.velocity_fraction > 0.0) {
            return Err(PlanError::config("velocity_fraction", self.velocity_fraction, "must be finite and > 0"));
        }
        if !(self.mu.is_finite() && self.mu > 0.0 && self.mu <= 4.0) {
            return Err(PlanError::config("mu", self.mu, "must be in (0, 4]"));
        }
        Ok(())
    }
}

/// Inertia at iteration `t` of `t_max` (eq. 3).
#[inline]
pub fn adaptive_inertia(w_min: f64, w_max: f64, lambda: f64, t: f64, t_max: f64) -> f64 {
    let x = if t_max > 0.0 { t / t_max } else { 1.0 };
    w_min + (w_max - w_min) * (-lambda * x * x).exp()
}

/// Inertia falling linearly from `w_max` at t = 0 to `w_min` at t_max (ref. [2]).
#[inline]
pub fn linear_inertia(w_min: f64, w_max: f64, t: f64, t_max: f64) -> f64 {
    let x = if t_max > 0.0 { t / t_max } else { 1.0 };
    w_max - (w_max - w_min) * x
}

/// Learning factors (c1, c2) at iteration `t` of `t_max` (eq. 4).
#[inline]
pub fn adaptive_learning(p: &PsoParams, t: f64, t_max: f64) -> (f64, f64) {
    let x = if t_max > 0.0 { t / t_max } else { 1.0 };
    ((p.c1_min - p.c1_max) * x + p.c1_max, (p.c2_max - p.c2_min) * x + p.c2_min)
}

/// (w, c1, c2, chaos on?) for `schedule` at iteration `t` of `t_max`.
pub fn coefficients(schedule: Schedule, p: &PsoParams, t: f64, t_max: f64) -> (f64, f64, f64, bool) {
    match schedule {
        Schedule::Constant => (p.inertia, p.c_standard, p.c_standard, false),
        Schedule::Linear => (linear_inertia(p.w_min, p.w_max, t, t_max), p.c_standard, p.c_standard, false),
        Schedule::Adaptive => {
            let w = if p.adaptive_inertia {
                adaptive_inertia(p.w_min, p.w_max, p.lambda, t, t_max)
            } else {
                linear_inertia(p.w_min, p.w_max, t, t_max)
            };
            let (c1, c2) =
                if p.adaptive_learning { adaptive_learning(p, t, t_max) } else { (p.c_standard, p.c_standard) };
            (w, c1, c2, p.chaos)
        }
    }
}

/// The swarm as plain data, particle-major: coordinate `d` of particle `i` is at `i * dim + d`.
#[derive(Clone, Debug)]
pub struct Swarm {
    pub dim: usize,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub cost: Vec<f64>,
    pub best_position: Vec<f64>,
    pub best_cost: Vec<f64>,
    pub global_position: Vec<f64>,
    pub global_cost: f64,
}

impl Swarm {
    /// After particle `i`'s position and cost changed: update its personal best and the global best.
    pub fn update_bests(&mut self, i: usize) {
        let row = i * self.dim..(i + 1) * self.dim;
        let f = self.cost[i];
        if f < self.best_cost[i] {
            self.best_cost[i] = f;
            self.best_position[row.clone()].copy_from_slice(&self.position[row.clone()]);
        }
        if f < self.global_cost {
            self.global_cost = f;
            self.global_position.copy_from_slice(&self.position[row]);
        }
    }
}

/// The result of optimising one block.
#[derive(Clone, Debug)]
pub struct BlockOutcome {
    pub best: Vec<f64>,
    pub cost: f64,
    pub iterations: usize,
    pub evaluations: u64,
    pub status: Status,
}

/// Everything a block search needs besides the objective.
pub struct BlockSearch<'a> {
    pub schedule: Schedule,
    pub params: &'a PsoParams,
    pub termination: &'a Termination,
    pub lower: &'a [f64],
    pub upper: &'a [f64],
    /// Positions placed in the initial swarm before the random ones (at most `particles`).
    pub seeds: &'a [Vec<f64>],
    pub budget: BlockBudget<'a>,
    /// Costs from here up are of infeasible positions (the evaluator's penalty floor; infinity
    /// where the objective has none): the stall tolerance of an infeasible best is relative to its
    /// cost above it.
    pub infeasible_from: f64,
}

/// The chaos step's logistic map and its candidate buffer, allocated once per block.
struct Chaos {
    map: LogisticMap,
    candidate: Vec<f64>,
}

/// What every step of one block's search reads: the box's ranges and the velocity limits.
struct SearchBox {
    range: Vec<f64>,
    vmax: Vec<f64>,
}

impl BlockSearch<'_> {
    /// Minimises `objective` over the box, applying `operator` after each iteration; tells
    /// `observers` the best cost after each iteration (one of them may stop the search: status
    /// `Cancelled`).
    pub fn run(
        &self,
        objective: &mut dyn FnMut(&[f64]) -> f64,
        rng: &mut Xoshiro256PlusPlus,
        observers: &mut Observers<'_>,
        operator: &mut dyn SwarmOperator,
    ) -> BlockOutcome {
        let range: Vec<f64> = self.lower.iter().zip(self.upper).map(|(l, u)| u - l).collect();
        let vmax: Vec<f64> = range.iter().map(|r| r * self.params.velocity_fraction).collect();
        let bx = SearchBox { range, vmax };
        let mut evaluations = 0u64;
        let (mut swarm, stopped) = self.initial_swarm(&bx, objective, rng, &mut evaluations);
        if let Some(s) = stopped {
            return BlockOutcome {
                best: swarm.global_position,
                cost: swarm.global_cost,
                iterations: 0,
                evaluations,
                status: s,
            };
        }
        let t_max = self.termination.iterations as f64;
        let mut chaos = Chaos {
            map: LogisticMap::new(swarm.dim, self.params.mu, || rng.random::<f64>()),
            candidate: vec![0.0; swarm.dim],
        };
        let mut stall = 0usize;
        let mut iterations = 0usize;
        let mut status = Status::MaxIterations;
        for t in 0..self.termination.iterations {
            if let Some(target) = self.termination.target_cost
                && swarm.global_cost <= target
            {
                status = Status::TargetCost;
                break;
            }
            let before = swarm.global_cost;
            let (w, c1, c2, use_chaos) = coefficients(self.schedule, self.params, t as f64, t_max);
            let mut stop = self.move_swarm(&mut swarm, &bx, (w, c1, c2), objective, rng, &mut evaluations);
            if stop.is_none() && use_chaos {
                let radius = self.params.chaos_radius * (1.0 - t as f64 / t_max);
                stop = self.chaos_step(&mut swarm, &bx, &mut chaos, radius, objective, rng, &mut evaluations);
            }
            if stop.is_none() {
                stop = operator.after_iteration(self, &mut swarm, objective, rng, &mut evaluations);
            }
            if let Some(s) = stop {
                status = s;
                break;
            }
            iterations = t + 1;
            if observers.iteration(iterations, swarm.global_cost, evaluations) {
                status = Status::Cancelled;
                break;
            }
            // Relative to the cost above the penalty floor when the best is infeasible: relative to
            // the floor itself a tolerance would stop a swarm still working its way out of a collision.
            let scale = if before >= self.infeasible_from { before - self.infeasible_from } else { before.abs() };
            let improved = before - swarm.global_cost > self.termination.stall_tolerance * scale.max(1.0);
            stall = if improved { 0 } else { stall + 1 };
            if self.termination.stall_iterations.is_some_and(|s| stall >= s) {
                status = Status::Stalled;
                break;
            }
        }
        if status == Status::MaxIterations
            && let Some(target) = self.termination.target_cost
            && swarm.global_cost <= target
        {
            status = Status::TargetCost;
        }
        BlockOutcome { best: swarm.global_position, cost: swarm.global_cost, iterations, evaluations, status }
    }

    /// The initial swarm: the seeds at rest, a share of the rest near the first seed, the others
    /// anywhere in the box, each scored (at least one, whatever the budget) with its bests set. The
    /// status is the budget's when it ran out before every particle was scored.
    fn initial_swarm(
        &self,
        bx: &SearchBox,
        objective: &mut dyn FnMut(&[f64]) -> f64,
        rng: &mut Xoshiro256PlusPlus,
        evaluations: &mut u64,
    ) -> (Swarm, Option<Status>) {
        let dim = self.lower.len();
        let m = self.params.particles;
        let mut swarm = Swarm {
            dim,
            position: Vec::with_capacity(m * dim),
            velocity: Vec::with_capacity(m * dim),
            cost: Vec::with_capacity(m),
            best_position: Vec::new(),
            best_cost: Vec::new(),
            global_position: vec![0.0; dim],
            global_cost: f64::INFINITY,
        };
        let clamp = |x: f64, d: usize| x.clamp(self.lower[d], self.upper[d]);
        let n_seeds = self.seeds.len().min(m);
        let n_local = ((m - n_seeds) as f64 * self.params.local_fraction).round() as usize;
        for i in 0..m {
            let mut spread = 1.0;
            if let Some(seed) = self.seeds.get(i) {
                // A seed starts at rest: it is a known good route, not a random guess.
                spread = 0.0;
                swarm.position.extend(seed.iter().enumerate().map(|(d, &x)| clamp(x, d)));
            } else if let Some(centre) = self.seeds.first().filter(|_| i < n_seeds + n_local) {
                spread = self.params.init_spread;
                swarm.position.extend(
                    (0..dim).map(|d| clamp(centre[d] + (2.0 * rng.random::<f64>() - 1.0) * spread * bx.range[d], d)),
                );
            } else {
                swarm.position.extend((0..dim).map(|d| self.lower[d] + rng.random::<f64>() * bx.range[d]));
            }
            swarm.velocity.extend((0..dim).map(|d| (2.0 * rng.random::<f64>() - 1.0) * bx.vmax[d] * spread));
        }
        let mut status = None;
        for i in 0..m {
            // Always score at least one particle, so every block has a real best.
            if i > 0
                && let Some(s) = self.budget.expired(*evaluations)
            {
                status = Some(s);
                // Unscored particles never become a best.
                swarm.cost.extend(std::iter::repeat_n(f64::INFINITY, m - i));
                break;
            }
            let f = objective(&swarm.position[i * dim..(i + 1) * dim]);
            *evaluations += 1;
            swarm.cost.push(f);
        }
        swarm.best_position = swarm.position.clone();
        swarm.best_cost = swarm.cost.clone();
        for i in 0..m {
            if swarm.cost[i] < swarm.global_cost {
                swarm.global_cost = swarm.cost[i];
                swarm.global_position.copy_from_slice(&swarm.position[i * dim..(i + 1) * dim]);
            }
        }
        (swarm, status)
    }

    /// One velocity and position update of every particle (eq. 1-2) with its new cost; the
    /// budget's status if it ran out first.
    fn move_swarm(
        &self,
        swarm: &mut Swarm,
        bx: &SearchBox,
        (w, c1, c2): (f64, f64, f64),
        objective: &mut dyn FnMut(&[f64]) -> f64,
        rng: &mut Xoshiro256PlusPlus,
        evaluations: &mut u64,
    ) -> Option<Status> {
        let dim = swarm.dim;
        for i in 0..swarm.cost.len() {
            if let Some(s) = self.budget.expired(*evaluations) {
                return Some(s);
            }
            for d in 0..dim {
                let k = i * dim + d;
                let (r1, r2) = (rng.random::<f64>(), rng.random::<f64>());
                let x = swarm.position[k];
                let mut v = w * swarm.velocity[k]
                    + c1 * r1 * (swarm.best_position[k] - x)
                    + c2 * r2 * (swarm.global_position[d] - x);
                v = v.clamp(-bx.vmax[d], bx.vmax[d]);
                let (nx, nv) = self.keep_inside(x + v, v, d, bx, rng);
                swarm.position[k] = nx;
                swarm.velocity[k] = nv;
            }
            swarm.cost[i] = objective(&swarm.position[i * dim..(i + 1) * dim]);
            *evaluations += 1;
            swarm.update_bests(i);
        }
        None
    }

    /// A coordinate that stepped outside the box, and its velocity, by the boundary policy.
    fn keep_inside(&self, nx: f64, v: f64, d: usize, bx: &SearchBox, rng: &mut Xoshiro256PlusPlus) -> (f64, f64) {
        let (lo, hi) = (self.lower[d], self.upper[d]);
        if (lo..=hi).contains(&nx) {
            return (nx, v);
        }
        match self.params.boundary {
            BoundaryPolicy::Clamp => (nx.clamp(lo, hi), 0.0),
            BoundaryPolicy::Reflect => {
                let back = if nx < lo { lo + (lo - nx) } else { hi - (nx - hi) };
                (back.clamp(lo, hi), -v)
            }
            BoundaryPolicy::Random => (lo + rng.random::<f64>() * bx.range[d], v),
        }
    }

    /// The chaos step (eq. 5): logistic-map candidates around the global best within `radius` of
    /// each range; a better one replaces the worst particle and so becomes the best.
    #[allow(clippy::too_many_arguments)]
    fn chaos_step(
        &self,
        swarm: &mut Swarm,
        bx: &SearchBox,
        chaos: &mut Chaos,
        radius: f64,
        objective: &mut dyn FnMut(&[f64]) -> f64,
        rng: &mut Xoshiro256PlusPlus,
        evaluations: &mut u64,
    ) -> Option<Status> {
        let dim = swarm.dim;
        let Chaos { map, candidate } = chaos;
        for _ in 0..self.params.chaos_candidates {
            if let Some(s) = self.budget.expired(*evaluations) {
                return Some(s);
            }
            map.step(|| rng.random::<f64>());
            for (d, slot) in candidate.iter_mut().enumerate() {
                let c = swarm.global_position[d] + radius * (2.0 * map.state[d] - 1.0) * bx.range[d];
                *slot = c.clamp(self.lower[d], self.upper[d]);
            }
            let f = objective(candidate);
            *evaluations += 1;
            if f < swarm.global_cost {
                let m = swarm.cost.len();
                let worst = (0..m).max_by(|&a, &b| swarm.cost[a].total_cmp(&swarm.cost[b])).unwrap_or(0);
                swarm.position[worst * dim..(worst + 1) * dim].copy_from_slice(candidate);
                swarm.cost[worst] = f;
                swarm.update_bests(worst);
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn params() -> PsoParams {
        PsoParams::default()
    }

    #[test]
    fn eq3_inertia_at_start_middle_end() {
        // w(0) = w_max; w(t_max/2) = w_min + (w_max - w_min) e^{-3/4}; w(t_max) = w_min + 0.5 e^{-3}.
        assert!((adaptive_inertia(0.4, 0.9, 3.0, 0.0, 100.0) - 0.9).abs() < 1e-15);
        let mid = 0.4 + 0.5 * (-0.75f64).exp();
        assert!((adaptive_inertia(0.4, 0.9, 3.0, 50.0, 100.0) - mid).abs() < 1e-15);
        assert!((adaptive_inertia(0.4, 0.9, 3.0, 100.0, 100.0) - (0.4 + 0.5 * (-3.0f64).exp())).abs() < 1e-15);
    }

    #[test]
    fn eq4_learning_factors_at_start_middle_end() {
        let p = params();
        assert_eq!(adaptive_learning(&p, 0.0, 100.0), (2.5, 0.5));
        assert_eq!(adaptive_learning(&p, 50.0, 100.0), (1.5, 1.5));
        assert_eq!(adaptive_learning(&p, 100.0, 100.0), (0.5, 2.5));
    }

    #[test]
    fn variants_pick_their_coefficients() {
        let p = params();
        assert_eq!(coefficients(Schedule::Constant, &p, 10.0, 100.0), (1.0, 2.0, 2.0, false));
        let (w, ..) = coefficients(Schedule::Linear, &p, 50.0, 100.0);
        assert!((w - 0.65).abs() < 1e-15);
        let ablated = PsoParams { adaptive_inertia: false, adaptive_learning: false, chaos: false, ..p };
        let (w, c1, c2, chaos) = coefficients(Schedule::Adaptive, &ablated, 50.0, 100.0);
        assert!((w - 0.65).abs() < 1e-15 && c1 == 2.0 && c2 == 2.0 && !chaos);
    }

    /// The sphere about (1, 1, 1, 1) in [-5, 5]^4, scaled by `scale` and lifted by `floor`.
    fn lifted_sphere(
        schedule: Schedule,
        term: Termination,
        seed: u64,
        (floor, scale): (f64, f64),
        infeasible_from: f64,
    ) -> BlockOutcome {
        let p = params();
        let (lower, upper) = (vec![-5.0; 4], vec![5.0; 4]);
        let search = BlockSearch {
            schedule,
            params: &p,
            termination: &term,
            lower: &lower,
            upper: &upper,
            seeds: &[],
            budget: BlockBudget { deadline: None, max_evaluations: None, cancel: None },
            infeasible_from,
        };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut f = |x: &[f64]| floor + scale * x.iter().map(|v| (v - 1.0) * (v - 1.0)).sum::<f64>();
        search.run(&mut f, &mut rng, &mut Observers::new(), &mut NoOperator)
    }

    fn sphere_search(schedule: Schedule, seed: u64) -> BlockOutcome {
        let term = Termination { iterations: 200, stall_iterations: None, ..Termination::default() };
        lifted_sphere(schedule, term, seed, (0.0, 1.0), f64::INFINITY)
    }

    #[test]
    fn improved_pso_finds_the_sphere_minimum_and_is_deterministic() {
        let a = sphere_search(Schedule::Adaptive, 7);
        assert!(a.cost < 1e-6, "{}", a.cost);
        assert!(a.best.iter().all(|x| (x - 1.0).abs() < 1e-3));
        let b = sphere_search(Schedule::Adaptive, 7);
        assert_eq!(a.best, b.best);
        // Initial swarm, then per iteration one update per particle plus the chaos candidates.
        let p = params();
        assert_eq!(a.evaluations as usize, p.particles + 200 * (p.particles + p.chaos_candidates));
    }

    /// A sphere lifted by a penalty floor (every position "infeasible"), searched under the default
    /// stall rule with the floor known or not.
    fn penalised_sphere(infeasible_from: f64) -> BlockOutcome {
        let term = Termination { iterations: 50, ..Termination::default() };
        lifted_sphere(Schedule::Linear, term, 3, (1e6, 1e3), infeasible_from)
    }

    #[test]
    fn an_infeasible_best_stalls_relative_to_its_cost_above_the_floor() {
        // Relative to the whole cost a step counts only above 1e-3 of 1e6 (1,000): the search stalls
        // far from the minimum. Relative to what lies above the floor it searches on until it has
        // settled there.
        let blind = penalised_sphere(f64::INFINITY);
        let aware = penalised_sphere(1e6);
        assert_eq!(blind.status, Status::Stalled);
        assert!(aware.iterations > blind.iterations, "{}", aware.iterations);
        assert!(aware.cost - 1e6 < 1e-2 * (blind.cost - 1e6), "{} against {}", aware.cost, blind.cost);
    }

    #[test]
    fn evaluation_budget_stops_the_block() {
        let p = params();
        let term = Termination::default();
        let lower = vec![-1.0; 2];
        let upper = vec![1.0; 2];
        let search = BlockSearch {
            schedule: Schedule::Adaptive,
            params: &p,
            termination: &term,
            lower: &lower,
            upper: &upper,
            seeds: &[vec![0.5, 0.5]],
            budget: BlockBudget { deadline: None, max_evaluations: Some(45), cancel: None },
            infeasible_from: f64::INFINITY,
        };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut f = |x: &[f64]| x[0] * x[0] + x[1] * x[1];
        let out = search.run(&mut f, &mut rng, &mut Observers::new(), &mut NoOperator);
        assert_eq!(out.status, Status::EvaluationBudget);
        assert_eq!(out.evaluations, 45);
    }
}
