//! The logistic map (paper eq. 5) and the chaotic perturbation of the swarm's best position.
//!
//! How chaos perturbs the swarm (the paper leaves this open; this is our reading, after its ref. [4]):
//! - when: after every velocity/position update of the `improved` algorithm (if `chaos` is on);
//! - what: `candidates` chaotic points around the global best, each from one step of a per-dimension
//!   logistic sequence z <- mu z (1 - z) with mu = 4: `g_d + r(t) (2 z_d - 1) (upper_d - lower_d)`,
//!   clamped to the bounds, where the radius `r(t) = radius (1 - t / t_max)` shrinks to zero so the
//!   search is wide early and local late;
//! - who changes: a candidate better than the global best becomes the global best and replaces the
//!   position (and personal best) of the swarm's worst particle; worse candidates are discarded, so
//!   chaos never makes the swarm's best worse ("update particles with higher values are saved").
//!
//! Why: the logistic map at mu = 4 is ergodic on (0, 1), so the candidates cover the neighbourhood of
//! the best without the clustering of repeated uniform draws, and re-injecting the best candidate into
//! the worst particle restores diversity exactly where the swarm has converged.

/// Values the map sends to a fixed point or a short cycle (0, 1/4 -> 3/4, 1/2 -> 1 -> 0, 3/4), or that
/// floating point can collapse onto them.
fn degenerate(z: f64) -> bool {
    const EPS: f64 = 1e-9;
    !(EPS..=1.0 - EPS).contains(&z) || [0.25, 0.5, 0.75].iter().any(|c| (z - c).abs() < EPS)
}

/// One step of the logistic map.
#[inline]
pub fn logistic(z: f64, mu: f64) -> f64 {
    mu * z * (1.0 - z)
}

/// A vector of logistic sequences, one per dimension, reseeded from `fresh` when one degenerates.
#[derive(Clone, Debug)]
pub struct LogisticMap {
    pub state: Vec<f64>,
    pub mu: f64,
}

impl LogisticMap {
    /// `fresh` yields values in [0, 1); degenerate ones are redrawn.
    pub fn new(dim: usize, mu: f64, mut fresh: impl FnMut() -> f64) -> Self {
        let state = (0..dim).map(|_| draw(&mut fresh)).collect();
        Self { state, mu }
    }

    /// Advances every sequence one step.
    pub fn step(&mut self, mut fresh: impl FnMut() -> f64) {
        for z in &mut self.state {
            let next = logistic(*z, self.mu);
            *z = if degenerate(next) { draw(&mut fresh) } else { next };
        }
    }
}

fn draw(fresh: &mut impl FnMut() -> f64) -> f64 {
    loop {
        let z = fresh();
        if !degenerate(z) {
            return z;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logistic_map_fixed_points_and_range() {
        assert_eq!(logistic(0.0, 4.0), 0.0);
        assert_eq!(logistic(0.75, 4.0), 0.75);
        assert_eq!(logistic(0.5, 4.0), 1.0);
        // mu = 4 maps [0, 1] onto [0, 1].
        for k in 0..=1000 {
            let z = k as f64 / 1000.0;
            let y = logistic(z, 4.0);
            assert!((0.0..=1.0).contains(&y));
        }
    }

    #[test]
    fn logistic_sequence_is_ergodic_with_the_arcsine_density() {
        // The invariant density of the mu = 4 map is 1 / (pi sqrt(z (1 - z))); its CDF at 1/4 is 1/3.
        let mut lcg = crate::testing::uniform(0);
        let mut map = LogisticMap::new(1, 4.0, &mut lcg);
        let n = 200_000;
        let mut below = 0;
        for _ in 0..n {
            map.step(&mut lcg);
            if map.state[0] < 0.25 {
                below += 1;
            }
        }
        let fraction = below as f64 / n as f64;
        assert!((fraction - 1.0 / 3.0).abs() < 0.01, "{fraction}");
    }

    #[test]
    fn sensitive_dependence_on_initial_conditions() {
        let (mut a, mut b) = (0.3_f64, 0.3 + 1e-12);
        for _ in 0..60 {
            a = logistic(a, 4.0);
            b = logistic(b, 4.0);
        }
        assert!((a - b).abs() > 1e-3);
    }

    #[test]
    fn degenerate_states_are_reseeded() {
        let mut map = LogisticMap { state: vec![0.5], mu: 4.0 };
        map.step(|| 0.3);
        assert_eq!(map.state[0], 0.3);
    }
}
