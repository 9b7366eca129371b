//! The tangent visibility graph of a set of convex boundaries: the exact shortest routes among
//! circular, polygonal and elliptic threats (tangent segments joined by arcs), searched by Dijkstra
//! from the goal. A polygon inflated by the margin is its convex vertices' discs of that radius joined
//! by its offset edges, so its convex vertices enter as discs whose arcs are limited to the vertex's
//! outward normal cone (at zero inflation: the exact visibility graph of the vertices). An ellipse
//! inflated by the margin enters as itself: its outer parallel curve (an `Oval`), convex and smooth,
//! with tangents found as the roots of support-function equations and arcs measured along the curve,
//! so routes around ellipses are exact too.
//!
//! It gives the planner an exact guide route and exact distances-to-goal at the tangent points, from
//! which the distance field is propagated (see `field`), so narrow gaps between threats that a grid
//! alone would close stay open.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::f64::consts::{PI, TAU};
use std::ops::ControlFlow;

use crate::geometry::{EllipseShape, Point, golden_section, point_segment_distance};
use crate::termination::Until;
use crate::world::{Threat, World};

#[derive(Clone, Copy, Debug)]
struct Disc {
    c: Point,
    r: f64,
    /// For a polygon's convex vertex: the part of the circle outside the inflated polygon, as
    /// (start angle, counter-clockwise sweep); the rest of the circle lies inside it.
    cone: Option<(f64, f64)>,
}

/// Angular slack (rad) at the edges of a vertex disc's cone: an arc that far past the edge moves
/// `r * CONE_SLACK` off the offset edge, nothing at the graph's scales.
const CONE_SLACK: f64 = 1e-7;

impl Disc {
    /// Whether `p` (on the disc's circle) lies in its vertex's outward cone, where the circle is the
    /// inflated polygon's boundary; elsewhere it is inside the polygon's inflation, so no shortest
    /// route touches it there (always true for a whole disc).
    fn in_cone(&self, p: &Point) -> bool {
        match self.cone {
            None => true,
            Some(_) if self.r == 0.0 => true,
            Some((from, sweep)) => {
                let v = p - self.c;
                let rel = (v.y.atan2(v.x) - from).rem_euclid(TAU);
                rel <= sweep + CONE_SLACK || rel >= TAU - CONE_SLACK
            }
        }
    }
}

/// An ellipse inflated by `r`: the curve at distance `r` outside it. Its points are named, like a
/// disc's, by the angle of their outward normal; the ellipse's own parametric angle `t` (the point
/// `(a cos t, b sin t)` in its frame) spreads samples more evenly along thin ellipses.
#[derive(Clone, Copy, Debug)]
struct Oval {
    e: EllipseShape,
    r: f64,
    cos: f64,
    sin: f64,
}

/// Largest parametric step of the Gauss-Legendre pieces of an ellipse arc, as a fraction of the
/// axis ratio b/a: the integrand has branch points about b/a off the real axis, so pieces of half
/// that width converge to about 1e-9 with five nodes.
const ARC_PIECE: f64 = 0.5;

impl Oval {
    fn new(e: EllipseShape, r: f64) -> Self {
        Self { e, r, cos: e.angle.cos(), sin: e.angle.sin() }
    }

    /// The unit direction `(c, s)` in the ellipse's frame.
    #[inline]
    fn in_frame(&self, c: f64, s: f64) -> (f64, f64) {
        (c * self.cos + s * self.sin, s * self.cos - c * self.sin)
    }

    /// `cos` and `sin` of the normal angle `th` measured in the ellipse's frame.
    #[inline]
    fn local(&self, th: f64) -> (f64, f64) {
        let (s, c) = th.sin_cos();
        self.in_frame(c, s)
    }

    /// The support function: the largest `n . x` over the inflated ellipse, `n = (c, s)` a unit
    /// vector.
    #[inline]
    fn support(&self, c: f64, s: f64) -> f64 {
        let (u, v) = self.in_frame(c, s);
        let (a, b) = (self.e.a, self.e.b);
        c * self.e.center.x + s * self.e.center.y + (a * a * u * u + b * b * v * v).sqrt() + self.r
    }

    /// The point whose outward normal has angle `th`.
    fn point(&self, th: f64) -> Point {
        let (u, v) = self.local(th);
        let (a, b) = (self.e.a, self.e.b);
        let q = (a * a * u * u + b * b * v * v).sqrt();
        let (x, y) = (a * a * u / q + self.r * u, b * b * v / q + self.r * v);
        self.e.center + Point::new(self.cos * x - self.sin * y, self.sin * x + self.cos * y)
    }

    fn parametric(&self, th: f64) -> f64 {
        let (u, v) = self.local(th);
        (self.e.b * v).atan2(self.e.a * u)
    }

    fn normal_angle(&self, t: f64) -> f64 {
        let (s, c) = t.sin_cos();
        (self.e.a * s).atan2(self.e.b * c) + self.e.angle
    }

    /// The parametric sweep matching the normal sweep `sweep` from `from` (same sign; the map
    /// between the two angles keeps the orientation).
    fn parametric_sweep(&self, from: f64, sweep: f64) -> (f64, f64) {
        let (t0, t1) = (self.parametric(from), self.parametric(from + sweep));
        let dt = if sweep >= 0.0 { (t1 - t0).rem_euclid(TAU) } else { -(t0 - t1).rem_euclid(TAU) };
        (t0, dt)
    }

    /// Length of the arc from normal angle `from` over `sweep`: the ellipse's own arc (integrated
    /// over its parametric angle) plus the inflation's `r |sweep|`.
    fn arc_length(&self, from: f64, sweep: f64) -> f64 {
        let (t0, dt) = self.parametric_sweep(from, sweep);
        let (a, b) = (self.e.a, self.e.b);
        let width = (ARC_PIECE * a.min(b) / a.max(b)).clamp(1e-4, 0.1);
        let pieces = (dt.abs() / width).ceil().max(1.0) as usize;
        let h = dt / pieces as f64;
        let speed = |t: f64| {
            let (s, c) = t.sin_cos();
            (a * a * s * s + b * b * c * c).sqrt()
        };
        let mut sum = 0.0;
        for k in 0..pieces {
            let mid = t0 + h * (k as f64 + 0.5);
            for (x, w) in GAUSS_5 {
                sum += w * speed(mid + 0.5 * h * x);
            }
        }
        0.5 * sum * h.abs() + self.r * sweep.abs()
    }

