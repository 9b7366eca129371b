//! The chain ("variable structure") search: the n control points are searched in consecutive blocks
//! of N, each block's swarm starting from the last point of the block before.
//!
//! A block sees only its own N points, so its cost must account for the rest of the route or it walks
//! into dead ends. A block is scored by the cost of the fixed prefix, plus its own polyline (from the
//! previous block's last point, with the turn at the junction and, for the last block, the final leg
//! to the goal), plus a cost-to-go from its last point to the goal:
//! - `CostToGo::StraightLine` (the paper, as written): the straight-line distance to the goal,
//!   ignoring threats on the way. This is what lets a block end in a pocket that is closed further on.
//! - `CostToGo::Field` (the default): the obstacle-aware distance to the goal of `field`, so a block
//!   end in a pocket is charged the detour out of it. The field's guide route also seeds each block's
//!   swarm with the offsets where the guide crosses the block's stations.
//!
//! Every block's score therefore estimates the whole path's cost, so the per-iteration best costs of
//! all blocks, concatenated, form one convergence curve.

use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;
use std::time::{Duration, Instant};

use crate::config::{Encoding, PlannerConfig};
use crate::cost::{CostTerms, Evaluator, Problem};
use crate::encoding::Frame;
use crate::error::Result;
use crate::geometry::Point;
use crate::guidance::{Guidance, offset_on_route, offset_toward};
use crate::restriction::{SideRestriction, restrict_frame};
use crate::swarm::BlockSearch;
use crate::termination::{BlockBudget, Status};
use crate::world::CorridorThreats;

/// A finished plan.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Start, the n control points, goal.
    pub control_points: Vec<Point>,
    /// Lateral offsets of the n control points in the encoding frame.
    pub offsets: Vec<f64>,
    pub cost: f64,
    pub terms: CostTerms,
    /// Smallest exact clearance from any threat or moving obstacle (km, negative inside).
    pub min_clearance: f64,
    /// Smallest margin of the path inside the map (km, negative outside).
    pub bounds_margin: f64,
    /// Inside the map and never closer than the safety margin to anything, checked exactly.
    pub feasible: bool,
    pub evaluations: u64,
    pub iterations: usize,
    pub elapsed: Duration,
    pub convergence: Vec<f64>,
    pub status: Status,
    pub block_status: Vec<Status>,
    /// The seed the run used (drawn from the system when none was given), to reproduce it.
    pub seed: u64,
    /// Where the returned path came from.
    pub source: Source,
    /// The distance field's route from start to goal (clear of the static threats by the safety
    /// margin, checked exactly), if it found one.
    pub guide: Option<Vec<Point>>,
}

/// The origin of a returned path.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Source {
    Swarm,
    /// The guide route, feasible, cost less than the swarm's feasible path.
    Guide,
    /// The swarm's path was infeasible and the guide route was not: the guide is returned.
    GuideFallback,
}

/// Plans a path for `problem`: builds the field and guide, picks the frame, searches, and returns the
/// guide instead when the swarm's path is infeasible (and the guide is not) or costs more.
pub fn plan(problem: &Problem, config: &PlannerConfig, seed: Option<u64>) -> Result<Outcome> {
    plan_restricted(problem, config, seed, &[])
}

