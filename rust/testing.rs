//! Helpers shared by the unit tests: one deterministic random stream, one random threat map and
//! one 3-D band.

use std::sync::Arc;

use crate::terrain::Ground;
use crate::vertical::Vertical;
use crate::world::Threat;

/// The 3-D tests' band (30-120 m above the ground, climb and descent within 15 degrees, no volumes)
/// over the ground `z` of `rows` x `cols` cells of 0.1 km from the origin, the ends at 130 m.
pub fn band_over(rows: usize, cols: usize, z: Vec<f64>) -> Vertical {
    let ground = Arc::new(Ground::from_elevation(0.0, 0.0, 0.1, 0.1, rows, cols, z).expect("grid"));
    let grade = 15f64.to_radians().tan();
    Vertical {
        ground,
        agl_low: 30.0,
        agl_high: 120.0,
        climb: grade,
        descent: grade,
        start_altitude: 130.0,
        goal_altitude: 130.0,
        vertical_margin: 0.0,
        volumes: vec![],
        climb_weight: 1.0,
        preferred: None,
    }
}

/// A deterministic stream in [0, 1) (a 64-bit LCG, the top 53 bits); the same seed, the same stream.
pub fn uniform(mut state: u64) -> impl FnMut() -> f64 {
    move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `count` threats at random on the 100 x 100 km map, every third an ellipse, sizes from `min` to
/// `max` km skewed toward small (min + (max - min) u^3), so boxes overlap and nest.
pub fn mixed_threats(count: usize, seed: u64, min: f64, max: f64) -> Vec<Threat> {
    let mut u = uniform(seed);
    (0..count)
        .map(|i| {
            let (x, y) = (100.0 * u(), 100.0 * u());
            let size = min + (max - min) * u().powi(3);
            if i % 3 == 0 {
                Threat::ellipse(i, x, y, size, size * (0.2 + 0.8 * u()), 6.0 * u()).expect("valid ellipse")
            } else {
                Threat::circle(i, x, y, size).expect("valid circle")
            }
        })
        .collect()
}
