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

use crate::cost::{CostTerms, Evaluator, Problem};
use crate::encoding::Frame;
use crate::error::{PlanError, Result};
use crate::field::DistanceField;
use crate::geometry::Point;
use crate::swarm::{Algorithm, BlockSearch, PsoParams};
use crate::termination::{BlockBudget, Status, Termination};

/// The field and guide keep this fraction of the danger band clear on top of the safety margin: a
/// taut guide touches the inflated threats, so chords between its station crossings would cut into
/// them; the slack lets those chords, which seed the swarm, start feasible.
const FIELD_SLACK: f64 = 0.5;

/// How a chain block values the route beyond its last point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CostToGo {
    StraightLine,
    /// A distance field with about `cells` cells along the map's longer side.
    Field {
        cells: usize,
    },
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
    /// Put the straight route from the block's start to the goal into each block's initial swarm.
    pub seed_guess: bool,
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
        }
    }
}

impl PlannerConfig {
    pub fn validate(&self) -> Result<()> {
        self.pso.validate()?;
        if self.control_points == 0 {
            return Err(PlanError::config(
                "control_points",
                self.control_points,
                "must be >= 1",
            ));
        }
        if self.chain && (self.block_size == 0 || self.block_size > self.control_points) {
            return Err(PlanError::config(
                "block_size",
                self.block_size,
                format!(
                    "must be between 1 and control_points = {}",
                    self.control_points
                ),
            ));
        }
        if self.termination.iterations == 0 {
            return Err(PlanError::config("iterations", 0, "must be >= 1"));
        }
        if self.termination.stall_iterations == Some(0) {
            return Err(PlanError::config(
                "stall_iterations",
                0,
                "must be >= 1 (or None)",
            ));
        }
        if !(self.termination.stall_tolerance.is_finite()
            && self.termination.stall_tolerance >= 0.0)
        {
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
            return Err(PlanError::config(
                "field_cells",
                cells,
                "must be between 2 and 4096",
            ));
        }
        if self.termination.max_evaluations == Some(0) {
            return Err(PlanError::config(
                "max_evaluations",
                0,
                "must be >= 1 (or None)",
            ));
        }
        Ok(())
    }

    fn effective_block_size(&self) -> usize {
        if self.chain {
            self.block_size
        } else {
            self.control_points
        }
    }
}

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
}

/// Where the straight line `from`-`to` crosses station `i`'s normal line, as an offset.
fn offset_toward(frame: &Frame, i: usize, from: &Point, to: &Point) -> f64 {
    let (s, n) = (frame.stations[i], frame.normals[i]);
    let d = to - from;
    // Solve from + a d = s + y n for y.
    let det = d.x * (-n.y) - d.y * (-n.x);
    if det.abs() < 1e-12 {
        return frame.offset_of(i, from);
    }
    let r = s - from;
    let y = (d.x * r.y - d.y * r.x) / det;
    y.clamp(frame.lower[i], frame.upper[i])
}

/// Offset at station `i` where `route` first crosses the station's normal line (the nearest point of
/// the route to the station when it never crosses).
fn offset_on_route(frame: &Frame, i: usize, route: &[Point]) -> f64 {
    let (s, n) = (frame.stations[i], frame.normals[i]);
    // Signed distance along the axis direction (perpendicular to the normal) from the station line.
    let axis = Point::new(n.y, -n.x);
    let side = |p: &Point| (p - s).dot(&axis);
    for w in route.windows(2) {
        let (da, db) = (side(&w[0]), side(&w[1]));
        if (da <= 0.0 && db >= 0.0) || (da >= 0.0 && db <= 0.0) {
            let t = if da == db { 0.0 } else { da / (da - db) };
            return frame.offset_of(i, &(w[0] + (w[1] - w[0]) * t));
        }
    }
    let nearest = route
        .iter()
        .min_by(|a, b| (*a - s).norm().total_cmp(&(*b - s).norm()))
        .copied()
        .unwrap_or(s);
    frame.offset_of(i, &nearest)
}

