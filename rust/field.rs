//! An obstacle-aware cost-to-go: the distance to the goal over a grid laid on the map, around the
//! static threats inflated by the safety margin, read with bilinear interpolation in O(1).
//!
//! The field is built once per world and goal by a Dijkstra sweep from the goal with any-angle
//! relaxation (Basic Theta*): a node may take its neighbour's parent as its own parent when it sees
//! it, so values are lengths of taut polylines, not of 8-connected staircases (whose error reaches
//! 8%). Nodes inside a threat receive a value from their free neighbours but never propagate one, so
//! the interpolation stays finite right up to and across the boundary. Moving obstacles are not in
//! the field: they stay in the swarm's time-indexed cost, so the same field serves every re-plan.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::geometry::Point;
use crate::termination::Until;
use crate::world::World;

#[derive(Clone, Debug)]
pub struct DistanceField {
    origin: Point,
    hx: f64,
    hy: f64,
    nx: usize,
    ny: usize,
    values: Vec<f64>,
    /// A node's parent: another node (index below the node count) or an anchor (index minus count).
    parent: Vec<u32>,
    /// Points with known distances to the goal that seed the sweep; the goal itself is anchor 0.
    anchors: Vec<(Point, f64)>,
    goal: Point,
    /// The value given to points from which the goal cannot be reached.
    pub unreachable: f64,
}

struct Clearance<'a> {
    world: &'a World,
    margin: f64,
}

impl Clearance<'_> {
    fn blocked(&self, p: &Point) -> bool {
        self.world.point_blocked(p, self.margin)
    }

    fn visible(&self, a: &Point, b: &Point) -> bool {
        self.world.static_segment_clear(a, b, self.margin)
    }
}

impl DistanceField {
    /// Builds the field over `world.bounds` with about `cells` cells along the longer side.
    pub fn build(world: &World, goal: Point, margin: f64, cells: usize) -> Self {
        Self::build_with_anchors(world, goal, margin, cells, &[])
    }

    /// As `build`, with extra sources: points with exact distances to the goal (the tangent graph's
    /// nodes), so routes through gaps narrower than a cell reach the nodes beyond them.
    pub fn build_with_anchors(world: &World, goal: Point, margin: f64, cells: usize, extra: &[(Point, f64)]) -> Self {
        Self::build_until(world, goal, margin, cells, extra, Until::NEVER).0
    }

    /// As `build_with_anchors`, giving up when `until` is reached (a deadline, a cancel): the second
    /// value is false when it did, and the field is then incomplete (nodes not yet reached read as
    /// unreachable) and must not be used.
    pub fn build_until(
        world: &World,
        goal: Point,
        margin: f64,
        cells: usize,
        extra: &[(Point, f64)],
        until: Until<'_>,
    ) -> (Self, bool) {
        let mut field = Self::empty_grid(world, goal, cells, extra);
        if until.reached() {
            return (field, false);
        }
        let env = Clearance { world, margin };
        let blocked: Vec<bool> = (0..field.values.len()).map(|k| env.blocked(&field.node(k))).collect();
        let mut heap = field.seed_anchors(&env, &blocked);
        let (closed, complete) = field.sweep(&env, &blocked, &mut heap, until);
        field.settle(&closed, &blocked, world.bounds.diagonal());
        (field, complete)
    }

    /// The grid over the map, every node unreached, with its anchors (the goal first).
    fn empty_grid(world: &World, goal: Point, cells: usize, extra: &[(Point, f64)]) -> Self {
        let b = &world.bounds;
        let (w, h) = (b.xmax - b.xmin, b.ymax - b.ymin);
        let step = w.max(h) / cells.max(2) as f64;
        let nx = ((w / step).round() as usize).max(1) + 1;
        let ny = ((h / step).round() as usize).max(1) + 1;
        let count = nx * ny;
        Self {
            origin: Point::new(b.xmin, b.ymin),
            hx: w / (nx - 1) as f64,
            hy: h / (ny - 1) as f64,
            nx,
            ny,
            values: vec![f64::INFINITY; count],
            parent: vec![count as u32; count],
            anchors: std::iter::once((goal, 0.0)).chain(extra.iter().copied()).collect(),
            goal,
            unreachable: f64::INFINITY,
        }
    }

