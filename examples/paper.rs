//! Plans the paper's scenario over a few seeds and prints length, clearance and time.
//! `cargo run --release --example paper [algorithm] [seeds]`
use uavpso_rs::{Algorithm, Bounds, CostWeights, PlannerConfig, Point, Problem, Threat, World, plan};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let algorithm = Algorithm::parse(args.get(1).map_or("improved", String::as_str))?;
    let seeds: u64 = args.get(2).map_or(Ok(10), |s| s.parse())?;
    let threats = [
        (23.0, 70.0, 12.0),
        (25.0, 20.0, 12.0),
        (45.0, 55.0, 11.0),
        (75.0, 70.0, 11.0),
        (75.0, 25.0, 9.0),
        (47.0, 25.0, 7.0),
        (55.0, 80.0, 8.0),
        (85.0, 45.0, 7.0),
    ];
    let threats =
        threats.iter().enumerate().map(|(i, &(x, y, r))| Threat::circle(i, x, y, r)).collect::<Result<Vec<_>, _>>()?;
    let world = World::new(Bounds::new(0.0, 100.0, 0.0, 100.0)?, threats, vec![]);
    let problem =
        Problem::new(world, Point::new(0.0, 0.0), Point::new(100.0, 100.0), 0.0, 0.1, 0.0, CostWeights::default())?;
    let mut config = PlannerConfig { algorithm, ..PlannerConfig::default() };
    if let Some(n) = args.get(3) {
        config.control_points = n.parse()?;
    }
    if let Some(b) = args.get(4) {
        config.block_size = b.parse()?;
    }
    if let Ok(v) = std::env::var("PARTICLES") {
        config.pso.particles = v.parse()?;
    }
    if let Ok(v) = std::env::var("ITERS") {
        config.termination.iterations = v.parse()?;
    }
    if let Ok(v) = std::env::var("STALL") {
        config.termination.stall_iterations = Some(v.parse()?);
    }
    if let Ok(v) = std::env::var("CELLS") {
        config.cost_to_go = uavpso_rs::CostToGo::Field { cells: v.parse()? };
    }
    if std::env::var("STRAIGHT").is_ok() {
        config.cost_to_go = uavpso_rs::CostToGo::StraightLine;
    }
    let t = std::time::Instant::now();
    let f = uavpso_rs::field::DistanceField::build(&problem.world, problem.goal, 0.0, 64);
    println!("field build {:.3} ms (value at start {:.3})", t.elapsed().as_secs_f64() * 1e3, f.value(&problem.start));
    for seed in 0..seeds {
        let out = plan(&problem, &config, Some(seed))?;
        let length = uavpso_rs::cost::length(&out.control_points);
        println!(
            "seed {seed:2} length {length:8.3} gap {:6.2}% clearance {:7.3} feasible {} evals {:6} {:?} {:.2} ms",
            (length / 146.2488 - 1.0) * 100.0,
            out.min_clearance,
            out.feasible,
            out.evaluations,
            out.status,
            out.elapsed.as_secs_f64() * 1e3
        );
    }
    Ok(())
}
