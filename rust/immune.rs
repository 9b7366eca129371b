//! Immune operators on top of PSO: the `immune` algorithm, the paper's second baseline (an immune
//! PSO in the line of IS-PSO, anchors section 5). After each PSO update:
//!
//! 1. **Immune memory**: the best distinct positions found so far (`memory`) are kept.
//! 2. **Vaccination**: each particle, with probability `vaccination`, receives one coordinate
//!    ("gene") of the global best; the change is kept only if it lowers the particle's cost.
//! 3. **New antibodies**: `new_fraction` of the swarm size is generated, half around memory entries
//!    (within 5% of the range), half uniformly in the box.
//! 4. **Concentration-based selection** from the pool of old and new: the best always survives; the
//!    others are drawn without replacement with probability
//!    `alpha * (f_max - f_i) / sum(f_max - f_j) + (1 - alpha) * S_i / sum(S_j)`, where
//!    `S_i = sum_j |f_i - f_j|`. This is the literature's rule `P_i ~ 1 / D(x_i)`, with concentration
//!    `D(x_i) = 1 / S_i`, re-derived for minimisation: the fitness part favours low cost (the classic
//!    textbook code ranks excitation the wrong way round for minimisation), the concentration part
//!    favours antibodies whose cost is unlike the others', which keeps the swarm diverse.

use rand::RngExt;
use rand::rngs::Xoshiro256PlusPlus;

use crate::swarm::{BlockSearch, Swarm, SwarmOperator};
use crate::termination::{BlockBudget, Status};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImmuneParams {
    pub vaccination: f64,
    pub new_fraction: f64,
    pub memory: usize,
    pub alpha: f64,
}

impl Default for ImmuneParams {
    fn default() -> Self {
        Self { vaccination: 0.2, new_fraction: 0.5, memory: 5, alpha: 0.7 }
    }
}

/// State the operators keep across iterations of one block.
#[derive(Debug, Default)]
pub struct ImmuneMemory {
    entries: Vec<(Vec<f64>, f64)>,
}

impl ImmuneMemory {
    fn remember(&mut self, x: &[f64], f: f64, capacity: usize) {
        if !f.is_finite() || self.entries.iter().any(|(y, _)| y.as_slice() == x) {
            return;
        }
        self.entries.push((x.to_vec(), f));
        self.entries.sort_by(|a, b| a.1.total_cmp(&b.1));
        self.entries.truncate(capacity.max(1));
    }
}

/// The immune operators as a `SwarmOperator`: its memory lives as long as one block's search.
pub struct ImmuneOperator {
    params: ImmuneParams,
    memory: ImmuneMemory,
}

impl ImmuneOperator {
    pub fn new(params: ImmuneParams) -> Self {
        Self { params, memory: ImmuneMemory::default() }
    }
}

impl SwarmOperator for ImmuneOperator {
    fn after_iteration(
        &mut self,
        search: &BlockSearch<'_>,
        swarm: &mut Swarm,
        objective: &mut dyn FnMut(&[f64]) -> f64,
        rng: &mut Xoshiro256PlusPlus,
        evaluations: &mut u64,
    ) -> Option<Status> {
        let step =
            ImmuneStep { params: &self.params, lower: search.lower, upper: search.upper, budget: &search.budget };
        step.apply(swarm, &mut self.memory, objective, rng, evaluations)
    }
}

/// Everything one application of the operators needs.
struct ImmuneStep<'a> {
    params: &'a ImmuneParams,
    lower: &'a [f64],
    upper: &'a [f64],
    budget: &'a BlockBudget<'a>,
}

impl ImmuneStep<'_> {
    /// Applies vaccination, new antibodies and selection to `swarm`; returns the budget status if a
    /// budget ran out midway (the swarm is then consistent, just not fully updated).
    fn apply(
        &self,
        swarm: &mut Swarm,
        memory: &mut ImmuneMemory,
        objective: &mut dyn FnMut(&[f64]) -> f64,
        rng: &mut Xoshiro256PlusPlus,
        evaluations: &mut u64,
    ) -> Option<Status> {
        let dim = swarm.dim;
        let m = swarm.cost.len();
        let p = self.params;
        memory.remember(&swarm.global_position, swarm.global_cost, p.memory);
        let mut trial = vec![0.0; dim];
        // Vaccination.
        for i in 0..m {
            if rng.random::<f64>() >= p.vaccination {
                continue;
            }
            if let Some(s) = self.budget.expired(*evaluations) {
                return Some(s);
            }
            let row = i * dim..(i + 1) * dim;
            trial.copy_from_slice(&swarm.position[row.clone()]);
            let d = rng.random_range(0..dim);
            trial[d] = swarm.global_position[d];
            let f = objective(&trial);
            *evaluations += 1;
            if f < swarm.cost[i] {
                swarm.position[row.clone()].copy_from_slice(&trial);
                swarm.cost[i] = f;
                swarm.update_bests(i);
            }
        }
        // New antibodies.
        let count = ((m as f64) * p.new_fraction).round() as usize;
        let mut pool_x: Vec<f64> = swarm.position.clone();
        let mut pool_f: Vec<f64> = swarm.cost.clone();
        for k in 0..count {
            if let Some(s) = self.budget.expired(*evaluations) {
                return Some(s);
            }
            // Half the newcomers start near a remembered antibody (when there is one), half anywhere.
            let around = (k % 2 == 0 && !memory.entries.is_empty())
                .then(|| &memory.entries[rng.random_range(0..memory.entries.len())].0);
            for d in 0..dim {
                let range = self.upper[d] - self.lower[d];
                let x = match around {
                    Some(centre) => centre[d] + (2.0 * rng.random::<f64>() - 1.0) * 0.05 * range,
                    None => self.lower[d] + rng.random::<f64>() * range,
                };
                trial[d] = x.clamp(self.lower[d], self.upper[d]);
            }
            let f = objective(&trial);
            *evaluations += 1;
            pool_x.extend_from_slice(&trial);
            pool_f.push(f);
        }
        let chosen = select(&pool_f, m, p.alpha, rng);
        // Rebuild the swarm from the chosen antibodies; survivors keep their velocity and personal best.
        let (old_v, old_bx, old_bf) = (swarm.velocity.clone(), swarm.best_position.clone(), swarm.best_cost.clone());
        for (slot, &j) in chosen.iter().enumerate() {
            let (dst, src) = (slot * dim..(slot + 1) * dim, j * dim..(j + 1) * dim);
            swarm.position[dst.clone()].copy_from_slice(&pool_x[src.clone()]);
            swarm.cost[slot] = pool_f[j];
            if j < m {
                swarm.velocity[dst.clone()].copy_from_slice(&old_v[src.clone()]);
                swarm.best_position[dst.clone()].copy_from_slice(&old_bx[src]);
                swarm.best_cost[slot] = old_bf[j];
            } else {
                swarm.velocity[dst.clone()].fill(0.0);
                swarm.best_position[dst.clone()].copy_from_slice(&pool_x[src]);
                swarm.best_cost[slot] = pool_f[j];
            }
            swarm.update_bests(slot);
        }
        None
    }
}

