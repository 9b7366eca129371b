//! The world a plan lives in: map bounds, static threats and moving obstacles, with exact clearance
//! queries for straight segments flown at constant speed.

use std::ops::ControlFlow;
use std::sync::Arc;

use crate::error::{PlanError, Result, coordinate, finite, number, positive, size};
use crate::geometry::{
    EllipseShape, Point, bounding_box, closest_approach, hull_distance, missing_clear, point_segment_distance,
    segment_circle_clearance, segment_ellipse_clearance,
};
use crate::index::ThreatIndex;
use crate::polygon::PolygonShape;

/// Axis-aligned map rectangle, km.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub xmin: f64,
    pub xmax: f64,
    pub ymin: f64,
    pub ymax: f64,
}

impl Bounds {
    pub fn new(xmin: f64, xmax: f64, ymin: f64, ymax: f64) -> Result<Self> {
        for (name, v) in [("bounds.xmin", xmin), ("bounds.xmax", xmax), ("bounds.ymin", ymin), ("bounds.ymax", ymax)] {
            coordinate(name, v)?;
        }
        if xmax <= xmin {
            return Err(PlanError::input("bounds.xmax", xmax, format!("must exceed bounds.xmin = {xmin}")));
        }
        if ymax <= ymin {
            return Err(PlanError::input("bounds.ymax", ymax, format!("must exceed bounds.ymin = {ymin}")));
        }
        Ok(Self { xmin, xmax, ymin, ymax })
    }

    #[inline]
    pub fn contains(&self, p: &Point) -> bool {
        p.x >= self.xmin && p.x <= self.xmax && p.y >= self.ymin && p.y <= self.ymax
    }

    /// Distance from `p` to the rectangle (0 inside).
    #[inline]
    pub fn outside_distance(&self, p: &Point) -> f64 {
        if self.contains(p) {
            return 0.0; // the usual case, without the square root
        }
        let dx = (self.xmin - p.x).max(0.0).max(p.x - self.xmax);
        let dy = (self.ymin - p.y).max(0.0).max(p.y - self.ymax);
        // Coordinates are bounded (see `error::coordinate`): no overflow, and faster than `hypot`.
        (dx * dx + dy * dy).sqrt()
    }

    /// Signed distance from `p` to the rectangle's edges: positive inside, negative outside.
    #[inline]
    pub fn inside_margin(&self, p: &Point) -> f64 {
        if self.contains(p) {
            (p.x - self.xmin).min(self.xmax - p.x).min(p.y - self.ymin).min(self.ymax - p.y)
        } else {
            -self.outside_distance(p)
        }
    }

    pub fn diagonal(&self) -> f64 {
        (self.xmax - self.xmin).hypot(self.ymax - self.ymin)
    }
}

/// A static threat: a disc, a rotated ellipse or a simple polygon.
#[derive(Clone, Debug, PartialEq)]
pub enum Threat {
    Circle { center: Point, r: f64 },
    Ellipse(EllipseShape),
    Polygon(PolygonShape),
}

impl Threat {
    /// A disc of radius `r` km about (x, y); `index` names it in errors.
    pub fn circle(index: usize, x: f64, y: f64, r: f64) -> Result<Self> {
        coordinate(&format!("threats[{index}].x"), x)?;
        coordinate(&format!("threats[{index}].y"), y)?;
        size(&format!("threats[{index}].r"), r)?;
        Ok(Self::Circle { center: Point::new(x, y), r })
    }

    /// An ellipse with semi-axes `a`, `b` km, its `a` axis at `angle` rad counter-clockwise from +x.
    pub fn ellipse(index: usize, x: f64, y: f64, a: f64, b: f64, angle: f64) -> Result<Self> {
        coordinate(&format!("threats[{index}].x"), x)?;
        coordinate(&format!("threats[{index}].y"), y)?;
        size(&format!("threats[{index}].a"), a)?;
        size(&format!("threats[{index}].b"), b)?;
        finite(&format!("threats[{index}].angle"), angle)?;
        if angle.abs() > std::f64::consts::TAU {
            return Err(PlanError::input(
                format!("threats[{index}].angle"),
                number(angle),
                "must be in radians, within +-2 pi (a larger value is likely degrees)",
            ));
        }
        Ok(Self::Ellipse(EllipseShape::new(Point::new(x, y), a, b, angle)))
    }

    /// A simple polygon with `vertices` in km, convex or not, either orientation (see
    /// `PolygonShape::new` for what is refused).
    pub fn polygon(index: usize, vertices: &[Point]) -> Result<Self> {
        Ok(Self::Polygon(PolygonShape::new(&format!("threats[{index}].vertices"), vertices)?))
    }

    #[inline]
    pub fn center(&self) -> Point {
        match self {
            Self::Circle { center, .. } => *center,
            Self::Ellipse(e) => e.center,
            Self::Polygon(p) => p.center,
        }
    }

