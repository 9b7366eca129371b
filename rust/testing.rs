//! Helpers shared by the unit tests: one deterministic random stream and one random threat map.

use crate::world::Threat;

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
