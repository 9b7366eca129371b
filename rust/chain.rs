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
//! - In 3-D, where the guide flies, the guide's own rest from the block's last station (and the way
//!   back onto it), the block's altitudes ending where that rest can be flown from (`lookahead`):
//!   the terrain field's value leaves out the climbing still to come and the altitude a block must
//!   end at for the next ridge.
//!
//! Every block's score therefore estimates the whole path's cost, so the per-iteration best costs of
//! all blocks, concatenated, form one convergence curve.

use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use crate::config::{CostToGo, Encoding, PlannerConfig};
use crate::cost::{CostTerms, Evaluator, Problem};
use crate::encoding::Frame;
use crate::error::{PlanError, Result};
use crate::geometry::Point;
use crate::guidance::{Guidance, offset_on_route, offset_toward};
use crate::lookahead::Lookahead;
use crate::observe::{Convergence, Every, Observer, Observers};
use crate::restriction::{SideRestriction, restrict_frame};
use crate::swarm::BlockSearch;
use crate::termination::{BlockBudget, Cancel, Status, Until};
use crate::vertical::{DecodeScratch, Profile, Vertical};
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
    /// In 3-D: the control polygon's altitude profile (its knots and their altitudes, m AMSL) and
    /// the altitude above the ground each control point asks for (m; the targets its profile and
    /// that of any smoothing of it track).
    pub profile: Option<Profile>,
    pub control_targets: Vec<f64>,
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
    plan_with(problem, config, seed, restrictions, None, None, None)
}

/// The planner's one entry with every option: avoidance `restrictions`, `guidance` built already
/// (`plan_guided`'s) or None, and an external `cancel` (`Cancel`): set from any thread, it stops the
/// search within one evaluation, and the plan returns its best so far with status `Cancelled`
/// (guidance being built stops too, and the plan goes on without what was not finished, to its
/// first evaluation). `observer` is told of each block's start, of the iterations it asks for and of
/// each block's end (`observe::Observer`; it may stop the search as a cancel does). Gives the same
/// plan as the other entries when nothing cancels or stops it.
pub fn plan_with(
    problem: &Problem,
    config: &PlannerConfig,
    seed: Option<u64>,
    restrictions: &[SideRestriction],
    guidance: Option<&Guidance>,
    cancel: Option<&Cancel>,
    observer: Option<(&mut dyn Observer, Every)>,
) -> Result<Outcome> {
    config.validate()?;
    let began = Instant::now();
    let stop = cancel.map(Cancel::flag);
    match guidance {
        Some(g) => {
            if !g.fits(problem, config) {
                return Err(PlanError::config(
                    "guidance",
                    "built for another problem",
                    "must be built for this problem's ends, margin, danger band and guidance settings",
                ));
            }
            guided(problem, config, seed, restrictions, g, Run { began, cancel: stop, observer })
        }
        None => {
            let g = Guidance::build(problem, config, guidance_until(config, began, stop));
            guided(problem, config, seed, restrictions, &g, Run { began, cancel: stop, observer })
        }
    }
}

/// `plan_restricted` with guidance already built (`Guidance::build`) for the same ends, margin,
/// band and guidance settings (refused otherwise): the attempts of one re-plan share one, since
/// moving obstacles never enter it. Gives the same plan as building it anew.
pub fn plan_guided(
    problem: &Problem,
    config: &PlannerConfig,
    seed: Option<u64>,
    restrictions: &[SideRestriction],
    guidance: &Guidance,
) -> Result<Outcome> {
    plan_with(problem, config, seed, restrictions, Some(guidance), None, None)
}

