//! A bounding-volume hierarchy over the static threats, built once per world, so that a query about
//! a segment or a point touches only the threats near it.
//!
//! Each threat enters as the axis-aligned box of its bounding disc. Nodes split at the median centre
//! along the longer side of their box, down to leaves of at most `LEAF_SIZE` threats. Queries walk
//! the tree with a fixed-size stack (no allocation) and skip every node whose box lies farther than
//! the query's reach: the distance from a segment to a box is exact, so no threat within reach is
//! ever skipped.

use std::ops::ControlFlow;

use crate::geometry::{Point, point_segment_distance};

const LEAF_SIZE: usize = 4;

/// Depth bound: a median split halves the count, so 64 levels cover any count that fits in memory.
const MAX_DEPTH: usize = 64;

#[derive(Clone, Copy, Debug, PartialEq)]
struct Aabb {
    min: Point,
    max: Point,
}

impl Aabb {
    fn empty() -> Self {
        Self { min: Point::repeat(f64::INFINITY), max: Point::repeat(f64::NEG_INFINITY) }
    }

    fn of_disc(c: Point, r: f64) -> Self {
        Self { min: c - Point::repeat(r), max: c + Point::repeat(r) }
    }

    fn union(&self, other: &Aabb) -> Self {
        Self { min: self.min.inf(&other.min), max: self.max.sup(&other.max) }
    }

    #[inline]
    fn overlaps(&self, other: &Aabb) -> bool {
        self.min.x <= other.max.x && other.min.x <= self.max.x && self.min.y <= other.max.y && other.min.y <= self.max.y
    }

    /// Euclidean distance from `p` to the box (0 inside).
    #[inline]
    fn point_distance(&self, p: &Point) -> f64 {
        let dx = (self.min.x - p.x).max(0.0).max(p.x - self.max.x);
        let dy = (self.min.y - p.y).max(0.0).max(p.y - self.max.y);
        // Not `hypot`: coordinates are bounded at construction (see `error::coordinate`), so the
        // squares cannot overflow, and libm's hypot is several times slower.
        (dx * dx + dy * dy).sqrt()
    }

