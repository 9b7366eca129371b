//! Simple polygons (convex or not): the shape of real no-fly zones. Exact distances and containment;
//! a segment that crosses an edge or runs through the interior is a collision, one that only touches
//! the boundary is not.

use std::sync::Arc;

use crate::error::{PlanError, Result, coordinate};
use crate::geometry::{Point, closest_parameter, point_segment_distance};

/// Most vertices a polygon may have: validation tests every pair of edges for crossings.
pub const MAX_VERTICES: usize = 4096;

/// A simple polygon, counter-clockwise, without repeated vertices.
#[derive(Clone, Debug, PartialEq)]
pub struct PolygonShape {
    vertices: Arc<[Point]>,
    /// Centre of the vertices' bounding box.
    pub center: Point,
    radius: f64,
}

#[inline]
fn cross(u: &Point, v: &Point) -> f64 {
    u.x * v.y - u.y * v.x
}

/// Orientation of `c` relative to the line `a`-`b`: > 0 left, < 0 right, 0 on it.
#[inline]
fn orient(a: &Point, b: &Point, c: &Point) -> f64 {
    cross(&(b - a), &(c - a))
}

/// Whether `p`, known to be on the line of `a`-`b`, lies within the segment's box.
#[inline]
fn within(a: &Point, b: &Point, p: &Point) -> bool {
    p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
}

/// Whether the closed segments `a`-`b` and `c`-`d` share a point (touching and collinear overlap
/// included). Exact in the orientation signs.
pub fn segments_meet(a: &Point, b: &Point, c: &Point, d: &Point) -> bool {
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        return true;
    }
    (d1 == 0.0 && within(c, d, a))
        || (d2 == 0.0 && within(c, d, b))
        || (d3 == 0.0 && within(a, b, c))
        || (d4 == 0.0 && within(a, b, d))
}

/// Distance between the segments `a`-`b` and `c`-`d` (0 when they meet).
pub fn segment_segment_distance(a: &Point, b: &Point, c: &Point, d: &Point) -> f64 {
    if segments_meet(a, b, c, d) {
        return 0.0;
    }
    point_segment_distance(a, c, d)
        .min(point_segment_distance(b, c, d))
        .min(point_segment_distance(c, a, b))
        .min(point_segment_distance(d, a, b))
}

impl PolygonShape {
    /// Validates `vertices` (km, either orientation, the closing vertex may repeat the first), named
    /// `field` in errors: finite coordinates within range, at least 3 distinct vertices, no two edges
    /// crossing or touching other than neighbours at their common vertex, non-zero area.
    pub fn new(field: &str, vertices: &[Point]) -> Result<Self> {
        if vertices.len() > MAX_VERTICES + 1 {
            return Err(PlanError::input(
                field,
                format!("{} vertices", vertices.len()),
                format!("at most {MAX_VERTICES}"),
            ));
        }
        for (k, p) in vertices.iter().enumerate() {
            coordinate(&format!("{field}[{k}][0]"), p.x)?;
            coordinate(&format!("{field}[{k}][1]"), p.y)?;
        }
        let mut v: Vec<Point> = Vec::with_capacity(vertices.len());
        for p in vertices {
            if v.last() != Some(p) {
                v.push(*p);
            }
        }
        while v.len() > 1 && v.first() == v.last() {
            v.pop();
        }
        if v.len() < 3 {
            return Err(PlanError::input(field, format!("{} distinct vertices", v.len()), "needs at least 3"));
        }
        let n = v.len();
        let area2: f64 = (0..n).map(|i| cross(&v[i], &v[(i + 1) % n])).sum();
        let scale = v.iter().map(|p| p.x.abs().max(p.y.abs())).fold(1.0_f64, f64::max);
        if area2.abs() <= 1e-12 * scale * scale {
            return Err(PlanError::input(field, format!("area {}", 0.5 * area2.abs()), "must enclose an area"));
        }
        for i in 0..n {
            let (a, b) = (v[i], v[(i + 1) % n]);
            // Neighbours share a vertex; they must not fold back over each other.
            let c = v[(i + 2) % n];
            if orient(&a, &b, &c) == 0.0 && (c - b).dot(&(a - b)) > 0.0 {
                return Err(PlanError::input(
                    field,
                    format!("edges {i} and {}", (i + 1) % n),
                    "fold back over each other",
                ));
            }
            for j in i + 2..n {
                if i == 0 && j == n - 1 {
                    continue; // the closing edge neighbours the first
                }
                if segments_meet(&a, &b, &v[j], &v[(j + 1) % n]) {
                    return Err(PlanError::input(
                        field,
                        format!("edges {i} and {j}"),
                        "cross or touch: not a simple polygon",
                    ));
                }
            }
        }
        if area2 < 0.0 {
            v.reverse();
        }
        let lo = v.iter().fold(v[0], |m, p| m.inf(p));
        let hi = v.iter().fold(v[0], |m, p| m.sup(p));
        let center = (lo + hi) * 0.5;
        let radius = v.iter().map(|p| (p - center).norm()).fold(0.0, f64::max);
        Ok(Self { vertices: v.into(), center, radius })
    }