    /// Normal angles along the arc from `from` over `sweep`, both ends included: at most `max_step`
    /// apart both in normal and in parametric angle.
    fn arc_angles(&self, from: f64, sweep: f64, max_step: f64) -> Vec<f64> {
        let (t0, dt) = self.parametric_sweep(from, sweep);
        let unwrap = |th: f64| {
            if sweep >= 0.0 { from + (th - from).rem_euclid(TAU) } else { from - (from - th).rem_euclid(TAU) }
        };
        let steps = ((dt.abs() / max_step).ceil() as usize).max(1);
        let mut out = vec![from];
        let mut prev = from;
        for k in 1..=steps {
            let th =
                if k == steps { from + sweep } else { unwrap(self.normal_angle(t0 + dt * k as f64 / steps as f64)) };
            let parts = ((th - prev).abs() / max_step).ceil().max(1.0) as usize;
            for s in 1..=parts {
                out.push(prev + (th - prev) * s as f64 / parts as f64);
            }
            prev = th;
        }
        out
    }

    /// Where the tangent lines at normal angles `t0` and `t1` meet: outside the oval, so a polyline
    /// through such points never cuts it.
    fn tangent_meet(&self, t0: f64, t1: f64) -> Point {
        let det = (t1 - t0).sin();
        if det.abs() < 1e-9 {
            return self.point(0.5 * (t0 + t1));
        }
        let ((s0, c0), (s1, c1)) = (t0.sin_cos(), t1.sin_cos());
        let (h0, h1) = (self.support(c0, s0), self.support(c1, s1));
        Point::new((h0 * s1 - h1 * s0) / det, (c0 * h1 - c1 * h0) / det)
    }
}

/// Five-point Gauss-Legendre nodes and weights on [-1, 1].
const GAUSS_5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

/// A convex boundary of the graph: a disc (a circle or a polygon's convex vertex) or an oval.
#[derive(Clone, Copy, Debug)]
enum Shape {
    Disc(Disc),
    Oval(Oval),
}

impl Shape {
    /// The support function in the unit direction `(c, s)`.
    #[inline]
    fn support(&self, c: f64, s: f64) -> f64 {
        match self {
            Self::Disc(d) => c * d.c.x + s * d.c.y + d.r,
            Self::Oval(o) => o.support(c, s),
        }
    }

    fn point(&self, th: f64) -> Point {
        match self {
            Self::Disc(d) => d.c + Point::new(th.cos(), th.sin()) * d.r,
            Self::Oval(o) => o.point(th),
        }
    }

    fn in_cone(&self, p: &Point) -> bool {
        match self {
            Self::Disc(d) => d.in_cone(p),
            Self::Oval(_) => true,
        }
    }

    /// A single point (a polygon's vertex at zero inflation).
    fn is_point(&self) -> bool {
        matches!(self, Self::Disc(d) if d.r == 0.0)
    }

    fn arc_length(&self, from: f64, sweep: f64) -> f64 {
        match self {
            Self::Disc(d) => d.r * sweep.abs(),
            Self::Oval(o) => o.arc_length(from, sweep),
        }
    }
}

/// What an oval counts for in `disc_count`. A pair of ovals (root searches) costs about five pairs
/// of discs (closed forms): 9 ms for jacksboro's 56 ovals, 15 ms for 157 circles; counting an oval
/// as 4 keeps a graph at the limit (50 ovals) near 7 ms.
const OVAL_WEIGHT: usize = 4;

/// How large the graph of `world`'s threats is, in discs: one per circle, one per convex vertex of
/// each polygon, `OVAL_WEIGHT` per ellipse (whose tangents are root searches). The graph's cost
/// grows with its square.
pub fn disc_count(world: &World) -> usize {
    world
        .threats()
        .iter()
        .map(|t| match t {
            Threat::Polygon(p) => p.convex_vertices().count(),
            Threat::Ellipse(_) => OVAL_WEIGHT,
            Threat::Circle { .. } => 1,
        })
        .sum()
}

/// A disc on each convex vertex of the polygon `vertices` (counter-clockwise), of radius `r`, its
/// arcs limited to the vertex's outward normal cone.
fn vertex_discs(
    vertices: impl IntoIterator<Item = (Point, Point, Point)>,
    r: f64,
    owner: usize,
    out: &mut Vec<(Shape, usize)>,
) {
    for (vertex, n_in, n_out) in vertices {
        let from = n_in.y.atan2(n_in.x);
        let sweep = (n_out.y.atan2(n_out.x) - from).rem_euclid(TAU);
        out.push((Shape::Disc(Disc { c: vertex, r, cone: Some((from, sweep)) }), owner));
    }
}

#[derive(Clone, Copy, Debug)]
enum Edge {
    Line,
    /// Counter-clockwise (sweep > 0) or clockwise arc on shape `shape` from normal angle `from`.
    Arc {
        shape: usize,
        from: f64,
        sweep: f64,
    },
}

impl Edge {
    fn reversed(self) -> Self {
        match self {
            Edge::Line => Edge::Line,
            Edge::Arc { shape, from, sweep } => Edge::Arc { shape, from: from + sweep, sweep: -sweep },
        }
    }
}

/// Exact distances to the goal over the tangent graph, and the route from the start.
#[derive(Clone, Debug)]
pub struct TangentGraph<'w> {
    world: &'w World,
    inflation: f64,
    shapes: Vec<Shape>,
    /// The threat each shape belongs to.
    owner: Vec<usize>,
    /// Whether any threat is not a circle (a circle's arcs need only the map's edges otherwise).
    any_non_circle: bool,
    nodes: Vec<Point>,
    adjacency: Vec<Vec<(usize, f64, Edge)>>,
    /// Distance to the goal of each node (`INFINITY` where unreachable).
    pub distance: Vec<f64>,
    next: Vec<Option<(usize, Edge)>>,
}

const GOAL: usize = 0;
const START: usize = 1;
const EPS: f64 = 1e-9;

/// Length, km, below which a piece of an arc whose clearance is neither settled nor failed counts
/// as clear (`TangentGraph::arc_clear`), and the most pieces one arc is cut into.
const ARC_RESOLUTION: f64 = 1e-7;
const ARC_PIECES: usize = 4096;

/// What a point of an arc says about the piece of the arc around it.
enum Slack {
    Blocked,
    Clear,
    Unsure,
}

impl<'w> TangentGraph<'w> {
    /// The graph of `world`'s threats inflated by `inflation`, with `start` and `goal`; tangent
    /// points outside the map are dropped.
    pub fn build(world: &'w World, inflation: f64, start: Point, goal: Point) -> Self {
        match Self::build_until(world, inflation, start, goal, Until::NEVER) {
            Some(graph) => graph,
            None => unreachable!("a build that never gives up always finishes"),
        }
    }

