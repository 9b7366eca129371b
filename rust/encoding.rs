//! The paper's path encoding: control points on stations along an axis, each free to move along the
//! axis normal. The paper's axis is the straight start-goal line divided into n + 1 equal parts; any
//! other axis (a curved guide) only changes the stations and normals.

use crate::error::{PlanError, Result};
use crate::geometry::Point;
use crate::world::Bounds;

/// Stations, unit normals and per-station offset bounds that keep each control point in the map.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub start: Point,
    pub goal: Point,
    pub stations: Vec<Point>,
    pub normals: Vec<Point>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

impl Frame {
    /// The paper's frame: `n` stations on the n + 1 equal divisions of the start-goal segment, normals
    /// pointing to the left of the start-goal direction.
    pub fn straight(start: Point, goal: Point, n: usize, bounds: &Bounds) -> Result<Self> {
        let axis = goal - start;
        let length = axis.norm();
        if length <= 0.0 {
            return Err(PlanError::input("goal", format!("({}, {})", goal.x, goal.y), "must differ from start"));
        }
        let u = axis / length;
        let normal = Point::new(-u.y, u.x);
        let stations: Vec<Point> = (1..=n).map(|i| start + axis * (i as f64 / (n + 1) as f64)).collect();
        let normals = vec![normal; n];
        Self::from_stations(start, goal, stations, normals, bounds)
    }

    /// The curvilinear frame of a route (a guide): `n` stations at equal arc length along it, each
    /// normal perpendicular to the route's direction averaged over half a station spacing either side
    /// (so normals turn smoothly through the route's corners), offsets limited to `corridor` km.
    pub fn along_route(route: &[Point], n: usize, bounds: &Bounds, corridor: f64) -> Result<Self> {
        let (Some(&start), Some(&goal)) = (route.first(), route.last()) else {
            return Err(PlanError::input("route", "[]", "needs at least two points"));
        };
        let mut cumulative = Vec::with_capacity(route.len());
        let mut total = 0.0;
        cumulative.push(0.0);
        for w in route.windows(2) {
            total += (w[1] - w[0]).norm();
            cumulative.push(total);
        }
        if total <= 0.0 {
            return Err(PlanError::input("goal", format!("({}, {})", goal.x, goal.y), "must differ from start"));
        }
        let at = |s: f64| -> Point {
            let s = s.clamp(0.0, total);
            let k = cumulative.partition_point(|&c| c < s).clamp(1, route.len() - 1);
            let (c0, c1) = (cumulative[k - 1], cumulative[k]);
            let f = if c1 > c0 { (s - c0) / (c1 - c0) } else { 0.0 };
            route[k - 1] + (route[k] - route[k - 1]) * f
        };
        let spacing = total / (n + 1) as f64;
        let mut stations = Vec::with_capacity(n);
        let mut normals = Vec::with_capacity(n);
        for i in 1..=n {
            let s = spacing * i as f64;
            let d = at(s + 0.5 * spacing) - at(s - 0.5 * spacing);
            let d = if d.norm() > 0.0 { d / d.norm() } else { (goal - start) / (goal - start).norm().max(1e-300) };
            stations.push(at(s));
            normals.push(Point::new(-d.y, d.x));
        }
        let mut frame = Self::from_stations(start, goal, stations, normals, bounds)?;
        for (lo, hi) in frame.lower.iter_mut().zip(frame.upper.iter_mut()) {
            *lo = lo.max(-corridor);
            *hi = hi.min(corridor);
        }
        Ok(frame)
    }

    /// A frame over arbitrary stations (each inside `bounds`) and unit normals.
    pub fn from_stations(
        start: Point,
        goal: Point,
        stations: Vec<Point>,
        normals: Vec<Point>,
        bounds: &Bounds,
    ) -> Result<Self> {
        let mut lower = Vec::with_capacity(stations.len());
        let mut upper = Vec::with_capacity(stations.len());
        for (i, (s, nrm)) in stations.iter().zip(&normals).enumerate() {
            let (lo, hi) = line_in_bounds(s, nrm, bounds).ok_or_else(|| {
                PlanError::input(format!("stations[{i}]"), format!("({}, {})", s.x, s.y), "lies outside the map")
            })?;
            lower.push(lo);
            upper.push(hi);
        }
        Ok(Self { start, goal, stations, normals, lower, upper })
    }

    pub fn len(&self) -> usize {
        self.stations.len()
    }

    pub fn is_empty(&self) -> bool {
        self.stations.is_empty()
    }

    /// Control point `i` at lateral offset `offset`.
    #[inline]
    pub fn point(&self, i: usize, offset: f64) -> Point {
        self.stations[i] + self.normals[i] * offset
    }

