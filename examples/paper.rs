//! Plans the paper's scenario from Rust alone, over a few seeds, and prints length, gap to the exact
//! optimum (146.2488 km), clearance, evaluations and time.
//!
//! `cargo run --release --example paper [algorithm] [seeds] [control_points] [block_size] [paper]`
//! (`algorithm`: standard, linear, improved or immune; a fifth argument `paper` selects the paper's
//! mode, `PlannerConfig::paper()`.)
use uavpso_rs::{Algorithm, PlannerConfig, plan};

const OPTIMUM_KM: f64 = 146.2488;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let algorithm = Algorithm::parse(args.get(1).map_or("improved", String::as_str))?;
    let seeds: u64 = args.get(2).map_or(Ok(10), |s| s.parse())?;
    let problem = uavpso_rs::scenarios::paper_problem()?;
    let base =
        if args.get(5).is_some_and(|m| m == "paper") { PlannerConfig::paper() } else { PlannerConfig::default() };
    let mut config = PlannerConfig { algorithm, ..base };
    if let Some(n) = args.get(3) {
        config.control_points = n.parse()?;
    }
    if let Some(b) = args.get(4) {
        config.block_size = b.parse()?;
    }
    for seed in 0..seeds {
        let out = plan(&problem, &config, Some(seed))?;
        let length = uavpso_rs::cost::length(&out.control_points);
        println!(
            "seed {seed:2}  length {length:8.3} km  gap {:6.2}%  clearance {:7.3} km  feasible {}  {} evaluations  {:?}  {:.2} ms",
            (length / OPTIMUM_KM - 1.0) * 100.0,
            out.min_clearance,
            out.feasible,
            out.evaluations,
            out.status,
            out.elapsed.as_secs_f64() * 1e3
        );
    }
    Ok(())
}
