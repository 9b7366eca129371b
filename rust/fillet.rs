//! Fillets: a polyline's corners replaced by circular arcs of the vehicle's turn radius, tangent to
//! both legs, sampled as a track; and the radius a sampled track asks of its vehicle
//! (`curvature_radii`, what the turn-radius check of `uavpso_rs.flyable` measures).
//!
//! Where two arcs would overlap on a short leg, the two corners become one (the legs extended to
//! meet) or the smaller corner is dropped. With a start heading the track leaves the start tangent
//! to it: a turn of the radius toward the first leg (the shorter side), then the legs.
//!
//! The arithmetic is the Python reference's (`numpy_reference.fillet`) operation for operation, so
//! the two agree bit for bit: every step is a plain IEEE operation or a libm call in the same order,
//! and Rust never fuses a multiply and an add on its own.

/// Angular step of the sampled arcs (rad).
pub const ARC_STEP_RAD: f64 = 0.02;
/// Longest straight step of a returned track (km).
pub const SPACING_KM: f64 = 0.2;

/// A vertex turning by less than this (rad) is on a straight stretch (see `curvature_radii`).
pub const STRAIGHT_RAD: f64 = 1e-9;
/// A vertex turning by more than this (rad) is a corner, radius 0 (see `curvature_radii`).
pub const MAX_CURVE_TURN_RAD: f64 = 0.1;

/// Two corners merge where their outer legs meet only within this many of those legs' lengths:
/// nearly parallel legs meet absurdly far away (the merged track would run off to it), and then the
/// smaller corner is dropped instead.
pub const MERGE_REACH: f64 = 10.0;

type P = [f64; 2];

fn sub(a: P, b: P) -> P {
    [a[0] - b[0], a[1] - b[1]]
}

fn norm(v: P) -> f64 {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}

/// Python's float remainder: the sign of the divisor.
fn py_mod(x: f64, m: f64) -> f64 {
    let r = x % m;
    if r != 0.0 { if (m < 0.0) != (r < 0.0) { r + m } else { r } } else { 0.0f64.copysign(m) }
}

/// Consecutive repeats dropped (a point equal to the one before it).
pub fn distinct(points: &[P]) -> Vec<P> {
    let mut out = Vec::with_capacity(points.len());
    for (k, p) in points.iter().enumerate() {
        if k == 0 || *p != points[k - 1] {
            out.push(*p);
        }
    }
    out
}

/// Points on the circle from angle `a0` through `sweep` (signed), ends included; appended to `out`
/// (the last one left off when `skip_last`).
fn arc(out: &mut Vec<P>, centre: P, radius: f64, a0: f64, sweep: f64, skip_last: bool) {
    let steps = ((sweep.abs() / ARC_STEP_RAD).ceil() as usize).max(1);
    let step = 1.0 / steps as f64; // numpy.linspace(0, 1, steps + 1): k * step, the last exactly 1
    let end = if skip_last { steps } else { steps + 1 };
    for k in 0..end {
        let u = if k == steps { 1.0 } else { k as f64 * step };
        let a = a0 + sweep * u;
        out.push([centre[0] + radius * a.cos(), centre[1] + radius * a.sin()]);
    }
}

/// `a` to `b` in steps of at most `SPACING_KM`, `b` excluded; appended to `out`.
fn line(out: &mut Vec<P>, a: P, b: P) {
    let d = sub(b, a);
    let n = ((norm(d) / SPACING_KM).ceil() as usize).max(1);
    for k in 0..n {
        let u = k as f64 / n as f64;
        out.push([a[0] + d[0] * u, a[1] + d[1] * u]);
    }
}

fn unit(v: P) -> P {
    let n = norm(v);
    [v[0] / n, v[1] / n]
}

/// Signed angle from direction `u` to `v` (counter-clockwise positive).
fn turn(u: P, v: P) -> f64 {
    (u[0] * v[1] - u[1] * v[0]).atan2(u[0] * v[0] + u[1] * v[1])
}

/// How the track leaves the start: the turning arc's samples (start included) and where the straight
/// leg toward the aim begins.
struct Entry {
    arc: Vec<P>,
    leave: P,
}