/// `plan` with the search narrowed by avoidance restrictions (see `SideRestriction`).
pub fn plan_restricted(
    problem: &Problem,
    config: &PlannerConfig,
    seed: Option<u64>,
    restrictions: &[SideRestriction],
) -> Result<Outcome> {
    config.validate()?;
    let began = Instant::now();
    // Guidance may use half of a deadline; the swarm gets the rest (and whatever guidance left).
    let guidance = Guidance::build(problem, config, config.termination.deadline.map(|d| began + d / 2));
    let frame = match (&config.encoding, &guidance.guide) {
        (Encoding::Guide { corridor }, Some(g)) => {
            Frame::along_route(g, config.control_points, &problem.world.bounds, *corridor)?
        }
        _ => Frame::straight(problem.start, problem.goal, config.control_points, &problem.world.bounds)?,
    };
    let mut frame = frame;
    restrict_frame(problem, &mut frame, restrictions)?;
    let mut out = search(problem, &frame, config, seed, &guidance, began)?;
    // The guide is a route too: return it when the swarm's path is infeasible or costs more.
    if let Some(g) = &guidance.guide {
        let clearance = problem.world.path_clearance(g, problem.start_time, problem.speed);
        let bounds_margin = problem.world.path_bounds_margin(g);
        let evaluator = Evaluator::new(problem, g.len() - 1, 0.0);
        let terms = evaluator.terms(g, problem.start_time, None);
        let cost = evaluator.total(&terms, 0.0);
        if clearance >= problem.safety_margin && bounds_margin >= 0.0 && (!out.feasible || cost < out.cost) {
            out.source = if out.feasible { Source::Guide } else { Source::GuideFallback };
            out.terms = terms;
            out.cost = cost;
            out.min_clearance = clearance;
            out.bounds_margin = bounds_margin;
            out.feasible = true;
            out.control_points = g.clone();
            out.offsets.clear();
        }
    }
    out.guide = guidance.guide;
    out.elapsed = began.elapsed();
    Ok(out)
}

/// Plans a path in a given encoding frame (its start and goal must be the problem's), without the
/// guide fallback.
pub fn plan_in_frame(problem: &Problem, frame: &Frame, config: &PlannerConfig, seed: Option<u64>) -> Result<Outcome> {
    config.validate()?;
    let began = Instant::now();
    let guidance = Guidance::build(problem, config, config.termination.deadline.map(|d| began + d / 2));
    let mut out = search(problem, frame, config, seed, &guidance, began)?;
    out.guide = guidance.guide;
    Ok(out)
}