fn guided(
    problem: &Problem,
    config: &PlannerConfig,
    seed: Option<u64>,
    restrictions: &[SideRestriction],
    guidance: &Guidance,
    run: Run<'_, '_>,
) -> Result<Outcome> {
    let began = run.began;
    let mut frame = match (&config.encoding, &guidance.guide) {
        (Encoding::Guide { corridor }, Some(g)) => {
            Frame::along_route(g, config.control_points, &problem.world.bounds, *corridor)?
        }
        _ => Frame::straight(problem.start, problem.goal, config.control_points, &problem.world.bounds)?,
    };
    restrict_frame(problem, &mut frame, restrictions)?;
    // The guide is a route too: returned when the swarm's path is infeasible or costs more (after
    // the departure, when the path has one).
    let route = guidance.guide.as_ref().map(|g| match &guidance.departure {
        Some((points, _)) if problem.vertical.is_some() => [&points[..points.len() - 1], &g[..]].concat(),
        _ => g.clone(),
    });
    let guide = route.as_ref().map(|g| Candidate::of(problem, g.clone(), Vec::new(), Vec::new()));
    // In 2-D a fixed prefix that enters a threat stays in the swarm's final path (the same
    // segments, costed the same), so once one does, a feasible guide is what will be returned and
    // the blocks after it are not searched. (In 3-D the final profile is flown anew: no such proof.)
    let fallback_proven = problem.vertical.is_none() && guide.as_ref().is_some_and(|g| g.feasible(problem));
    let (swarm, effort) = search(problem, &frame, config, seed, guidance, run, fallback_proven)?;
    let (chosen, source) = match guide {
        Some(g) if g.feasible(problem) && !swarm.feasible(problem) => (g, Source::GuideFallback),
        Some(g) if g.feasible(problem) && g.cost < swarm.cost => (g, Source::Guide),
        _ => (swarm, Source::Swarm),
    };
    Ok(Outcome::new(problem, chosen, effort, source, route, began))
}

/// Plans a path in a given encoding frame (its start and goal must be the problem's), without the
/// guide fallback.
pub fn plan_in_frame(problem: &Problem, frame: &Frame, config: &PlannerConfig, seed: Option<u64>) -> Result<Outcome> {
    config.validate()?;
    let began = Instant::now();
    let guidance = Guidance::build(problem, config, guidance_until(config, began, None));
    let run = Run { began, cancel: None, observer: None };
    let (swarm, effort) = search(problem, frame, config, seed, &guidance, run, false)?;
    Ok(Outcome::new(problem, swarm, effort, Source::Swarm, guidance.guide, began))
}

/// A candidate path with its cost terms and exact checks.
struct Candidate {
    control_points: Vec<Point>,
    offsets: Vec<f64>,
    terms: CostTerms,
    cost: f64,
    min_clearance: f64,
    bounds_margin: f64,
    /// In 3-D: the decoded profile, the targets it tracked, and whether the exact vertical check
    /// passed.
    profile: Option<Profile>,
    targets: Vec<f64>,
    vertical_ok: bool,
}

impl Candidate {
    /// `points` (start to goal) costed and checked exactly against `problem`; in 3-D flown at the
    /// profile that tracks `targets` (m above the ground, one per point; the band's floor when
    /// empty).
    fn of(problem: &Problem, points: Vec<Point>, offsets: Vec<f64>, targets: Vec<f64>) -> Self {
        let evaluator = Evaluator::new(problem, points.len() - 1, 0.0);
        let mut terms = evaluator.terms(&points, problem.start_time, None);
        let mut cost = evaluator.total(&terms, 0.0);
        let min_clearance = problem.world.path_clearance(&points, problem.start_time, problem.speed);
        let bounds_margin = problem.world.path_bounds_margin(&points);
        let (mut profile, mut vertical_ok) = (None, true);
        let mut targets = targets;
        if let Some(v) = &problem.vertical {
            if targets.len() != points.len() {
                targets = vec![v.default_target(); points.len()];
            }
            let p = v.profile(&points, v.start_altitude, Some(v.goal_altitude), &targets, problem.safety_margin);
            let check = v.check(&p.points, &p.altitudes, problem.safety_margin);
            vertical_ok = p.terms.violation == 0.0 && check.first_failure.is_none();
            terms.length = p.terms.length;
            terms.violation += p.terms.violation + if check.first_failure.is_some() { VERTICAL_FAILURE } else { 0.0 };
            cost = evaluator.total(&terms, 0.0) + v.climb_weight * p.terms.climb + v.deviation_cost(p.terms.deviation);
            profile = Some(p);
        }
        Self {
            control_points: points,
            offsets,
            terms,
            cost,
            min_clearance,
            bounds_margin,
            profile,
            targets,
            vertical_ok,
        }
    }

