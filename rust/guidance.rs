//! Guidance for one plan: the obstacle-aware cost-to-go (the distance field, anchored on the exact
//! tangent graph) and the guide route that gives the control points their frame and seeds the swarm.

use std::sync::Arc;

use crate::config::{CostToGo, Encoding, PlannerConfig};
use crate::cost::Problem;
use crate::encoding::Frame;
use crate::field::DistanceField;
use crate::geometry::Point;
use crate::termination::Until;
use crate::terrain_field::TerrainField;
use crate::vertical::{DecodeScratch, Vertical};
use crate::visibility::TangentGraph;
use crate::world::{Bounds, Threat};

/// The field and guide keep this fraction of the danger band clear on top of the safety margin: a
/// taut guide touches the inflated threats, so chords between its station crossings would cut into
/// them; the slack lets those chords, which seed the swarm, start feasible.
const FIELD_SLACK: f64 = 0.5;

/// Largest graph (`visibility::disc_count`: circles, polygons' convex vertices, four per ellipse)
/// built for every plan. Its cost grows with the square of the count: on the benchmark machine 0.1
/// ms for the paper's 8 circles, 3-5 ms for 6-16 thin ellipses, 10 ms for a 135-circle maze, 15 ms
/// for 157 circles; 9 ms for jacksboro's 56 ellipses (224), which plan without it unless the field
/// finds no route.
pub const TANGENT_GRAPH_LIMIT: usize = 200;

/// Largest angle, rad, between the vertices that stand for an arc of the guide.
const ARC_STEP: f64 = 0.1;

/// The field (cost-to-go) and guide route of one plan. They depend only on the static threats, the
/// ends, the margin, the danger band and the configuration's guidance settings, never on moving
/// obstacles: the attempts of one re-plan share one (`chain::plan_guided`).
#[derive(Clone, Debug)]
pub struct Guidance {
    /// Shared: a later build from another start may keep it (`build_reusing`).
    pub(crate) field: Option<Arc<DistanceField>>,
    pub(crate) guide: Option<Vec<Point>>,
    /// In 3-D: the terrain-aware field, the cost-to-go in place of `field` (which is then None), and
    /// a departure (`TerrainField::departure`) when its routes cannot leave the start at its
    /// altitude: the fixed first part of every path, the guide and the search starting where it
    /// ends, at that altitude.
    pub(crate) terrain: Option<TerrainField>,
    pub(crate) departure: Option<(Vec<Point>, f64)>,
    /// How many tangent graphs the build made (2 under the limit, 1 where the field alone could not
    /// find a route past it, else 0): what the real-time loop's simulated clock charges for.
    tangent_graphs: u8,
    /// Whether `field` came from an earlier build (`build_reusing`) rather than this one.
    reused_field: bool,
    key: GuidanceKey,
    /// The static world the field was built in: kept only for the same threats (shared, not equal:
    /// a re-plan's world shares them) and bounds.
    world: Option<(Arc<[Threat]>, Bounds)>,
}

/// What a guidance was built for: a plan may use it only for the same.
#[derive(Clone, Copy, Debug, PartialEq)]
struct GuidanceKey {
    start: Point,
    goal: Point,
    safety_margin: f64,
    danger_band: f64,
    cost_to_go: CostToGo,
    straight_encoding: bool,
}

impl GuidanceKey {
    fn of(problem: &Problem, config: &PlannerConfig) -> Self {
        Self {
            start: problem.start,
            goal: problem.goal,
            safety_margin: problem.safety_margin,
            danger_band: problem.weights.danger_band,
            cost_to_go: config.cost_to_go,
            straight_encoding: matches!(config.encoding, Encoding::Straight),
        }
    }
}

impl Guidance {
    /// Whether this guidance was built for `problem`'s ends, margin and band and `config`'s guidance
    /// settings (the static threats are the caller's to keep: a re-plan's world shares them).
    pub fn fits(&self, problem: &Problem, config: &PlannerConfig) -> bool {
        self.key == GuidanceKey::of(problem, config)
    }

    /// Whether the distance field was finished (it may not be, under a deadline).
    pub fn has_field(&self) -> bool {
        self.field.is_some()
    }

    /// How many tangent graphs the build made (see the field's doc).
    pub fn tangent_graphs(&self) -> u8 {
        self.tangent_graphs
    }

    /// Whether the distance field was kept from an earlier build (`build_reusing`), not built.
    pub fn reused_field(&self) -> bool {
        self.reused_field
    }