    /// The vertices, counter-clockwise.
    pub fn vertices(&self) -> &[Point] {
        &self.vertices
    }

    /// Radius of a circle about `center` that contains the polygon.
    pub fn bounding_radius(&self) -> f64 {
        self.radius
    }

    fn edges(&self) -> impl Iterator<Item = (Point, Point)> + '_ {
        let n = self.vertices.len();
        (0..n).map(move |i| (self.vertices[i], self.vertices[(i + 1) % n]))
    }

    /// Whether `p` lies inside or on the boundary (crossing number; the boundary by distance 0).
    pub fn contains(&self, p: &Point) -> bool {
        let mut inside = false;
        for (a, b) in self.edges() {
            if (a.y > p.y) != (b.y > p.y) {
                let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
                if x > p.x {
                    inside = !inside;
                }
            }
        }
        inside
    }

    /// Distance from `p` to the boundary.
    pub fn boundary_distance(&self, p: &Point) -> f64 {
        self.edges().map(|(a, b)| point_segment_distance(p, &a, &b)).fold(f64::INFINITY, f64::min)
    }

    /// Signed distance from `p` to the boundary: negative inside.
    pub fn signed_distance(&self, p: &Point) -> f64 {
        let d = self.boundary_distance(p);
        if d > 0.0 && self.contains(p) { -d } else { d }
    }

    /// Signed distance from `p` to the edges other than the two that meet at `vertex` (negative
    /// inside the polygon): whether another part of the polygon (across a non-convex pocket) comes
    /// nearer to a point close to that vertex than the vertex does.
    pub fn clearance_beyond_vertex(&self, p: &Point, vertex: &Point) -> f64 {
        let d = self
            .edges()
            .filter(|(a, b)| a != vertex && b != vertex)
            .map(|(a, b)| point_segment_distance(p, &a, &b))
            .fold(f64::INFINITY, f64::min);
        if self.contains(p) { -d } else { d }
    }

    /// The convex vertices, each with the outward normals of its incoming and outgoing edges: the
    /// only vertices a shortest path around the polygon bends at.
    pub fn convex_vertices(&self) -> impl Iterator<Item = (Point, Point, Point)> + '_ {
        let n = self.vertices.len();
        let outward = |e: Point| Point::new(e.y, -e.x) / e.norm();
        (0..n).filter_map(move |i| {
            let (prev, here, next) = (self.vertices[(i + n - 1) % n], self.vertices[i], self.vertices[(i + 1) % n]);
            let (e_in, e_out) = (here - prev, next - here);
            (cross(&e_in, &e_out) > 0.0).then(|| (here, outward(e_in), outward(e_out)))
        })
    }

    /// Smallest distance from the segment to the polygon's edges (0 when it meets one).
    pub fn segment_edge_distance(&self, a: &Point, b: &Point) -> f64 {
        let mut best = f64::INFINITY;
        for (c, d) in self.edges() {
            best = best.min(segment_segment_distance(a, b, &c, &d));
            if best == 0.0 {
                break;
            }
        }
        best
    }

    /// Signed clearance of segment `a`-`b`: its distance from the polygon outside; when it crosses an
    /// edge or runs through the interior, minus the depth of its deepest point found (the sign is
    /// exact: the segment is split where it meets the boundary and each piece's midpoint tested;
    /// the depth is the largest of nine samples per inside piece, a lower bound on the true depth).
    /// A segment that only touches the boundary has clearance 0.
    pub fn segment_clearance(&self, a: &Point, b: &Point) -> f64 {
        let distance = self.segment_edge_distance(a, b);
        // Clear of every edge, the segment is wholly inside or wholly outside. A distance at the
        // rounding level is no proof of that (a segment leaving from a hair inside a vertex measures
        // 1e-57 from the edge it crosses: found by fuzzing), so such a segment is cut at the edges.
        let scale = (b - a).norm().max(1.0);
        if distance > 1e-12 * scale {
            return if self.contains(a) { -self.depth_between(a, b, 0.0, 1.0) } else { distance };
        }
        let mut cuts = vec![0.0, 1.0];
        for (c, d) in self.edges() {
            if !segments_meet(a, b, &c, &d) {
                continue;
            }
            let ab = b - a;
            let den = cross(&ab, &(d - c));
            if den != 0.0 {
                cuts.push((cross(&(c - a), &(d - c)) / den).clamp(0.0, 1.0));
            } else {
                // Collinear overlap: its ends, projected on a-b.
                cuts.push(closest_parameter(&c, a, b));
                cuts.push(closest_parameter(&d, a, b));
            }
        }
        cuts.sort_by(f64::total_cmp);
        let mut depth = 0.0_f64;
        for w in cuts.windows(2) {
            let (t0, t1) = (w[0], w[1]);
            if t1 - t0 <= 1e-12 {
                continue;
            }
            let mid = a + (b - a) * (0.5 * (t0 + t1));
            if self.boundary_distance(&mid) > 1e-12 * scale && self.contains(&mid) {
                depth = depth.max(self.depth_between(a, b, t0, t1));
            }
        }
        -depth
    }

    /// The largest boundary distance of nine points spread over `a`-`b` between `t0` and `t1`.
    fn depth_between(&self, a: &Point, b: &Point, t0: f64, t1: f64) -> f64 {
        (0..9)
            .map(|k| {
                let t = t0 + (t1 - t0) * (k as f64 + 0.5) / 9.0;
                self.boundary_distance(&(a + (b - a) * t))
            })
            .fold(f64::MIN_POSITIVE, f64::max)
    }

    /// Whether segment `a`-`b` stays at least `margin` from the polygon (touching allowed at 0).
    pub fn segment_clear(&self, a: &Point, b: &Point, margin: f64) -> bool {
        if point_segment_distance(&self.center, a, b) >= self.radius + margin {
            return true;
        }
        if margin > 0.0 {
            // At a positive margin the segment meets no edge, so it is wholly inside or outside.
            return self.segment_edge_distance(a, b) >= margin && !self.contains(a);
        }
        self.segment_clearance(a, b) >= margin
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> Point {
        Point::new(x, y)
    }

    fn square() -> PolygonShape {
        PolygonShape::new("threats[0].vertices", &[p(0.0, 0.0), p(0.0, 10.0), p(10.0, 10.0), p(10.0, 0.0)]).unwrap()
    }

    /// A U open to the top: x in [0, 30], y in [0, 30], the slot x in (10, 20), y in (10, 30].
    fn u_shape() -> PolygonShape {
        let v = [
            p(0.0, 0.0),
            p(30.0, 0.0),
            p(30.0, 30.0),
            p(20.0, 30.0),
            p(20.0, 10.0),
            p(10.0, 10.0),
            p(10.0, 30.0),
            p(0.0, 30.0),
        ];
        PolygonShape::new("threats[0].vertices", &v).unwrap()
    }

    #[test]
    fn orientation_is_normalised_and_convex_vertices_found() {
        let sq = square(); // given clockwise
        let v = sq.vertices();
        let area2: f64 = (0..4).map(|i| cross(&v[i], &v[(i + 1) % 4])).sum();
        assert!(area2 > 0.0);
        assert_eq!(sq.convex_vertices().count(), 4);
        let u = u_shape();
        let convex: Vec<Point> = u.convex_vertices().map(|(q, _, _)| q).collect();
        assert_eq!(convex.len(), 6); // the slot's two bottom corners are reflex
        assert!(!convex.contains(&p(20.0, 10.0)) && !convex.contains(&p(10.0, 10.0)));
        // Outward normals of the corner (30, 0): from the bottom edge (0, -1), to the right edge (1, 0).
        let (_, n_in, n_out) = u.convex_vertices().find(|(q, _, _)| *q == p(30.0, 0.0)).unwrap();
        assert!((n_in - p(0.0, -1.0)).norm() < 1e-15 && (n_out - p(1.0, 0.0)).norm() < 1e-15);
    }

    #[test]
    fn hand_computed_clearances() {
        let sq = square();
        assert_eq!(sq.segment_clearance(&p(-5.0, 12.0), &p(15.0, 12.0)), 2.0); // passes 2 km above
        assert_eq!(sq.segment_clearance(&p(13.0, 14.0), &p(20.0, 20.0)), 5.0); // nearest the corner
        assert_eq!(sq.segment_clearance(&p(-5.0, 10.0), &p(15.0, 10.0)), 0.0); // along the top edge
    }

    #[test]
    fn crossing_grazing_and_interior() {
        let sq = square();
        // Through the middle: deepest point 5 km in.
        let c = sq.segment_clearance(&p(-5.0, 5.0), &p(15.0, 5.0));
        assert!((-5.0..-4.9).contains(&c), "{c}");
        // Grazing the vertex (10, 10) from outside: touching only.
        assert_eq!(sq.segment_clearance(&p(5.0, 15.0), &p(15.0, 5.0)), 0.0);
        // Wholly inside, touching nothing.
        assert!(sq.segment_clearance(&p(4.0, 5.0), &p(6.0, 5.0)) < -3.9);
        // From a vertex into the interior.
        assert!(sq.segment_clearance(&p(10.0, 10.0), &p(5.0, 5.0)) < 0.0);
        // From a vertex outward.
        assert_eq!(sq.segment_clearance(&p(10.0, 10.0), &p(15.0, 15.0)), 0.0);
    }

    #[test]
    fn non_convex_pocket() {
        let u = u_shape();
        // Down the slot's middle, clear of both arms by 5 km, stopping 2 km above its floor.
        assert_eq!(u.segment_clearance(&p(15.0, 40.0), &p(15.0, 12.0)), 2.0);
        assert!(!u.contains(&p(15.0, 20.0)) && u.contains(&p(5.0, 20.0)));
        // Across the slot: through both arms.
        assert!(u.segment_clearance(&p(-5.0, 20.0), &p(35.0, 20.0)) < -4.9);
        assert!(u.segment_clear(&p(15.0, 40.0), &p(15.0, 12.0), 1.9));
        assert!(!u.segment_clear(&p(15.0, 40.0), &p(15.0, 12.0), 2.1));
        assert_eq!(u.signed_distance(&p(15.0, 20.0)), 5.0);
        assert_eq!(u.signed_distance(&p(5.0, 20.0)), -5.0);
    }

    #[test]
    fn bad_polygons_are_refused_with_the_field() {
        let e = |v: &[Point]| PolygonShape::new("threats[3].vertices", v).unwrap_err().to_string();
        assert!(e(&[p(0.0, 0.0), p(1.0, 1.0), p(0.0, 0.0)]).contains("needs at least 3"));
        assert!(e(&[p(0.0, 0.0), p(1.0, 1.0), p(2.0, 2.0)]).contains("area"));
        let bowtie = [p(0.0, 0.0), p(10.0, 10.0), p(10.0, 0.0), p(0.0, 5.0)];
        assert!(e(&bowtie).contains("not a simple polygon") && e(&bowtie).starts_with("threats[3].vertices"));
        assert!(e(&[p(0.0, 0.0), p(f64::NAN, 1.0), p(2.0, 0.0)]).contains("threats[3].vertices[1][0]"));
        let spike = [p(0.0, 0.0), p(10.0, 0.0), p(5.0, 0.0), p(5.0, 5.0)];
        assert!(e(&spike).contains("fold back"));
        // A closing vertex that repeats the first is fine.
        assert!(
            PolygonShape::new("threats[0].vertices", &[p(0.0, 0.0), p(1.0, 0.0), p(0.0, 1.0), p(0.0, 0.0)]).is_ok()
        );
    }

    #[test]
    fn clearance_matches_dense_sampling() {
        // Brute force: the sign from dense samples of the segment (inside = negative), the distance
        // from dense samples when outside.
        let u = u_shape();
        let mut r = crate::testing::uniform(11);
        for _ in 0..400 {
            let a = p(-10.0 + 50.0 * r(), -10.0 + 50.0 * r());
            let b = p(-10.0 + 50.0 * r(), -10.0 + 50.0 * r());
            let c = u.segment_clearance(&a, &b);
            let samples: Vec<f64> =
                (0..=4000).map(|k| u.signed_distance(&(a + (b - a) * (k as f64 / 4000.0)))).collect();
            let min = samples.iter().copied().fold(f64::INFINITY, f64::min);
            if min < -1e-3 {
                assert!(c < 0.0, "{a:?} {b:?}: {c} vs sampled {min}");
                // Never deeper than the true depth (the samples are 0.02 km apart: distances move
                // by at most that between them).
                assert!(c >= min - 0.01, "depth overstated: {c} vs {min}");
            } else if min > 1e-3 {
                assert!((c - min).abs() < 1e-2, "{a:?} {b:?}: {c} vs sampled {min}");
                assert!(c <= min + 1e-12);
            }
        }
    }

    #[test]
    fn a_segment_leaving_from_a_hair_inside_a_vertex_is_not_deep_inside() {
        // Found by fuzzing: the vertex at the origin is nearly straight (edges along y = x), the
        // segment starts 1e-57 inside it and leaves at once; its distance to the edges rounds to a
        // positive hair, which once read as "wholly inside" and gave a depth of 141 km.
        let v = [
            p(-12.47, -12.47),
            p(20.0, -12.47),
            p(20.0, 0.0),
            p(19.84375, 20.0),
            p(1.1268747826167592e-240, 1.1445480242912292e-240),
        ];
        let poly = PolygonShape::new("threats[0].vertices", &v).unwrap();
        let (a, b) = (p(0.0, -1.5696635069805634e-57), p(6.080932617187479, 169.99999999988322));
        let c = poly.segment_clearance(&a, &b);
        assert!(c.abs() < 1e-9, "{c}");
        // Beside it, a segment that really runs inside still measures its depth.
        let inside = poly.segment_clearance(&p(5.0, -5.0), &p(15.0, -5.0));
        assert!(inside < -4.0, "{inside}");
    }
}