/// Plans a path for `problem` in the paper's straight frame.
pub fn plan(problem: &Problem, config: &PlannerConfig, seed: Option<u64>) -> Result<Outcome> {
    config.validate()?;
    let frame = Frame::straight(
        problem.start,
        problem.goal,
        config.control_points,
        &problem.world.bounds,
    )?;
    plan_in_frame(problem, &frame, config, seed)
}

/// Plans a path in a given encoding frame (its start and goal must be the problem's).
pub fn plan_in_frame(
    problem: &Problem,
    frame: &Frame,
    config: &PlannerConfig,
    seed: Option<u64>,
) -> Result<Outcome> {
    config.validate()?;
    let began = Instant::now();
    let seed = seed.unwrap_or_else(|| rand::make_rng::<Xoshiro256PlusPlus>().next_u64_value());
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let n = frame.len();
    let block_size = config.effective_block_size().min(n).max(1);
    let blocks: Vec<(usize, usize)> = (0..n)
        .step_by(block_size)
        .map(|b| (b, (b + block_size).min(n)))
        .collect();
    let field = match config.cost_to_go {
        CostToGo::StraightLine => None,
        CostToGo::Field { cells } => Some(DistanceField::build(
            &problem.world,
            problem.goal,
            problem.safety_margin + FIELD_SLACK * problem.weights.danger_band,
            cells,
        )),
    };
    let guide = field.as_ref().and_then(|f| {
        f.guide(
            &problem.world,
            problem.start,
            problem.safety_margin + FIELD_SLACK * problem.weights.danger_band,
        )
    });
    let guide_offsets: Option<Vec<f64>> = guide
        .as_ref()
        .map(|g| (0..n).map(|i| offset_on_route(frame, i, g)).collect());
    let max_to_go = field
        .as_ref()
        .map_or(problem.world.bounds.diagonal(), |f| f.unreachable);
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
        let evaluations_left = config
            .termination
            .max_evaluations
            .map(|m| m.saturating_sub(evaluations).max(1));
        let budget = BlockBudget::share(
            plan_deadline,
            evaluations_left,
            blocks.len() - b,
            Instant::now(),
        );
        let guess: Vec<f64> = (lo..hi)
            .map(|i| offset_toward(frame, i, &anchor, &problem.goal))
            .collect();
        let mut seeds = Vec::new();
        if config.seed_guess {
            if let Some(g) = &guide_offsets {
                seeds.push(g[lo..hi].to_vec());
            }
            seeds.push(guess);
        }
        let search = BlockSearch {
            algorithm: config.algorithm,
            params: &config.pso,
            termination: &config.termination,
            lower: &frame.lower[lo..hi],
            upper: &frame.upper[lo..hi],
            seeds: &seeds,
            budget,
        };
        let mut objective = |x: &[f64]| {
            scratch.clear();
            scratch.push(anchor);
            scratch.extend(x.iter().enumerate().map(|(k, &y)| frame.point(lo + k, y)));
            if is_last {
                scratch.push(problem.goal);
            }
            let mut terms = evaluator.terms(&scratch, anchor_time, heading);
            terms.length += prefix.length;
            terms.exposure += prefix.exposure;
            terms.turn += prefix.turn;
            terms.violation += prefix.violation;
            let end = scratch[scratch.len() - 1];
            let to_go = match &field {
                _ if is_last => 0.0,
                None => (problem.goal - end).norm(),
                Some(f) => f.value(&end),
            };
            evaluator.total(&terms, to_go)
        };
        let out = search.run(&mut objective, &mut rng, &mut convergence);
        evaluations += out.evaluations;
        iterations += out.iterations;
        block_status.push(out.status);

        // Fix the block: extend the prefix with its polyline.
        let mut points = vec![anchor];
        points.extend(
            out.best
                .iter()
                .enumerate()
                .map(|(k, &y)| frame.point(lo + k, y)),
        );
        let terms = evaluator.terms(&points, anchor_time, heading);
        prefix.length += terms.length;
        prefix.exposure += terms.exposure;
        prefix.turn += terms.turn;
        prefix.violation += terms.violation;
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
    let min_clearance =
        problem
            .world
            .path_clearance(&control_points, problem.start_time, problem.speed);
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