    /// This guidance's distance field, when `problem` (from any start) among the same static
    /// threats and bounds, with `config`'s guidance settings, may keep it.
    fn field_for(&self, problem: &Problem, config: &PlannerConfig) -> Option<Arc<DistanceField>> {
        let (threats, bounds) = self.world.as_ref()?;
        let key = GuidanceKey { start: self.key.start, ..GuidanceKey::of(problem, config) };
        let same_world = problem.world.shares_threats(threats) && problem.world.bounds == *bounds;
        (key == self.key && same_world && problem.vertical.is_none()).then(|| self.field.clone()).flatten()
    }

    /// The exact tangent graph at the safety margin gives the field its anchors and a guide; the
    /// graph at margin + slack gives a guide whose station chords stay clear, preferred unless the
    /// slack closes a gap and costs more than 2% of length. Last resort: the field's own grid route.
    /// `until` (a deadline, a cancel): when the distance field is not finished by then, the plan
    /// does without it (the straight-line cost-to-go), so a tight real-time budget is kept on maps
    /// where the field is slow, and a cancel stops the build as it stops the search.
    pub fn build(problem: &Problem, config: &PlannerConfig, until: Until<'_>) -> Self {
        Self::build_reusing(problem, config, until, None)
    }

    /// As `build`, keeping `previous`'s distance field where it was built among the same static
    /// threats and bounds, for the same goal, margin, band and guidance settings, from any start:
    /// a re-plan from where the UAV is then rebuilds only the tangent graphs and the guides. The
    /// field is the distance to the goal. Its anchors are tangent points with their exact
    /// distances to the goal, which no start changes, so it stays a valid cost-to-go; it differs
    /// from a fresh build's only by the anchors at each start's own tangent points.
    pub fn build_reusing(
        problem: &Problem,
        config: &PlannerConfig,
        until: Until<'_>,
        previous: Option<&Guidance>,
    ) -> Self {
        let key = GuidanceKey::of(problem, config);
        let cells = match (config.cost_to_go, config.encoding) {
            (CostToGo::Field { cells }, _) => cells,
            (CostToGo::StraightLine, Encoding::Guide { .. }) => 64,
            (CostToGo::StraightLine, Encoding::Straight) => {
                return Self::without_field(None, None, key);
            }
        };
        if let Some(v) = &problem.vertical {
            return Self::terrain(problem, v, config, key, until);
        }
        let kept = previous.and_then(|g| g.field_for(problem, config));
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
            if kept.is_none() {
                anchors.extend(exact.anchors());
            }
            if slack.start_distance() <= 1.02 * exact.start_distance() {
                candidates.push(slack.route(ARC_STEP));
            }
            candidates.push(exact.route(ARC_STEP));
        }
        let reused_field = kept.is_some();
        let (field, complete) = match kept {
            Some(field) => (field, true),
            None => {
                let (field, complete) = DistanceField::build_until(world, problem.goal, margin, cells, &anchors, until);
                (Arc::new(field), complete)
            }
        };
        if complete {
            candidates.push(field.guide(world, problem.start, margin));
        }
        let mut guide = candidates.into_iter().flatten().find(clear);
        let mut tangent_graphs = if small { 2 } else { 0 };
        if guide.is_none() && !small && !until.reached() {
            tangent_graphs = 1;
            // Past the limit the field's grid guides, but it can close a passage narrower than a
            // cell: it must not be the only judge of whether a route exists. The exact graph, for as
            // long as the deadline allows, decides.
            let exact = TangentGraph::build_until(world, margin + 1e-6, problem.start, problem.goal, until);
            guide = exact.and_then(|g| g.route(ARC_STEP)).filter(clear);
        }
        let field = (complete && config.cost_to_go != CostToGo::StraightLine).then_some(field);
        let world = Some((world.threats_shared(), world.bounds));
        Self { field, guide, terrain: None, departure: None, tangent_graphs, reused_field, key, world }
    }

    /// A guidance with no distance field (the 3-D one's terrain field and departure added by the
    /// caller).
    fn without_field(guide: Option<Vec<Point>>, terrain: Option<TerrainField>, key: GuidanceKey) -> Self {
        Self { field: None, guide, terrain, departure: None, tangent_graphs: 0, reused_field: false, key, world: None }
    }

    /// The 3-D guidance: the terrain-aware field (`TerrainField`) and its route from the start; none
    /// when `until` came first (the plan then goes on with the straight-line cost-to-go).
    fn terrain(problem: &Problem, v: &Vertical, config: &PlannerConfig, key: GuidanceKey, until: Until<'_>) -> Self {
        let none = Self::without_field(None, None, key);
        let build =
            |start| TerrainField::build_until(v, &problem.world, start, problem.goal, problem.safety_margin, until);
        let focused = focus_pays(problem, v);
        let Some(mut field) = build(focused.then_some(problem.start)) else { return none };
        let mut found = Self::terrain_guide(problem, v, &field, field.is_focused());
        // A goal-directed field that finds no feasible way from the start (no route, a route no
        // profile flies, no departure where one is needed) may have stopped short of it, or kept
        // other labels than the whole sweep would: the whole sweep decides.
        if field.is_focused() && found.is_none() {
            let Some(full) = build(None) else { return none };
            field = full;
            found = Self::terrain_guide(problem, v, &field, false);
        }
        let (departure, guide) = found.unwrap_or((None, None));
        let guide = guide.filter(|g| problem.world.path_bounds_margin(g) >= 0.0);
        let terrain = (config.cost_to_go != CostToGo::StraightLine).then_some(field);
        Self { departure, ..Self::without_field(guide, terrain, key) }
    }

    /// The departure (when the start needs one) and the guide of `field` from the start, string-pulled
    /// (a route the start cannot leave at its altitude is kept as it is); None when it has no route
    /// from the start, or, when `strict`, when that route is infeasible or there is no departure
    /// where one is needed and the field's focus left part of the departure's window unlabelled.
    #[allow(clippy::type_complexity)]
    fn terrain_guide(
        problem: &Problem,
        v: &Vertical,
        field: &TerrainField,
        strict: bool,
    ) -> Option<(Option<(Vec<Point>, f64)>, Option<Vec<Point>>)> {
        let departure = field.departure(v, problem.start, v.start_altitude);
        if strict
            && departure.is_none()
            && field.needs_departure(problem.start, v.start_altitude)
            && !field.complete_near(problem.start)
        {
            return None;
        }
        let (from, z) = match &departure {
            Some((points, z)) => (points[points.len() - 1], *z),
            None => (problem.start, v.start_altitude),
        };
        let mut route = field.route(from, z)?;
        route.dedup(); // a departure ends on a cell's centre, where the route's first step goes
        let (guide, feasible) = pull(problem, v, &route, z);
        if strict && !feasible {
            return None;
        }
        Some((departure, Some(guide)))
    }
}