fn search(
    problem: &Problem,
    frame: &Frame,
    config: &PlannerConfig,
    seed: Option<u64>,
    guidance: &Guidance,
    began: Instant,
) -> Result<Outcome> {
    let seed = seed.unwrap_or_else(|| rand::make_rng::<Xoshiro256PlusPlus>().next_u64_value());
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let n = frame.len();
    let block_size = config.effective_block_size().min(n).max(1);
    let blocks: Vec<(usize, usize)> = (0..n).step_by(block_size).map(|b| (b, (b + block_size).min(n))).collect();
    let field = guidance.field.as_ref();
    let guide_offsets: Option<Vec<f64>> =
        guidance.guide.as_ref().map(|g| (0..n).map(|i| offset_on_route(frame, i, g)).collect());
    let max_to_go = field.map_or(problem.world.bounds.diagonal(), |f| f.unreachable);
    let evaluator = Evaluator::new(problem, n + 1, max_to_go);
    let plan_deadline = config.termination.deadline.map(|d| began + d);

    let mut offsets: Vec<f64> = Vec::with_capacity(n);
    let mut prefix = CostTerms::default();
    let mut anchor = problem.start;
    let mut anchor_time = problem.start_time;
    let mut heading: Option<Point> = None;
    let mut evaluations = 0u64;
    let mut iterations = 0usize;
    let mut convergence = Vec::new();
    let mut block_status = Vec::with_capacity(blocks.len());
    let mut scratch: Vec<Point> = Vec::with_capacity(block_size + 2);

    for (b, &(lo, hi)) in blocks.iter().enumerate() {
        let is_last = b + 1 == blocks.len();
        let evaluations_left = config.termination.max_evaluations.map(|m| m.saturating_sub(evaluations).max(1));
        let budget = BlockBudget::share(plan_deadline, evaluations_left, blocks.len() - b, Instant::now());
        let guess: Vec<f64> = (lo..hi).map(|i| offset_toward(frame, i, &anchor, &problem.goal)).collect();
        let mut seeds = Vec::new();
        if config.seed_guess {
            if let Some(g) = &guide_offsets {
                seeds.push(g[lo..hi].to_vec());
            }
            seeds.push(guess);
        }
        let search = BlockSearch {
            schedule: config.algorithm.schedule(),
            params: &config.pso,
            termination: &config.termination,
            lower: &frame.lower[lo..hi],
            upper: &frame.upper[lo..hi],
            seeds: &seeds,
            budget,
        };
        // Segment k of every candidate lies between the offset ranges of its two ends.
        let range = |i: usize| [frame.point(i, frame.lower[i]), frame.point(i, frame.upper[i])];
        let mut hulls = vec![vec![anchor, range(lo)[0], range(lo)[1]]];
        hulls.extend((lo + 1..hi).map(|i| [range(i - 1), range(i)].concat()));
        if is_last {
            hulls.push(vec![range(hi - 1)[0], range(hi - 1)[1], problem.goal]);
        }
        let corridors =
            CorridorThreats::new(&problem.world, &hulls, problem.safety_margin + problem.weights.danger_band);
        let mut objective = |x: &[f64]| {
            scratch.clear();
            scratch.push(anchor);
            scratch.extend(x.iter().enumerate().map(|(k, &y)| frame.point(lo + k, y)));
            if is_last {
                scratch.push(problem.goal);
            }
            let mut terms = evaluator.terms_among(&scratch, anchor_time, heading, &corridors);
            terms.add(&prefix);
            let end = scratch[scratch.len() - 1];
            let to_go = match field {
                _ if is_last => 0.0,
                None => (problem.goal - end).norm(),
                Some(f) => f.value(&end),
            };
            evaluator.total(&terms, to_go)
        };
        let out = search.run(&mut objective, &mut rng, &mut convergence, config.algorithm.operator().as_mut());
        evaluations += out.evaluations;
        iterations += out.iterations;
        block_status.push(out.status);

        // Fix the block: extend the prefix with its polyline.
        let mut points = vec![anchor];
        points.extend(out.best.iter().enumerate().map(|(k, &y)| frame.point(lo + k, y)));
        let terms = evaluator.terms(&points, anchor_time, heading);
        prefix.add(&terms);
        anchor_time += terms.length / problem.speed;
        if let [.., before, last] = points.as_slice()
            && last != before
        {
            heading = Some(last - before);
        }
        anchor = points[points.len() - 1];
        offsets.extend_from_slice(&out.best);
    }

    let control_points = frame.polyline(&offsets);
    let final_evaluator = Evaluator::new(problem, n + 1, 0.0);
    let terms = final_evaluator.terms(&control_points, problem.start_time, None);
    let cost = final_evaluator.total(&terms, 0.0);
    let min_clearance = problem.world.path_clearance(&control_points, problem.start_time, problem.speed);
    let bounds_margin = problem.world.path_bounds_margin(&control_points);
    let feasible = min_clearance >= problem.safety_margin && bounds_margin >= 0.0;
    let status = overall_status(&block_status);
    Ok(Outcome {
        control_points,
        offsets,
        cost,
        terms,
        min_clearance,
        bounds_margin,
        feasible,
        evaluations,
        iterations,
        elapsed: began.elapsed(),
        convergence,
        status,
        block_status,
        seed,
        source: Source::Swarm,
        guide: None,
    })
}

/// A budget that cut any block is the plan's status; otherwise the last block's reason.
fn overall_status(block_status: &[Status]) -> Status {
    block_status
        .iter()
        .copied()
        .filter(Status::is_budget)
        .max()
        .or_else(|| block_status.last().copied())
        .unwrap_or(Status::MaxIterations)
}

/// `RngExt::random` for a generator we own by value.
trait NextU64 {
    fn next_u64_value(self) -> u64;
}

impl NextU64 for Xoshiro256PlusPlus {
    fn next_u64_value(mut self) -> u64 {
        use rand::RngExt;
        self.random::<u64>()
    }
}