    /// Radius of a circle about `center()` that contains the threat.
    #[inline]
    pub fn bounding_radius(&self) -> f64 {
        match self {
            Self::Circle { r, .. } => *r,
            Self::Ellipse(e) => e.bounding_radius(),
            Self::Polygon(p) => p.bounding_radius(),
        }
    }

    /// Signed distance from `p` to the threat's boundary (negative inside).
    #[inline]
    pub fn point_clearance(&self, p: &Point) -> f64 {
        match self {
            Self::Circle { center, r } => (p - center).norm() - r,
            Self::Ellipse(e) => e.signed_distance(p),
            Self::Polygon(poly) => poly.signed_distance(p),
        }
    }

    /// Whether `p` is at least `margin` from the threat (`point_clearance(p) >= margin`), an
    /// ellipse's settled by cheap bounds where they can.
    #[inline]
    pub fn point_clear(&self, p: &Point, margin: f64) -> bool {
        match self {
            Self::Ellipse(e) => e.point_clear(p, margin),
            t => t.point_clearance(p) >= margin,
        }
    }

    /// A cheap lower bound on `segment_clearance` (exact for circles).
    pub fn clearance_lower_bound(&self, a: &Point, b: &Point) -> f64 {
        match self {
            Self::Circle { center, r } => segment_circle_clearance(a, b, center, *r),
            Self::Ellipse(e) => {
                let outer = point_segment_distance(&e.center, a, b) - e.bounding_radius();
                let (pa, pb) = (e.to_local(a), e.to_local(b));
                let ua = Point::new(pa.x / e.a, pa.y / e.b);
                let ub = Point::new(pb.x / e.a, pb.y / e.b);
                let scaled = point_segment_distance(&Point::zeros(), &ua, &ub) - 1.0;
                // Inside, the depth is at most the larger semi-axis.
                let inner = if scaled >= 0.0 { scaled * e.a.min(e.b) } else { -e.a.max(e.b) };
                outer.max(inner)
            }
            Self::Polygon(p) => point_segment_distance(&p.center, a, b) - p.bounding_radius(),
        }
    }

    /// Whether segment `a`-`b` stays at least `margin` from the threat: exact, but settles most cases
    /// with cheap bounds before the exact distance (which for an ellipse is an iterative search).
    pub fn segment_clear(&self, a: &Point, b: &Point, margin: f64) -> bool {
        match self {
            Self::Circle { center, r } => segment_circle_clearance(a, b, center, *r) >= margin,
            Self::Ellipse(e) => {
                if point_segment_distance(&e.center, a, b) >= e.bounding_radius() + margin {
                    return true;
                }
                // In the frame where the ellipse is the unit circle, distances shrink by at most
                // max(a, b) and at least min(a, b): bounds on the true clearance, both ways.
                let (pa, pb) = (e.to_local(a), e.to_local(b));
                let ua = Point::new(pa.x / e.a, pa.y / e.b);
                let ub = Point::new(pb.x / e.a, pb.y / e.b);
                let scaled = point_segment_distance(&Point::zeros(), &ua, &ub) - 1.0;
                if scaled < 0.0 {
                    // It meets the ellipse: clear only of a negative margin (a rounding allowance).
                    return margin < 0.0 && segment_ellipse_clearance(a, b, e) >= margin;
                }
                if scaled * e.a.min(e.b) >= margin {
                    return true;
                }
                if scaled * e.a.max(e.b) < margin {
                    return false; // even the upper bound falls short of the margin
                }
                margin <= 0.0 || missing_clear(a, b, e, margin)
            }
            Self::Polygon(p) => p.segment_clear(a, b, margin),
        }
    }

    /// Exact signed clearance of the segment `a`-`b`.
    #[inline]
    pub fn segment_clearance(&self, a: &Point, b: &Point) -> f64 {
        match self {
            Self::Circle { center, r } => segment_circle_clearance(a, b, center, *r),
            Self::Ellipse(e) => segment_ellipse_clearance(a, b, e),
            Self::Polygon(p) => p.segment_clearance(a, b),
        }
    }
}

/// Shortest time step, s, between a moving obstacle's samples (a microsecond).
pub const MIN_TIME_STEP: f64 = 1e-6;

/// An obstacle moving through known (or predicted) positions at `t0 + k * dt`.
///
/// Between samples it moves in a straight line; after the last sample it keeps its last velocity;
/// before the first sample it waits at the first position (it is known to be there, nothing more).
#[derive(Clone, Debug, PartialEq)]
pub struct MovingObstacle {
    pub positions: Vec<Point>,
    pub radius: f64,
    pub t0: f64,
    pub dt: f64,
}