    /// Whether segment `a`-`b` meets the box (Liang-Barsky clipping).
    fn meets_segment(&self, a: &Point, b: &Point) -> bool {
        let d = b - a;
        let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
        for (p, q) in
            [(-d.x, a.x - self.min.x), (d.x, self.max.x - a.x), (-d.y, a.y - self.min.y), (d.y, self.max.y - a.y)]
        {
            if p == 0.0 {
                if q < 0.0 {
                    return false;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
                if t0 > t1 {
                    return false;
                }
            }
        }
        true
    }

    /// Euclidean distance from segment `a`-`b` to the box: between two disjoint convex sets in the
    /// plane it is attained at a vertex of one of them.
    #[inline]
    fn segment_distance(&self, a: &Point, b: &Point) -> f64 {
        let ends = self.point_distance(a).min(self.point_distance(b));
        if ends == 0.0 || self.meets_segment(a, b) {
            return 0.0;
        }
        let corners = [self.min, Point::new(self.max.x, self.min.y), self.max, Point::new(self.min.x, self.max.y)];
        corners.iter().map(|c| point_segment_distance(c, a, b)).fold(ends, f64::min)
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Node {
    bounds: Aabb,
    /// Leaf: first entry in `order`. Inner: index of the right child (the left one is the next node).
    first: u32,
    /// Leaf: number of threats (at least 1). Inner: 0.
    count: u32,
}

/// A bounding-volume hierarchy of bounding discs (one per threat, in the threats' order). It knows
/// discs only, not threats: the world builds it from its threats' bounding discs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ThreatIndex {
    nodes: Vec<Node>,
    order: Vec<u32>,
}

impl ThreatIndex {
    pub fn build(discs: &[(Point, f64)]) -> Self {
        let boxes: Vec<Aabb> = discs.iter().map(|(c, r)| Aabb::of_disc(*c, *r)).collect();
        let mut order: Vec<u32> = (0..discs.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * discs.len() / LEAF_SIZE + 1);
        if !discs.is_empty() {
            split(&boxes, &mut order, 0, &mut nodes, 0);
        }
        Self { nodes, order }
    }

    /// Calls `visit` with the index of every threat whose bounding disc may lie within `reach` of
    /// segment `a`-`b` (never misses one; may include some farther away), until it breaks.
    /// Each threat is visited at most once.
    #[inline]
    pub fn near_segment<B>(
        &self,
        a: &Point,
        b: &Point,
        reach: f64,
        visit: impl FnMut(usize) -> ControlFlow<B>,
    ) -> ControlFlow<B> {
        // Overlap of the segment's box grown by `reach` is a looser test than the exact distance,
        // but two comparisons per axis: cheaper overall, as the visitor rejects far threats anyway.
        self.near_box(&a.inf(b), &a.sup(b), reach, visit)
    }

    /// As `near_segment`, for everything inside the box from `min` to `max`. Threats are visited in
    /// the same relative order by every query (the tree's depth-first order), so a larger box's
    /// visits, filtered, are a smaller one's.
    #[inline]
    pub fn near_box<B>(
        &self,
        min: &Point,
        max: &Point,
        reach: f64,
        visit: impl FnMut(usize) -> ControlFlow<B>,
    ) -> ControlFlow<B> {
        let span = Aabb { min: min - Point::repeat(reach), max: max + Point::repeat(reach) };
        self.walk(|bounds| span.overlaps(bounds), visit)
    }

    /// As `near_segment`, for the point `p`.
    #[inline]
    pub fn near_point<B>(&self, p: &Point, reach: f64, visit: impl FnMut(usize) -> ControlFlow<B>) -> ControlFlow<B> {
        self.walk(|bounds| bounds.point_distance(p) <= reach, visit)
    }

    /// The smallest `measure(threat, best_so_far)` over all threats, where `measure` (a signed
    /// clearance) is never below the distance from the segment to the threat's bounding box when
    /// that is positive: subtrees farther than the best so far are skipped. `INFINITY` when there
    /// are no threats.
    pub fn min_over_segment(&self, a: &Point, b: &Point, measure: impl FnMut(usize, f64) -> f64) -> f64 {
        self.min_over_segment_below(a, b, f64::INFINITY, measure)
    }

    /// As `min_over_segment`, starting from the known value `bound`: the result is the smaller of
    /// `bound` and the smallest measure, and subtrees that cannot beat `bound` are never visited.
    pub fn min_over_segment_below(
        &self,
        a: &Point,
        b: &Point,
        bound: f64,
        mut measure: impl FnMut(usize, f64) -> f64,
    ) -> f64 {
        let mut best = bound;
        // Nearer child first, so the first leaves reached are close and prune the rest.
        let mut stack = [(0u32, 0.0f64); MAX_DEPTH];
        let mut top = usize::from(!self.nodes.is_empty());
        // Outside a box, its threats are at least that far; touching it, they may be any depth.
        let pruned = |d: f64, best: f64| d > 0.0 && d >= best;
        while top > 0 {
            top -= 1;
            let (id, d) = stack[top];
            if pruned(d, best) {
                continue;
            }
            let node = &self.nodes[id as usize];
            if node.count > 0 {
                for &i in &self.order[node.first as usize..(node.first + node.count) as usize] {
                    best = best.min(measure(i as usize, best));
                }
                continue;
            }
            let (left, right) = (id + 1, node.first);
            let dl = self.nodes[left as usize].bounds.segment_distance(a, b);
            let dr = self.nodes[right as usize].bounds.segment_distance(a, b);
            let (near, far) = if dl <= dr { ((left, dl), (right, dr)) } else { ((right, dr), (left, dl)) };
            if !pruned(far.1, best) {
                stack[top] = far;
                top += 1;
            }
            if !pruned(near.1, best) {
                stack[top] = near;
                top += 1;
            }
        }
        best
    }

    fn walk<B>(&self, near: impl Fn(&Aabb) -> bool, mut visit: impl FnMut(usize) -> ControlFlow<B>) -> ControlFlow<B> {
        let mut stack = [0u32; MAX_DEPTH];
        let mut top = usize::from(!self.nodes.is_empty());
        while top > 0 {
            top -= 1;
            let id = stack[top];
            let node = &self.nodes[id as usize];
            if !near(&node.bounds) {
                continue;
            }
            if node.count > 0 {
                for &i in &self.order[node.first as usize..(node.first + node.count) as usize] {
                    visit(i as usize)?;
                }
            } else {
                stack[top] = node.first;
                stack[top + 1] = id + 1;
                top += 2;
            }
        }
        ControlFlow::Continue(())
    }
}

/// Builds the subtree over `order` (entries `offset..` of the whole order) and returns its node index.
fn split(boxes: &[Aabb], order: &mut [u32], offset: usize, nodes: &mut Vec<Node>, depth: usize) -> usize {
    let bounds = order.iter().fold(Aabb::empty(), |acc, &i| acc.union(&boxes[i as usize]));
    let id = nodes.len();
    if order.len() <= LEAF_SIZE || depth + 2 >= MAX_DEPTH {
        nodes.push(Node { bounds, first: offset as u32, count: order.len() as u32 });
        return id;
    }
    nodes.push(Node { bounds, first: 0, count: 0 });
    let extent = bounds.max - bounds.min;
    let key = |i: &u32| {
        let b = &boxes[*i as usize];
        if extent.x >= extent.y { b.min.x + b.max.x } else { b.min.y + b.max.y }
    };
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |p, q| key(p).total_cmp(&key(q)));
    let (left, right) = order.split_at_mut(mid);
    split(boxes, left, offset, nodes, depth + 1);
    let right_id = split(boxes, right, offset + mid, nodes, depth + 1);
    nodes[id].first = right_id as u32;
    id
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::testing::{mixed_threats, uniform};
    use crate::world::Threat;

    fn threats(count: usize, seed: u64) -> Vec<Threat> {
        mixed_threats(count, seed, 0.2, 8.2)
    }

    fn index_of(threats: &[Threat]) -> ThreatIndex {
        ThreatIndex::build(&threats.iter().map(|t| (t.center(), t.bounding_radius())).collect::<Vec<_>>())
    }

    #[test]
    fn segment_queries_match_brute_force() {
        for (count, seed) in [(1, 1), (5, 2), (37, 3), (600, 4)] {
            let ts = threats(count, seed);
            let index = index_of(&ts);
            let mut u = uniform(seed + 100);
            for _ in 0..300 {
                let a = Point::new(120.0 * u() - 10.0, 120.0 * u() - 10.0);
                let b = a + Point::new(30.0 * u() - 15.0, 30.0 * u() - 15.0);
                let reach = 3.0 * u();
                let mut seen = vec![false; count];
                let _ = index.near_segment::<()>(&a, &b, reach, |i| {
                    assert!(!seen[i], "threat {i} visited twice");
                    seen[i] = true;
                    ControlFlow::Continue(())
                });
                for (i, t) in ts.iter().enumerate() {
                    // Everything within reach of the segment must have been offered.
                    if t.segment_clearance(&a, &b) <= reach {
                        assert!(seen[i], "missed threat {i} of {count}");
                    }
                }
                let brute = ts.iter().map(|t| t.segment_clearance(&a, &b)).fold(f64::INFINITY, f64::min);
                let indexed = index.min_over_segment(&a, &b, |i, _| ts[i].segment_clearance(&a, &b));
                assert_eq!(indexed, brute);
            }
        }
    }

    #[test]
    fn point_queries_match_brute_force() {
        let ts = threats(400, 9);
        let index = index_of(&ts);
        let mut u = uniform(10);
        for _ in 0..2000 {
            let p = Point::new(110.0 * u() - 5.0, 110.0 * u() - 5.0);
            let reach = 2.0 * u();
            let mut seen = vec![false; ts.len()];
            let _ = index.near_point::<()>(&p, reach, |i| {
                seen[i] = true;
                ControlFlow::Continue(())
            });
            for (i, t) in ts.iter().enumerate() {
                if t.point_clearance(&p) <= reach {
                    assert!(seen[i], "missed threat {i}");
                }
            }
        }
    }

    #[test]
    fn a_break_stops_the_walk_and_an_empty_index_visits_nothing() {
        let ts = threats(50, 5);
        let index = index_of(&ts);
        let (a, b) = (Point::new(-10.0, -10.0), Point::new(110.0, 110.0));
        let mut visits = 0;
        let flow = index.near_segment(&a, &b, 1e9, |i| {
            visits += 1;
            ControlFlow::Break(i)
        });
        assert!(flow.is_break());
        assert_eq!(visits, 1);
        let empty = ThreatIndex::build(&[]);
        assert!(empty.near_point::<()>(&a, 1e9, |_| ControlFlow::Break(())).is_continue());
        assert_eq!(empty.min_over_segment(&a, &b, |_, _| 0.0), f64::INFINITY);
    }

    #[test]
    fn box_distance_is_exact() {
        let bx = Aabb { min: Point::new(0.0, 0.0), max: Point::new(2.0, 1.0) };
        // Parallel above, crossing, diagonal past a corner (distance to the corner (2, 1)).
        assert!((bx.segment_distance(&Point::new(-1.0, 3.0), &Point::new(3.0, 3.0)) - 2.0).abs() < 1e-15);
        assert_eq!(bx.segment_distance(&Point::new(-1.0, 0.5), &Point::new(3.0, 0.5)), 0.0);
        let d = bx.segment_distance(&Point::new(3.0, 1.0), &Point::new(2.0, 2.0));
        assert!((d - 0.5_f64.sqrt()).abs() < 1e-15, "{d}");
    }
}