    fn feasible(&self, problem: &Problem) -> bool {
        self.min_clearance >= problem.safety_margin && self.bounds_margin >= 0.0 && self.vertical_ok
    }
}

/// The violation (km) a profile that fails the exact vertical check is charged on top of its own:
/// it never ranks as feasible.
const VERTICAL_FAILURE: f64 = 1.0;

/// A control point's altitude preference `u` in [0, 1] as metres above the ground: the band's floor
/// to its ceiling (`Vertical::preference_span` above the floor).
fn target_agl(v: &Vertical, u: f64) -> f64 {
    v.agl_low + u * v.preference_span()
}

/// The preference `u` whose `target_agl` is `agl` (clamped to [0, 1]).
fn preference_of(v: &Vertical, agl: f64) -> f64 {
    ((agl - v.agl_low) / v.preference_span()).clamp(0.0, 1.0)
}

/// When a plan's guidance gives up: at half of the plan's deadline (the swarm gets the rest, and
/// whatever guidance left) or on its cancel.
fn guidance_until<'c>(config: &PlannerConfig, began: Instant, cancel: Option<&'c AtomicBool>) -> Until<'c> {
    Until { deadline: config.termination.deadline.map(|d| began + d / 2), cancel }
}

/// How one plan runs: when it began (its deadline counts from then), the external stop, and who
/// watches its search besides its convergence curve.
struct Run<'c, 'o> {
    began: Instant,
    cancel: Option<&'c AtomicBool>,
    observer: Option<(&'o mut dyn Observer, Every)>,
}

/// What a search spent and why it stopped.
struct Effort {
    evaluations: u64,
    iterations: usize,
    convergence: Vec<f64>,
    block_status: Vec<Status>,
    seed: u64,
}

impl Outcome {
    fn new(
        problem: &Problem,
        chosen: Candidate,
        effort: Effort,
        source: Source,
        guide: Option<Vec<Point>>,
        began: Instant,
    ) -> Self {
        let feasible = chosen.feasible(problem);
        Self {
            profile: chosen.profile,
            control_targets: chosen.targets,
            control_points: chosen.control_points,
            offsets: chosen.offsets,
            cost: chosen.cost,
            terms: chosen.terms,
            min_clearance: chosen.min_clearance,
            bounds_margin: chosen.bounds_margin,
            feasible,
            evaluations: effort.evaluations,
            iterations: effort.iterations,
            elapsed: began.elapsed(),
            convergence: effort.convergence,
            status: overall_status(&effort.block_status),
            block_status: effort.block_status,
            seed: effort.seed,
            source,
            guide,
        }
    }
}

/// The fixed part of the route as the chain goes on: the polyline so far (as offsets), its cost
/// terms, and where, when and heading which way the next block starts; in 3-D also the altitude
/// there, the targets so far (m above the ground, one per point from the start), the climb and the
/// deviation from a preferred height.
struct Chain {
    offsets: Vec<f64>,
    prefix: CostTerms,
    anchor: Point,
    anchor_time: f64,
    heading: Option<Point>,
    anchor_altitude: f64,
    targets: Vec<f64>,
    climb: f64,
    /// With a preferred height: the prefix's deviation from it (km x km).
    deviation: f64,
    /// In 3-D: the points of the block just fixed (its anchor first, the goal last if it ends there)
    /// and the goal's altitude above its ground.
    block_points: Vec<Point>,
    goal_target: f64,
}

impl Chain {
    /// Fixes the block that ended at offsets `best` (stations from `lo`): its polyline joins the
    /// prefix and its last point becomes the next anchor. In 3-D, `fix_vertical` then fixes its
    /// altitudes (and replaces the prefix's length with the flown 3-D length).
    fn fix(
        &mut self,
        problem: &Problem,
        frame: &Frame,
        evaluator: &Evaluator<'_>,
        lo: usize,
        best: &[f64],
        is_last: bool,
    ) {
        let mut points = vec![self.anchor];
        points.extend(best.iter().enumerate().map(|(k, &y)| frame.point(lo + k, y)));
        let mut terms = evaluator.terms(&points, self.anchor_time, self.heading);
        if problem.vertical.is_some() {
            if is_last {
                points.push(problem.goal);
            }
            terms = evaluator.terms(&points, self.anchor_time, self.heading);
            self.block_points = points.clone();
        }
        self.prefix.add(&terms);
        self.anchor_time += terms.length / problem.speed;
        let ends = if problem.vertical.is_some() && is_last { &points[..points.len() - 1] } else { &points[..] };
        if let [.., before, last] = ends
            && last != before
        {
            self.heading = Some(last - before);
        }
        self.anchor = ends[ends.len() - 1];
        self.offsets.extend_from_slice(best);
    }

