//! The planning problem and its cost: a weighted sum of path length, threat exposure and turning,
//! plus a collision penalty that puts every path that violates the safety margin or leaves the map
//! above every path that does neither.
//!
//! Threat exposure is the length of path flown inside a danger band of width `danger_band` around each
//! threat (inflated by the safety margin), weighted by `(1 - e / band)^2` where `e` is the distance to
//! the inflated boundary: 1 at the boundary, falling smoothly to 0 at the band's outer edge. It is the
//! integral form of the literature's per-segment threat cost (anchors section 4): it does not depend
//! on how finely the path is divided, and for circles it has a closed form, so it is exact.

use crate::error::{MAX_COORDINATE, MIN_SIZE, PlanError, Result, finite, number, speed as speed_in_range};
use crate::geometry::{EllipseShape, Point, point_segment_distance, segment_ellipse_clearance_estimate, turn_angle};
use crate::vertical::Vertical;
use crate::world::{MovingObstacle, SegmentThreats, Threat, World};
use std::sync::Arc;

/// Largest cost weight: with the map's size bounded, every cost stays finite (fuzzing found 1e300
/// weights overflowing a path's cost to infinity).
pub const MAX_WEIGHT: f64 = 1e6;

/// Narrowest danger band, km (a metre).
pub const MIN_DANGER_BAND: f64 = 1e-3;

/// Weights of the cost terms and the shape of the danger band.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostWeights {
    /// Per km of path.
    pub length: f64,
    /// Per km of exposure.
    pub threat: f64,
    /// Per radian of heading change at the control points.
    pub turn: f64,
    /// Width of the band, km beyond the safety margin, in which a threat costs exposure.
    pub danger_band: f64,
    /// Cost per km of violation depth, on top of the penalty floor.
    pub penalty_slope: f64,
}

impl Default for CostWeights {
    fn default() -> Self {
        Self { length: 1.0, threat: 1.0, turn: 0.5, danger_band: 1.0, penalty_slope: 100.0 }
    }
}

impl CostWeights {
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("weights.length", self.length),
            ("weights.threat", self.threat),
            ("weights.turn", self.turn),
            ("weights.penalty_slope", self.penalty_slope),
        ] {
            if !(v.is_finite() && (0.0..=MAX_WEIGHT).contains(&v)) {
                return Err(PlanError::config(name, number(v), format!("must be >= 0 and <= {MAX_WEIGHT:e}")));
            }
        }
        // The closed-form exposure divides by the band squared: below a metre it cancels catastrophically.
        if !(self.danger_band.is_finite() && (MIN_DANGER_BAND..=MAX_COORDINATE).contains(&self.danger_band)) {
            return Err(PlanError::config(
                "weights.danger_band",
                number(self.danger_band),
                format!("must be between {MIN_DANGER_BAND} and {MAX_COORDINATE} km"),
            ));
        }
        Ok(())
    }
}

/// Everything that defines one planning query.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    pub world: World,
    pub start: Point,
    pub goal: Point,
    /// Time at which the UAV is at `start`, s (moving obstacles are indexed by absolute time).
    pub start_time: f64,
    /// km/s.
    pub speed: f64,
    /// Minimum distance, km, a feasible path keeps from every threat boundary.
    pub safety_margin: f64,
    pub weights: CostWeights,
    /// The vertical part of a 3-D problem (None: the 2-D problem in the horizontal plane).
    pub vertical: Option<Arc<Vertical>>,
}

impl Problem {
    pub fn new(
        world: World,
        start: Point,
        goal: Point,
        start_time: f64,
        speed: f64,
        safety_margin: f64,
        weights: CostWeights,
    ) -> Result<Self> {
        for (name, p) in [("start", start), ("goal", goal)] {
            finite(&format!("{name}[0]"), p.x)?;
            finite(&format!("{name}[1]"), p.y)?;
            if !world.bounds.contains(&p) {
                return Err(PlanError::input(name, format!("({}, {})", p.x, p.y), "lies outside the map bounds"));
            }
            for (i, t) in world.threats().iter().enumerate() {
                if t.point_clearance(&p) < 0.0 {
                    return Err(PlanError::input(
                        name,
                        format!("({}, {})", p.x, p.y),
                        format!("lies inside threats[{i}]"),
                    ));
                }
            }
        }
        // Closer than a millimetre the axis's length underflows or rounds to nothing (hypothesis found
        // a goal 1e-306 km from the start that passed here and failed in the frame).
        if (goal - start).norm() < MIN_SIZE {
            return Err(PlanError::input(
                "goal",
                format!("({}, {})", number(goal.x), number(goal.y)),
                format!("must differ from start by at least {MIN_SIZE} km"),
            ));
        }
        finite("start_time", start_time)?;
        speed_in_range("uav_speed", speed)?;
        crate::error::margin("safety_margin", safety_margin)?;
        weights.validate()?;
        Ok(Self { world, start, goal, start_time, speed, safety_margin, weights, vertical: None })
    }