impl MovingObstacle {
    pub fn new(index: usize, positions: Vec<Point>, radius: f64, t0: f64, dt: f64) -> Result<Self> {
        if positions.is_empty() {
            return Err(PlanError::input(format!("moving[{index}].positions"), "[]", "needs at least one position"));
        }
        for (k, p) in positions.iter().enumerate() {
            coordinate(&format!("moving[{index}].positions[{k}][0]"), p.x)?;
            coordinate(&format!("moving[{index}].positions[{k}][1]"), p.y)?;
        }
        size(&format!("moving[{index}].radius"), radius)?;
        finite(&format!("moving[{index}].t0"), t0)?;
        positive(&format!("moving[{index}].dt"), dt)?;
        if dt < MIN_TIME_STEP {
            // Times are divided by dt: a subnormal step overflows them to infinity.
            return Err(PlanError::input(
                format!("moving[{index}].dt"),
                number(dt),
                format!("must be at least {MIN_TIME_STEP} s"),
            ));
        }
        Ok(Self { positions, radius, t0, dt })
    }

    fn last_velocity(&self) -> Point {
        match self.positions.len() {
            0 | 1 => Point::zeros(),
            k => (self.positions[k - 1] - self.positions[k - 2]) / self.dt,
        }
    }

    /// Centre at time `t`.
    pub fn position_at(&self, t: f64) -> Point {
        let k = self.positions.len();
        let s = (t - self.t0) / self.dt;
        if s <= 0.0 || k == 1 {
            return self.positions[0];
        }
        let last = (k - 1) as f64;
        if s >= last {
            return self.positions[k - 1] + self.last_velocity() * ((s - last) * self.dt);
        }
        // s is in (0, last): truncation is the floor (and no libm call where the target lacks SSE4.1).
        let i = s as usize;
        let f = s - i as f64;
        self.positions[i] * (1.0 - f) + self.positions[i + 1] * f
    }

    /// Smallest distance from the obstacle's boundary to a UAV flying straight from `a` at time `ta`
    /// to `b` at time `tb` (negative when it is inside the obstacle at some instant). Exact: the time
    /// interval is split at the obstacle's sample times, where both motions are linear.
    pub fn segment_clearance(&self, a: &Point, ta: f64, b: &Point, tb: f64) -> f64 {
        if tb <= ta {
            return (a - self.position_at(ta)).norm().min((b - self.position_at(ta)).norm()) - self.radius;
        }
        let at = |t: f64| a + (b - a) * ((t - ta) / (tb - ta));
        // Each breakpoint's positions are worked out once: a piece starts where the last ended.
        let (mut p_prev, mut q_prev) = (at(ta), self.position_at(ta));
        let mut best = f64::INFINITY;
        let mut piece_to = |t1: f64| {
            let (p1, q1) = (at(t1), self.position_at(t1));
            best = best.min(closest_approach(&p_prev, &p1, &q_prev, &q1));
            (p_prev, q_prev) = (p1, q1);
        };
        // Breakpoints: the sample times strictly inside (ta, tb), by integer sample index, so the
        // loop is bounded by the number of samples whatever the magnitudes of t0 and dt (a float
        // counter stops advancing past 2^53, and t0 + k dt stops changing when dt is below t0's ulp).
        // (The floor of a non-negative u by truncation: no libm call where the target lacks SSE4.1.)
        let u = (ta - self.t0) / self.dt;
        let first = if u >= 0.0 { (u as usize).saturating_add(1).min(self.positions.len()) } else { 0 };
        let mut t_prev = ta;
        for i in first..self.positions.len() {
            let t_break = self.t0 + i as f64 * self.dt;
            if t_break >= tb {
                break;
            }
            if t_break > t_prev {
                piece_to(t_break);
                t_prev = t_break;
            }
        }
        piece_to(tb);
        best - self.radius
    }
}

/// Map bounds, static threats and moving obstacles. The threats are fixed at construction, with a
/// spatial index over them, so queries cost in proportion to the threats near them. The threats and
/// their index are shared between clones: a re-plan adds its moving obstacles to the static world
/// (`with_moving`) without copying or re-indexing the threats.
#[derive(Clone, Debug, PartialEq)]
pub struct World {
    pub bounds: Bounds,
    threats: Arc<[Threat]>,
    index: Arc<ThreatIndex>,
    pub moving: Vec<MovingObstacle>,
}

impl World {
    pub fn new(bounds: Bounds, threats: Vec<Threat>, moving: Vec<MovingObstacle>) -> Self {
        let discs: Vec<(Point, f64)> = threats.iter().map(|t| (t.center(), t.bounding_radius())).collect();
        let index = Arc::new(ThreatIndex::build(&discs));
        Self { bounds, threats: threats.into(), index, moving }
    }

    /// The same bounds and static threats (shared, not rebuilt) with other moving obstacles.
    pub fn with_moving(&self, moving: Vec<MovingObstacle>) -> Self {
        Self { bounds: self.bounds, threats: Arc::clone(&self.threats), index: Arc::clone(&self.index), moving }
    }

    pub fn threats(&self) -> &[Threat] {
        &self.threats
    }

    /// The static threats, shared (a handle, not a copy).
    pub(crate) fn threats_shared(&self) -> Arc<[Threat]> {
        Arc::clone(&self.threats)
    }

