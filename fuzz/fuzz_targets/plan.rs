//! Planning with tiny budgets and any settings: an error or an outcome, never a panic; a path
//! reported feasible passes an independent exact check; start and goal are the problem's.
#![no_main]

use libfuzzer_sys::fuzz_target;
use uavpso_rs::{Algorithm, CostToGo, CostWeights, Encoding, PlannerConfig, Problem, plan};

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let mut b = common::Bytes::new(data);
    let Some(world) = common::world(&mut b) else { return };
    let (start, goal) = (b.point(0.0, 150.0), b.point(0.0, 150.0));
    let margin = b.number(0.0, 2.0);
    let Ok(problem) = Problem::new(world, start, goal, 0.0, 0.1, margin, CostWeights::default()) else { return };
    let mut config = PlannerConfig::default();
    config.algorithm =
        [Algorithm::Standard, Algorithm::Linear, Algorithm::Improved, Algorithm::Immune(Default::default())]
            [usize::from(b.byte()) % 4];
    config.pso.particles = 1 + b.count(7);
    config.control_points = 1 + b.count(11);
    config.block_size = 1 + b.count(config.control_points - 1);
    config.chain = b.byte() % 4 != 0;
    config.termination.iterations = 1 + b.count(4);
    config.termination.max_evaluations = Some(1 + b.count(200) as u64);
    config.cost_to_go =
        if b.byte() % 2 == 0 { CostToGo::StraightLine } else { CostToGo::Field { cells: 2 + b.count(30) } };
    config.encoding =
        if b.byte() % 2 == 0 { Encoding::Straight } else { Encoding::Guide { corridor: b.number(0.0, 30.0) } };
    config.seed_guess = b.byte() % 2 == 0;
    let Ok(out) = plan(&problem, &config, Some(u64::from(b.byte()))) else { return };
    assert_eq!(out.control_points.first(), Some(&problem.start));
    assert_eq!(out.control_points.last(), Some(&problem.goal));
    let clearance = problem.world.path_clearance(&out.control_points, problem.start_time, problem.speed);
    if out.feasible {
        assert!(clearance >= problem.safety_margin, "{clearance}");
        assert!(problem.world.path_bounds_margin(&out.control_points) >= 0.0);
    }
    assert!(out.cost.is_finite() || !out.feasible);
});