/// Indices of `m` antibodies from `costs`: the best first, then by the selection probability.
pub fn select(costs: &[f64], m: usize, alpha: f64, rng: &mut Xoshiro256PlusPlus) -> Vec<usize> {
    let n = costs.len();
    let finite_max = costs.iter().copied().filter(|f| f.is_finite()).fold(f64::NEG_INFINITY, f64::max);
    let f: Vec<f64> = costs.iter().map(|&c| if c.is_finite() { c } else { finite_max }).collect();
    let fitness: Vec<f64> = f.iter().map(|&c| finite_max - c).collect();
    let spread: Vec<f64> = f.iter().map(|&a| f.iter().map(|&b| (a - b).abs()).sum()).collect();
    let normalise = |v: &[f64]| -> Vec<f64> {
        let total: f64 = v.iter().sum();
        if total > 0.0 { v.iter().map(|x| x / total).collect() } else { vec![1.0 / n as f64; n] }
    };
    let (fit, div) = (normalise(&fitness), normalise(&spread));
    let mut weight: Vec<f64> = fit.iter().zip(&div).map(|(a, b)| alpha * a + (1.0 - alpha) * b).collect();
    let best = (0..n).min_by(|&a, &b| f[a].total_cmp(&f[b])).unwrap_or(0);
    let mut chosen = vec![best];
    weight[best] = 0.0;
    while chosen.len() < m.min(n) {
        let total: f64 = weight.iter().sum();
        let pick = if total > 0.0 {
            let mut r = rng.random::<f64>() * total;
            let mut k = n - 1;
            for (i, w) in weight.iter().enumerate() {
                if *w > 0.0 && r < *w {
                    k = i;
                    break;
                }
                r -= w;
            }
            if weight[k] > 0.0 { k } else { (0..n).find(|&i| weight[i] > 0.0).unwrap_or(k) }
        } else {
            (0..n).find(|i| !chosen.contains(i)).unwrap_or(0)
        };
        chosen.push(pick);
        weight[pick] = 0.0;
    }
    chosen
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn selection_keeps_the_best_and_prefers_low_cost() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let costs = [5.0, 1.0, 9.0, 3.0, 8.0, 2.0];
        let mut counts = [0usize; 6];
        for _ in 0..4000 {
            let chosen = select(&costs, 3, 0.7, &mut rng);
            assert_eq!(chosen[0], 1);
            let mut sorted = chosen.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), 3, "without replacement");
            for c in chosen {
                counts[c] += 1;
            }
        }
        // Among the rest, cheaper antibodies are drawn more often: 2.0 before 9.0.
        assert!(counts[5] > counts[2], "{counts:?}");
    }

    #[test]
    fn concentration_alone_favours_unusual_costs() {
        // alpha = 0: only diversity counts; the outlier (100) is the most dissimilar.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let costs = [1.0, 10.0, 10.1, 10.2, 100.0];
        let mut outlier = 0;
        for _ in 0..2000 {
            if select(&costs, 2, 0.0, &mut rng)[1] == 4 {
                outlier += 1;
            }
        }
        assert!(outlier > 1000, "{outlier}");
    }

    #[test]
    fn an_empty_memory_never_panics_the_newcomers() {
        // Found by fuzzing: with no memory, newcomers "near a remembered antibody" sampled an empty
        // range. Memory 0 keeps it empty for the whole run.
        let problem = crate::scenarios::paper_problem().unwrap();
        let params = ImmuneParams { memory: 0, ..ImmuneParams::default() };
        let mut config = crate::PlannerConfig { algorithm: crate::Algorithm::Immune(params), ..Default::default() };
        config.pso.particles = 3;
        config.termination.iterations = 3;
        let out = crate::plan(&problem, &config, Some(1)).unwrap();
        assert!(out.evaluations > 0);
    }
}