    /// This problem in three dimensions: `vertical`'s band, limits and volumes over its ground. The
    /// map must lie on the ground's grid and the ends' altitudes inside the band there.
    pub fn with_vertical(self, vertical: Vertical) -> Result<Self> {
        vertical.validate()?;
        self.with_shared_vertical(Arc::new(vertical))
    }

    /// `with_vertical` for an already validated vertical part, shared (a re-plan's problems share
    /// their scenario's).
    pub fn with_shared_vertical(mut self, vertical: Arc<Vertical>) -> Result<Self> {
        let b = &self.world.bounds;
        let corners = [Point::new(b.xmin, b.ymin), Point::new(b.xmax, b.ymax)];
        if !vertical.ground.covers(&corners[0], &corners[1]) {
            let (x0, x1, y0, y1) = vertical.ground.extent();
            return Err(PlanError::input(
                "terrain",
                format!("grid x {x0}..{x1}, y {y0}..{y1} km"),
                format!("must cover the map bounds ({}, {}, {}, {})", b.xmin, b.xmax, b.ymin, b.ymax),
            ));
        }
        for (name, p, z) in [
            ("start_altitude_m", self.start, vertical.start_altitude),
            ("goal_altitude_m", self.goal, vertical.goal_altitude),
        ] {
            let (lo, hi) = vertical.band_at(&p);
            if !(lo <= z && z <= hi) {
                return Err(PlanError::input(
                    name,
                    z,
                    format!("must lie in the band above the ground there ({lo:.1} to {hi:.1} m)"),
                ));
            }
        }
        self.vertical = Some(vertical);
        Ok(self)
    }

    fn obstacle_count(&self) -> usize {
        self.world.threats().len() + self.world.moving.len()
    }
}

/// The terms of one path's cost, unweighted.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CostTerms {
    pub length: f64,
    pub exposure: f64,
    pub turn: f64,
    /// Total depth, km, by which segments come closer than the safety margin to obstacles, plus the
    /// distance of vertices outside the map. Zero for a feasible path.
    pub violation: f64,
}

impl CostTerms {
    /// Adds `other`'s terms to these (the terms of a polyline are the sums over its parts).
    pub fn add(&mut self, other: &CostTerms) {
        self.length += other.length;
        self.exposure += other.exposure;
        self.turn += other.turn;
        self.violation += other.violation;
    }
}