    /// As `build`, giving up (`None`) once `until` is reached (a deadline, a cancel): the bitangent
    /// sweep, quadratic in the shapes, checks it after each shape.
    pub fn build_until(world: &'w World, inflation: f64, start: Point, goal: Point, until: Until<'_>) -> Option<Self> {
        let bounds = &world.bounds;
        let mut shapes: Vec<(Shape, usize)> = Vec::new();
        for (k, t) in world.threats().iter().enumerate() {
            match t {
                Threat::Polygon(p) => vertex_discs(p.convex_vertices(), inflation, k, &mut shapes),
                Threat::Ellipse(e) => shapes.push((Shape::Oval(Oval::new(*e, inflation)), k)),
                Threat::Circle { center, r } => {
                    shapes.push((Shape::Disc(Disc { c: *center, r: r + inflation, cone: None }), k))
                }
            }
        }
        let (shapes, owner): (Vec<Shape>, Vec<usize>) = shapes.into_iter().unzip();
        let mut g = Self {
            world,
            inflation,
            shapes,
            owner,
            any_non_circle: world.threats().iter().any(|t| !matches!(t, Threat::Circle { .. })),
            nodes: vec![],
            adjacency: vec![],
            distance: vec![],
            next: vec![],
        };
        // The nodes on each shape with their normal angles in [0, 2 pi).
        let mut on_shape: Vec<Vec<(f64, usize)>> = vec![Vec::new(); g.shapes.len()];
        g.add_node(goal);
        g.add_node(start);
        g.connect(GOAL, START);
        let inside = |p: &Point| bounds.contains(p);
        for (i, members) in on_shape.iter_mut().enumerate() {
            let s = g.shapes[i];
            for point in [GOAL, START] {
                for (t, angle) in point_tangents(&g.nodes[point], &s) {
                    if s.in_cone(&t) && inside(&t) && g.point_free(&t, i) {
                        let k = g.add_node(t);
                        members.push((angle, k));
                        g.connect(point, k);
                    }
                }
            }
        }
        for i in 0..g.shapes.len() {
            if until.reached() {
                return None;
            }
            for j in i + 1..g.shapes.len() {
                let (si, sj) = (g.shapes[i], g.shapes[j]);
                for ((p, ap), (q, aq)) in bitangents(&si, &sj) {
                    let candidate = si.in_cone(&p) && sj.in_cone(&q) && inside(&p) && inside(&q);
                    if candidate && g.point_free(&p, i) && g.point_free(&q, j) && g.segment_free(&p, &q) {
                        let (a, b) = (g.add_node(p), g.add_node(q));
                        on_shape[i].push((ap, a));
                        on_shape[j].push((aq, b));
                        g.link(a, b, (q - p).norm(), Edge::Line);
                    }
                }
            }
        }
        for (i, members) in on_shape.iter_mut().enumerate() {
            g.add_arcs(i, members);
        }
        g.search_from_goal();
        Some(g)
    }

    fn add_node(&mut self, p: Point) -> usize {
        self.nodes.push(p);
        self.adjacency.push(Vec::new());
        self.nodes.len() - 1
    }

    fn link(&mut self, a: usize, b: usize, w: f64, e: Edge) {
        self.adjacency[a].push((b, w, e));
        self.adjacency[b].push((a, w, e.reversed()));
    }

    fn connect(&mut self, a: usize, b: usize) {
        let (p, q) = (self.nodes[a], self.nodes[b]);
        if self.segment_free(&p, &q) {
            self.link(a, b, (q - p).norm(), Edge::Line);
        }
    }

    /// How far inside its inflation a point or segment may come and still count as free: rounding
    /// in the tangent construction, relative to the inflation's scale.
    fn tolerance(&self) -> f64 {
        EPS * self.inflation.max(1.0)
    }