    /// Whether this world's static threats are `threats` itself (shared by `with_moving`), not
    /// merely equal.
    pub(crate) fn shares_threats(&self, threats: &Arc<[Threat]>) -> bool {
        Arc::ptr_eq(&self.threats, threats)
    }

    pub fn index(&self) -> &ThreatIndex {
        &self.index
    }

    /// Calls `visit` on every threat whose bounding disc may come within `reach` of segment `a`-`b`
    /// (all that do, and perhaps a few more).
    #[inline]
    pub fn threats_near_segment(&self, a: &Point, b: &Point, reach: f64, mut visit: impl FnMut(usize, &Threat)) {
        let _ = self.index.near_segment::<()>(a, b, reach, |i| {
            visit(i, &self.threats[i]);
            ControlFlow::Continue(())
        });
    }

    /// Smallest signed clearance of the segment from any static threat (`INFINITY` with none).
    pub fn static_clearance(&self, a: &Point, b: &Point) -> f64 {
        self.static_clearance_below(a, b, f64::INFINITY)
    }

    /// The smaller of `bound` and the segment's static clearance; threats that cannot come closer
    /// than `bound` cost nothing (for the minimum over a long polyline).
    pub fn static_clearance_below(&self, a: &Point, b: &Point, bound: f64) -> f64 {
        self.index.min_over_segment_below(a, b, bound, |i, best| {
            let t = &self.threats[i];
            // A threat that cannot come closer than the best so far needs no exact (iterative) distance.
            if t.clearance_lower_bound(a, b) < best { t.segment_clearance(a, b) } else { best }
        })
    }

    /// Whether segment `a`-`b` keeps `margin` (>= 0) from every static threat, exactly.
    #[inline]
    pub fn static_segment_clear(&self, a: &Point, b: &Point, margin: f64) -> bool {
        self.index
            .near_segment(a, b, margin, |i| {
                if self.threats[i].segment_clear(a, b, margin) {
                    ControlFlow::Continue(())
                } else {
                    ControlFlow::Break(())
                }
            })
            .is_continue()
    }

