//! Avoidance manoeuvres as restrictions of the search: the four-case strategy's "pass on this side"
//! turned into offset bounds of the control points.

use crate::cost::Problem;
use crate::encoding::Frame;
use crate::error::{PlanError, Result};
use crate::geometry::Point;

/// Which side of a moving obstacle the path must pass (relative to the frame's direction).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    Left,
    Right,
}

/// An avoidance manoeuvre turned into a restriction of the search: the control points the UAV reaches
/// while `obstacle` (an index into `world.moving`) is beside them must lie on `side` of it, at least
/// its radius plus the safety margin plus `extra` km away.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SideRestriction {
    pub obstacle: usize,
    pub side: Side,
    pub extra: f64,
}

/// Narrows `frame`'s offset bounds by `restrictions`. A station's arrival time is estimated from the
/// arc length along the stations at the UAV's speed; a station is affected while the obstacle, at
/// that time, is within one station spacing plus its reach along the frame's direction.
pub fn restrict_frame(problem: &Problem, frame: &mut Frame, restrictions: &[SideRestriction]) -> Result<()> {
    for (k, r) in restrictions.iter().enumerate() {
        let Some(m) = problem.world.moving.get(r.obstacle) else {
            return Err(PlanError::config(
                format!("restrictions[{k}].obstacle"),
                r.obstacle,
                format!("must index one of the {} moving obstacles", problem.world.moving.len()),
            ));
        };
        if !(r.extra.is_finite() && r.extra >= 0.0) {
            return Err(PlanError::config(format!("restrictions[{k}].extra"), r.extra, "must be finite and >= 0"));
        }
        let reach = m.radius + problem.safety_margin + r.extra;
        let mut arc = 0.0;
        let mut previous = frame.start;
        for i in 0..frame.len() {
            let station = frame.stations[i];
            let spacing = (station - previous).norm();
            arc += spacing;
            previous = station;
            let n = frame.normals[i];
            let tangent = Point::new(n.y, -n.x);
            let rel = m.position_at(problem.start_time + arc / problem.speed) - station;
            if rel.dot(&tangent).abs() > reach + spacing {
                continue;
            }
            let lateral = rel.dot(&n);
            let (lo, hi) = (frame.lower[i], frame.upper[i]);
            match r.side {
                Side::Left => frame.lower[i] = (lateral + reach).clamp(lo, hi),
                Side::Right => frame.upper[i] = (lateral - reach).clamp(lo, hi),
            }
        }
    }
    Ok(())
}