/// Whether a goal-directed terrain field saves much over the whole sweep: when the ellipse of paths
/// 10% longer than the straight line between the ends (about what such a sweep labels where the
/// route is nearly straight) covers under two fifths of the grid (Jacksboro's 25-30 km crossings:
/// 32-35%). Where the ends span the map (MetaBox's corner to corner: about half) it would label most
/// cells anyway, at a goal-directed sweep's higher cost a cell, and the labels it keeps, in another
/// order than the whole sweep's, gave worse guides there.
fn focus_pays(problem: &Problem, v: &Vertical) -> bool {
    let g = &v.ground;
    let half = 0.5 * (problem.goal - problem.start).norm();
    let a = 1.1 * half;
    let ellipse = std::f64::consts::PI * a * (a * a - half * half).sqrt();
    ellipse < 0.4 * (g.rows as f64 * g.dy) * (g.cols as f64 * g.dx)
}

/// The route through cell centres string-pulled: from each kept point, the farthest later point it
/// can go straight to with the whole path still admitting a feasible profile (from altitude `z` at
/// its first point to the goal's) and clear of the threats, found by doubling the jump and then
/// halving it (each try one exact profile of the whole path). A route that is not feasible itself
/// is returned as it is; with whether it was.
fn pull(problem: &Problem, v: &Vertical, route: &[Point], z: f64) -> (Vec<Point>, bool) {
    let margin = problem.safety_margin;
    let mut scratch = DecodeScratch::default();
    let mut targets = Vec::new();
    let mut feasible = |path: &[Point]| {
        targets.clear();
        targets.resize(path.len(), v.agl_low);
        v.decode(path, z, Some(v.goal_altitude), &targets, margin, &mut scratch).violation == 0.0
    };
    if !feasible(route) {
        return (route.to_vec(), false);
    }
    if route.len() < 3 {
        return (route.to_vec(), true);
    }
    let world = &problem.world;
    let mut out = vec![route[0]];
    let mut candidate = Vec::with_capacity(route.len());
    let mut i = 0;
    while i + 1 < route.len() {
        let mut joins = |j: usize, out: &[Point]| {
            let last = out[out.len() - 1];
            if !world.static_path_clear(&[last, route[j]], margin) {
                return false;
            }
            candidate.clear();
            candidate.extend_from_slice(out);
            candidate.extend_from_slice(&route[j..]);
            feasible(&candidate)
        };
        // The next point always joins (the route is feasible); double the jump while it does.
        let (mut good, mut step) = (i + 1, 2);
        while i + step < route.len() && joins(i + step, &out) {
            good = i + step;
            step *= 2;
        }
        let mut bad = (i + step).min(route.len());
        while bad - good > 1 {
            let mid = (good + bad) / 2;
            if joins(mid, &out) { good = mid } else { bad = mid }
        }
        out.push(route[good]);
        i = good;
    }
    (out, true)
}

