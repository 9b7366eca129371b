//! Cost evaluation: for any valid problem and polyline the terms are finite and non-negative, the
//! violation is zero exactly when the exact clearance keeps the margin inside the map, and every
//! violating path costs more than the penalty floor.
#![no_main]

use libfuzzer_sys::fuzz_target;
use uavpso_rs::error::MAX_COORDINATE;
use uavpso_rs::{CostWeights, Evaluator, Problem};

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let mut b = common::Bytes::new(data);
    let Some(world) = common::world(&mut b) else { return };
    let weights = CostWeights {
        length: b.number(0.0, 2.0),
        threat: b.number(0.0, 2.0),
        turn: b.number(0.0, 2.0),
        danger_band: b.number(0.0, 5.0),
        penalty_slope: b.number(0.0, 200.0),
    };
    let (start, goal) = (b.point(0.0, 150.0), b.point(0.0, 150.0));
    let margin = b.number(0.0, 3.0);
    let Ok(problem) = Problem::new(world, start, goal, b.number(0.0, 100.0), b.number(0.0, 1.0), margin, weights)
    else {
        return;
    };
    let mut path = vec![start];
    path.extend((0..b.count(8)).map(|_| b.point(-20.0, 170.0)));
    path.push(goal);
    if path
        .iter()
        .any(|p| !(p.x.is_finite() && p.y.is_finite() && p.x.abs() <= MAX_COORDINATE && p.y.abs() <= MAX_COORDINATE))
    {
        return;
    }
    let ev = Evaluator::new(&problem, path.len() - 1, 0.0);
    let terms = ev.terms(&path, problem.start_time, None);
    for v in [terms.length, terms.exposure, terms.turn, terms.violation] {
        assert!(v.is_finite() && v >= 0.0, "{terms:?} {problem:?} {path:?}");
    }
    let cost = ev.total(&terms, 0.0);
    assert!(cost.is_finite());
    let clearance = problem.world.path_clearance(&path, problem.start_time, problem.speed);
    let inside = problem.world.path_bounds_margin(&path);
    // Iterative ellipse distances agree with the bounds-first test to rounding, not to the last bit.
    let tol = 1e-7;
    if terms.violation == 0.0 {
        assert!(clearance >= margin - tol && inside >= -tol, "{clearance} {inside} {terms:?}");
    }
    if clearance < margin - tol || inside < -tol {
        assert!(terms.violation > 0.0 && cost >= ev.penalty_floor(), "{clearance} {inside} {terms:?}");
    }
});