    /// Seeds the sweep with the corners of each anchor's cell that see it. The goal's corners are
    /// seeded even unseen (a goal within the margin of a threat still gets a field).
    fn seed_anchors(&mut self, env: &Clearance<'_>, blocked: &[bool]) -> BinaryHeap<(Reverse<u64>, usize)> {
        let count = self.values.len();
        let mut heap = BinaryHeap::new();
        for a in 0..self.anchors.len() {
            let (p, d) = self.anchors[a];
            let corners = self.cell_corners(&p);
            let seen: Vec<usize> =
                corners.iter().copied().filter(|&k| !blocked[k] && env.visible(&p, &self.node(k))).collect();
            let chosen = if seen.is_empty() && a == 0 { corners.to_vec() } else { seen };
            for k in chosen {
                let g = d + (self.node(k) - p).norm();
                if g < self.values[k] {
                    self.values[k] = g;
                    self.parent[k] = (count + a) as u32;
                    heap.push((Reverse(g.to_bits()), k));
                }
            }
        }
        heap
    }

    /// The Lazy Theta* sweep from the seeded nodes: a relaxation assumes the neighbour sees its new
    /// parent; the one line-of-sight check is made when the node is expanded, and a node that does
    /// not see its parent takes the best closed neighbour that it does see instead. That is one long
    /// check per node rather than one per neighbour, which is most of the sweep's cost on maps with
    /// many threats. Returns the settled nodes and whether the sweep finished before `until`.
    fn sweep(
        &mut self,
        env: &Clearance<'_>,
        blocked: &[bool],
        heap: &mut BinaryHeap<(Reverse<u64>, usize)>,
        until: Until<'_>,
    ) -> (Vec<bool>, bool) {
        let count = self.values.len();
        let mut closed = vec![false; count];
        let mut expanded = 0usize;
        while let Some((Reverse(bits), k)) = heap.pop() {
            if closed[k] || f64::from_bits(bits) > self.values[k] {
                continue;
            }
            expanded += 1;
            // Checked at the first expansion too: a cancel set before the sweep stops it at once.
            if expanded % 256 == 1 && until.reached() {
                return (closed, false);
            }
            let pk = self.node(k);
            let (pp, _) = self.parent_point(self.parent[k]);
            if !env.visible(&pp, &pk) {
                match self.best_closed_neighbour(k, &closed, env) {
                    Some((g, n)) => {
                        self.values[k] = g;
                        self.parent[k] = n as u32;
                    }
                    None => {
                        // Seen by no settled node: not reached (yet); a later relaxation may retry it.
                        self.values[k] = f64::INFINITY;
                        self.parent[k] = count as u32;
                        continue;
                    }
                }
            }
            closed[k] = true;
            self.relax_neighbours(k, &closed, blocked, heap);
        }
        (closed, true)
    }

    /// Relaxes the unsettled neighbours of the settled node `k` through its parent (any-angle);
    /// blocked neighbours take their value from `k` itself and never enter the heap.
    fn relax_neighbours(
        &mut self,
        k: usize,
        closed: &[bool],
        blocked: &[bool],
        heap: &mut BinaryHeap<(Reverse<u64>, usize)>,
    ) {
        let pk = self.node(k);
        let par = self.parent[k];
        let (pp, gp) = self.parent_point(par);
        for n in self.neighbours(k) {
            if closed[n] {
                continue;
            }
            let pn = self.node(n);
            if blocked[n] {
                let g = self.values[k] + (pn - pk).norm();
                if g < self.values[n] {
                    self.values[n] = g;
                    self.parent[n] = k as u32;
                }
                continue;
            }
            let g = gp + (pn - pp).norm();
            if g < self.values[n] {
                self.values[n] = g;
                self.parent[n] = par;
                heap.push((Reverse(g.to_bits()), n));
            }
        }
    }