/// Polyline length.
pub fn length(points: &[Point]) -> f64 {
    points.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

/// Sum of the unsigned heading changes at the interior vertices (zero-length segments ignored).
pub fn turning(points: &[Point]) -> f64 {
    let mut total = 0.0;
    let mut heading: Option<Point> = None;
    for w in points.windows(2) {
        let d = w[1] - w[0];
        if d.norm_squared() == 0.0 {
            continue;
        }
        if let Some(h) = heading {
            total += turn_angle(&h, &d);
        }
        heading = Some(d);
    }
    total
}

/// Closed-form exposure of segment `a`-`b` to a disc of radius `radius` (already inflated by the
/// margin) about `center`: the integral of min(1, (1 - e / band)^2) over the part of the segment
/// within `band` of the boundary, `e` the distance to the boundary.
pub fn circle_exposure(a: &Point, b: &Point, center: &Point, radius: f64, band: f64) -> f64 {
    let ab = b - a;
    disc_terms(a, &ab, ab.norm(), center, radius, band).0
}

/// Exposure (as `circle_exposure`) and violation depth (how far the segment enters the disc) of the
/// segment from `a` along `ab`, of length `len` (the caller has it), against a disc of radius `radius`.
#[inline]
fn disc_terms(a: &Point, ab: &Point, len: f64, center: &Point, radius: f64, band: f64) -> (f64, f64) {
    let outer = radius + band;
    let rel = center - a;
    if len == 0.0 {
        return (0.0, (radius - rel.norm()).max(0.0));
    }
    // In u, the distance along the line from the foot of the perpendicular from the centre, the
    // segment spans [ua, ub]; the centre lies h off the line.
    let inverse = 1.0 / len;
    let s0 = rel.dot(ab) * inverse;
    let h = (ab.x * rel.y - ab.y * rel.x).abs() * inverse;
    if h >= outer {
        return (0.0, 0.0);
    }
    let (ua, ub) = (-s0, len - s0);
    let nearest = ua.max(0.0).min(ub);
    let nearest_squared = h * h + nearest * nearest;
    if nearest_squared >= outer * outer {
        return (0.0, 0.0);
    }
    let violation = if nearest_squared < radius * radius { radius - nearest_squared.sqrt() } else { 0.0 };
    // The band is band_inner <= |u| <= band_outer; rho = sqrt(h^2 + u^2) is known at both edges.
    let band_outer = (outer * outer - h * h).sqrt();
    let (band_inner, rho_inner) = if h < radius { ((radius * radius - h * h).sqrt(), radius) } else { (0.0, h) };
    let mut total = 0.0;
    // Inside the inflated disc exposure is capped at 1 per km; the violation term handles the rest.
    let (lo, hi) = (ua.max(-band_inner), ub.min(band_inner));
    if hi > lo {
        total += hi - lo;
    }
    // Either side of the foot, in |u|: the segment spans [from, to].
    for (from, to) in [(ua.max(0.0), ub), ((-ub).max(0.0), -ua)] {
        let (lo, hi) = (from.max(band_inner), to.min(band_outer));
        if hi > lo {
            let rho = |u: f64, edge: f64, at_edge: f64| if u == edge { at_edge } else { (h * h + u * u).sqrt() };
            let (rho_lo, rho_hi) = (rho(lo, band_inner, rho_inner), rho(hi, band_outer, outer));
            // G(u) = integral of (outer - rho)^2 du = (outer^2 + h^2) u + u^3 / 3 - outer (u rho + h^2
            // asinh(u / h)), and asinh(hi / h) - asinh(lo / h) = ln((hi + rho_hi) / (lo + rho_lo)):
            // one logarithm per side, where libm's asinh costs a hypot and a log1p per end.
            let log_term = if h > 0.0 { h * h * ((hi + rho_hi) / (lo + rho_lo)).ln() } else { 0.0 };
            let integral = (outer * outer + h * h) * (hi - lo) + (hi * hi * hi - lo * lo * lo) / 3.0
                - outer * (hi * rho_hi - lo * rho_lo + log_term);
            // The weight is in [0, 1], so each side lies in [0, its length]; the clamp removes the
            // rounding of the difference (large terms that nearly cancel).
            total += (integral / (band * band)).clamp(0.0, hi - lo);
        }
    }
    (total, violation)
}

/// Gauss-Legendre nodes and weights on [0, 1], 8 points.
#[allow(clippy::excessive_precision)]
const GAUSS_8: [(f64, f64); 8] = [
    (0.019_855_071_751_231_856, 0.050_614_268_145_188_13),
    (0.101_666_761_293_186_63, 0.111_190_517_226_687_24),
    (0.237_233_795_041_835_5, 0.156_853_322_938_943_64),
    (0.408_282_678_752_175_1, 0.181_341_891_689_180_99),
    (0.591_717_321_247_824_9, 0.181_341_891_689_180_99),
    (0.762_766_204_958_164_5, 0.156_853_322_938_943_64),
    (0.898_333_238_706_813_4, 0.111_190_517_226_687_24),
    (0.980_144_928_248_768_1, 0.050_614_268_145_188_13),
];

#[inline]
fn band_weight(e: f64, band: f64) -> f64 {
    if e >= band {
        0.0
    } else if e <= 0.0 {
        1.0
    } else {
        let x = 1.0 - e / band;
        x * x
    }
}

/// Exposure by 8-point Gauss-Legendre quadrature of the band weight of `clearance(s)`, s in [0, 1].
/// Used where no closed form exists (polygons, moving obstacles); the collision test stays exact.
fn quadrature_exposure(len: f64, band: f64, clearance: impl Fn(f64) -> f64) -> f64 {
    len * GAUSS_8.iter().map(|&(s, w)| w * band_weight(clearance(s), band)).sum::<f64>()
}

/// Gauss-Legendre nodes and weights on [0, 1], 4 points.
#[allow(clippy::excessive_precision)]
const GAUSS_4: [(f64, f64); 4] = [
    (0.069_431_844_202_973_71, 0.173_927_422_568_726_93),
    (0.330_009_478_207_571_87, 0.326_072_577_431_273_07),
    (0.669_990_521_792_428_1, 0.326_072_577_431_273_07),
    (0.930_568_155_797_026_3, 0.173_927_422_568_726_93),
];

/// The part [lo, hi] of [0, 1] where `p + d s` lies within the circle of radius `r` about the
/// origin (`None` where it never does).
#[inline]
fn clip_to_circle(p: &Point, d: &Point, r: f64) -> Option<(f64, f64)> {
    let dd = d.dot(d);
    if dd == 0.0 {
        return (p.dot(p) <= r * r).then_some((0.0, 1.0));
    }
    let half = p.dot(d) / dd;
    let disc = half * half - (p.dot(p) - r * r) / dd;
    if disc < 0.0 {
        return None;
    }
    let root = disc.sqrt();
    let (lo, hi) = ((-half - root).max(0.0), (-half + root).min(1.0));
    (hi > lo).then_some((lo, hi))
}

/// Exposure of the segment from `a` along `ab` (length `len`) to an ellipse: 4-point
/// Gauss-Legendre quadrature of the band weight over the part of the segment that can come within
/// `margin + band` of it (inside the circle of radius `max(a, b) + reach` about its centre, and
/// inside the ellipse scaled by `1 + reach / min(a, b)`, the bound of the unit-circle frame), where
/// the whole-segment rule spent most of its eight nodes on weight 0.
fn ellipse_exposure(e: &EllipseShape, a: &Point, ab: &Point, len: f64, margin: f64, band: f64) -> f64 {
    let reach = margin + band;
    let Some((lo1, hi1)) = clip_to_circle(&(a - e.center), ab, e.bounding_radius() + reach) else { return 0.0 };
    // The scaled frame: the ellipse is the unit circle there.
    let (pa, pd) = (e.to_local(a), e.to_local(&(a + ab)) - e.to_local(a));
    let scale = Point::new(1.0 / e.a, 1.0 / e.b);
    let (ua, ud) = (pa.component_mul(&scale), pd.component_mul(&scale));
    let Some((lo2, hi2)) = clip_to_circle(&ua, &ud, 1.0 + reach / e.a.min(e.b)) else { return 0.0 };
    let (lo, hi) = (lo1.max(lo2), hi1.min(hi2));
    if hi <= lo {
        return 0.0;
    }
    let width = hi - lo;
    len * width
        * GAUSS_4
            .iter()
            .map(|&(x, w)| w * band_weight(e.band_distance(&(a + ab * (lo + width * x)), reach) - margin, band))
            .sum::<f64>()
}

/// Exposure and violation of segment `a`-`b` (`ab` = b - a, of length `len`) against one static threat.
fn static_segment_terms(t: &Threat, a: &Point, b: &Point, ab: &Point, len: f64, margin: f64, band: f64) -> (f64, f64) {
    match t {
        Threat::Circle { center, r } => disc_terms(a, ab, len, center, r + margin, band),
        Threat::Ellipse(_) | Threat::Polygon(_) => {
            // Cheap rejection: no part of the threat can be within margin + band of the segment.
            if point_segment_distance(&t.center(), a, b) >= t.bounding_radius() + margin + band {
                return (0.0, 0.0);
            }
            // The exact distance is an iterative search: ask for it only where cheap bounds cannot
            // settle the question.
            // The violation's sign is exact (`segment_clear`); its size only steers the penalty, so
            // a segment inside an ellipse gets the cheaper estimate of its depth.
            let violation = if t.segment_clear(a, b, margin) {
                0.0
            } else {
                let clearance = match t {
                    Threat::Ellipse(e) => segment_ellipse_clearance_estimate(a, b, e),
                    _ => t.segment_clearance(a, b),
                };
                (margin - clearance).max(f64::MIN_POSITIVE)
            };
            if violation == 0.0 && t.segment_clear(a, b, margin + band) {
                return (0.0, 0.0);
            }
            let exposure = match t {
                // The band weight needs distances to a metre, not the exact root search's precision.
                Threat::Ellipse(e) => ellipse_exposure(e, a, ab, len, margin, band),
                _ => quadrature_exposure(len, band, |s| t.point_clearance(&(a + ab * s)) - margin),
            };
            (exposure, violation)
        }
    }
}

fn moving_segment_terms(
    m: &MovingObstacle,
    a: &Point,
    ta: f64,
    b: &Point,
    tb: f64,
    margin: f64,
    band: f64,
) -> (f64, f64) {
    let clearance = m.segment_clearance(a, ta, b, tb) - margin;
    if clearance >= band {
        return (0.0, 0.0);
    }
    let exposure = quadrature_exposure((b - a).norm(), band, |s| {
        let t = ta + s * (tb - ta);
        (a + (b - a) * s - m.position_at(t)).norm() - m.radius - margin
    });
    (exposure, (-clearance).max(0.0))
}

/// Steepest gradient a feasible 3-D path can have for the penalty floor's bound (a path steeper than its
/// limits is infeasible; limits beyond this are taken as this).
const MAX_GRADE: f64 = 1e3;

/// Evaluates polylines against a problem. Holds the penalty floor, which depends on how many segments
/// the paths it scores may have and on the largest cost-to-go it may be asked to add.
#[derive(Clone, Debug)]
pub struct Evaluator<'a> {
    pub problem: &'a Problem,
    penalty_floor: f64,
}

