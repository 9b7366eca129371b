//! The fillet to a turn radius: any polyline and radius the Python boundary accepts (finite points,
//! a size-checked radius, a finite heading) either gives nothing to fly or a track that starts at
//! the polyline's start (to rounding, after an entry turn), ends at its last point, has no repeated consecutive points and is finite
//! everywhere; its curvature radii are finite or infinite, never NaN, and never negative.
#![no_main]

use libfuzzer_sys::fuzz_target;
use uavpso_rs::fillet::{curvature_radii, fillet};

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let mut b = common::Bytes::new(data);
    // A small map: a 400,000 km leg would be sampled every 0.2 km, two million points.
    let points: Vec<[f64; 2]> = (0..1 + b.count(9))
        .map(|_| {
            let p = b.point(-50.0, 50.0);
            [p.x, p.y]
        })
        .collect();
    let radius = b.number(1e-3, 20.0);
    let heading = if b.byte() % 2 == 0 { None } else { Some(b.number(-7.0, 7.0)) };
    let accepted = points.iter().flatten().all(|v| v.is_finite() && v.abs() <= 50.0)
        && radius.is_finite()
        && (1e-3..=20.0).contains(&radius)
        && heading.is_none_or(f64::is_finite);
    if !accepted {
        return;
    }
    let radii = curvature_radii(&points);
    assert!(radii.iter().all(|r| *r >= 0.0), "{radii:?} {points:?}");
    let Some(path) = fillet(&points, radius, heading) else { return };
    assert!(path.len() >= 2, "{path:?}");
    assert!(path.iter().flatten().all(|v| v.is_finite()), "{points:?} {radius} {heading:?}");
    assert!(path.windows(2).all(|w| w[0] != w[1]), "repeated points: {points:?} {radius} {heading:?}");
    // Without a heading the first leg starts at the start exactly; with one, the entry arc's first
    // sample is the start up to the rounding of its cosine and sine.
    let start_gap = ((path[0][0] - points[0][0]).powi(2) + (path[0][1] - points[0][1]).powi(2)).sqrt();
    if heading.is_none() {
        assert_eq!(path[0], points[0], "{points:?} {radius}");
    } else {
        assert!(start_gap <= 1e-9 * (1.0 + radius + points[0][0].abs() + points[0][1].abs()), "{start_gap}");
    }
    assert_eq!(path[path.len() - 1], points[points.len() - 1], "{points:?} {radius} {heading:?}");
    assert!(curvature_radii(&path).iter().all(|r| *r >= 0.0));
});
