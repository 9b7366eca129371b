//! Ready-made problems for Rust users, examples and benchmarks.

use crate::cost::{CostWeights, Problem};
use crate::error::{PlanError, Result};
use crate::geometry::Point;
use crate::world::{Bounds, Threat, World};

/// The paper's eight circular threats `(x, y, r)`, km.
pub const PAPER_THREATS: [(f64, f64, f64); 8] = [
    (23.0, 70.0, 12.0),
    (25.0, 20.0, 12.0),
    (45.0, 55.0, 11.0),
    (75.0, 70.0, 11.0),
    (75.0, 25.0, 9.0),
    (47.0, 25.0, 7.0),
    (55.0, 80.0, 8.0),
    (85.0, 45.0, 7.0),
];

/// The paper's threats as `Threat`s.
pub fn paper_threats() -> Result<Vec<Threat>> {
    PAPER_THREATS.iter().enumerate().map(|(i, &(x, y, r))| Threat::circle(i, x, y, r)).collect()
}

/// The paper's simulation: 100 x 100 km, its eight threats, (0, 0) to (100, 100) at 0.1 km/s.
pub fn paper_problem() -> Result<Problem> {
    let world = World::new(Bounds::new(0.0, 100.0, 0.0, 100.0)?, paper_threats()?, vec![]);
    Problem::new(world, Point::new(0.0, 0.0), Point::new(100.0, 100.0), 0.0, 0.1, 0.0, CostWeights::default())
}

/// The map side of `scattered_threats`, km.
pub const SCATTERED_SIDE: f64 = 100.0;

/// `count` equal discs at uniformly random centres on the 100 x 100 km map, covering about
/// `coverage` of it (overlaps aside), none within 2 km of the corners (0, 0) and (100, 100): the scale
/// family of the benchmarks. The same seed gives the same discs.
pub fn scattered_threats(count: usize, coverage: f64, seed: u64) -> Result<Vec<Threat>> {
    use rand::{RngExt, SeedableRng};
    if !(coverage.is_finite() && coverage > 0.0 && coverage < 1.0) {
        return Err(PlanError::input("coverage", coverage, "must be in (0, 1)"));
    }
    if count == 0 {
        return Ok(Vec::new());
    }
    let side = SCATTERED_SIDE;
    let r = (coverage * side * side / (std::f64::consts::PI * count as f64)).sqrt();
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(seed);
    let corners = [Point::new(0.0, 0.0), Point::new(side, side)];
    let mut threats = Vec::with_capacity(count);
    while threats.len() < count {
        let c = Point::new(rng.random::<f64>() * side, rng.random::<f64>() * side);
        if corners.iter().all(|k| (c - k).norm() >= r + 2.0) {
            threats.push(Threat::circle(threats.len(), c.x, c.y, r)?);
        }
    }
    Ok(threats)
}

/// The scale family's problem: `scattered_threats` from (0, 0) to (100, 100) at 0.1 km/s.
pub fn scattered_problem(count: usize, coverage: f64, seed: u64) -> Result<Problem> {
    let side = SCATTERED_SIDE;
    let world = World::new(Bounds::new(0.0, side, 0.0, side)?, scattered_threats(count, coverage, seed)?, vec![]);
    Problem::new(world, Point::new(0.0, 0.0), Point::new(side, side), 0.0, 0.1, 0.0, CostWeights::default())
}