/// Where the straight line `from`-`to` crosses station `i`'s normal line, as an offset.
pub(crate) fn offset_toward(frame: &Frame, i: usize, from: &Point, to: &Point) -> f64 {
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
pub(crate) fn offset_on_route(frame: &Frame, i: usize, route: &[Point]) -> f64 {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::plan_guided;
    use crate::scenarios::paper_problem;
    use crate::world::World;

    fn from(problem: &Problem, x: f64, y: f64) -> Problem {
        // As the loop's `from_here`: the same world (its threats shared), another start, validated.
        let p = problem;
        Problem::new(p.world.clone(), Point::new(x, y), p.goal, p.start_time, p.speed, p.safety_margin, p.weights)
            .expect("a start clear of the threats")
    }

    #[test]
    fn a_new_start_keeps_the_field_and_rebuilds_the_graphs_and_the_guide() {
        let config = PlannerConfig::default();
        let first_problem = paper_problem().expect("the paper's scenario is valid");
        let first = Guidance::build(&first_problem, &config, Until::NEVER);
        assert!(!first.reused_field());
        for (x, y) in [(10.0, 30.0), (60.0, 10.0), (70.0, 85.0)] {
            let moved = from(&first_problem, x, y);
            let kept = Guidance::build_reusing(&moved, &config, Until::NEVER, Some(&first));
            let fresh = Guidance::build(&moved, &config, Until::NEVER);
            assert!(kept.reused_field() && !fresh.reused_field());
            let (Some(k), Some(f)) = (&kept.field, &first.field) else { panic!("both have a field") };
            assert!(Arc::ptr_eq(k, f), "the field is shared, not rebuilt");
            // The guide is the new start's (the tangent graph's route, as a fresh build picks it).
            assert_eq!(kept.guide, fresh.guide);
            assert_eq!(kept.guide.as_ref().and_then(|g| g.first()), Some(&moved.start));
            assert!(kept.fits(&moved, &config));
            // The kept field is still the distance to the goal from the new start: within 1% of the
            // exact shortest route (the tangent graph's), as the fresh field is.
            let exact =
                TangentGraph::build(&moved.world, moved.safety_margin + 1e-6, moved.start, moved.goal).start_distance();
            for field in [k, fresh.field.as_ref().expect("a field")] {
                let v = field.value(&moved.start);
                assert!((v - exact).abs() <= 0.01 * exact, "({x}, {y}): field {v} against exact {exact}");
            }
            // And it plans as well: feasible, within 0.5% of the fresh guidance's plan.
            let with_kept = plan_guided(&moved, &config, Some(7), &[], &kept).expect("plans");
            let with_fresh = plan_guided(&moved, &config, Some(7), &[], &fresh).expect("plans");
            assert!(with_kept.feasible && with_fresh.feasible);
            let (a, b) = (with_kept.terms.length, with_fresh.terms.length);
            assert!((a - b).abs() <= 0.005 * b, "({x}, {y}): {a} km with the kept field, {b} fresh");
        }
    }

    #[test]
    fn a_field_is_kept_only_for_the_same_goal_margin_band_settings_and_shared_threats() {
        let config = PlannerConfig::default();
        let problem = paper_problem().expect("the paper's scenario is valid");
        let first = Guidance::build(&problem, &config, Until::NEVER);
        let moved = from(&problem, 10.0, 30.0);
        let kept =
            |p: &Problem, c: &PlannerConfig| Guidance::build_reusing(p, c, Until::NEVER, Some(&first)).reused_field();
        assert!(kept(&moved, &config));
        assert!(!kept(&Problem { goal: Point::new(95.0, 99.0), ..moved.clone() }, &config));
        assert!(!kept(&Problem { safety_margin: 0.5, ..moved.clone() }, &config));
        let mut wider = moved.clone();
        wider.weights.danger_band = 2.0;
        assert!(!kept(&wider, &config));
        let coarser = PlannerConfig { cost_to_go: CostToGo::Field { cells: 32 }, ..config };
        assert!(!kept(&moved, &coarser));
        // Equal threats in a world of their own: not the same world as far as a kept field knows.
        let rebuilt = World::new(moved.world.bounds, moved.world.threats().to_vec(), vec![]);
        assert!(!kept(&Problem { world: rebuilt, ..moved.clone() }, &config));
        // A re-plan's world among moving obstacles shares the threats: kept.
        let among = moved.world.with_moving(vec![]);
        assert!(kept(&Problem { world: among, ..moved.clone() }, &config));
        // No field to keep: the straight-line cost-to-go keeps none.
        let straight = PlannerConfig { cost_to_go: CostToGo::StraightLine, ..config };
        let without = Guidance::build(&problem, &straight, Until::NEVER);
        assert!(!Guidance::build_reusing(&moved, &straight, Until::NEVER, Some(&without)).reused_field());
    }
}