    /// Start, the control points for `offsets`, goal.
    pub fn polyline(&self, offsets: &[f64]) -> Vec<Point> {
        let mut pts = Vec::with_capacity(offsets.len() + 2);
        pts.push(self.start);
        pts.extend(offsets.iter().enumerate().map(|(i, &y)| self.point(i, y)));
        pts.push(self.goal);
        pts
    }

    /// Offset at station `i` of the point of the station's normal line nearest to `p`.
    pub fn offset_of(&self, i: usize, p: &Point) -> f64 {
        (p - self.stations[i]).dot(&self.normals[i]).clamp(self.lower[i], self.upper[i])
    }
}

/// The interval of `y` with `s + y * n` inside `bounds`, or `None` when `s` is outside.
fn line_in_bounds(s: &Point, n: &Point, b: &Bounds) -> Option<(f64, f64)> {
    if !b.contains(s) {
        return None;
    }
    let mut lo = f64::NEG_INFINITY;
    let mut hi = f64::INFINITY;
    for (pos, dir, min, max) in [(s.x, n.x, b.xmin, b.xmax), (s.y, n.y, b.ymin, b.ymax)] {
        if dir.abs() > 1e-15 {
            let (t1, t2) = ((min - pos) / dir, (max - pos) / dir);
            lo = lo.max(t1.min(t2));
            hi = hi.min(t1.max(t2));
        }
    }
    Some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_frame_on_the_diagonal() {
        let b = Bounds::new(0.0, 100.0, 0.0, 100.0).unwrap();
        let f = Frame::straight(Point::new(0.0, 0.0), Point::new(100.0, 100.0), 3, &b).unwrap();
        assert!((f.stations[1] - Point::new(50.0, 50.0)).norm() < 1e-12);
        // At the centre the normal line meets the corners (0, 100) and (100, 0): +-50 sqrt 2.
        assert!((f.upper[1] - 50.0 * 2f64.sqrt()).abs() < 1e-9);
        assert!((f.lower[1] + 50.0 * 2f64.sqrt()).abs() < 1e-9);
        // At a quarter the normal line leaves through the left and bottom edges: +-25 sqrt 2.
        assert!((f.upper[0] - 25.0 * 2f64.sqrt()).abs() < 1e-9);
        let p = f.point(0, f.upper[0]);
        assert!(p.x.abs() < 1e-9 && (p.y - 50.0).abs() < 1e-9);
    }

    #[test]
    fn offsets_round_trip() {
        let b = Bounds::new(0.0, 100.0, 0.0, 100.0).unwrap();
        let f = Frame::straight(Point::new(10.0, 20.0), Point::new(90.0, 40.0), 5, &b).unwrap();
        for i in 0..5 {
            let p = f.point(i, 7.5);
            assert!((f.offset_of(i, &p) - 7.5).abs() < 1e-12);
        }
    }

    #[test]
    fn frame_along_a_bent_route() {
        // An L: 40 km east, then 40 km north; 3 stations at 20, 40 and 60 km of arc length.
        let b = Bounds::new(0.0, 100.0, 0.0, 100.0).unwrap();
        let route = [Point::new(10.0, 10.0), Point::new(50.0, 10.0), Point::new(50.0, 50.0)];
        let f = Frame::along_route(&route, 3, &b, 15.0).unwrap();
        assert!((f.stations[0] - Point::new(30.0, 10.0)).norm() < 1e-12);
        assert!((f.stations[1] - Point::new(50.0, 10.0)).norm() < 1e-12);
        assert!((f.stations[2] - Point::new(50.0, 30.0)).norm() < 1e-12);
        // Left of east is north; at the corner the normal bisects (north-west); left of north is west.
        assert!((f.normals[0] - Point::new(0.0, 1.0)).norm() < 1e-12);
        let diag = Point::new(-1.0, 1.0) / 2f64.sqrt();
        assert!((f.normals[1] - diag).norm() < 1e-12);
        assert!((f.normals[2] - Point::new(-1.0, 0.0)).norm() < 1e-12);
        // The corridor clips the offsets; the map clips them too (10 km below the first station).
        assert_eq!(f.upper[0], 15.0);
        assert!((f.lower[0] + 10.0).abs() < 1e-12);
    }

    #[test]
    fn start_equal_to_goal_is_rejected() {
        let b = Bounds::new(0.0, 1.0, 0.0, 1.0).unwrap();
        let err = Frame::straight(Point::new(0.5, 0.5), Point::new(0.5, 0.5), 3, &b).unwrap_err();
        assert!(err.to_string().starts_with("goal"), "{err}");
    }
}
