//! Ready-made problems for Rust users, examples and benchmarks.

use crate::cost::{CostWeights, Problem};
use crate::error::Result;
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