    /// Whether `p` is closer than `margin` (>= 0) to some static threat (or inside one).
    #[inline]
    pub fn point_blocked(&self, p: &Point, margin: f64) -> bool {
        self.index
            .near_point(p, margin, |i| {
                if self.threats[i].point_clearance(p) < margin {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            })
            .is_break()
    }

    /// Whether the polyline keeps `margin` from every static threat (exact, with cheap bounds first).
    pub fn static_path_clear(&self, points: &[Point], margin: f64) -> bool {
        points.windows(2).all(|w| self.static_segment_clear(&w[0], &w[1], margin))
    }

    /// Smallest clearance of a polyline from the static threats alone.
    pub fn static_path_clearance(&self, points: &[Point]) -> f64 {
        points.windows(2).map(|w| self.static_clearance(&w[0], &w[1])).fold(f64::INFINITY, f64::min)
    }

    /// Smallest signed clearance of the segment flown from `a` at `ta` to `b` at `tb` from the moving
    /// obstacles alone; `INFINITY` without any.
    pub fn moving_clearance(&self, a: &Point, ta: f64, b: &Point, tb: f64) -> f64 {
        self.moving.iter().map(|m| m.segment_clearance(a, ta, b, tb)).fold(f64::INFINITY, f64::min)
    }

    /// Smallest signed clearance of the segment flown from `a` at `ta` to `b` at `tb` from anything
    /// (static threats and moving obstacles); `INFINITY` in an empty world.
    pub fn segment_clearance(&self, a: &Point, ta: f64, b: &Point, tb: f64) -> f64 {
        self.static_clearance(a, b).min(self.moving_clearance(a, ta, b, tb))
    }

    /// Smallest clearance along a polyline flown at `speed` from `start_time`.
    pub fn path_clearance(&self, points: &[Point], start_time: f64, speed: f64) -> f64 {
        let mut t = start_time;
        let mut best = f64::INFINITY;
        for w in points.windows(2) {
            let dt = (w[1] - w[0]).norm() / speed;
            best = best.min(self.segment_clearance(&w[0], t, &w[1], t + dt));
            t += dt;
        }
        best
    }

    /// Exact check of a track flown at `speed` from `start_time` against `margin`: its smallest
    /// clearance from anything, and the indices of the segments closer than `margin` to something.
    /// `None` when `deadline` passed first (the check is then unfinished and says nothing).
    pub fn check_track(
        &self,
        points: &[Point],
        start_time: f64,
        speed: f64,
        margin: f64,
        deadline: Option<std::time::Instant>,
    ) -> Option<(f64, Vec<usize>)> {
        let mut best = f64::INFINITY;
        let mut violating = Vec::new();
        let mut t = start_time;
        let mut nearby: Vec<usize> = Vec::new();
        let segments = points.len().saturating_sub(1);
        for first in (0..segments).step_by(TRACK_STRETCH) {
            if deadline.is_some_and(|d| std::time::Instant::now() >= d) {
                return None;
            }
            let stretch = &points[first..=(first + TRACK_STRETCH).min(segments)];
            // Only threats within max(best, margin) of a segment can change either answer; the
            // stretch's box holds every segment of it. Until some clearance is known, walk the index.
            let listed = best.is_finite();
            if listed && let Some((min, max)) = bounding_box(stretch) {
                nearby.clear();
                let _ = self.index.near_box::<()>(&min, &max, with_slack(best.max(margin)), |i| {
                    nearby.push(i);
                    ControlFlow::Continue(())
                });
            }
            for (k, w) in stretch.windows(2).enumerate() {
                let (a, b) = (&w[0], &w[1]);
                let t1 = t + (b - a).norm() / speed;
                // Below max(best, margin) this is the segment's own clearance, which decides whether
                // it violates the margin; above it nothing lowers the minimum.
                let bound = best.max(margin);
                let fixed = if listed {
                    nearby.iter().fold(bound, |c, &i| {
                        let threat = &self.threats[i];
                        if threat.clearance_lower_bound(a, b) < c { c.min(threat.segment_clearance(a, b)) } else { c }
                    })
                } else {
                    self.static_clearance_below(a, b, bound)
                };
                let clearance = fixed.min(self.moving_clearance(a, t, b, t1));
                if clearance < margin {
                    violating.push(first + k);
                }
                best = best.min(clearance);
                t = t1;
            }
        }
        Some((best, violating))
    }

    /// Smallest signed margin of the polyline's vertices inside the map (negative outside). The map is
    /// convex, so a segment stays inside whenever both its ends do.
    pub fn path_bounds_margin(&self, points: &[Point]) -> f64 {
        points.iter().map(|p| self.bounds.inside_margin(p)).fold(f64::INFINITY, f64::min)
    }
}

/// A source of the static threats near the segments of a polyline, segment by segment.
pub trait SegmentThreats {
    /// Calls `visit` on every threat whose bounding disc may come within `reach` of segment `a`-`b`,
    /// the polyline's segment number `segment`, in the index's depth-first order (so every source
    /// sums a segment's terms in the same order, and gives the same result to the last bit).
    fn near_segment(&self, segment: usize, a: &Point, b: &Point, reach: f64, visit: impl FnMut(usize, &Threat));
}

impl SegmentThreats for World {
    #[inline]
    fn near_segment(&self, _segment: usize, a: &Point, b: &Point, reach: f64, visit: impl FnMut(usize, &Threat)) {
        self.threats_near_segment(a, b, reach, visit);
    }
}

/// Most threats a corridor's list holds; beyond, its segments walk the index: a linear scan of a short
/// list is cheaper than a walk, of a long one not.
const CORRIDOR_LIST_LIMIT: usize = 32;

/// Segments of a track checked against one list of the threats near them: one walk of the index per
/// stretch instead of one per segment (a smoothed track is hundreds of short segments).
const TRACK_STRETCH: usize = 16;

/// `reach` grown by a relative and an absolute slack of 1e-9 (km): rounding in the products that test
/// it is many orders of magnitude smaller, so no threat within reach is ever dropped.
fn with_slack(reach: f64) -> f64 {
    const SLACK: f64 = 1e-9;
    reach * (1.0 + SLACK) + SLACK
}

/// The threats near polylines whose segment `k` is known in advance to lie in a convex region, the
/// hull of `hulls[k]` (the k-th segment of every polyline a chain block scores lies between two
/// stations' offset ranges). Found once per block, the lists spare each of its thousands of
/// evaluations a walk of the index, and an exact test without a square root (the squared distance to
/// the segment times its squared length) drops most entries before the threat's own test.
#[derive(Clone, Debug)]
pub struct CorridorThreats<'a> {
    world: &'a World,
    reach: f64,
    /// Per corridor: its range in `entries`, or `None` where the list would be long.
    spans: Vec<Option<(usize, usize)>>,
    entries: Vec<CorridorEntry>,
}

#[derive(Clone, Copy, Debug)]
struct CorridorEntry {
    threat: usize,
    center: Point,
    /// (bounding radius + reach), with slack, squared.
    reach_squared: f64,
}

impl<'a> CorridorThreats<'a> {
    /// Lists, for each hull, the threats whose bounding discs may come within `reach` of it.
    pub fn new<H: AsRef<[Point]>>(world: &'a World, hulls: impl IntoIterator<Item = H>, reach: f64) -> Self {
        let mut spans = Vec::new();
        let mut entries = Vec::new();
        for hull in hulls {
            let hull = hull.as_ref();
            let Some((min, max)) = bounding_box(hull) else {
                spans.push(Some((entries.len(), entries.len())));
                continue;
            };
            let begin = entries.len();
            let full = world.index.near_box(&min, &max, with_slack(reach), |i| {
                let t = &world.threats[i];
                let r = with_slack(t.bounding_radius() + reach);
                // The box of a slanted corridor is much larger than the corridor.
                if hull_distance(&t.center(), hull) > r {
                    return ControlFlow::Continue(());
                }
                if entries.len() - begin == CORRIDOR_LIST_LIMIT {
                    return ControlFlow::Break(());
                }
                entries.push(CorridorEntry { threat: i, center: t.center(), reach_squared: r * r });
                ControlFlow::Continue(())
            });
            if full.is_break() {
                entries.truncate(begin);
                spans.push(None);
            } else {
                spans.push(Some((begin, entries.len())));
            }
        }
        Self { world, reach, spans, entries }
    }
}