    // The index holds the threats' bounding discs; a threat here blocks only what comes within
    // `inflation` of its bounding disc, so that is the reach of the queries.
    fn segment_free(&self, a: &Point, b: &Point) -> bool {
        let tol = self.tolerance();
        self.world
            .index()
            .near_segment(a, b, self.inflation, |i| {
                let blocked = match &self.world.threats()[i] {
                    Threat::Circle { center, r } => {
                        let r = r + self.inflation;
                        point_segment_distance(center, a, b) < r - EPS * r.max(1.0)
                    }
                    t => !t.segment_clear(a, b, self.inflation - tol),
                };
                if blocked { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
            })
            .is_continue()
    }

    /// Whether `p` keeps the inflation plus `extra` from threat `t`, less the rounding tolerance
    /// (a circle's relative to its inflated radius).
    fn keeps(&self, t: &Threat, p: &Point, extra: f64) -> bool {
        match t {
            Threat::Circle { center, r } => {
                let r = r + self.inflation;
                (p - center).norm() >= r + extra - EPS * r.max(1.0)
            }
            t => t.point_clear(p, self.inflation + extra - self.tolerance()),
        }
    }

    /// Whether `p` is outside every inflated threat; `skip` is the shape it lies on (a circle's or
    /// an oval's is not asked again; a polygon's own distance test settles its vertices' tangent
    /// points).
    fn point_free(&self, p: &Point, skip: usize) -> bool {
        let own = match self.shapes[skip] {
            Shape::Disc(Disc { cone: Some(_), .. }) => usize::MAX,
            _ => self.owner[skip],
        };
        self.world
            .index()
            .near_point(p, self.inflation, |i| {
                let blocked = i != own && !self.keeps(&self.world.threats()[i], p, 0.0);
                if blocked { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
            })
            .is_continue()
    }

    /// Whether the arc of shape `i` from `from` over `sweep` stays in the map and at least the
    /// inflation (less the rounding tolerance) from every other threat (a circle's arc: from every
    /// polygon and ellipse; its overlaps with other discs are settled exactly by
    /// `blocked_intervals`). Exact to `ARC_RESOLUTION`: a clearance is 1-Lipschitz along the arc, so
    /// a piece of length `L` whose midpoint clears by `L / 2` clears throughout, one whose midpoint
    /// fails is blocked, and any other is halved. Past `ARC_PIECES` pieces (boundaries that
    /// coincide along the arc) the midpoints seen decide.
    fn arc_clear(&self, i: usize, from: f64, sweep: f64) -> bool {
        let shape = self.shapes[i];
        let mut pieces = vec![(from, sweep, shape.arc_length(from, sweep))];
        let mut seen = 0;
        while let Some((from, sweep, length)) = pieces.pop() {
            seen += 1;
            let half = 0.5 * length;
            match self.arc_point_slack(i, &shape.point(from + 0.5 * sweep), half) {
                Slack::Blocked => return false,
                Slack::Clear => {}
                Slack::Unsure if half <= ARC_RESOLUTION || seen > ARC_PIECES => {}
                Slack::Unsure => {
                    let h = 0.5 * sweep;
                    let first = shape.arc_length(from, h);
                    pieces.push((from, h, first));
                    pieces.push((from + h, h, (length - first).max(0.0)));
                }
            }
        }
        true
    }

    /// Whether the point `p` of an arc of shape `i` is blocked, or clears the map's edges and every
    /// other threat by more than `reach` beyond the inflation, or neither.
    fn arc_point_slack(&self, i: usize, p: &Point, reach: f64) -> Slack {
        let inside = self.world.bounds.inside_margin(p);
        if inside < 0.0 {
            return Slack::Blocked;
        }
        let mut slack = if inside >= reach { Slack::Clear } else { Slack::Unsure };
        let tol = self.tolerance();
        let own = self.owner[i];
        let disc_arc = matches!(self.shapes[i], Shape::Disc(_));
        if disc_arc && !self.any_non_circle {
            return slack;
        }
        let blocked = self
            .world
            .index()
            .near_point(p, self.inflation + reach, |k| {
                let t = &self.world.threats()[k];
                if k == own {
                    // On its own shape's boundary by construction; a polygon's vertex disc may still
                    // meet the polygon's other edges across a pocket.
                    if let (Threat::Polygon(poly), Shape::Disc(Disc { c, cone: Some(_), .. })) = (t, &self.shapes[i]) {
                        let clearance = poly.clearance_beyond_vertex(p, c);
                        if clearance < self.inflation - tol {
                            return ControlFlow::Break(());
                        }
                        if clearance < self.inflation - tol + reach {
                            slack = Slack::Unsure;
                        }
                    }
                    return ControlFlow::Continue(());
                }
                if disc_arc && matches!(t, Threat::Circle { .. }) {
                    return ControlFlow::Continue(());
                }
                if !self.keeps(t, p, 0.0) {
                    return ControlFlow::Break(());
                }
                if !self.keeps(t, p, reach) {
                    slack = Slack::Unsure;
                }
                ControlFlow::Continue(())
            })
            .is_break();
        if blocked { Slack::Blocked } else { slack }
    }

    /// Arcs between angularly consecutive nodes on shape `i` that no other threat overlaps and that
    /// stay in the map.
    fn add_arcs(&mut self, i: usize, members: &mut [(f64, usize)]) {
        if members.len() < 2 {
            return;
        }
        members.sort_by(|a, b| a.0.total_cmp(&b.0));
        let blocked = self.blocked_intervals(i);
        for idx in 0..members.len() {
            let (a0, k0) = members[idx];
            let (a1, k1) = members[(idx + 1) % members.len()];
            let sweep = (a1 - a0).rem_euclid(TAU);
            if sweep < 1e-12 {
                self.link(k0, k1, 0.0, Edge::Line);
                continue;
            }
            let free = blocked.iter().all(|&(lo, width)| {
                let rel = (lo - a0).rem_euclid(TAU);
                !(rel < sweep - 1e-12 || rel + width > TAU + 1e-12)
            });
            if !free {
                continue;
            }
            if self.arc_clear(i, a0, sweep) {
                let length = self.shapes[i].arc_length(a0, sweep);
                self.link(k0, k1, length, Edge::Arc { shape: i, from: a0, sweep });
            }
        }
    }

    /// (start angle, width) of the parts of disc `i`'s boundary inside other discs (ovals and
    /// polygons are sampled by `samples_clear`).
    fn blocked_intervals(&self, i: usize) -> Vec<(f64, f64)> {
        let Shape::Disc(di) = self.shapes[i] else { return Vec::new() };
        let mut out = Vec::new();
        if let Some((from, sweep)) = di.cone {
            // Inside its own inflated polygon. The cone's edges are where the offset edges leave the
            // circle; tangent points there carry angle errors of about 1e-16 / r rad (1e-10 at the
            // tangent graph's 1e-6 km inflation), so the interval is trimmed by CONE_SLACK.
            out.push((from + sweep + CONE_SLACK, TAU - sweep - 2.0 * CONE_SLACK));
        }
        for (j, sj) in self.shapes.iter().enumerate() {
            let Shape::Disc(dj) = sj else { continue };
            if j == i {
                continue;
            }
            let dist = (dj.c - di.c).norm();
            if dist >= di.r + dj.r || dist + dj.r <= di.r {
                continue; // apart, or dj strictly inside di: di's boundary untouched
            }
            if dist + di.r <= dj.r {
                out.push((0.0, TAU + 1.0)); // di wholly inside dj
                continue;
            }
            let cos_half = ((dist * dist + di.r * di.r - dj.r * dj.r) / (2.0 * dist * di.r)).clamp(-1.0, 1.0);
            let half = cos_half.acos();
            let centre = (dj.c.y - di.c.y).atan2(dj.c.x - di.c.x);
            out.push((centre - half, 2.0 * half));
        }
        out
    }

    fn search_from_goal(&mut self) {
        let n = self.nodes.len();
        self.distance = vec![f64::INFINITY; n];
        self.next = vec![None; n];
        self.distance[GOAL] = 0.0;
        let mut heap = BinaryHeap::from([(Reverse(0u64), GOAL)]);
        while let Some((Reverse(bits), u)) = heap.pop() {
            let du = f64::from_bits(bits);
            if du > self.distance[u] {
                continue;
            }
            for &(v, w, e) in &self.adjacency[u] {
                let dv = du + w;
                if dv < self.distance[v] {
                    self.distance[v] = dv;
                    // Walking from v toward the goal reverses the edge u -> v.
                    self.next[v] = Some((u, e.reversed()));
                    heap.push((Reverse(dv.to_bits()), v));
                }
            }
        }
    }

    /// Length of the shortest route from the start (`INFINITY` if none).
    pub fn start_distance(&self) -> f64 {
        self.distance[START]
    }

    /// The tangent points with a finite distance to the goal, and those distances (goal included).
    pub fn anchors(&self) -> impl Iterator<Item = (Point, f64)> + '_ {
        self.nodes.iter().zip(&self.distance).filter(|(_, d)| d.is_finite()).map(|(p, d)| (*p, *d))
    }

    /// The shortest route from the start to the goal as a polyline; an arc becomes the polyline of
    /// its tangent lines at most `max_step` rad apart (for a circle: the chords of a slightly larger
    /// circle), which never cuts the shape.
    pub fn route(&self, max_step: f64) -> Option<Vec<Point>> {
        self.sampled_route(max_step, false)
    }

    /// The shortest route with its arcs sampled on the shapes themselves (at most `max_step` rad
    /// apart, the tangent points included): every three consecutive samples of a circle's arc lie
    /// on its circle, so they measure its radius exactly, and where a straight leg meets an arc they
    /// measure more. The chords cut inside a disc of radius r by r (1 - cos(step / 2)).
    pub fn route_on_discs(&self, max_step: f64) -> Option<Vec<Point>> {
        self.sampled_route(max_step, true)
    }

    fn sampled_route(&self, max_step: f64, on_shapes: bool) -> Option<Vec<Point>> {
        if !self.distance[START].is_finite() {
            return None;
        }
        let mut out = vec![self.nodes[START]];
        let mut k = START;
        for _ in 0..self.nodes.len() {
            let (next, edge) = self.next[k]?;
            if let Edge::Arc { shape, from, sweep } = edge {
                match &self.shapes[shape] {
                    Shape::Disc(d) => {
                        let steps = ((sweep.abs() / max_step).ceil() as usize).max(1);
                        let h = sweep / steps as f64;
                        // Vertices midway between chord ends, on the circle whose chords are tangent to the disc.
                        if on_shapes {
                            for s in 1..steps {
                                let a = from + h * s as f64;
                                out.push(d.c + Point::new(a.cos(), a.sin()) * d.r);
                            }
                        } else {
                            let r_out = d.r / (0.5 * h).cos();
                            for s in 0..steps {
                                let a = from + h * (s as f64 + 0.5);
                                out.push(d.c + Point::new(a.cos(), a.sin()) * r_out);
                            }
                        }
                    }
                    Shape::Oval(o) => {
                        let angles = o.arc_angles(from, sweep, max_step);
                        if on_shapes {
                            out.extend(angles[1..angles.len() - 1].iter().map(|&a| o.point(a)));
                        } else {
                            out.extend(angles.windows(2).map(|w| o.tangent_meet(w[0], w[1])));
                        }
                    }
                }
            }
            out.push(self.nodes[next]);
            if next == GOAL {
                return Some(out);
            }
            k = next;
        }
        None
    }
}

/// The angle of `p - c` in [0, 2 pi).
fn angle_about(p: &Point, c: &Point) -> f64 {
    let v = p - c;
    v.y.atan2(v.x).rem_euclid(TAU)
}

/// Tangent points on `s` of the lines through `p`, with their normal angles in [0, 2 pi).
fn point_tangents(p: &Point, s: &Shape) -> Vec<(Point, f64)> {
    match s {
        Shape::Disc(d) => disc_point_tangents(p, d).into_iter().map(|t| (t, angle_about(&t, &d.c))).collect(),
        // The line n . x = n . p touches the oval where its support equals n . p.
        Shape::Oval(o) => {
            angle_roots(|c, s| o.support(c, s) - c * p.x - s * p.y).into_iter().map(|th| (o.point(th), th)).collect()
        }
    }
}

fn disc_point_tangents(p: &Point, d: &Disc) -> Vec<Point> {
    let v = p - d.c;
    let dist = v.norm();
    if dist <= d.r {
        return Vec::new();
    }
    if d.r == 0.0 {
        return vec![d.c]; // a polygon's vertex at zero inflation
    }
    let base = v.y.atan2(v.x);
    let half = (d.r / dist).acos();
    [base + half, base - half].iter().map(|a| d.c + Point::new(a.cos(), a.sin()) * d.r).collect()
}

type Tangent = ((Point, f64), (Point, f64));

/// The common tangent segments of two shapes, as (point on `a`, point on `b`) with their normal
/// angles: closed form for two discs; for an oval, the roots of `h_a(th) = h_b(th)` (the two on
/// the same side of the line, external) and `h_a(th) = -h_b(th + pi)` (on opposite sides,
/// internal), `h` the support functions.
fn bitangents(a: &Shape, b: &Shape) -> Vec<Tangent> {
    match (a, b) {
        (Shape::Disc(da), Shape::Disc(db)) => disc_bitangents(da, db)
            .into_iter()
            .map(|(p, q)| ((p, angle_about(&p, &da.c)), (q, angle_about(&q, &db.c))))
            .collect(),
        (Shape::Disc(d), _) if a.is_point() => {
            point_tangents(&d.c, b).into_iter().map(|(q, aq)| ((d.c, 0.0), (q, aq))).collect()
        }
        (_, Shape::Disc(d)) if b.is_point() => {
            point_tangents(&d.c, a).into_iter().map(|(p, ap)| ((p, ap), (d.c, 0.0))).collect()
        }
        _ => {
            let mut out = Vec::new();
            for th in angle_roots(|c, s| a.support(c, s) - b.support(c, s)) {
                out.push(((a.point(th), th), (b.point(th), th)));
            }
            for th in angle_roots(|c, s| a.support(c, s) + b.support(-c, -s)) {
                let back = (th + PI).rem_euclid(TAU);
                out.push(((a.point(th), th), (b.point(back), back)));
            }
            out
        }
    }
}

/// The (up to four) common tangent segments of two discs, as (point on `a`, point on `b`).
fn disc_bitangents(a: &Disc, b: &Disc) -> Vec<(Point, Point)> {
    let v = b.c - a.c;
    let dist = v.norm();
    let mut out = Vec::with_capacity(4);
    if dist <= 0.0 {
        return out;
    }
    if a.r == 0.0 && b.r == 0.0 {
        out.push((a.c, b.c));
        return out;
    }
    let base = v.y.atan2(v.x);
    for sign in [1.0, -1.0] {
        // sign = 1: external tangents; -1: internal (crossing between the discs).
        let cos_t = (a.r - sign * b.r) / dist;
        if cos_t.abs() > 1.0 {
            continue;
        }
        let half = cos_t.acos();
        for s in [1.0, -1.0] {
            let ang = base + s * half;
            let n = Point::new(ang.cos(), ang.sin());
            out.push((a.c + n * a.r, b.c + n * (sign * b.r)));
        }
    }
    out
}

/// Samples of the circle of angles at which `angle_roots` looks for sign changes.
const ROOT_SAMPLES: usize = 64;

/// The angles in [0, 2 pi) where the smooth periodic `f` vanishes: sign changes between
/// `ROOT_SAMPLES` samples refined by the Illinois method to rounding, and pairs of roots closer
/// than a sample step found where `|f|` dips between samples of one sign (a golden-section search
/// for the extremum there; the tangents of nearly touching shapes).
fn angle_roots(g: impl Fn(f64, f64) -> f64) -> Vec<f64> {
    static DIRECTIONS: std::sync::OnceLock<Vec<(f64, f64)>> = std::sync::OnceLock::new();
    let directions = DIRECTIONS.get_or_init(|| {
        (0..ROOT_SAMPLES).map(|k| (k as f64 * TAU / ROOT_SAMPLES as f64).sin_cos()).map(|(s, c)| (c, s)).collect()
    });
    let f = |th: f64| {
        let (s, c) = th.sin_cos();
        g(c, s)
    };
    let h = TAU / ROOT_SAMPLES as f64;
    let x = |k: usize| k as f64 * h;
    let values: Vec<f64> = directions.iter().map(|&(c, s)| g(c, s)).collect();
    let value = |k: usize| values[k % ROOT_SAMPLES];
    let mut roots = Vec::new();
    for k in 0..ROOT_SAMPLES {
        let (f0, f1) = (value(k), value(k + 1));
        if f0 == 0.0 {
            roots.push(x(k));
        } else if f1 != 0.0 && (f0 < 0.0) != (f1 < 0.0) {
            roots.push(illinois(&f, x(k), x(k + 1), f0, f1));
        } else if f1 != 0.0 {
            let fp = value(k + ROOT_SAMPLES - 1);
            let dips = f0.abs() <= fp.abs() && f0.abs() <= f1.abs() && (fp < 0.0) == (f0 < 0.0);
            if dips {
                let sign = f0.signum();
                let (lo, hi) = (x(k) - h, x(k) + h);
                let m = golden_min(|t| sign * f(t), lo, hi);
                let fm = f(m);
                if (fm < 0.0) != (f0 < 0.0) && fm != 0.0 {
                    roots.push(illinois(&f, lo, m, fp, fm));
                    roots.push(illinois(&f, m, hi, fm, f1));
                }
            }
        }
    }
    roots.iter_mut().for_each(|r| *r = r.rem_euclid(TAU));
    roots
}

/// The root of `f` between `lo` and `hi`, where `f` has the signs of `flo` and `fhi` (opposite):
/// regula falsi with the Illinois halving, to rounding.
fn illinois(f: &impl Fn(f64) -> f64, mut lo: f64, mut hi: f64, mut flo: f64, mut fhi: f64) -> f64 {
    let mut side = 0;
    let mut x = lo;
    for _ in 0..100 {
        x = (lo * fhi - hi * flo) / (fhi - flo);
        if !(x > lo.min(hi) && x < lo.max(hi)) {
            x = 0.5 * (lo + hi);
        }
        let fx = f(x);
        if fx == 0.0 || (hi - lo).abs() <= 4.0 * f64::EPSILON * x.abs().max(1.0) {
            return x;
        }
        if (fx < 0.0) == (flo < 0.0) {
            lo = x;
            flo = fx;
            if side == -1 {
                fhi *= 0.5;
            }
            side = -1;
        } else {
            hi = x;
            fhi = fx;
            if side == 1 {
                flo *= 0.5;
            }
            side = 1;
        }
    }
    x
}

/// The minimiser of `f` on [`lo`, `hi`] by golden-section search (to about 1e-10 of the interval).
fn golden_min(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    let ((x1, f1), (x2, f2)) = golden_section(f, lo, hi, 1e-10 * (hi - lo));
    if f1 <= f2 { x1 } else { x2 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Bounds, Threat};

    fn bounds() -> Bounds {
        Bounds::new(0.0, 100.0, 0.0, 100.0).unwrap()
    }

    fn paper() -> World {
        world(crate::scenarios::paper_threats().unwrap())
    }

    fn world(threats: Vec<Threat>) -> World {
        World::new(bounds(), threats, vec![])
    }

    #[test]
    fn known_values_on_the_paper_map() {
        let (s, g) = (Point::new(0.0, 0.0), Point::new(100.0, 100.0));
        let d0 = TangentGraph::build(&paper(), 0.0, s, g).start_distance();
        assert!((d0 - 146.2488).abs() < 5e-5, "{d0}");
        let d1 = TangentGraph::build(&paper(), 1.0, s, g).start_distance();
        assert!((d1 - 147.3431).abs() < 5e-5, "{d1}");
        let map = paper();
        let axis = TangentGraph::build(&map, 0.0, Point::new(0.0, 50.0), Point::new(100.0, 50.0));
        assert!((axis.start_distance() - 101.3550).abs() < 5e-5);
    }

    #[test]
    fn one_circle_closed_form_and_route_clearance() {
        let threats = vec![Threat::circle(0, 50.0, 50.0, 15.0).unwrap()];
        let w = world(threats.clone());
        let g = TangentGraph::build(&w, 0.0, Point::new(10.0, 50.0), Point::new(90.0, 50.0));
        let (half, r) = (40.0_f64, 15.0_f64);
        let exact = 2.0 * (half * half - r * r).sqrt() + r * (std::f64::consts::PI - 2.0 * (r / half).acos());
        assert!((g.start_distance() - exact).abs() < 1e-9);
        let route = g.route(0.05).unwrap();
        let clearance =
            route.windows(2).map(|w| threats[0].segment_clearance(&w[0], &w[1])).fold(f64::INFINITY, f64::min);
        assert!(clearance >= -1e-9, "{clearance}");
        let length: f64 = route.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        assert!(length >= exact && length < exact * 1.001);
    }

    #[test]
    fn route_on_discs_samples_the_arc_itself() {
        let threats = vec![Threat::circle(0, 50.0, 50.0, 15.0).unwrap()];
        let w = world(threats);
        let g = TangentGraph::build(&w, 1.0, Point::new(10.0, 50.0), Point::new(90.0, 50.0));
        let route = g.route_on_discs(0.02).unwrap();
        let centre = Point::new(50.0, 50.0);
        // Interior samples of the arc lie on the inflated circle (r = 16), and every three of them
        // measure its radius (the circumradius of points on a circle is its radius).
        let on: Vec<Point> = route[1..route.len() - 1].to_vec();
        assert!(on.iter().all(|p| ((p - centre).norm() - 16.0).abs() < 1e-9));
        for t in on.windows(3) {
            let (a, b, c) = ((t[1] - t[0]).norm(), (t[2] - t[1]).norm(), (t[0] - t[2]).norm());
            let u = t[1] - t[0];
            let v = t[2] - t[0];
            let cross = (u.x * v.y - u.y * v.x).abs();
            assert!((a * b * c / (2.0 * cross) - 16.0).abs() < 1e-6);
        }
        let length: f64 = route.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        assert!((length - g.start_distance()).abs() < 1e-3 * length);
    }

    #[test]
    fn overlapping_discs_block_their_lens() {
        let threats = vec![Threat::circle(0, 50.0, 42.0, 10.0).unwrap(), Threat::circle(1, 50.0, 58.0, 10.0).unwrap()];
        let w = world(threats.clone());
        let g = TangentGraph::build(&w, 0.0, Point::new(0.0, 50.0), Point::new(100.0, 50.0));
        let route = g.route(0.05).unwrap();
        for t in &threats {
            let c = route.windows(2).map(|w| t.segment_clearance(&w[0], &w[1])).fold(f64::INFINITY, f64::min);
            assert!(c >= -1e-9);
        }
    }
    /// Dense samples of an oval's boundary: the ellipse's points pushed out along their normals.
    fn oval_samples(o: &Oval, n: usize) -> Vec<Point> {
        (0..n).map(|k| o.point(TAU * k as f64 / n as f64)).collect()
    }

    fn random_oval(u: &mut impl FnMut() -> f64) -> Oval {
        let a = 1.0 + 9.0 * u();
        let e =
            EllipseShape::new(Point::new(20.0 + 60.0 * u(), 20.0 + 60.0 * u()), a, a * (0.1 + 0.9 * u()), 7.0 * u());
        Oval::new(e, 2.0 * u())
    }

    /// Signed distance of `x` from the line through `p` and `q` (positive to the left).
    fn side(p: &Point, q: &Point, x: &Point) -> f64 {
        let d = (q - p).normalize();
        d.x * (x.y - p.y) - d.y * (x.x - p.x)
    }

    #[test]
    fn oval_points_lie_at_the_inflation_from_the_ellipse() {
        let mut u = crate::testing::uniform(11);
        for _ in 0..200 {
            let o = random_oval(&mut u);
            for q in oval_samples(&o, 37) {
                assert!((o.e.signed_distance(&q) - o.r).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn point_tangents_to_an_oval_touch_it_and_match_the_extreme_sight_lines() {
        // Truth: the lines from p to the two extreme points of a dense boundary sample (by angle
        // seen from p) are the tangents, to the sampling's resolution.
        let mut u = crate::testing::uniform(5);
        for _ in 0..200 {
            let o = random_oval(&mut u);
            let p = Point::new(100.0 * u(), 100.0 * u());
            let tangents = point_tangents(&p, &Shape::Oval(o));
            if o.e.signed_distance(&p) <= o.r {
                assert!(tangents.is_empty());
                continue;
            }
            assert_eq!(tangents.len(), 2);
            let samples = oval_samples(&o, 20_000);
            let centre_dir = (o.e.center - p).normalize();
            let seen = |x: &Point| {
                let v = (x - p).normalize();
                (centre_dir.x * v.y - centre_dir.y * v.x).atan2(centre_dir.dot(&v))
            };
            let (lo, hi) =
                samples.iter().map(seen).fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), a| (l.min(a), h.max(a)));
            let mut found: Vec<f64> = tangents.iter().map(|(t, _)| seen(t)).collect();
            found.sort_by(f64::total_cmp);
            assert!((found[0] - lo).abs() < 1e-5 && (found[1] - hi).abs() < 1e-5, "{found:?} {lo} {hi}");
            for (t, th) in &tangents {
                assert!((o.e.signed_distance(t) - o.r).abs() < 1e-9);
                assert!((o.point(*th) - t).norm() < 1e-12);
                // The whole oval on one side of the tangent line.
                let sides: Vec<f64> = samples.iter().map(|x| side(&p, t, x)).collect();
                let (smin, smax) = sides.iter().fold((0.0f64, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
                assert!(smin > -1e-9 || smax < 1e-9, "{smin} {smax}");
            }
        }
    }

    #[test]
    fn a_circular_oval_has_the_discs_closed_form_tangents() {
        // A second implementation: an ellipse with a = b inflated by r is a disc of radius a + r.
        let mut u = crate::testing::uniform(9);
        let sorted = |mut v: Vec<Point>| {
            v.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
            v
        };
        for _ in 0..200 {
            let (c1, c2) = (Point::new(100.0 * u(), 100.0 * u()), Point::new(100.0 * u(), 100.0 * u()));
            let (r1, r2, i1, i2) = (1.0 + 9.0 * u(), 1.0 + 9.0 * u(), u(), u());
            let oval = Shape::Oval(Oval::new(EllipseShape::new(c1, r1, r1, 6.0 * u()), i1));
            let disc1 = Disc { c: c1, r: r1 + i1, cone: None };
            let disc2 = Shape::Disc(Disc { c: c2, r: r2 + i2, cone: None });
            let p = Point::new(100.0 * u(), 100.0 * u());
            let got = sorted(point_tangents(&p, &oval).into_iter().map(|t| t.0).collect());
            let want = sorted(disc_point_tangents(&p, &disc1));
            assert_eq!(got.len(), want.len());
            assert!(got.iter().zip(&want).all(|(a, b)| (a - b).norm() < 1e-9), "{got:?} {want:?}");
            let Shape::Disc(d2) = disc2 else { unreachable!() };
            let got = bitangents(&oval, &disc2);
            let want = disc_bitangents(&disc1, &d2);
            assert_eq!(got.len(), want.len(), "{c1:?} {c2:?}");
            let got_a = sorted(got.iter().map(|t| t.0.0).collect());
            let got_b = sorted(got.iter().map(|t| t.1.0).collect());
            let want_a = sorted(want.iter().map(|t| t.0).collect());
            let want_b = sorted(want.iter().map(|t| t.1).collect());
            assert!(got_a.iter().zip(&want_a).all(|(a, b)| (a - b).norm() < 1e-8));
            assert!(got_b.iter().zip(&want_b).all(|(a, b)| (a - b).norm() < 1e-8));
        }
    }

    #[test]
    fn oval_bitangents_support_both_ovals() {
        let mut u = crate::testing::uniform(13);
        let mut disjoint = 0;
        for _ in 0..300 {
            let (a, b) = (random_oval(&mut u), random_oval(&mut u));
            let (sa, sb) = (oval_samples(&a, 4000), oval_samples(&b, 4000));
            let tangents = bitangents(&Shape::Oval(a), &Shape::Oval(b));
            // Disjoint ovals have exactly four common tangents (two external, two internal).
            let apart = sa.iter().all(|x| b.e.signed_distance(x) > b.r + 1e-3);
            if apart {
                disjoint += 1;
                assert_eq!(tangents.len(), 4);
            }
            for ((p, tp), (q, tq)) in tangents {
                assert!((a.e.signed_distance(&p) - a.r).abs() < 1e-9 && (b.e.signed_distance(&q) - b.r).abs() < 1e-9);
                assert!((a.point(tp) - p).norm() < 1e-12 && (b.point(tq) - q).norm() < 1e-12);
                if (q - p).norm() < 1e-6 {
                    continue;
                }
                let range = |s: &[Point]| {
                    s.iter()
                        .map(|x| side(&p, &q, x))
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)))
                };
                let ((alo, ahi), (blo, bhi)) = (range(&sa), range(&sb));
                // Each oval wholly on one side of the line (it touches both).
                assert!(alo > -1e-7 || ahi < 1e-7, "{alo} {ahi}");
                assert!(blo > -1e-7 || bhi < 1e-7, "{blo} {bhi}");
            }
        }
        assert!(disjoint > 100, "{disjoint}");
    }

    #[test]
    fn oval_arc_lengths_match_dense_polylines_and_the_perimeter() {
        let mut u = crate::testing::uniform(17);
        for _ in 0..50 {
            let o = random_oval(&mut u);
            let (from, sweep) = (TAU * u(), (2.0 * u() - 1.0) * 6.0);
            let n = 200_000;
            let dense: f64 = (0..n)
                .map(|k| {
                    (o.point(from + sweep * (k + 1) as f64 / n as f64) - o.point(from + sweep * k as f64 / n as f64))
                        .norm()
                })
                .sum();
            let got = o.arc_length(from, sweep);
            assert!((got - dense).abs() < 1e-6 * dense.max(1.0), "{got} {dense}");
            // The whole loop: the ellipse's perimeter plus 2 pi r (Steiner's formula for a parallel
            // curve), the perimeter by the arithmetic-geometric mean (Gauss-Kummer series, to
            // convergence).
            let (a, b) = (o.e.a, o.e.b);
            let h = ((a - b) / (a + b)).powi(2);
            let (mut term, mut sum) = (1.0, 1.0);
            for k in 1..200 {
                let c = (0.5 - (k - 1) as f64) / k as f64; // binom(1/2, k) recursively
                term *= c;
                sum += term * term * h.powi(k);
            }
            let perimeter = std::f64::consts::PI * (a + b) * sum + TAU * o.r;
            let loop_length = o.arc_length(0.3, TAU - 1e-15) + o.arc_length(0.3 - 1e-15, 1e-15);
            assert!((loop_length - perimeter).abs() < 1e-8 * perimeter, "{loop_length} {perimeter}");
        }
    }

    /// The ellipse as a `sides`-gon through its boundary (`scale` 1: inscribed) or around it
    /// (`scale` 1 / cos(pi / sides): circumscribed).
    fn ellipse_polygon(e: &EllipseShape, sides: usize, scale: f64) -> Vec<Point> {
        (0..sides)
            .map(|k| {
                let t = TAU * k as f64 / sides as f64;
                let (x, y) = (e.a * scale * t.cos(), e.b * scale * t.sin());
                e.center + Point::new(e.angle.cos() * x - e.angle.sin() * y, e.angle.sin() * x + e.angle.cos() * y)
            })
            .collect()
    }

    #[test]
    fn ellipse_routes_lie_between_the_inscribed_and_circumscribed_polygons_routes() {
        // Inflation keeps inclusions: inscribed polygon + disc within the oval within circumscribed
        // polygon + disc, so the exact route's length lies between those two graphs' (polygons are
        // exact in the graph, and the two bounds meet within 1 / cos(pi / 48)).
        let mut checked = 0;
        for seed in 0..4u64 {
            let threats = crate::testing::mixed_threats(14, seed, 2.0, 14.0);
            let with = |scale: Option<f64>| -> Vec<Threat> {
                threats
                    .iter()
                    .enumerate()
                    .map(|(i, t)| match (t, scale) {
                        (Threat::Ellipse(e), Some(s)) => Threat::polygon(i, &ellipse_polygon(e, 48, s)).unwrap(),
                        _ => t.clone(),
                    })
                    .collect()
            };
            let (s, g) = (Point::new(0.0, 0.0), Point::new(100.0, 100.0));
            for inflation in [1e-6, 0.8] {
                let exact = TangentGraph::build(&world(with(None)), inflation, s, g).start_distance();
                let inner = TangentGraph::build(&world(with(Some(1.0))), inflation, s, g).start_distance();
                let outer_scale = 1.0 / (std::f64::consts::PI / 48.0).cos();
                let outer = TangentGraph::build(&world(with(Some(outer_scale))), inflation, s, g).start_distance();
                if !inner.is_finite() {
                    continue;
                }
                assert!(inner <= exact + 1e-9 && exact <= outer + 1e-9, "{seed} {inflation}: {inner} {exact} {outer}");
                checked += 1;
                let route = TangentGraph::build(&world(with(None)), inflation, s, g).route(0.05).unwrap();
                let clearance = route
                    .windows(2)
                    .flat_map(|w| threats.iter().map(move |t| t.segment_clearance(&w[0], &w[1])))
                    .fold(f64::INFINITY, f64::min);
                assert!(clearance >= inflation - 1e-9, "{clearance}");
            }
        }
        assert!(checked >= 6, "{checked}");
    }
    #[test]
    fn a_small_threat_on_an_arc_is_never_cut() {
        let p = Point::new;
        // A 50 m square straddling the top of a 20 km circle, and a 60 m circle straddling the flat
        // side of a thin ellipse: each is far narrower than the arcs' old sampling step (0.05 rad,
        // 1 km there), which let routes cut them. The route must go round them, and its polyline
        // (tangent lines outside the arcs) must clear every threat.
        let square = |c: Point, h: f64| {
            [p(c.x - h, c.y - h), p(c.x + h, c.y - h), p(c.x + h, c.y + h), p(c.x - h, c.y + h)].to_vec()
        };
        let cases = [
            vec![
                Threat::circle(0, 50.0, 50.0, 20.0).unwrap(),
                Threat::polygon(
                    1,
                    &square(Point::new(50.0 + 20.0 * 1.4_f64.cos(), 50.0 + 20.0 * 1.4_f64.sin()), 0.025),
                )
                .unwrap(),
            ],
            vec![
                Threat::ellipse(0, 50.0, 50.0, 30.0, 4.0, 0.0).unwrap(),
                Threat::circle(1, 61.0, 50.0 + 4.0 * (1.0 - (11.0f64 / 30.0).powi(2)).sqrt(), 0.03).unwrap(),
            ],
        ];
        for threats in cases {
            let (s, g) = (p(2.0, 52.0), p(98.0, 52.0));
            let alone = TangentGraph::build(&world(threats[..1].to_vec()), 1e-6, s, g).start_distance();
            let map = world(threats.clone());
            let graph = TangentGraph::build(&map, 1e-6, s, g);
            assert!(graph.start_distance() > alone + 1e-6, "{} {alone}", graph.start_distance());
            let route = graph.route(0.01).unwrap();
            for t in &threats {
                let c = route.windows(2).map(|w| t.segment_clearance(&w[0], &w[1])).fold(f64::INFINITY, f64::min);
                assert!(c >= 0.0, "{c} {t:?}");
            }
        }
    }
    #[test]
    fn a_vertex_arc_meeting_its_own_polygon_across_a_pocket_is_blocked() {
        // A spike's tip at (15, 6) inside a C-shaped zone whose top bar's lower edge (y = 20) lies
        // 14 km above it: at an inflation of 7.5 the tip's circle meets the bar's band between 60
        // and 120 degrees, the middle of the tip's cone, while 30-55 degrees are free.
        let p = Point::new;
        let v = [
            p(0.0, 0.0),
            p(30.0, 0.0),
            p(30.0, 2.0),
            p(16.0, 2.0),
            p(15.0, 6.0),
            p(14.0, 2.0),
            p(3.0, 2.0),
            p(3.0, 20.0),
            p(30.0, 20.0),
            p(30.0, 23.0),
            p(0.0, 23.0),
        ];
        let map = world(vec![Threat::polygon(0, &v).unwrap()]);
        let g = TangentGraph::build(&map, 7.5, p(50.0, 50.0), p(60.0, 60.0));
        let tip = g.shapes.iter().position(|s| matches!(s, Shape::Disc(d) if d.c == p(15.0, 6.0))).unwrap();
        let deg = std::f64::consts::PI / 180.0;
        assert!(g.arc_clear(tip, 30.0 * deg, 25.0 * deg,));
        assert!(!g.arc_clear(tip, 40.0 * deg, 85.0 * deg,));
        assert!(!g.arc_clear(tip, 125.0 * deg, -85.0 * deg,));
    }
}
