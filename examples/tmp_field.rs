use std::time::Instant;
use uavpso_rs::field::DistanceField;
use uavpso_rs::termination::Until;
use uavpso_rs::visibility::TangentGraph;
fn main() {
    let problem = uavpso_rs::scenarios::paper_problem().expect("p");
    let g = TangentGraph::build(&problem.world, 1e-6, problem.start, problem.goal);
    let anchors: Vec<_> = g.anchors().collect();
    let n: u32 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(4000);
    let t = Instant::now();
    let mut sum = 0.0;
    for _ in 0..n {
        let (f, _) = DistanceField::build_until(&problem.world, problem.goal, 0.0, 64, &anchors, Until::NEVER);
        sum += f.value(&problem.start);
    }
    println!("field {:.3} ms ({sum})", t.elapsed().as_secs_f64() * 1e3 / f64::from(n));
}