/// The shorter turn of `radius` from `start` on `heading` after which a straight line reaches `aim`
/// tangentially (None when `aim` lies inside both turning circles).
fn entry(start: P, heading: f64, aim: P, radius: f64) -> Option<Entry> {
    let h = [heading.cos(), heading.sin()];
    let mut best: Option<(f64, P, f64, f64)> = None; // (length, centre, a0, sweep)
    for side in [1.0f64, -1.0] {
        let n = [side * -h[1], side * h[0]];
        let c = [start[0] + radius * n[0], start[1] + radius * n[1]];
        let d = sub(aim, c);
        let dist = norm(d);
        if dist < radius * (1.0 + 1e-12) {
            continue;
        }
        let base = d[1].atan2(d[0]);
        let half = (radius / dist).acos();
        let t_angle = base - side * half;
        let a0 = (start[1] - c[1]).atan2(start[0] - c[0]);
        let sweep = py_mod((t_angle - a0) * side, 2.0 * std::f64::consts::PI) * side;
        let length = sweep.abs() * radius + (dist * dist - radius * radius).sqrt();
        if best.is_none_or(|b| length < b.0) {
            best = Some((length, c, a0, sweep));
        }
    }
    best.map(|(_, c, a0, sweep)| {
        let mut samples = Vec::new();
        arc(&mut samples, c, radius, a0, sweep, false);
        let leave = *samples.last().unwrap_or(&start);
        Entry { arc: samples, leave }
    })
}

/// `polyline` with every corner replaced by an arc of `radius` tangent to both legs, sampled every
/// `ARC_STEP_RAD` (straight legs every `SPACING_KM`); with `start_heading` (rad, counter-clockwise
/// from +x) it leaves the start on that heading. None when nothing is left to fly (the goal is inside
/// both turning circles of the start). `radius` must be positive and finite.
pub fn fillet(polyline: &[P], radius: f64, start_heading: Option<f64>) -> Option<Vec<P>> {
    let mut w = distinct(polyline);
    if w.len() < 2 {
        return None;
    }
    let r = radius;
    for _ in 0..4 * w.len() + 8 {
        if w.len() < 2 {
            return None;
        }
        let mut start_entry = None;
        if let Some(h) = start_heading {
            match entry(w[0], h, w[1], r) {
                Some(e) => start_entry = Some(e),
                None => {
                    if w.len() <= 2 {
                        return None;
                    }
                    w.remove(1);
                    continue;
                }
            }
        }
        let first = start_entry.as_ref().map_or(w[0], |e| e.leave);
        let mut pts = Vec::with_capacity(w.len());
        pts.push(first);
        pts.extend_from_slice(&w[1..]);
        let mut dirs = Vec::with_capacity(pts.len() - 1);
        let mut legs = Vec::with_capacity(pts.len() - 1);
        let mut degenerate = false;
        for k in 1..pts.len() {
            let d = sub(pts[k], pts[k - 1]);
            let length = norm(d);
            if length <= 0.0 {
                degenerate = true;
                break;
            }
            dirs.push(unit(d));
            legs.push(length);
        }
        if degenerate {
            w.remove(1);
            continue;
        }
        let turns: Vec<f64> = (1..dirs.len()).map(|i| turn(dirs[i - 1], dirs[i])).collect();
        let mut tangent = Vec::with_capacity(turns.len() + 2);
        tangent.push(0.0);
        for t in &turns {
            tangent.push(if t.abs() < std::f64::consts::PI - 1e-9 { r * (t.abs() / 2.0).tan() } else { f64::INFINITY });
        }
        tangent.push(0.0);
        // The leg whose two arcs overlap the most (the first of equals, as numpy's argmax).
        let mut j = 0;
        let mut worst = f64::NEG_INFINITY;
        for (k, leg) in legs.iter().enumerate() {
            let excess = tangent[k] + tangent[k + 1] - leg;
            if excess > worst || k == 0 {
                worst = excess;
                j = k;
            }
        }
        if worst <= 1e-12 {
            return Some(filleted(&pts, &dirs, &turns, &tangent, r, start_entry));
        }
        merge(&mut w, j, &turns);
    }
    None
}