impl<'a> Evaluator<'a> {
    /// `max_segments`: the most segments any scored path has; `max_cost_to_go`: the largest value
    /// (in km, weighted like length) that will be added to a feasible path's cost.
    pub fn new(problem: &'a Problem, max_segments: usize, max_cost_to_go: f64) -> Self {
        let w = &problem.weights;
        let mut max_length = max_segments as f64 * problem.world.bounds.diagonal();
        let mut climb_bound = 0.0;
        if let Some(v) = &problem.vertical {
            // In 3-D a path is at most as steep as its limits allow, and climbs at most that.
            let grade = v.climb.max(v.descent).min(MAX_GRADE);
            max_length *= (1.0 + grade * grade).sqrt();
            climb_bound = v.climb_weight * max_length * v.climb.min(MAX_GRADE);
            // A preferred height's deviation is counted up to its cap over every km flown.
            if let Some(h) = &v.preferred {
                climb_bound += h.weight * max_length * v.deviation_cap(h) / 1000.0;
            }
        }
        // Exposure is at most 1 per km of path per obstacle, turning at most pi per vertex.
        let feasible_bound = w.length * (max_length + max_cost_to_go)
            + w.threat * max_length * problem.obstacle_count() as f64
            + w.turn * max_segments as f64 * std::f64::consts::PI
            + climb_bound;
        Self { problem, penalty_floor: feasible_bound + 1.0 }
    }