impl SegmentThreats for CorridorThreats<'_> {
    #[inline]
    fn near_segment(&self, segment: usize, a: &Point, b: &Point, reach: f64, mut visit: impl FnMut(usize, &Threat)) {
        let Some(&Some((begin, end))) = self.spans.get(segment).filter(|_| reach <= self.reach) else {
            return self.world.threats_near_segment(a, b, reach, visit);
        };
        let d = b - a;
        let length_squared = d.norm_squared();
        for entry in &self.entries[begin..end] {
            let rel = entry.center - a;
            let along = rel.dot(&d);
            let across = d.x * rel.y - d.y * rel.x;
            // Beyond an end the nearest point is that end; between them, the foot on the line.
            let beyond = if along < 0.0 { along } else { (along - length_squared).max(0.0) };
            if across * across + beyond * beyond <= entry.reach_squared * length_squared {
                visit(entry.threat, &self.world.threats[entry.threat]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn with_moving_shares_the_threats_and_answers_as_a_fresh_world() {
        let threats = crate::testing::mixed_threats(40, 7, 2.0, 6.0);
        let bounds = Bounds::new(0.0, 100.0, 0.0, 100.0).unwrap();
        let m = MovingObstacle::new(0, vec![p(80.0, 10.0), p(10.0, 80.0)], 3.0, 0.0, 700.0).unwrap();
        let fixed = World::new(bounds, threats.clone(), vec![]);
        let shared = fixed.with_moving(vec![m.clone()]);
        let fresh = World::new(bounds, threats, vec![m]);
        assert!(Arc::ptr_eq(&fixed.threats, &shared.threats) && Arc::ptr_eq(&fixed.index, &shared.index));
        assert_eq!(shared, fresh);
        let path = [p(0.0, 0.0), p(40.0, 60.0), p(100.0, 100.0)];
        for t0 in [0.0, 100.0, 300.0] {
            let (a, b) = (shared.path_clearance(&path, t0, 0.1), fresh.path_clearance(&path, t0, 0.1));
            assert_eq!(a.to_bits(), b.to_bits());
        }
        assert!(fixed.path_clearance(&path, 0.0, 0.1) >= shared.path_clearance(&path, 0.0, 0.1));
    }

    fn p(x: f64, y: f64) -> Point {
        Point::new(x, y)
    }

    #[test]
    fn constructors_name_the_field() {
        let err = Threat::circle(3, 1.0, 2.0, -1.0).unwrap_err();
        assert!(err.to_string().starts_with("threats[3].r = -1"), "{err}");
        let err = Threat::ellipse(0, f64::NAN, 2.0, 1.0, 1.0, 0.0).unwrap_err();
        assert!(err.to_string().starts_with("threats[0].x = NaN"), "{err}");
        let err = Bounds::new(0.0, -1.0, 0.0, 1.0).unwrap_err();
        assert!(err.to_string().contains("bounds.xmax"), "{err}");
        let err = MovingObstacle::new(1, vec![], 1.0, 0.0, 1.0).unwrap_err();
        assert!(err.to_string().contains("moving[1].positions"), "{err}");
        // Found by fuzzing: a subnormal step sent times to infinity and positions to NaN.
        let err = MovingObstacle::new(0, vec![p(1.0, 1.0)], 1.0, 0.0, 1.186e-321).unwrap_err();
        assert!(err.to_string().starts_with("moving[0].dt = 1.186e-321"), "{err}");
    }

    #[test]
    fn moving_obstacle_interpolates_and_extrapolates() {
        let m = MovingObstacle::new(0, vec![p(0.0, 0.0), p(2.0, 0.0), p(2.0, 4.0)], 1.0, 10.0, 2.0).unwrap();
        assert_eq!(m.position_at(0.0), p(0.0, 0.0));
        assert!((m.position_at(11.0) - p(1.0, 0.0)).norm() < 1e-15);
        assert!((m.position_at(13.0) - p(2.0, 2.0)).norm() < 1e-15);
        // Last velocity is (0, 2) per second.
        assert!((m.position_at(16.0) - p(2.0, 8.0)).norm() < 1e-15);
    }

    #[test]
    fn moving_clearance_catches_a_crossing_between_samples() {
        // The obstacle crosses the UAV's line at t = 5, halfway between its samples at t = 0 and t = 10.
        let m = MovingObstacle::new(0, vec![p(5.0, -5.0), p(5.0, 5.0)], 0.5, 0.0, 10.0).unwrap();
        let c = m.segment_clearance(&p(0.0, 0.0), 0.0, &p(10.0, 0.0), 10.0);
        assert!((c + 0.5).abs() < 1e-12, "{c}");
        // The same flight 5 s later passes well behind it (obstacle keeps going up at 1 km/s).
        let c = m.segment_clearance(&p(0.0, 0.0), 5.0, &p(10.0, 0.0), 15.0);
        assert!(c > 1.0, "{c}");
    }

    #[test]
    fn moving_clearance_with_piecewise_motion_matches_dense_sampling() {
        let m =
            MovingObstacle::new(0, vec![p(0.0, 10.0), p(6.0, 3.0), p(9.0, 8.0), p(3.0, 1.0)], 1.0, 0.5, 1.5).unwrap();
        let (a, ta, b, tb) = (p(-2.0, 0.0), 0.0, p(12.0, 9.0), 7.0);
        let exact = m.segment_clearance(&a, ta, &b, tb);
        let sampled = (0..=200_000)
            .map(|k| {
                let s = k as f64 / 200_000.0;
                let t = ta + s * (tb - ta);
                (a + (b - a) * s - m.position_at(t)).norm() - 1.0
            })
            .fold(f64::INFINITY, f64::min);
        assert!(exact <= sampled + 1e-12 && sampled - exact < 1e-6, "{exact} {sampled}");
    }

    /// A deterministic stream of coordinates in [0, 100) (a 64-bit LCG), for sweeps over segments.
    /// Coordinates in [0, 100) km.
    fn coordinates(seed: u64) -> impl FnMut() -> f64 {
        let mut u = crate::testing::uniform(seed);
        move || 100.0 * u()
    }

    #[test]
    fn segment_clear_agrees_with_the_exact_clearance() {
        let e = Threat::ellipse(0, 50.0, 50.0, 12.0, 3.0, 0.4).unwrap();
        let mut next = coordinates(0u64);
        for _ in 0..2000 {
            let (a, b) = (p(next(), next()), p(next(), next()));
            // A negative margin allows a shallow cut (the tangent graph's rounding allowance).
            for margin in [-0.3, 0.0, 0.5, 2.0] {
                let exact = e.segment_clearance(&a, &b) >= margin;
                assert_eq!(e.segment_clear(&a, &b, margin), exact, "{a:?} {b:?} {margin}");
            }
        }
    }

    #[test]
    fn point_clear_agrees_with_the_exact_clearance() {
        // Thin and round ellipses, points from inside to well beyond the margins, where each of
        // the bounds (scaled frame, closest-point sandwich) and the exact fallback decides.
        let mut u = crate::testing::uniform(3);
        for _ in 0..20_000 {
            let a = 0.5 + 12.0 * u();
            let e = Threat::ellipse(0, 50.0, 50.0, a, a / (1.0 + 9.0 * u()), 6.0 * u()).unwrap();
            let reach = a + 4.0;
            let q = p(50.0 + reach * (2.0 * u() - 1.0), 50.0 + reach * (2.0 * u() - 1.0));
            for margin in [-0.3, 0.0, 0.5, 2.0] {
                assert_eq!(e.point_clear(&q, margin), e.point_clearance(&q) >= margin, "{q:?} {margin}");
            }
        }
    }

    #[test]
    fn lower_bound_never_exceeds_the_exact_clearance() {
        let e = Threat::ellipse(0, 50.0, 50.0, 12.0, 3.0, 0.4).unwrap();
        let mut next = coordinates(7u64);
        for _ in 0..2000 {
            let (a, b) = (p(next(), next()), p(next(), next()));
            assert!(e.clearance_lower_bound(&a, &b) <= e.segment_clearance(&a, &b) + 1e-9);
        }
    }

    #[test]
    fn bounds_margins() {
        let b = Bounds::new(0.0, 100.0, 0.0, 50.0).unwrap();
        assert_eq!(b.inside_margin(&p(10.0, 20.0)), 10.0);
        assert!((b.inside_margin(&p(103.0, 54.0)) + 5.0).abs() < 1e-15);
    }

    #[test]
    fn check_track_matches_the_segment_queries_and_gives_up_at_a_deadline() {
        let threats =
            vec![Threat::circle(0, 30.0, 30.0, 8.0).unwrap(), Threat::ellipse(1, 70.0, 60.0, 12.0, 4.0, 0.7).unwrap()];
        let m = MovingObstacle::new(0, vec![p(50.0, 0.0), p(50.0, 100.0)], 2.0, 0.0, 100.0).unwrap();
        let w = World::new(Bounds::new(0.0, 100.0, 0.0, 100.0).unwrap(), threats, vec![m]);
        let mut next = coordinates(3u64);
        let track: Vec<Point> = (0..300).map(|_| p(next(), next())).collect();
        let (clearance, violating) = w.check_track(&track, 0.0, 1.0, 1.0, None).unwrap();
        let mut t = 0.0;
        let mut expected = Vec::new();
        let mut best = f64::INFINITY;
        for (k, s) in track.windows(2).enumerate() {
            let t1 = t + (s[1] - s[0]).norm();
            let c = w.segment_clearance(&s[0], t, &s[1], t1);
            best = best.min(c);
            if c < 1.0 {
                expected.push(k);
            }
            t = t1;
        }
        assert_eq!(clearance, best);
        assert_eq!(violating, expected);
        assert!(w.check_track(&track, 0.0, 1.0, 1.0, Some(std::time::Instant::now())).is_none());
    }

    #[test]
    fn moving_clearance_ends_whatever_the_time_magnitudes() {
        // Found by fuzzing: with dt far below t0's ulp the float counter of sample times never
        // advanced, and the loop never ended.
        // The constructor now refuses such a step; the fields are public, so the loop must still end.
        let m = MovingObstacle {
            positions: vec![p(0.0, 0.0), p(1.0, 0.0), p(2.0, 0.0)],
            radius: 1.0,
            t0: 1e17,
            dt: 1e-300,
        };
        let c = m.segment_clearance(&p(0.0, 5.0), 1e17 - 10.0, &p(10.0, 5.0), 1e17 + 10.0);
        assert!(c.is_finite() && c <= 4.0, "{c}");
    }

    #[test]
    fn corridor_lists_visit_what_the_index_visits_within_reach_in_its_order() {
        // Dense enough that some corridors overflow their list and fall back to the index.
        let mut next = coordinates(11u64);
        let threats = crate::testing::mixed_threats(400, 11, 0.2, 6.0);
        let w = World::new(Bounds::new(0.0, 100.0, 0.0, 100.0).unwrap(), threats, vec![]);
        let reach = 1.5;
        let hulls: Vec<Vec<Point>> = (0..60)
            .map(|k| {
                let base = p(next(), next());
                let spread = if k % 2 == 0 { 3.0 } else { 40.0 };
                (0..4).map(|_| base + p(next(), next()) * (spread / 100.0)).collect()
            })
            .collect();
        let corridors = CorridorThreats::new(&w, &hulls, reach);
        assert!(corridors.spans.iter().any(Option::is_none) && corridors.spans.iter().any(Option::is_some));
        for (k, hull) in hulls.iter().enumerate() {
            for _ in 0..50 {
                // Ends anywhere in the hull: convex combinations of its vertices.
                let mut inside = || {
                    let weights: Vec<f64> = (0..hull.len()).map(|_| next()).collect();
                    let sum: f64 = weights.iter().sum();
                    hull.iter().zip(&weights).fold(Point::zeros(), |acc, (v, w)| acc + v * (w / sum))
                };
                let (a, b) = (inside(), inside());
                let mut from_corridor = Vec::new();
                corridors.near_segment(k, &a, &b, reach, |i, _| from_corridor.push(i));
                let mut from_index = Vec::new();
                w.threats_near_segment(&a, &b, reach, |i, _| from_index.push(i));
                // Every threat within reach is listed; the list is the index's, in its order.
                for (i, t) in w.threats().iter().enumerate() {
                    if point_segment_distance(&t.center(), &a, &b) <= t.bounding_radius() + reach {
                        assert!(from_corridor.contains(&i), "corridor {k} misses threat {i}");
                    }
                }
                let mut rest = from_index.iter();
                assert!(from_corridor.iter().all(|i| rest.any(|j| j == i)), "corridor {k}: not the index's order");
            }
        }
    }

    #[test]
    fn check_track_of_a_long_dense_track_matches_each_segments_exact_clearance() {
        // Hundreds of threats and a meandering track of short steps, as a smoothed track is: the
        // stretch lists must find every threat that sets a segment's clearance.
        let mut next = coordinates(21u64);
        let threats = crate::testing::mixed_threats(300, 21, 0.3, 5.0);
        let w = World::new(Bounds::new(0.0, 100.0, 0.0, 100.0).unwrap(), threats, vec![]);
        let mut heading = 0.0f64;
        let mut track = vec![p(50.0, 50.0)];
        for _ in 0..3000 {
            heading += (next() - 50.0) / 200.0;
            let last = track[track.len() - 1];
            let step = p(heading.cos(), heading.sin()) * 0.2;
            track.push(p((last.x + step.x).clamp(0.0, 100.0), (last.y + step.y).clamp(0.0, 100.0)));
        }
        for margin in [0.0, 0.5, 3.0] {
            let (clearance, violating) = w.check_track(&track, 0.0, 1.0, margin, None).unwrap();
            let exact: Vec<f64> = track.windows(2).map(|s| w.static_clearance(&s[0], &s[1])).collect();
            assert_eq!(clearance, exact.iter().copied().fold(f64::INFINITY, f64::min));
            let expected: Vec<usize> = (0..exact.len()).filter(|&k| exact[k] < margin).collect();
            assert!(!expected.is_empty() && expected.len() < exact.len(), "margin {margin}: a weak case");
            assert_eq!(violating, expected, "margin {margin}");
        }
    }
}