/// Makes room on leg `leg` (from vertex `leg` to `leg + 1`): two corners turning the same way become
/// one where their outer legs meet (within `MERGE_REACH`); otherwise the smaller corner goes.
fn merge(w: &mut Vec<P>, leg: usize, turns: &[f64]) {
    let (i, k) = (leg, leg + 1);
    let inner_i = 0 < i && i < w.len() - 1;
    let inner_k = 0 < k && k < w.len() - 1;
    if inner_i && inner_k && turns[i - 1] * turns[k - 1] > 0.0 && k + 1 < w.len() {
        let (p, d1) = (w[i - 1], sub(w[i], w[i - 1]));
        let (q, d2) = (w[k + 1], sub(w[k], w[k + 1]));
        let den = d1[0] * d2[1] - d1[1] * d2[0];
        if den.abs() > 1e-15 {
            let qp = sub(q, p);
            let s = (qp[0] * d2[1] - qp[1] * d2[0]) / den;
            let t = (qp[0] * d1[1] - qp[1] * d1[0]) / den;
            if s > 0.0 && t > 0.0 && s <= MERGE_REACH && t <= MERGE_REACH {
                let meet = [p[0] + s * d1[0], p[1] + s * d1[1]];
                w.splice(i..=k, [meet]);
                return;
            }
        }
    }
    if inner_i && inner_k {
        w.remove(if turns[i - 1].abs() <= turns[k - 1].abs() { i } else { k });
    } else if inner_k {
        w.remove(k);
    } else if inner_i {
        w.remove(i);
    } else if w.len() > 2 {
        // A single leg from start to goal with an entry turn that does not fit: nothing to drop.
        let last = w.len() - 1;
        w.drain(1..last);
    }
}

fn filleted(pts: &[P], dirs: &[P], turns: &[f64], tangent: &[f64], r: f64, start_entry: Option<Entry>) -> Vec<P> {
    let mut out: Vec<P> = Vec::new();
    if let Some(e) = start_entry {
        out.extend_from_slice(&e.arc[..e.arc.len() - 1]);
    }
    let mut cursor = pts[0];
    for v in 1..pts.len() - 1 {
        let (into, corner) = (dirs[v - 1], turns[v - 1]);
        let begin = [pts[v][0] - tangent[v] * into[0], pts[v][1] - tangent[v] * into[1]];
        line(&mut out, cursor, begin);
        if corner.abs() > 1e-12 {
            let side = if corner > 0.0 { 1.0 } else { -1.0 };
            let normal = [side * -into[1], side * into[0]];
            let centre = [begin[0] + r * normal[0], begin[1] + r * normal[1]];
            let a0 = (begin[1] - centre[1]).atan2(begin[0] - centre[0]);
            arc(&mut out, centre, r, a0, corner, true);
        }
        cursor = [pts[v][0] + tangent[v] * dirs[v][0], pts[v][1] + tangent[v] * dirs[v][1]];
    }
    line(&mut out, cursor, pts[pts.len() - 1]);
    out.push(pts[pts.len() - 1]);
    distinct(&out)
}

/// Unsigned heading change (rad) at every interior vertex of `p` (no repeated points).
fn vertex_turns(p: &[P]) -> Vec<f64> {
    p.windows(3)
        .map(|w| {
            let (d, e) = (sub(w[1], w[0]), sub(w[2], w[1]));
            (d[0] * e[1] - d[1] * e[0]).atan2(d[0] * e[0] + d[1] * e[1]).abs()
        })
        .collect()
}

