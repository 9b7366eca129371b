//! A 3-D block's cost-to-go along the guide: what the rest of the route costs when the UAV rejoins
//! the guide at the block's last station, and the altitudes there from which that rest can be flown.
//!
//! In 3-D the terrain field's value is a poor cost-to-go for a block: its 16-neighbour metric errs
//! by up to 4%, it leaves out the climbing still to come (weighted like length), and it knows nothing
//! of the altitude a block should end at for the ridge after it. A block that ends low in a valley
//! looks cheap and the next one cannot climb out: on Jacksboro's crossings the blocks' own estimates
//! of the whole cost were 1-2 km under what their paths cost, and every plan the swarm returned cost
//! 0.5-37% more than its guide. The guide (string-pulled against the exact profile, so it flies) is
//! decoded once, whole, with each station's guide point inserted as a vertex: at each station its
//! backward pass gives the altitudes from which the rest of the guide is flyable within the band
//! and the climb limits, and its forward pass the rest's cost (3-D length, climb, turns and threat
//! exposure, weighed as the evaluator and the climb weight weigh them). A block ending at station i
//! is then decoded to end within that window and charged that cost plus the way back onto the guide
//! (the horizontal distance to the station's guide point and any height it must regain): a real
//! completion's cost, so a block's score is what a whole route through it would cost, and the guide
//! seed's blocks score the guide's own cost. Built where the guide flies; elsewhere the blocks keep
//! the terrain field.

use crate::cost::{Evaluator, Problem};
use crate::encoding::Frame;
use crate::geometry::{Point, closest_parameter};
use crate::vertical::{DecodeScratch, Vertical};

/// What is left of the guide after each station (see the module docs).
#[derive(Clone, Debug)]
pub struct Lookahead {
    stations: Vec<Ahead>,
}

#[derive(Clone, Copy, Debug)]
struct Ahead {
    /// The guide's point at the station and its altitude there, m.
    point: Point,
    altitude: f64,
    /// The altitudes there from which the rest of the guide flies (the interval of the backward
    /// pass that holds the guide's own altitude).
    window: (f64, f64),
    /// The rest's cost from the station.
    cost: f64,
}

/// Where along `route` (segment index, parameter in it) the point nearest `p` lies.
fn position_on(route: &[Point], p: &Point) -> (usize, f64) {
    let mut best = (0, 0.0, f64::INFINITY);
    for (k, w) in route.windows(2).enumerate() {
        let t = closest_parameter(p, &w[0], &w[1]);
        let d = (w[0] + (w[1] - w[0]) * t - p).norm();
        if d < best.2 {
            best = (k, t, d);
        }
    }
    (best.0, best.1)
}

