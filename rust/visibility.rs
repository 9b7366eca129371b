//! The tangent visibility graph of a set of discs: the exact shortest routes among circular and
//! polygonal threats (tangent segments joined by arcs), searched by Dijkstra from the goal. A polygon
//! inflated by the margin is its convex vertices' discs of that radius joined by its offset edges, so
//! its convex vertices enter as discs whose arcs are limited to the vertex's outward normal cone
//! (at zero inflation: the exact visibility graph of the vertices). An ellipse enters as a
//! circumscribed polygon (`ellipse_sides` sides: 24 while the graph is small, fewer as it grows),
//! which contains it, so routes stay safe; they are exact for circles and polygons and within
//! `1/cos(pi/sides) - 1` of exact along an ellipse (0.9% at 24 sides, 8% at the least, 8).
//!
//! It gives the planner an exact guide route and exact distances-to-goal at the tangent points, from
//! which the distance field is propagated (see `field`), so narrow gaps between threats that a grid
//! alone would close stay open.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::f64::consts::TAU;
use std::ops::ControlFlow;

use crate::geometry::{Point, point_segment_distance};
use crate::world::{Bounds, Threat, World};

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

/// Sides of the polygons that stand for ellipses: at most `MAX_ELLIPSE_SIDES`, fewer when the graph
/// would exceed `DISC_BUDGET` discs, never fewer than `MIN_ELLIPSE_SIDES`.
pub const MAX_ELLIPSE_SIDES: usize = 24;
pub const MIN_ELLIPSE_SIDES: usize = 8;
pub const DISC_BUDGET: usize = 160;

/// Discs of everything but the ellipses, and the number of ellipses.
fn census(world: &World) -> (usize, usize) {
    world.threats().iter().fold((0, 0), |(discs, ellipses), t| match t {
        Threat::Polygon(p) => (discs + p.convex_vertices().count(), ellipses),
        Threat::Ellipse(_) => (discs, ellipses + 1),
        Threat::Circle { .. } => (discs + 1, ellipses),
    })
}

/// The sides each ellipse's polygon gets in `world`'s graph.
pub fn ellipse_sides(world: &World) -> usize {
    let (discs, ellipses) = census(world);
    if ellipses == 0 {
        return MAX_ELLIPSE_SIDES;
    }
    (DISC_BUDGET.saturating_sub(discs) / ellipses).clamp(MIN_ELLIPSE_SIDES, MAX_ELLIPSE_SIDES)
}

/// How many discs the graph of `world`'s threats has: one per circle, one per convex vertex of each
/// polygon and of each ellipse's polygon. The graph's cost grows with its square.
pub fn disc_count(world: &World) -> usize {
    let (discs, ellipses) = census(world);
    discs + ellipses * ellipse_sides(world)
}

/// A disc on each convex vertex of the polygon `vertices` (counter-clockwise), of radius `r`, its
/// arcs limited to the vertex's outward normal cone.
fn vertex_discs(vertices: impl IntoIterator<Item = (Point, Point, Point)>, r: f64, out: &mut Vec<Disc>) {
    for (vertex, n_in, n_out) in vertices {
        let from = n_in.y.atan2(n_in.x);
        let sweep = (n_out.y.atan2(n_out.x) - from).rem_euclid(TAU);
        out.push(Disc { c: vertex, r, cone: Some((from, sweep)) });
    }
}

/// The convex vertices of a convex counter-clockwise polygon with their outward edge normals.
fn convex_polygon_vertices(v: &[Point]) -> Vec<(Point, Point, Point)> {
    let n = v.len();
    let outward = |e: Point| Point::new(e.y, -e.x) / e.norm();
    (0..n).map(|i| (v[i], outward(v[i] - v[(i + n - 1) % n]), outward(v[(i + 1) % n] - v[i]))).collect()
}

#[derive(Clone, Copy, Debug)]
enum Edge {
    Line,
    /// Counter-clockwise (sweep > 0) or clockwise arc on disc `disc` from angle `from`.
    Arc {
        disc: usize,
        from: f64,
        sweep: f64,
    },
}

/// Exact distances to the goal over the tangent graph, and the route from the start.
#[derive(Clone, Debug)]
pub struct TangentGraph<'w> {
    world: &'w World,
    inflation: f64,
    discs: Vec<Disc>,
    /// The disc of each threat that is one disc (circles, ellipses); `usize::MAX` for polygons.
    whole: Vec<usize>,
    nodes: Vec<Point>,
    adjacency: Vec<Vec<(usize, f64, Edge)>>,
    /// Distance to the goal of each node (`INFINITY` where unreachable).
    pub distance: Vec<f64>,
    next: Vec<Option<(usize, Edge)>>,
}

const GOAL: usize = 0;
const START: usize = 1;
const EPS: f64 = 1e-9;

impl<'w> TangentGraph<'w> {
    /// The graph of `world`'s threats inflated by `inflation`, with `start` and `goal`; tangent
    /// points outside the map are dropped.
    pub fn build(world: &'w World, inflation: f64, start: Point, goal: Point) -> Self {
        match Self::build_until(world, inflation, start, goal, None) {
            Some(graph) => graph,
            None => unreachable!("without a deadline the build always finishes"),
        }
    }

