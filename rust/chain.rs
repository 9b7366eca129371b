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

use crate::algorithm::Algorithm;
use crate::cost::{CostTerms, Evaluator, Problem};
use crate::encoding::Frame;
use crate::error::{MAX_COORDINATE, PlanError, Result};
use crate::field::DistanceField;
use crate::geometry::Point;
use crate::swarm::{BlockSearch, PsoParams};
use crate::termination::{BlockBudget, Status, Termination};
use crate::visibility::TangentGraph;
use crate::world::CorridorThreats;

/// The field and guide keep this fraction of the danger band clear on top of the safety margin: a
/// taut guide touches the inflated threats, so chords between its station crossings would cut into
/// them; the slack lets those chords, which seed the swarm, start feasible.
const FIELD_SLACK: f64 = 0.5;

/// Most discs (`visibility::disc_count`: circles, polygons' convex vertices, ellipses' polygon
/// vertices) for which the tangent graph is built. Its cost grows with the square of the count: on
/// the benchmark machine 0.1 ms for the paper's 8 circles, 4 ms for 160 discs of 16 thin ellipses, 10
/// ms for a 135-circle maze, 15 ms for 157 circles.
pub const TANGENT_GRAPH_LIMIT: usize = 200;

/// Largest angle, rad, between the vertices that stand for an arc of the guide.
const ARC_STEP: f64 = 0.1;

/// Most control points a plan accepts (far beyond any useful path; bounds the allocations).
pub const MAX_CONTROL_POINTS: usize = 10_000;

/// Most iterations per block a plan accepts.
pub const MAX_ITERATIONS: usize = 10_000_000;

/// Longest deadline a plan accepts: a day (a longer one is a unit mistake, and `Instant + Duration`
/// must not overflow).
pub const MAX_DEADLINE: Duration = Duration::from_secs(86_400);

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

    fn effective_block_size(&self) -> usize {
        if self.chain { self.block_size } else { self.control_points }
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

/// The field (cost-to-go) and guide route of one plan.
struct Guidance {
    field: Option<DistanceField>,
    guide: Option<Vec<Point>>,
}

impl Guidance {
    /// The exact tangent graph at the safety margin gives the field its anchors and a guide; the
    /// graph at margin + slack gives a guide whose station chords stay clear, preferred unless the
    /// slack closes a gap and costs more than 2% of length. Last resort: the field's own grid route.
    /// `deadline`: when the distance field is not finished by then, the plan does without it (the
    /// straight-line cost-to-go), so a tight real-time budget is kept on maps where the field is slow.
    fn build(problem: &Problem, config: &PlannerConfig, deadline: Option<Instant>) -> Self {
        let cells = match (config.cost_to_go, config.encoding) {
            (CostToGo::Field { cells }, _) => cells,
            (CostToGo::StraightLine, Encoding::Guide { .. }) => 64,
            (CostToGo::StraightLine, Encoding::Straight) => return Self { field: None, guide: None },
        };
        let (world, margin) = (&problem.world, problem.safety_margin);
        let clear = |g: &Vec<Point>| world.static_path_clear(g, margin) && world.path_bounds_margin(g) >= 0.0;
        let mut candidates = Vec::with_capacity(3);
        let mut anchors: Vec<(Point, f64)> = Vec::new();
        // The graph has O(T^2) candidate edges; past the limit the field alone guides.
        let small = crate::visibility::disc_count(world) <= TANGENT_GRAPH_LIMIT;
        if small {
            let graph = |inflation: f64| TangentGraph::build(world, inflation, problem.start, problem.goal);
            // A hair beyond the margin, so tangent segments that touch a disc clear it by rounding too.
            let exact = graph(margin + 1e-6);
            let slack = graph(margin + FIELD_SLACK * problem.weights.danger_band);
            anchors.extend(exact.anchors());
            if slack.start_distance() <= 1.02 * exact.start_distance() {
                candidates.push(slack.route(ARC_STEP));
            }
            candidates.push(exact.route(ARC_STEP));
        }
        let (field, complete) = DistanceField::build_until(world, problem.goal, margin, cells, &anchors, deadline);
        if complete {
            candidates.push(field.guide(world, problem.start, margin));
        }
        let mut guide = candidates.into_iter().flatten().find(clear);
        if guide.is_none() && !small {
            // Past the limit the field's grid guides, but it can close a passage narrower than a
            // cell: it must not be the only judge of whether a route exists. The exact graph, for as
            // long as the deadline allows, decides.
            let exact = TangentGraph::build_until(world, margin + 1e-6, problem.start, problem.goal, deadline);
            guide = exact.and_then(|g| g.route(ARC_STEP)).filter(clear);
        }
        let field = (complete && config.cost_to_go != CostToGo::StraightLine).then_some(field);
        Self { field, guide }
    }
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
    let nearest = route.iter().min_by(|a, b| (*a - s).norm().total_cmp(&(*b - s).norm())).copied().unwrap_or(s);
    frame.offset_of(i, &nearest)
}

/// Which side of a moving obstacle the path must pass (relative to the frame's direction).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    Left,
    Right,
}

/// An avoidance manoeuvre turned into a restriction of the search: the control points the UAV reaches
/// while `obstacle` (an index into `world.moving`) is beside them must lie on `side` of it, at least
/// its radius plus the safety margin plus `extra` km away.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SideRestriction {
    pub obstacle: usize,
    pub side: Side,
    pub extra: f64,
}

/// Narrows `frame`'s offset bounds by `restrictions`. A station's arrival time is estimated from the
/// arc length along the stations at the UAV's speed; a station is affected while the obstacle, at
/// that time, is within one station spacing plus its reach along the frame's direction.
pub fn restrict_frame(problem: &Problem, frame: &mut Frame, restrictions: &[SideRestriction]) -> Result<()> {
    for (k, r) in restrictions.iter().enumerate() {
        let Some(m) = problem.world.moving.get(r.obstacle) else {
            return Err(PlanError::config(
                format!("restrictions[{k}].obstacle"),
                r.obstacle,
                format!("must index one of the {} moving obstacles", problem.world.moving.len()),
            ));
        };
        if !(r.extra.is_finite() && r.extra >= 0.0) {
            return Err(PlanError::config(format!("restrictions[{k}].extra"), r.extra, "must be finite and >= 0"));
        }
        let reach = m.radius + problem.safety_margin + r.extra;
        let mut arc = 0.0;
        let mut previous = frame.start;
        for i in 0..frame.len() {
            let station = frame.stations[i];
            let spacing = (station - previous).norm();
            arc += spacing;
            previous = station;
            let n = frame.normals[i];
            let tangent = Point::new(n.y, -n.x);
            let rel = m.position_at(problem.start_time + arc / problem.speed) - station;
            if rel.dot(&tangent).abs() > reach + spacing {
                continue;
            }
            let lateral = rel.dot(&n);
            let (lo, hi) = (frame.lower[i], frame.upper[i]);
            match r.side {
                Side::Left => frame.lower[i] = (lateral + reach).clamp(lo, hi),
                Side::Right => frame.upper[i] = (lateral - reach).clamp(lo, hi),
            }
        }
    }
    Ok(())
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