impl Lookahead {
    /// The lookahead of `route` (the guide, from the chain's anchor at `altitude`, its target
    /// `anchor_target` m above the ground, to the goal, its target `goal_target`) at the points
    /// where it crosses the frame's stations (`offsets`); None when the guide's profile does not keep
    /// every constraint or the stations do not follow each other along it.
    #[allow(clippy::too_many_arguments)]
    pub fn build(
        problem: &Problem,
        v: &Vertical,
        route: &[Point],
        frame: &Frame,
        offsets: &[f64],
        altitude: f64,
        anchor_target: f64,
        goal_target: f64,
    ) -> Option<Self> {
        if route.len() < 2 || offsets.len() != frame.len() {
            return None;
        }
        // The route with each station's guide point inserted where it lies along it.
        let mut points = vec![route[0]];
        let mut station_vertex = Vec::with_capacity(offsets.len());
        let mut at = (0, 0.0);
        for (i, &y) in offsets.iter().enumerate() {
            let q = frame.point(i, y);
            let here = position_on(route, &q);
            if here.0 < at.0 || (here.0 == at.0 && here.1 < at.1) {
                return None; // the stations double back along the route
            }
            points.extend_from_slice(&route[at.0 + 1..=here.0]);
            points.push(q);
            station_vertex.push(points.len() - 1);
            at = here;
        }
        points.extend_from_slice(&route[at.0 + 1..]);
        let mut targets = vec![v.default_target(); points.len()];
        let last = points.len() - 1;
        (targets[0], targets[last]) = (anchor_target, goal_target);
        let mut scratch = DecodeScratch::default();
        let terms = v.decode(&points, altitude, Some(v.goal_altitude), &targets, problem.safety_margin, &mut scratch);
        if terms.violation > 0.0 {
            return None;
        }
        let evaluator = Evaluator::new(problem, last, 0.0);
        let (knots, altitudes) = scratch.knots();
        // Each leg's cost (leg k from point k to k + 1): its 3-D length and climb from the profile,
        // its exposure and the turn onto it from the evaluator, its deviation from a preferred height.
        let mut rest_from = vec![0.0; points.len()];
        for k in (0..last).rev() {
            let (first, end) = (scratch.vertex_knot(k), scratch.vertex_knot(k + 1));
            let (mut length, mut climb) = (0.0, 0.0);
            for j in first..end {
                let dz = (altitudes[j + 1] - altitudes[j]) / 1000.0;
                length += ((knots[j + 1] - knots[j]).norm().powi(2) + dz * dz).sqrt();
                climb += dz.max(0.0);
            }
            let heading = (k > 0).then(|| points[k] - points[k - 1]);
            let mut leg = evaluator.terms(&points[k..k + 2], problem.start_time, heading);
            if leg.violation > 0.0 {
                return None;
            }
            leg.length = length;
            let deviation = v.deviation_cost(v.deviation_between(&scratch, first, end));
            rest_from[k] = rest_from[k + 1] + evaluator.total(&leg, 0.0) + v.climb_weight * climb + deviation;
        }
        let stations = station_vertex
            .iter()
            .map(|&vertex| {
                let k = scratch.vertex_knot(vertex);
                let z = altitudes[k];
                let window = scratch.reach_at(k).iter().copied().find(|&(lo, hi)| lo <= z && z <= hi).unwrap_or((z, z));
                Ahead { point: points[vertex], altitude: z, window, cost: rest_from[vertex] }
            })
            .collect();
        Some(Self { stations })
    }

    /// The altitudes a block ending at station `i` must end within.
    pub fn window(&self, i: usize) -> (f64, f64) {
        self.stations[i].window
    }