    /// As `build`, giving up (`None`) once `deadline` has passed: the bitangent sweep, quadratic
    /// in the discs, checks the clock after each disc.
    pub fn build_until(
        world: &'w World,
        inflation: f64,
        start: Point,
        goal: Point,
        deadline: Option<std::time::Instant>,
    ) -> Option<Self> {
        let bounds = &world.bounds;
        let mut discs = Vec::new();
        let mut whole = Vec::with_capacity(world.threats().len());
        let sides = ellipse_sides(world);
        for t in world.threats() {
            match t {
                Threat::Polygon(p) => {
                    whole.push(usize::MAX);
                    vertex_discs(p.convex_vertices(), inflation, &mut discs);
                }
                Threat::Ellipse(e) => {
                    whole.push(usize::MAX);
                    vertex_discs(convex_polygon_vertices(&e.circumscribed(sides)), inflation, &mut discs);
                }
                Threat::Circle { center, r } => {
                    whole.push(discs.len());
                    discs.push(Disc { c: *center, r: r + inflation, cone: None });
                }
            }
        }
        let mut g =
            Self { world, inflation, discs, whole, nodes: vec![], adjacency: vec![], distance: vec![], next: vec![] };
        let mut on_disc: Vec<Vec<usize>> = vec![Vec::new(); g.discs.len()];
        g.add_node(goal);
        g.add_node(start);
        g.connect(GOAL, START);
        let inside = |p: &Point| bounds.contains(p);
        for (i, d) in g.discs.clone().iter().enumerate() {
            for point in [GOAL, START] {
                for t in point_tangents(&g.nodes[point], d) {
                    if d.in_cone(&t) && inside(&t) && g.point_free(&t, i) {
                        let k = g.add_node(t);
                        on_disc[i].push(k);
                        g.connect(point, k);
                    }
                }
            }
        }
        for i in 0..g.discs.len() {
            if deadline.is_some_and(|d| std::time::Instant::now() > d) {
                return None;
            }
            for j in i + 1..g.discs.len() {
                let (di, dj) = (g.discs[i], g.discs[j]);
                for (p, q) in bitangents(&di, &dj) {
                    let candidate = di.in_cone(&p) && dj.in_cone(&q) && inside(&p) && inside(&q);
                    if candidate && g.point_free(&p, i) && g.point_free(&q, j) && g.segment_free(&p, &q) {
                        let (a, b) = (g.add_node(p), g.add_node(q));
                        on_disc[i].push(a);
                        on_disc[j].push(b);
                        g.link(a, b, (q - p).norm(), Edge::Line);
                    }
                }
            }
        }
        for (i, members) in on_disc.iter().enumerate() {
            g.add_arcs(i, members, bounds);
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
        let back = match e {
            Edge::Line => Edge::Line,
            Edge::Arc { disc, from, sweep } => Edge::Arc { disc, from: from + sweep, sweep: -sweep },
        };
        self.adjacency[a].push((b, w, e));
        self.adjacency[b].push((a, w, back));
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
                    Threat::Circle { .. } => {
                        let d = &self.discs[self.whole[i]];
                        point_segment_distance(&d.c, a, b) < d.r - EPS * d.r.max(1.0)
                    }
                    // Exact for the shape itself (an ellipse, not its polygon: chords inside the
                    // polygon that miss the ellipse are allowed, and shorter).
                    t => !t.segment_clear(a, b, self.inflation - tol),
                };
                if blocked { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
            })
            .is_continue()
    }

    /// Whether `p` is outside every inflated threat; `skip` is the disc it lies on (a circle's or
    /// ellipse's; a polygon's own distance test settles its vertices' tangent points).
    fn point_free(&self, p: &Point, skip: usize) -> bool {
        let tol = self.tolerance();
        self.world
            .index()
            .near_point(p, self.inflation, |i| {
                let blocked = match &self.world.threats()[i] {
                    Threat::Circle { .. } => {
                        let k = self.whole[i];
                        let d = &self.discs[k];
                        k != skip && (p - d.c).norm() < d.r - EPS * d.r.max(1.0)
                    }
                    t => t.point_clearance(p) < self.inflation - tol,
                };
                if blocked { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
            })
            .is_continue()
    }

    /// Whether the arc of disc `d` from `from` over `sweep` stays clear of every polygon and ellipse, sampled
    /// every 0.05 rad as `arc_in_bounds` is (the route is checked exactly before it is used).
    fn arc_clear_of_polygons(&self, d: &Disc, from: f64, sweep: f64) -> bool {
        let tol = self.tolerance();
        let steps = ((sweep.abs() / 0.05).ceil() as usize).max(1);
        (1..steps).all(|s| {
            let a = from + sweep * s as f64 / steps as f64;
            let p = d.c + Point::new(a.cos(), a.sin()) * d.r;
            self.world
                .index()
                .near_point(&p, self.inflation, |i| match &self.world.threats()[i] {
                    Threat::Circle { .. } => ControlFlow::Continue(()), // their discs' intervals settle it
                    t if t.point_clearance(&p) < self.inflation - tol => ControlFlow::Break(()),
                    _ => ControlFlow::Continue(()),
                })
                .is_continue()
        })
    }

    /// Arcs between angularly consecutive nodes on disc `i` that no other disc overlaps and that stay
    /// in the map.
    fn add_arcs(&mut self, i: usize, members: &[usize], bounds: &Bounds) {
        if members.len() < 2 {
            return;
        }
        let d = self.discs[i];
        let angle = |k: usize| {
            let v = self.nodes[k] - d.c;
            v.y.atan2(v.x).rem_euclid(TAU)
        };
        let mut sorted: Vec<(f64, usize)> = members.iter().map(|&k| (angle(k), k)).collect();
        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
        let blocked = self.blocked_intervals(i);
        for idx in 0..sorted.len() {
            let (a0, k0) = sorted[idx];
            let (a1, k1) = sorted[(idx + 1) % sorted.len()];
            let sweep = (a1 - a0).rem_euclid(TAU);
            if sweep < 1e-12 {
                self.link(k0, k1, 0.0, Edge::Line);
                continue;
            }
            let free = blocked.iter().all(|&(lo, width)| {
                let rel = (lo - a0).rem_euclid(TAU);
                !(rel < sweep - 1e-12 || rel + width > TAU + 1e-12)
            });
            if free && arc_in_bounds(&d, a0, sweep, bounds) && self.arc_clear_of_polygons(&d, a0, sweep) {
                self.link(k0, k1, d.r * sweep, Edge::Arc { disc: i, from: a0, sweep });
            }
        }
    }

    /// (start angle, width) of the parts of disc `i`'s boundary inside other discs.
    fn blocked_intervals(&self, i: usize) -> Vec<(f64, f64)> {
        let di = self.discs[i];
        let mut out = Vec::new();
        if let Some((from, sweep)) = di.cone {
            // Inside its own inflated polygon. The cone's edges are where the offset edges leave the
            // circle; tangent points there carry angle errors of about 1e-16 / r rad (1e-10 at the
            // tangent graph's 1e-6 km inflation), so the interval is trimmed by CONE_SLACK.
            out.push((from + sweep + CONE_SLACK, TAU - sweep - 2.0 * CONE_SLACK));
        }
        for (j, dj) in self.discs.iter().enumerate() {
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
                    let back = match e {
                        Edge::Line => Edge::Line,
                        Edge::Arc { disc, from, sweep } => Edge::Arc { disc, from: from + sweep, sweep: -sweep },
                    };
                    self.next[v] = Some((u, back));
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

    /// The shortest route from the start to the goal as a polyline; arcs become chords of a circle
    /// `arc_slack` beyond the disc (at most `max_step` rad apart), so the chords never cut the disc.
    pub fn route(&self, max_step: f64) -> Option<Vec<Point>> {
        self.sampled_route(max_step, false)
    }

    /// The shortest route with its arcs sampled on the discs themselves (at most `max_step` rad
    /// apart, the tangent points included): every three consecutive samples of an arc lie on its
    /// circle, so they measure its radius exactly, and where a straight leg meets an arc they measure
    /// more. The chords cut inside a disc of radius r by r (1 - cos(step / 2)).
    pub fn route_on_discs(&self, max_step: f64) -> Option<Vec<Point>> {
        self.sampled_route(max_step, true)
    }

    fn sampled_route(&self, max_step: f64, on_discs: bool) -> Option<Vec<Point>> {
        if !self.distance[START].is_finite() {
            return None;
        }
        let mut out = vec![self.nodes[START]];
        let mut k = START;
        for _ in 0..self.nodes.len() {
            let (next, edge) = self.next[k]?;
            if let Edge::Arc { disc, from, sweep } = edge {
                let d = self.discs[disc];
                let steps = ((sweep.abs() / max_step).ceil() as usize).max(1);
                let h = sweep / steps as f64;
                // Vertices midway between chord ends, on the circle whose chords are tangent to the disc.
                if on_discs {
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
            out.push(self.nodes[next]);
            if next == GOAL {
                return Some(out);
            }
            k = next;
        }
        None
    }
}

fn point_tangents(p: &Point, d: &Disc) -> Vec<Point> {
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

/// The (up to four) common tangent segments of two discs, as (point on `a`, point on `b`).
fn bitangents(a: &Disc, b: &Disc) -> Vec<(Point, Point)> {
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

fn arc_in_bounds(d: &Disc, from: f64, sweep: f64, bounds: &Bounds) -> bool {
    let steps = ((sweep / 0.05).ceil() as usize).max(1);
    (0..=steps).all(|s| {
        let a = from + sweep * s as f64 / steps as f64;
        bounds.contains(&(d.c + Point::new(a.cos(), a.sin()) * d.r))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Threat;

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
}