    /// Starts the chain at the end of a fixed departure (`points` from the start, ending at altitude
    /// `z`): its terms are the prefix, its targets those of its profile.
    fn depart(&mut self, problem: &Problem, v: &Vertical, evaluator: &Evaluator<'_>, points: &[Point], z: f64) {
        let targets = vec![v.default_target(); points.len()];
        let profile = v.profile(points, v.start_altitude, Some(z), &targets, problem.safety_margin);
        let mut terms = evaluator.terms(points, problem.start_time, None);
        terms.length = profile.terms.length;
        terms.violation += profile.terms.violation;
        self.prefix.add(&terms);
        self.climb += profile.terms.climb;
        self.deviation += profile.terms.deviation;
        self.anchor_time += terms.length / problem.speed;
        if let [.., before, last] = points {
            self.heading = Some(last - before);
        }
        self.anchor = points[points.len() - 1];
        self.anchor_altitude = z;
        self.targets = profile
            .vertex_knots
            .iter()
            .zip(points)
            .map(|(&k, p)| height_above_ground(v, *p, profile.altitudes[k]))
            .collect();
    }

    /// Fixes the altitudes of the block just fixed (`block_points`, preferences `best`): decoded from
    /// the anchor's altitude to end within `end` (the goal's altitude for the last block, the
    /// lookahead's window or nothing for the others), as its search scored it; the prefix gets its
    /// 3-D length and violation.
    fn fix_vertical(
        &mut self,
        problem: &Problem,
        best: &[f64],
        is_last: bool,
        end: Option<(f64, f64)>,
        targets: &mut Vec<f64>,
        decode: &mut DecodeScratch,
    ) {
        let Some(v) = problem.vertical.as_deref() else { return };
        block_targets(v, self, best, is_last, targets);
        let profile =
            v.decode_within(&self.block_points, self.anchor_altitude, end, targets, problem.safety_margin, decode);
        let flat = crate::cost::length(&self.block_points);
        self.prefix.length += profile.length - flat;
        self.prefix.violation += profile.violation;
        self.climb += profile.climb;
        self.deviation += profile.deviation;
        self.targets.extend_from_slice(&targets[1..]);
        self.anchor_altitude = profile.end_altitude; // the next block starts where this one ends
    }
}

/// The targets (m above the ground) of a block's points: the anchor's, each control point's
/// preference, the goal's altitude above its ground when the block ends there.
fn block_targets(v: &Vertical, chain: &Chain, prefs: &[f64], is_last: bool, out: &mut Vec<f64>) {
    out.clear();
    out.push(chain.targets.last().copied().unwrap_or(v.default_target()));
    out.extend(prefs.iter().map(|&u| target_agl(v, u)));
    if is_last {
        out.push(chain.goal_target);
    }
}

/// The altitude above the (highest) ground at `p` of `altitude`.
fn height_above_ground(v: &Vertical, p: Point, altitude: f64) -> f64 {
    altitude - v.ground.at(&p).0
}

/// The block search of the whole chain: blocks of stations searched in turn, each scored by the
/// fixed prefix, its own polyline and the cost-to-go from its last point. With `fallback_proven`
/// (a feasible guide will be returned for any infeasible path) the search ends at the first block
/// whose fixing leaves the prefix in collision: the later blocks keep the guide's offsets, with
/// status `InfeasiblePrefix`.
fn search(
    problem: &Problem,
    frame: &Frame,
    config: &PlannerConfig,
    seed: Option<u64>,
    guidance: &Guidance,
    run: Run<'_, '_>,
    fallback_proven: bool,
) -> Result<(Candidate, Effort)> {
    let Run { began, cancel, observer } = run;
    let seed = seed.unwrap_or_else(|| rand::make_rng::<Xoshiro256PlusPlus>().next_u64_value());
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let n = frame.len();
    let block_size = config.effective_block_size().min(n).max(1);
    let blocks: Vec<(usize, usize)> = (0..n).step_by(block_size).map(|b| (b, (b + block_size).min(n))).collect();
    let guide_offsets: Option<Vec<f64>> =
        guidance.guide.as_ref().map(|g| (0..n).map(|i| offset_on_route(frame, i, g)).collect());
    let max_to_go = match (&guidance.field, &guidance.terrain) {
        (_, Some(t)) => t.unreachable,
        (Some(f), None) => f.unreachable,
        (None, None) => problem.world.bounds.diagonal(),
    };
    let evaluator = Evaluator::new(problem, n + 1, max_to_go);
    let plan_deadline = config.termination.deadline.map(|d| began + d);
    let vertical = problem.vertical.as_deref();
    let mut chain = Chain {
        offsets: Vec::with_capacity(n),
        prefix: CostTerms::default(),
        anchor: problem.start,
        anchor_time: problem.start_time,
        heading: None,
        anchor_altitude: vertical.map_or(0.0, |v| v.start_altitude),
        targets: vertical.map_or_else(Vec::new, |v| vec![height_above_ground(v, problem.start, v.start_altitude)]),
        climb: 0.0,
        deviation: 0.0,
        block_points: Vec::new(),
        goal_target: vertical.map_or(0.0, |v| height_above_ground(v, problem.goal, v.goal_altitude)),
    };
    let mut decode = DecodeScratch::default();
    let mut targets: Vec<f64> = Vec::with_capacity(block_size + 2);
    // In 3-D the path may start with a fixed departure, the frame (along the guide) from its end.
    let departure = match (vertical, &guidance.departure) {
        (Some(v), Some((points, z))) if points.last() == Some(&frame.start) => {
            chain.depart(problem, v, &evaluator, points, *z);
            Some(points)
        }
        _ => None,
    };
    // In 3-D a block is scored by the guide's own rest from its last station, where the guide flies
    // (see `lookahead`); the terrain field otherwise.
    let lookahead = match (vertical, &guidance.guide, guide_offsets.as_deref()) {
        (Some(v), Some(route), Some(offsets))
            if config.cost_to_go != CostToGo::StraightLine && route.first() == Some(&chain.anchor) =>
        {
            let anchor_target = chain.targets.last().copied().unwrap_or(v.default_target());
            let (z, goal_target) = (chain.anchor_altitude, chain.goal_target);
            Lookahead::build(problem, v, route, frame, offsets, z, anchor_target, goal_target)
        }
        _ => None,
    };
    // The altitudes a 3-D block ending at station `hi - 1` must end within.
    let end_window = |is_last: bool, hi: usize| match (&lookahead, vertical) {
        (_, Some(v)) if is_last => Some((v.goal_altitude, v.goal_altitude)),
        (Some(l), _) => Some(l.window(hi - 1)),
        _ => None,
    };
    let mut effort = Effort { evaluations: 0, iterations: 0, convergence: Vec::new(), block_status: Vec::new(), seed };
    // The convergence curve is an observer like any other, told of every iteration.
    let mut convergence = Convergence::default();
    let mut observers = Observers::new();
    observers.add(&mut convergence, Every::Nth(1));
    if let Some((o, every)) = observer {
        observers.add(o, every);
    }
    for (b, &(lo, hi)) in blocks.iter().enumerate() {
        let is_last = b + 1 == blocks.len();
        let evaluations_left = config.termination.max_evaluations.map(|m| m.saturating_sub(effort.evaluations).max(1));
        let budget = BlockBudget::share(plan_deadline, evaluations_left, blocks.len() - b, Instant::now(), cancel);
        let mut seeds = block_seeds(problem, frame, config, &chain, guide_offsets.as_deref(), lo, hi);
        // In 3-D each control point also has an altitude preference in [0, 1] (`target_agl`).
        let (mut lower, mut upper) = (frame.lower[lo..hi].to_vec(), frame.upper[lo..hi].to_vec());
        if let Some(v) = vertical {
            lower.extend(std::iter::repeat_n(0.0, hi - lo));
            upper.extend(std::iter::repeat_n(1.0, hi - lo));
            // The preferred height, or the band's floor (hugging the ground).
            let seeded = v.preferred.map_or(0.0, |h| preference_of(v, h.agl));
            for s in &mut seeds {
                s.extend(std::iter::repeat_n(seeded, hi - lo));
            }
        }
        let block = BlockSearch {
            schedule: config.algorithm.schedule(),
            params: &config.pso,
            termination: &config.termination,
            lower: &lower,
            upper: &upper,
            seeds: &seeds,
            budget,
            infeasible_from: evaluator.penalty_floor(),
        };
        let corridors = block_corridors(problem, frame, &chain, lo, hi, is_last);
        let block_end = end_window(is_last, hi);
        let mut scratch: Vec<Point> = Vec::with_capacity(hi - lo + 2);
        let nb = hi - lo;
        let mut objective = |x: &[f64]| {
            scratch.clear();
            scratch.push(chain.anchor);
            scratch.extend(x[..nb].iter().enumerate().map(|(k, &y)| frame.point(lo + k, y)));
            if is_last {
                scratch.push(problem.goal);
            }
            let mut terms = evaluator.terms_among(&scratch, chain.anchor_time, chain.heading, &corridors);
            let end = scratch[scratch.len() - 1];
            let to_go_2d = match guidance.field.as_ref() {
                _ if is_last => 0.0,
                None => (problem.goal - end).norm(),
                Some(f) => f.value(&end),
            };
            let Some(v) = vertical else {
                terms.add(&chain.prefix);
                return evaluator.total(&terms, to_go_2d);
            };
            block_targets(v, &chain, &x[nb..], is_last, &mut targets);
            let profile = v.decode_within(
                &scratch,
                chain.anchor_altitude,
                block_end,
                &targets,
                problem.safety_margin,
                &mut decode,
            );
            terms.length = profile.length;
            terms.violation += profile.violation;
            terms.add(&chain.prefix);
            let climbed =
                v.climb_weight * (chain.climb + profile.climb) + v.deviation_cost(chain.deviation + profile.deviation);
            if let Some(l) = lookahead.as_ref().filter(|_| !is_last) {
                let rest = l.cost_to_go(hi - 1, &end, profile.end_altitude, problem.weights.length, v.climb_weight);
                return evaluator.total(&terms, 0.0) + rest + climbed;
            }
            let to_go = match &guidance.terrain {
                _ if is_last => 0.0,
                Some(t) => t.value(&end, profile.end_altitude),
                None => {
                    let rise = (profile.end_altitude - v.goal_altitude) / 1000.0;
                    (to_go_2d * to_go_2d + rise * rise).sqrt()
                }
            };
            evaluator.total(&terms, to_go) + climbed
        };
        observers.begin(b, lower.len(), effort.evaluations);
        let out = block.run(&mut objective, &mut rng, &mut observers, config.algorithm.operator().as_mut());
        observers.finish(out.status, out.cost, out.evaluations);
        effort.evaluations += out.evaluations;
        effort.iterations += out.iterations;
        effort.block_status.push(out.status);
        chain.fix(problem, frame, &evaluator, lo, &out.best[..nb], is_last);
        if vertical.is_some() {
            chain.fix_vertical(problem, &out.best[nb..], is_last, block_end, &mut targets, &mut decode);
        }
        if let Some(g) = guide_offsets.as_deref().filter(|_| fallback_proven && chain.prefix.violation > 0.0) {
            chain.offsets.extend_from_slice(&g[hi..]);
            effort.block_status.extend(std::iter::repeat_n(Status::InfeasiblePrefix, blocks.len() - b - 1));
            break;
        }
    }
    drop(observers);
    effort.convergence = convergence.0;
    let mut control_points = frame.polyline(&chain.offsets);
    if let Some(points) = departure {
        control_points.splice(0..0, points[..points.len() - 1].iter().copied());
    }
    Ok((Candidate::of(problem, control_points, chain.offsets, chain.targets), effort))
}

/// The positions a block's swarm starts from besides random ones: the guide's offsets at its
/// stations and the straight line from the anchor to the goal (none when seeding is off).
fn block_seeds(
    problem: &Problem,
    frame: &Frame,
    config: &PlannerConfig,
    chain: &Chain,
    guide_offsets: Option<&[f64]>,
    lo: usize,
    hi: usize,
) -> Vec<Vec<f64>> {
    let mut seeds = Vec::new();
    if config.seed_guess {
        if let Some(g) = guide_offsets {
            seeds.push(g[lo..hi].to_vec());
        }
        seeds.push((lo..hi).map(|i| offset_toward(frame, i, &chain.anchor, &problem.goal)).collect());
    }
    seeds
}

/// The threats near any candidate of the block: segment k of every candidate lies within the hull
/// of the offset ranges of its two ends (the anchor and the goal at the ends).
fn block_corridors<'w>(
    problem: &'w Problem,
    frame: &Frame,
    chain: &Chain,
    lo: usize,
    hi: usize,
    is_last: bool,
) -> CorridorThreats<'w> {
    let range = |i: usize| [frame.point(i, frame.lower[i]), frame.point(i, frame.upper[i])];
    let mut hulls = vec![vec![chain.anchor, range(lo)[0], range(lo)[1]]];
    hulls.extend((lo + 1..hi).map(|i| [range(i - 1), range(i)].concat()));
    if is_last {
        hulls.push(vec![range(hi - 1)[0], range(hi - 1)[1], problem.goal]);
    }
    CorridorThreats::new(&problem.world, &hulls, problem.safety_margin + problem.weights.danger_band)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenarios::scattered_problem;

    #[test]
    fn a_prefix_in_collision_ends_the_search_with_the_guide_it_would_have_returned() {
        // 3,000 discs of 0.33 km: the swarm's 7 km chords cannot thread them, the guide can.
        let problem = scattered_problem(3000, 0.1, 3).expect("map");
        let config = PlannerConfig::default();
        let out = plan(&problem, &config, Some(1)).expect("plan");
        assert_eq!(out.source, Source::GuideFallback);
        assert!(out.feasible && Some(&out.control_points) == out.guide.as_ref());
        let searched = out.block_status.iter().take_while(|s| **s != Status::InfeasiblePrefix).count();
        assert!(searched < out.block_status.len(), "{:?}", out.block_status);
        assert_eq!(out.status, Status::InfeasiblePrefix);
        // The same search run to its end (in the same frame, with no guide to fall back on) searches
        // the same blocks bit for bit (the same curve) and still ends in collision: the stop lost
        // nothing.
        let guidance = Guidance::build(&problem, &config, Until::NEVER);
        let Encoding::Guide { corridor } = config.encoding else { panic!("the default encodes along the guide") };
        let frame = Frame::along_route(
            guidance.guide.as_ref().expect("guide"),
            config.control_points,
            &problem.world.bounds,
            corridor,
        )
        .expect("frame");
        let full = plan_in_frame(&problem, &frame, &config, Some(1)).expect("plan");
        assert!(!full.feasible && full.min_clearance < 0.0);
        assert!(full.block_status.iter().all(|s| *s != Status::InfeasiblePrefix));
        assert!(!out.convergence.is_empty());
        assert_eq!(full.convergence[..out.convergence.len()], out.convergence[..]);
        assert!(full.evaluations > out.evaluations);
    }
}