    /// The cost to go of a block ending at `end`, altitude `z`, at station `i`: the least, over that
    /// station and the later ones, of the guide's rest from there plus the straight way there
    /// (`length_weight` per km) and the height to regain (`climb_weight` per km).
    pub fn cost_to_go(&self, i: usize, end: &Point, z: f64, length_weight: f64, climb_weight: f64) -> f64 {
        self.stations[i..]
            .iter()
            .map(|a| {
                a.cost + length_weight * (end - a.point).norm() + climb_weight * (a.altitude - z).max(0.0) / 1000.0
            })
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PlannerConfig;
    use crate::cost::CostWeights;
    use crate::geometry::point_segment_distance;
    use crate::guidance::{Guidance, offset_on_route};
    use crate::termination::Until;
    use crate::world::{Bounds, World};

    /// The tests' band (`testing::band_over`) over `z` (100 x 200 cells of 0.1 km).
    fn problem(z: Vec<f64>, start: Point, goal: Point) -> Problem {
        let world = World::new(Bounds::new(0.0, 20.0, 0.0, 10.0).expect("bounds"), vec![], vec![]);
        Problem::new(world, start, goal, 0.0, 0.05, 0.0, CostWeights::default())
            .expect("problem")
            .with_vertical(crate::testing::band_over(100, 200, z))
            .expect("3-D problem")
    }

    /// The problem's guide, frame and lookahead from its start.
    fn lookahead_of(problem: &Problem) -> (Vec<Point>, Frame, Vec<f64>, Lookahead) {
        let config = PlannerConfig::default();
        let guidance = Guidance::build(problem, &config, Until::NEVER);
        let guide = guidance.guide.clone().expect("a guide");
        let frame = Frame::along_route(&guide, config.control_points, &problem.world.bounds, 15.0).expect("frame");
        let offsets: Vec<f64> = (0..frame.len()).map(|i| offset_on_route(&frame, i, &guide)).collect();
        let v = problem.vertical.as_deref().expect("3-D");
        let target = 130.0 - v.ground.at(&problem.start).0;
        let goal_target = 130.0 - v.ground.at(&problem.goal).0;
        let l = Lookahead::build(problem, v, &guide, &frame, &offsets, 130.0, target, goal_target).expect("flies");
        (guide, frame, offsets, l)
    }

    #[test]
    fn over_flat_ground_the_rest_is_the_distance_left_and_a_low_end_pays_its_climb() {
        // Ends at cells' centres: the field's route runs along a row of centres, pulled straight.
        let p = problem(vec![100.0; 20_000], Point::new(1.05, 5.05), Point::new(18.95, 5.05));
        let (_, frame, offsets, l) = lookahead_of(&p);
        for (i, &y) in offsets.iter().enumerate() {
            let q = frame.point(i, y);
            // Level at 130 m along a straight guide: what is left is the straight distance.
            // (To a micrometre of climb: the profile keeps a millimetre inside the band at the
            // cells' edges, `BAND_SLACK_M`, so it rises that much off the band's floor once.)
            let got = l.cost_to_go(i, &q, 130.0, 1.0, 1.0);
            assert!((got - (18.95 - q.x)).abs() < 1e-5, "station {i}: {got} at {q:?}");
            assert!(l.window(i).0 <= 130.0 && 130.0 <= l.window(i).1);
            // 20 m lower it must climb them back (weighted like length).
            assert!((l.cost_to_go(i, &q, 110.0, 1.0, 1.0) - (18.95 - q.x) - 0.02).abs() < 1e-5);
            // 0.3 km off the line it rejoins it (at a later station: no more than the way across
            // plus the rest), never for less than the straight way to the goal.
            let off = q + Point::new(0.0, 0.3);
            let rest = l.cost_to_go(i, &off, 130.0, 1.0, 1.0);
            assert!(rest <= 18.95 - q.x + 0.3 + 1e-5 && rest >= (p.goal - off).norm() - 1e-9);
        }
    }

    #[test]
    fn the_rest_from_a_station_is_what_flying_the_guide_from_there_costs() {
        // A ridge across the way (150 m up over 3 km each side of x = 9): the guide climbs and
        // descends, and what is left from each station counts that climb.
        let z = (0..20_000)
            .map(|k| {
                let x = ((k % 200) as f64 + 0.5) * 0.1;
                100.0 + (150.0 * (1.0 - (x - 9.0).abs() / 3.0)).max(0.0)
            })
            .collect();
        let p = problem(z, Point::new(1.0, 2.0), Point::new(19.0, 2.0));
        let v = p.vertical.as_deref().expect("3-D");
        let (guide, frame, offsets, l) = lookahead_of(&p);
        let evaluator = Evaluator::new(&p, 64, 0.0);
        let mut scratch = DecodeScratch::default();
        for i in [0, 5, 9, 14] {
            let q = frame.point(i, offsets[i]);
            let z = l.stations[i].altitude;
            // The guide from the station on, decoded anew from the altitude it has there.
            let k = guide.windows(2).position(|w| point_segment_distance(&q, &w[0], &w[1]) < 1e-9).expect("on it");
            let mut rest = vec![q];
            rest.extend_from_slice(&guide[k + 1..]);
            let mut targets = vec![v.agl_low; rest.len()];
            targets[0] = z - v.ground.at(&q).0;
            *targets.last_mut().expect("goal") = 130.0 - v.ground.at(&p.goal).0;
            let profile = v.decode(&rest, z, Some(v.goal_altitude), &targets, 0.0, &mut scratch);
            assert_eq!(profile.violation, 0.0);
            let heading = guide[k + 1] - guide[k];
            let mut terms = evaluator.terms(&rest, 0.0, Some(heading));
            terms.length = profile.length;
            let cost = evaluator.total(&terms, 0.0) + v.climb_weight * profile.climb;
            // (`cost_to_go` may take a later station's rest and the straight way there: it is the
            // station's own rest that is the guide's.)
            let got = l.stations[i].cost;
            // (The whole decode and this one cross the same cells from the same altitude; they
            // differ by the band's and the grade's rounding allowances at their first knot.)
            assert!((got - cost).abs() < 1e-4 * cost, "station {i}: {got} against {cost}");
            assert!(l.cost_to_go(i, &q, z, 1.0, 1.0) <= got);
            assert!(profile.climb > 0.0 || q.x > 9.0, "station {i} before the ridge climbs");
        }
    }
}