    /// The cost floor of any infeasible path: larger than every feasible path's cost.
    pub fn penalty_floor(&self) -> f64 {
        self.penalty_floor
    }

    /// Terms of the polyline `points` with the UAV at `points[0]` at time `t0`; `heading` is the
    /// direction it flew into `points[0]` (counts the first turn), if any.
    pub fn terms(&self, points: &[Point], t0: f64, heading: Option<Point>) -> CostTerms {
        self.terms_among(points, t0, heading, &self.problem.world)
    }

    /// As `terms`, with the threats near each segment from `near` (a corridor's precomputed lists
    /// give the same terms as the world's index, faster).
    pub fn terms_among(
        &self,
        points: &[Point],
        t0: f64,
        heading: Option<Point>,
        near: &impl SegmentThreats,
    ) -> CostTerms {
        let pb = self.problem;
        let (margin, band) = (pb.safety_margin, pb.weights.danger_band);
        let mut out = CostTerms::default();
        let mut t = t0;
        let mut prev_dir = heading;
        for p in points {
            out.violation += pb.world.bounds.outside_distance(p);
        }
        for (k, w) in points.windows(2).enumerate() {
            let (a, b) = (&w[0], &w[1]);
            let d = b - a;
            let len = d.norm();
            // Times matter only to moving obstacles (a division per segment otherwise wasted).
            let t1 = if pb.world.moving.is_empty() { t } else { t + len / pb.speed };
            let mut seg = CostTerms { length: len, ..CostTerms::default() };
            if len > 0.0 {
                if let Some(h) = prev_dir {
                    seg.turn = turn_angle(&h, &d);
                }
                prev_dir = Some(d);
            }
            near.near_segment(k, a, b, margin + band, |_, threat| {
                let (e, v) = static_segment_terms(threat, a, b, &d, len, margin, band);
                seg.exposure += e;
                seg.violation += v;
            });
            for m in &pb.world.moving {
                let (e, v) = moving_segment_terms(m, a, t, b, t1, margin, band);
                seg.exposure += e;
                seg.violation += v;
            }
            out.add(&seg);
            t = t1;
        }
        out
    }