/// Radius (km) the vehicle needs at every vertex where `path` turns. Repeated points are dropped and
/// points on a straight stretch (turning by less than `STRAIGHT_RAD`) skipped, so sampling a track
/// more densely does not change what it measures. A vertex turning by more than
/// `MAX_CURVE_TURN_RAD` is a corner: radius 0, however long its legs (their circumradius grows with
/// them and would pass a right angle as a gentle turn). Any other has the circumradius of itself
/// and the turning vertices before and after it, exact on any sampling of a circle that turns by at
/// most that much per vertex. Empty when the path is straight.
pub fn curvature_radii(path: &[P]) -> Vec<f64> {
    let p = distinct(path);
    if p.len() < 3 {
        return Vec::new();
    }
    let turns = vertex_turns(&p);
    let mut q = Vec::with_capacity(p.len());
    q.push(p[0]);
    q.extend(p[1..p.len() - 1].iter().zip(&turns).filter(|(_, t)| **t > STRAIGHT_RAD).map(|(v, _)| *v));
    q.push(p[p.len() - 1]);
    if q.len() < 3 {
        return Vec::new();
    }
    let corners = vertex_turns(&q);
    q.windows(3)
        .zip(corners)
        .map(|(w, corner)| {
            if corner > MAX_CURVE_TURN_RAD {
                return 0.0;
            }
            let (a, b, c) = (w[0], w[1], w[2]);
            let (ab, bc, ca) = (norm(sub(b, a)), norm(sub(c, b)), norm(sub(a, c)));
            let (u, v) = (sub(b, a), sub(c, a));
            let cross = (u[0] * v[1] - u[1] * v[0]).abs();
            if cross > 0.0 { ab * bc * ca / (2.0 * cross) } else { f64::INFINITY }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_right_angle_becomes_a_quarter_circle_of_the_radius() {
        let path = fillet(&[[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]], 0.5, None).expect("fits");
        // The arc's centre is (1.5, 0.5): every sample between the tangent points lies on the circle.
        let on_arc: Vec<&P> = path.iter().filter(|p| p[0] > 1.5 + 1e-9 && p[1] < 0.5 - 1e-9).collect();
        assert!(on_arc.len() >= 70, "{} samples on the arc", on_arc.len());
        for p in on_arc {
            assert!((norm(sub(*p, [1.5, 0.5])) - 0.5).abs() < 1e-12);
        }
        assert_eq!(path[0], [0.0, 0.0]);
        assert_eq!(*path.last().unwrap(), [2.0, 2.0]);
    }

    #[test]
    fn a_polyline_without_a_leg_cannot_be_flown() {
        assert!(fillet(&[[0.0, 0.0], [0.0, 0.0]], 1.0, None).is_none());
        assert!(fillet(&[[3.0, 1.0]], 1.0, Some(0.0)).is_none());
    }

    #[test]
    fn a_goal_just_right_of_a_north_heading_is_reached_by_the_long_left_turn() {
        // Inside the right turning circle (centre (1, 0)): only the left turn, nearly all the way round.
        let path = fillet(&[[0.0, 0.0], [0.1, 0.0]], 1.0, Some(std::f64::consts::FRAC_PI_2)).expect("fits");
        let length: f64 = path.windows(2).map(|w| norm(sub(w[1], w[0]))).sum();
        assert!(length > std::f64::consts::PI, "{length}");
        assert!(path.iter().all(|p| p[0] <= 0.1 + 1e-12));
    }

    #[test]
    fn the_start_heading_is_left_tangentially() {
        // Heading north, goal due east 5 km: a right turn of radius 1 (centre (1, 0)) then straight.
        let path = fillet(&[[0.0, 0.0], [5.0, 0.0]], 1.0, Some(std::f64::consts::FRAC_PI_2)).expect("fits");
        let first = sub(path[1], path[0]);
        assert!(first[0].abs() < 0.02 * norm(first), "leaves heading north: {first:?}");
        assert_eq!(*path.last().unwrap(), [5.0, 0.0]);
    }

    #[test]
    fn a_sampled_circle_measures_its_radius_and_a_corner_zero() {
        let circle: Vec<P> = (0..=40).map(|k| [2.0 * (0.05 * k as f64).cos(), 2.0 * (0.05 * k as f64).sin()]).collect();
        let radii = curvature_radii(&circle);
        assert_eq!(radii.len(), 39);
        assert!(radii.iter().all(|r| (r - 2.0).abs() < 1e-9), "{radii:?}");
        assert_eq!(curvature_radii(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), vec![0.0]);
        // Points on a straight leg do not count.
        assert!(curvature_radii(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]).is_empty());
    }

    #[test]
    fn python_remainder_takes_the_divisors_sign() {
        assert_eq!(py_mod(-1.0, 3.0), 2.0);
        assert_eq!(py_mod(1.0, -3.0), -2.0);
        assert_eq!(py_mod(4.0, 2.0), 0.0);
        assert!(py_mod(-4.0, 2.0).is_sign_positive());
    }
}
