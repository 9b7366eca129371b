//! Plan time against the number of threats, from Rust alone: the scale family of the benchmarks
//! (`scenarios::scattered_problem`: equal discs covering 10% of 100 x 100 km, corner to corner).
//!
//! `cargo run --release --example scale [counts] [plans]`, e.g. `... scale 100,1000,10000 20`.
//! Prints, per count, the median and best plan time over `plans` seeds, the share of plans that are
//! collision-free (checked exactly) and the median length.
use uavpso_rs::{PlannerConfig, plan, scenarios::scattered_problem};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let counts: Vec<usize> =
        args.get(1).map_or("8,100,1000", String::as_str).split(',').map(str::parse).collect::<Result<_, _>>()?;
    let plans: u64 = args.get(2).map_or(Ok(20), |s| s.parse())?;
    println!("threats  median_ms  best_ms  collision_free  median_length_km");
    for count in counts {
        let problem = scattered_problem(count, 0.1, 7)?;
        let mut times = Vec::new();
        let mut lengths = Vec::new();
        let mut feasible = 0;
        for seed in 0..plans {
            let out = plan(&problem, &PlannerConfig::default(), Some(seed))?;
            times.push(out.elapsed.as_secs_f64() * 1e3);
            lengths.push(out.terms.length);
            feasible += usize::from(out.feasible);
        }
        times.sort_by(f64::total_cmp);
        lengths.sort_by(f64::total_cmp);
        let mid = times.len() / 2;
        println!(
            "{count:>7}  {:>9.2}  {:>7.2}  {:>13}/{plans}  {:>16.2}",
            times[mid], times[0], feasible, lengths[mid]
        );
    }
    Ok(())
}