    /// After the sweep: nodes left tentative (a deadline, or unseen) read as unreached (blocked
    /// nodes never enter the heap; their values were set from settled neighbours), and unreached
    /// nodes get the `unreachable` value, beyond any reached one.
    fn settle(&mut self, closed: &[bool], blocked: &[bool], diagonal: f64) {
        let count = self.values.len();
        for k in 0..count {
            if !closed[k] && !blocked[k] {
                self.values[k] = f64::INFINITY;
                self.parent[k] = count as u32;
            }
        }
        let max_finite = self.values.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max);
        self.unreachable = 2.0 * (max_finite + diagonal);
        for v in &mut self.values {
            if !v.is_finite() {
                *v = self.unreachable;
            }
        }
    }

    /// The 8-connected neighbours of node `k` on the grid.
    fn neighbours(&self, k: usize) -> impl Iterator<Item = usize> + use<> {
        let (nx, ny) = (self.nx as i64, self.ny as i64);
        let (ik, jk) = ((k % self.nx) as i64, (k / self.nx) as i64);
        [(-1i64, -1i64), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)].into_iter().filter_map(
            move |(di, dj)| {
                let (i, j) = (ik + di, jk + dj);
                (i >= 0 && j >= 0 && i < nx && j < ny).then_some((j * nx + i) as usize)
            },
        )
    }

    /// The closed neighbour of `k` that `k` sees with the smallest value through it.
    fn best_closed_neighbour(&self, k: usize, closed: &[bool], env: &Clearance<'_>) -> Option<(f64, usize)> {
        let pk = self.node(k);
        let mut best: Option<(f64, usize)> = None;
        for n in self.neighbours(k) {
            if !closed[n] {
                continue;
            }
            let pn = self.node(n);
            let g = self.values[n] + (pk - pn).norm();
            if best.is_none_or(|(b, _)| g < b) && env.visible(&pn, &pk) {
                best = Some((g, n));
            }
        }
        best
    }

    #[inline]
    fn node(&self, k: usize) -> Point {
        Point::new(self.origin.x + (k % self.nx) as f64 * self.hx, self.origin.y + (k / self.nx) as f64 * self.hy)
    }

    fn parent_point(&self, par: u32) -> (Point, f64) {
        let count = self.values.len();
        match (par as usize).checked_sub(count) {
            Some(a) => self.anchors[a],
            None => (self.node(par as usize), self.values[par as usize]),
        }
    }

    /// Cell indices (i, j) of the cell containing `p` (clamped to the grid) and the fractions in it.
    #[inline]
    fn locate(&self, p: &Point) -> (usize, usize, f64, f64) {
        let fx = ((p.x - self.origin.x) / self.hx).clamp(0.0, (self.nx - 1) as f64);
        let fy = ((p.y - self.origin.y) / self.hy).clamp(0.0, (self.ny - 1) as f64);
        let i = (fx.floor() as usize).min(self.nx - 2);
        let j = (fy.floor() as usize).min(self.ny - 2);
        (i, j, fx - i as f64, fy - j as f64)
    }

    fn cell_corners(&self, p: &Point) -> [usize; 4] {
        let (i, j, ..) = self.locate(p);
        let k = j * self.nx + i;
        [k, k + 1, k + self.nx, k + self.nx + 1]
    }

    /// Distance to the goal from `p`, km (bilinear between grid nodes).
    #[inline]
    pub fn value(&self, p: &Point) -> f64 {
        let (i, j, fx, fy) = self.locate(p);
        let k = j * self.nx + i;
        let v = &self.values;
        let bottom = v[k] * (1.0 - fx) + v[k + 1] * fx;
        let top = v[k + self.nx] * (1.0 - fx) + v[k + self.nx + 1] * fx;
        bottom * (1.0 - fy) + top * fy
    }

    /// The taut route from `start` to the goal through the field's parents (start and goal included),
    /// or `None` when no cell corner around `start` both sees it and reaches the goal.
    pub fn guide(&self, world: &World, start: Point, margin: f64) -> Option<Vec<Point>> {
        let env = Clearance { world, margin };
        if env.visible(&start, &self.goal) {
            return Some(vec![start, self.goal]);
        }
        // Any node that sees the start may be its parent; the nearby ones are the candidates.
        let (i0, j0, ..) = self.locate(&start);
        let mut best: Option<(f64, usize)> = None;
        for j in j0.saturating_sub(1)..(j0 + 3).min(self.ny) {
            for i in i0.saturating_sub(1)..(i0 + 3).min(self.nx) {
                let k = j * self.nx + i;
                if self.values[k] >= self.unreachable {
                    continue;
                }
                let p = self.node(k);
                let g = (p - start).norm() + self.values[k];
                if best.is_none_or(|(b, _)| g < b) && env.visible(&start, &p) {
                    best = Some((g, k));
                }
            }
        }
        let (_, mut k) = best?;
        // Node parents lead to an anchor; from there on the route is the anchor's own (not stored),
        // so the grid guide is only complete when it reaches the goal itself (anchor 0).
        let mut route = vec![start];
        let count = self.values.len();
        for _ in 0..count {
            route.push(self.node(k));
            let par = self.parent[k] as usize;
            if par == count {
                route.push(self.goal);
                return Some(route);
            }
            if par > count {
                return None;
            }
            k = par;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Bounds, Threat};
    use std::time::Instant;

    fn world(threats: Vec<Threat>) -> World {
        World::new(Bounds::new(0.0, 100.0, 0.0, 100.0).unwrap(), threats, vec![])
    }

    #[test]
    fn empty_world_field_is_euclidean_distance() {
        let goal = Point::new(100.0, 100.0);
        let f = DistanceField::build(&world(vec![]), goal, 0.0, 50);
        for &(x, y) in &[(0.0, 0.0), (13.0, 71.0), (99.0, 1.0), (50.5, 50.5)] {
            let p = Point::new(x, y);
            let exact = (goal - p).norm();
            // Bilinear interpolation of a cone: error below h / 2 at worst, far less away from the apex.
            assert!((f.value(&p) - exact).abs() < 0.05, "{p:?}: {} vs {exact}", f.value(&p));
        }
    }

    #[test]
    fn one_circle_field_matches_tangent_and_arc() {
        // Goal at (90, 50), circle r = 20 at (50, 50), query at (10, 50): two tangents and an arc.
        let goal = Point::new(90.0, 50.0);
        let f = DistanceField::build(&world(vec![Threat::circle(0, 50.0, 50.0, 20.0).unwrap()]), goal, 0.0, 100);
        let (half, r) = (40.0_f64, 20.0_f64);
        let exact = 2.0 * (half * half - r * r).sqrt() + r * (std::f64::consts::PI - 2.0 * (r / half).acos());
        let v = f.value(&Point::new(10.0, 50.0));
        assert!(v >= exact - 1e-6 && v < exact * 1.01, "{v} vs {exact}");
    }

    #[test]
    fn guide_avoids_the_threat() {
        let w = world(vec![Threat::circle(0, 50.0, 50.0, 20.0).unwrap()]);
        let goal = Point::new(90.0, 50.0);
        let f = DistanceField::build(&w, goal, 1.0, 100);
        let route = f.guide(&w, Point::new(10.0, 50.0), 1.0).expect("a route exists");
        assert!(w.path_clearance(&route, 0.0, 1.0) >= 1.0);
        assert_eq!(route.last(), Some(&goal));
    }

    #[test]
    fn a_passed_deadline_leaves_the_field_incomplete() {
        let w = world(vec![Threat::circle(0, 50.0, 50.0, 20.0).unwrap()]);
        let (_, complete) = DistanceField::build_until(
            &w,
            Point::new(90.0, 50.0),
            0.0,
            64,
            &[],
            Until { deadline: Some(Instant::now()), cancel: None },
        );
        assert!(!complete);
        let (_, complete) = DistanceField::build_until(&w, Point::new(90.0, 50.0), 0.0, 64, &[], Until::NEVER);
        assert!(complete);
    }

    #[test]
    fn enclosed_goal_is_unreachable() {
        // A ring of discs around the start region: no route from (50, 50) to the corner.
        let threats: Vec<Threat> = (0..24)
            .map(|k| {
                let a = k as f64 / 24.0 * std::f64::consts::TAU;
                Threat::circle(k, 50.0 + 20.0 * a.cos(), 50.0 + 20.0 * a.sin(), 4.0).unwrap()
            })
            .collect();
        let w = world(threats);
        let f = DistanceField::build(&w, Point::new(95.0, 95.0), 0.0, 100);
        assert_eq!(f.value(&Point::new(50.0, 50.0)), f.unreachable);
        assert!(f.guide(&w, Point::new(50.0, 50.0), 0.0).is_none());
    }
}