    /// Scalar cost of `terms` plus a feasible remainder `cost_to_go` (km, weighted like length).
    #[inline]
    pub fn total(&self, terms: &CostTerms, cost_to_go: f64) -> f64 {
        let w = &self.problem.weights;
        let base = w.length * (terms.length + cost_to_go) + w.threat * terms.exposure + w.turn * terms.turn;
        if terms.violation > 0.0 { self.penalty_floor + w.penalty_slope * terms.violation + base } else { base }
    }

    /// Cost of a whole polyline from the problem's start time.
    pub fn path_cost(&self, points: &[Point]) -> f64 {
        self.total(&self.terms(points, self.problem.start_time, None), 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Bounds, CorridorThreats};

    fn p(x: f64, y: f64) -> Point {
        Point::new(x, y)
    }

    fn numeric_circle_exposure(a: &Point, b: &Point, c: &Point, r: f64, band: f64) -> f64 {
        numeric_circle_exposure_with(a, b, c, r, band, 400_000)
    }

    /// Midpoint rule with `n` samples: the weight's derivative jumps only at the band's edges, so
    /// the error is O((len / n)^2).
    fn numeric_circle_exposure_with(a: &Point, b: &Point, c: &Point, r: f64, band: f64, n: usize) -> f64 {
        let len = (b - a).norm();
        (0..n)
            .map(|k| {
                let s = (k as f64 + 0.5) / n as f64;
                band_weight((a + (b - a) * s - c).norm() - r, band)
            })
            .sum::<f64>()
            * len
            / n as f64
    }

    #[test]
    fn circle_exposure_matches_numeric_integration() {
        let c = p(0.0, 0.0);
        for &(a, b) in &[
            (p(-10.0, 3.5), p(10.0, 3.5)), // grazes the band only
            (p(-10.0, 1.0), p(10.0, 1.0)), // cuts the disc
            (p(-10.0, 0.0), p(2.0, 0.0)),  // ends inside
            (p(3.2, -1.0), p(4.1, 7.0)),   // partial band
            (p(-8.0, -8.0), p(8.0, 8.0)),  // through the centre
        ] {
            let exact = circle_exposure(&a, &b, &c, 3.0, 2.0);
            let numeric = numeric_circle_exposure(&a, &b, &c, 3.0, 2.0);
            assert!((exact - numeric).abs() < 1e-6, "{a:?}-{b:?}: {exact} vs {numeric}");
        }
        assert_eq!(circle_exposure(&p(-10.0, 5.0), &p(10.0, 5.0), &c, 3.0, 2.0), 0.0);
    }

    #[test]
    fn disc_terms_match_numeric_integration_and_the_exact_distance_on_random_segments() {
        let mut next = crate::testing::uniform(5);
        let c = p(0.0, 0.0);
        for _ in 0..60 {
            // Ends within 9 km of a 3 km disc with a 2 km band: every relative position occurs.
            let mut end = || p(18.0 * next() - 9.0, 18.0 * next() - 9.0);
            let (a, b) = (end(), end());
            let ab = b - a;
            let (exposure, violation) = disc_terms(&a, &ab, ab.norm(), &c, 3.0, 2.0);
            let numeric = numeric_circle_exposure_with(&a, &b, &c, 3.0, 2.0, 100_000);
            assert!((exposure - numeric).abs() < 1e-6, "{a:?}-{b:?}: {exposure} vs {numeric}");
            let depth = (3.0 - point_segment_distance(&c, &a, &b)).max(0.0);
            assert!((violation - depth).abs() < 1e-12, "{a:?}-{b:?}: {violation} vs {depth}");
        }
    }

    #[test]
    fn corridor_lists_give_the_same_terms_as_the_index_to_the_last_bit() {
        let mut next = crate::testing::uniform(6);
        let threats = crate::testing::mixed_threats(60, 6, 1.0, 7.0);
        let world = World::new(Bounds::new(0.0, 100.0, 0.0, 100.0).unwrap(), threats, vec![]);
        let weights = CostWeights { danger_band: 2.0, ..CostWeights::default() };
        let pb = Problem::new(world, p(0.0, 0.0), p(100.0, 100.0), 0.0, 0.1, 0.5, weights).unwrap();
        let ev = Evaluator::new(&pb, 12, 0.0);
        // Vertex k of every polyline lies on the segment ranges[k]; segment k between two of them.
        let ranges: Vec<[Point; 2]> =
            (0..8).map(|_| [p(100.0 * next(), 100.0 * next()), p(100.0 * next(), 100.0 * next())]).collect();
        let hulls: Vec<Vec<Point>> = ranges.windows(2).map(|w| [w[0], w[1]].concat()).collect();
        let corridors = CorridorThreats::new(&pb.world, &hulls, pb.safety_margin + weights.danger_band);
        let mut seen_exposure = false;
        for _ in 0..2000 {
            let points: Vec<Point> = ranges.iter().map(|[lo, hi]| lo + (hi - lo) * next()).collect();
            let by_index = ev.terms(&points, 0.0, None);
            seen_exposure |= by_index.exposure > 0.0;
            assert_eq!(ev.terms_among(&points, 0.0, None, &corridors), by_index);
        }
        assert!(seen_exposure);
    }

    #[test]
    fn ellipse_exposure_tracks_numeric_integration_of_the_exact_distance() {
        // Truth: the midpoint rule over the exact signed distance. The 4-point rule over the part
        // of the segment within reach is a steering term, not exact: it must stay close on the
        // whole (summed over many segments) and never report exposure where no point of the
        // segment is in the band.
        let mut next = crate::testing::uniform(8);
        let (margin, band) = (0.5, 1.0);
        let (mut err, mut total, mut err_whole) = (0.0, 0.0, 0.0);
        for _ in 0..1000 {
            let a_axis = 1.0 + 9.0 * next();
            let e = EllipseShape::new(p(0.0, 0.0), a_axis, a_axis / (1.0 + 9.0 * next()), 7.0 * next());
            let mut end = || p(30.0 * next() - 15.0, 30.0 * next() - 15.0);
            let (a, b) = (end(), end());
            let ab = b - a;
            let n = 10_000;
            let numeric = (0..n)
                .map(|k| band_weight(e.signed_distance(&(a + ab * ((k as f64 + 0.5) / n as f64))) - margin, band))
                .sum::<f64>()
                * ab.norm()
                / n as f64;
            let got = ellipse_exposure(&e, &a, &ab, ab.norm(), margin, band);
            let whole =
                quadrature_exposure(ab.norm(), band, |s| e.band_distance(&(a + ab * s), margin + band) - margin);
            if numeric == 0.0 {
                assert_eq!(got, 0.0, "{a:?} {b:?}");
            }
            assert!(got >= 0.0 && got <= ab.norm() + 1e-12);
            err += (got - numeric).abs();
            err_whole += (whole - numeric).abs();
            total += numeric;
        }
        // Clipped to where the weight can be non-zero, half the nodes do better than the eight
        // spread over the whole segment (measured: 4.9% against 13.6% of the total).
        assert!(err < 0.07 * total, "{err} of {total}");
        assert!(err < 0.5 * err_whole, "{err} vs {err_whole}");
    }

    #[test]
    fn circle_exposure_hand_computed() {
        // A segment along the band's inner edge tangent: h = r, from u = 0 to u = sqrt(K^2 - r^2), etc.
        // Simplest hand case: a segment lying on a ray from the centre, from the boundary outwards:
        // integral_0^band (1 - e/band)^2 de = band / 3.
        let v = circle_exposure(&p(3.0, 0.0), &p(10.0, 0.0), &p(0.0, 0.0), 3.0, 2.0);
        assert!((v - 2.0 / 3.0).abs() < 1e-12, "{v}");
    }

    fn paper_like_problem() -> Problem {
        let world = World::new(
            Bounds::new(0.0, 100.0, 0.0, 100.0).unwrap(),
            vec![Threat::circle(0, 50.0, 50.0, 10.0).unwrap()],
            vec![],
        );
        Problem::new(world, p(0.0, 50.0), p(100.0, 50.0), 0.0, 0.1, 0.0, CostWeights::default()).unwrap()
    }

    #[test]
    fn hand_computed_cost_of_a_clear_path() {
        let pb = paper_like_problem();
        let ev = Evaluator::new(&pb, 3, 0.0);
        // Up 20 km, across, down: the middle leg runs 20 km from the centre, beyond the band.
        let path = [p(0.0, 50.0), p(0.0, 70.0), p(100.0, 70.0), p(100.0, 50.0)];
        let terms = ev.terms(&path, 0.0, None);
        assert!((terms.length - 140.0).abs() < 1e-12);
        assert!((terms.turn - std::f64::consts::PI).abs() < 1e-12);
        assert_eq!(terms.exposure, 0.0);
        assert_eq!(terms.violation, 0.0);
        let expected = 1.0 * 140.0 + 0.5 * std::f64::consts::PI;
        assert!((ev.path_cost(&path) - expected).abs() < 1e-12);
    }

    #[test]
    fn any_collision_costs_more_than_any_clear_path() {
        let pb = paper_like_problem();
        let ev = Evaluator::new(&pb, 2, 0.0);
        // A barely colliding short path against the most expensive clear path we can build.
        let colliding = [p(0.0, 50.0), p(50.0, 60.01), p(100.0, 50.0)];
        let clear = [p(0.0, 50.0), p(0.0, 100.0), p(100.0, 50.0)];
        assert!(ev.terms(&colliding, 0.0, None).violation > 0.0);
        assert!(ev.path_cost(&colliding) > ev.path_cost(&clear));
        assert!(ev.path_cost(&colliding) > ev.penalty_floor());
        // Leaving the map is a violation too.
        let outside = [p(0.0, 50.0), p(50.0, 101.0), p(100.0, 50.0)];
        assert!((ev.terms(&outside, 0.0, None).violation - 1.0).abs() < 1e-12);
    }

    #[test]
    fn moving_obstacle_cost_uses_arrival_time() {
        // The obstacle sits on the route at x = 50 only between t = 400 and 600 s; the UAV at 0.1 km/s
        // reaches x = 50 at t = 500 s from t0 = 0, but long after if it starts at t0 = 1000.
        let positions = vec![p(50.0, 80.0), p(50.0, 50.0), p(50.0, 20.0)];
        let m = MovingObstacle::new(0, positions, 2.0, 200.0, 300.0).unwrap();
        let world = World::new(Bounds::new(0.0, 100.0, 0.0, 100.0).unwrap(), vec![], vec![m]);
        let pb = Problem::new(world, p(0.0, 50.0), p(100.0, 50.0), 0.0, 0.1, 0.0, CostWeights::default()).unwrap();
        let ev = Evaluator::new(&pb, 1, 0.0);
        let path = [p(0.0, 50.0), p(100.0, 50.0)];
        assert!(ev.terms(&path, 0.0, None).violation > 0.0);
        assert_eq!(ev.terms(&path, 1000.0, None).violation, 0.0);
    }

    #[test]
    fn problem_rejects_start_inside_a_threat() {
        let world = World::new(
            Bounds::new(0.0, 100.0, 0.0, 100.0).unwrap(),
            vec![Threat::circle(0, 5.0, 5.0, 10.0).unwrap()],
            vec![],
        );
        let err = Problem::new(world, p(0.0, 0.0), p(100.0, 50.0), 0.0, 0.1, 0.0, CostWeights::default()).unwrap_err();
        assert!(err.to_string().contains("inside threats[0]"), "{err}");
    }
}
