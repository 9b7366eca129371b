//! criterion benchmarks of the hot path: one cost evaluation, the distance field, one block search
//! and full plans of the paper's scenario at the default configuration and in the paper's mode; and
//! the same map with each circle an ellipse of equal area (aspect 4): one cost evaluation and the
//! tangent graph, where ellipses are exact ovals; and in 3-D, over a synthetic 400 x 400 DEM of 75 m
//! cells (rolling hills and a ridge with a notch, a 30 km crossing in a 30-120 m band, 15 degree
//! climbs): the terrain field, the whole guidance, a block's profile and a cold plan.
//! `cargo bench --bench planner`

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;
use std::sync::Arc;
use uavpso_rs::field::DistanceField;
use uavpso_rs::observe::Observers;
use uavpso_rs::swarm::{BlockSearch, NoOperator};
use uavpso_rs::termination::Until;
use uavpso_rs::termination::{BlockBudget, Termination};
use uavpso_rs::terrain::Ground;
use uavpso_rs::terrain_field::TerrainField;
use uavpso_rs::vertical::{DecodeScratch, Vertical};
use uavpso_rs::world::CorridorThreats;
use uavpso_rs::{Bounds, CostWeights, Evaluator, Frame, Guidance, PlannerConfig, Point, Problem, Threat, World, plan};

/// The straight frame of `problem` at the default configuration, and a fixed wavy path on it (its
/// 20 control points offset by 10 sin(0.7 i) km).
fn fixed_path(problem: &Problem) -> (Frame, Vec<Point>) {
    let config = PlannerConfig::default();
    let frame = Frame::straight(problem.start, problem.goal, config.control_points, &problem.world.bounds)
        .expect("valid frame");
    let offsets: Vec<f64> = (0..config.control_points).map(|i| 10.0 * ((i as f64) * 0.7).sin()).collect();
    let path = frame.polyline(&offsets);
    (frame, path)
}

fn benches(c: &mut Criterion) {
    let problem = uavpso_rs::scenarios::paper_problem().expect("the paper's scenario is valid");
    let config = PlannerConfig::default();
    let (frame, path) = fixed_path(&problem);
    let evaluator = Evaluator::new(&problem, path.len() - 1, 0.0);

    c.bench_function("cost/full path (21 segments, 8 threats)", |b| b.iter(|| evaluator.path_cost(black_box(&path))));
    let block = &path[..7];
    c.bench_function("cost/one block (6 segments, 8 threats)", |b| {
        b.iter(|| evaluator.terms(black_box(block), 0.0, None))
    });
    // As the chain search scores a block: each segment against its corridor's list.
    let range = |i: usize| [frame.point(i, frame.lower[i]), frame.point(i, frame.upper[i])];
    let mut hulls = vec![vec![problem.start, range(0)[0], range(0)[1]]];
    hulls.extend((1..6).map(|i| [range(i - 1), range(i)].concat()));
    let corridors = CorridorThreats::new(&problem.world, &hulls, problem.safety_margin + problem.weights.danger_band);
    c.bench_function("cost/one block via its corridor lists (as the chain search scores it)", |b| {
        b.iter(|| evaluator.terms_among(black_box(block), 0.0, None, &corridors))
    });
    c.bench_function("guide/tangent graph", |b| {
        b.iter(|| {
            uavpso_rs::visibility::TangentGraph::build(black_box(&problem.world), 0.0, problem.start, problem.goal)
        })
    });
    c.bench_function("field/build 64 cells", |b| {
        b.iter(|| DistanceField::build(black_box(&problem.world), problem.goal, 0.5, 64))
    });
    c.bench_function("field/build 64 cells, seeded from the tangent graph (as plan does)", |b| {
        b.iter(|| {
            let graph = uavpso_rs::visibility::TangentGraph::build(&problem.world, 1e-6, problem.start, problem.goal);
            let anchors: Vec<(Point, f64)> = graph.anchors().collect();
            DistanceField::build_with_anchors(black_box(&problem.world), problem.goal, 0.0, 64, &anchors)
        })
    });
    let field = DistanceField::build(&problem.world, problem.goal, 0.5, 64);
    c.bench_function("field/lookup", |b| b.iter(|| field.value(black_box(&Point::new(37.3, 61.7)))));
    // All its iterations, as its name in docs/benchmarks.md says (no stall stop).
    let every_iteration = Termination { stall_iterations: None, ..config.termination };
    c.bench_function("search/one block (N = 5)", |b| {
        b.iter(|| {
            let search = BlockSearch {
                schedule: config.algorithm.schedule(),
                params: &config.pso,
                termination: &every_iteration,
                lower: &frame.lower[..5],
                upper: &frame.upper[..5],
                seeds: &[],
                budget: BlockBudget { deadline: None, max_evaluations: None, cancel: None },
                infeasible_from: evaluator.penalty_floor(),
            };
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
            let mut pts = Vec::with_capacity(7);
            let mut objective = |x: &[f64]| {
                pts.clear();
                pts.push(problem.start);
                pts.extend(x.iter().enumerate().map(|(k, &y)| frame.point(k, y)));
                let end = pts[pts.len() - 1];
                evaluator.total(&evaluator.terms(&pts, 0.0, None), field.value(&end))
            };
            search.run(&mut objective, &mut rng, &mut Observers::new(), &mut NoOperator)
        })
    });
    c.bench_function("plan/paper scenario, default config", |b| {
        let mut seed = 0;
        b.iter(|| {
            seed += 1;
            plan(black_box(&problem), &config, Some(seed)).expect("plans")
        })
    });
    // The paper's algorithm as written (the configuration benches/bench_peers.py races PySwarms with).
    let paper = PlannerConfig::paper();
    c.bench_function("plan/paper scenario, paper mode", |b| {
        let mut seed = 0;
        b.iter(|| {
            seed += 1;
            plan(black_box(&problem), &paper, Some(seed)).expect("plans")
        })
    });
}

/// The paper's map with each circle of radius r an ellipse of semi-axes 2r and r/2 (equal area),
/// turned by 0.4 rad per threat.
fn elliptic_paper(problem: &Problem) -> Problem {
    let threats: Vec<Threat> = problem
        .world
        .threats()
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let (c, r) = (t.center(), t.bounding_radius());
            Threat::ellipse(i, c.x, c.y, 2.0 * r, 0.5 * r, 0.4 * i as f64).expect("a valid ellipse")
        })
        .collect();
    let world = World::new(problem.world.bounds, threats, vec![]);
    Problem::new(world, problem.start, problem.goal, 0.0, problem.speed, 0.0, problem.weights).expect("valid")
}

fn ellipse_benches(c: &mut Criterion) {
    let circles = uavpso_rs::scenarios::paper_problem().expect("the paper's scenario is valid");
    let problem = elliptic_paper(&circles);
    let (_, path) = fixed_path(&problem);
    let evaluator = Evaluator::new(&problem, path.len() - 1, 0.0);
    c.bench_function("ellipses/cost, full path (21 segments, 8 ellipses of aspect 4)", |b| {
        b.iter(|| evaluator.path_cost(black_box(&path)))
    });
    c.bench_function("ellipses/tangent graph (8 ovals)", |b| {
        b.iter(|| {
            uavpso_rs::visibility::TangentGraph::build(black_box(&problem.world), 1e-6, problem.start, problem.goal)
        })
    });
}

/// The synthetic 3-D crossing (see the module docs): rolling hills 250-550 m, a ridge 350 m higher
/// across x = 13-15 km but for a notch at y = 8-10 km.
fn terrain_problem() -> Problem {
    let (n, cell) = (400usize, 0.075);
    let z: Vec<f64> = (0..n * n)
        .map(|k| {
            let (x, y) = (((k % n) as f64 + 0.5) * cell, ((k / n) as f64 + 0.5) * cell);
            let hills = 400.0 + 100.0 * (x / 2.3).sin() * (y / 3.1).cos() + 50.0 * ((x + y) / 1.7).sin();
            let ridge = if (13.0..15.0).contains(&x) && !(8.0..10.0).contains(&y) { 350.0 } else { 0.0 };
            hills + ridge
        })
        .collect();
    let ground = Ground::from_elevation(0.0, 0.0, cell, cell, n, n, z).expect("a valid grid");
    let (start, goal) = (Point::new(1.0, 15.0), Point::new(29.0, 15.0));
    let grade = 15f64.to_radians().tan();
    // The goal lies on a row edge: its default altitude keeps the millimetre an end there needs.
    let floor = |p: &Point| uavpso_rs::vertical::end_floor(&ground, p, 30.0);
    let vertical = Vertical {
        start_altitude: floor(&start),
        goal_altitude: floor(&goal),
        ground: Arc::new(ground),
        agl_low: 30.0,
        agl_high: 120.0,
        climb: grade,
        descent: grade,
        vertical_margin: 10.0,
        volumes: vec![],
        climb_weight: 1.0,
        preferred: None,
    };
    let world = World::new(Bounds::new(0.0, 30.0, 0.0, 30.0).expect("bounds"), vec![], vec![]);
    Problem::new(world, start, goal, 0.0, 0.05, 0.0, CostWeights::default())
        .expect("valid")
        .with_vertical(vertical)
        .expect("a valid 3-D problem")
}

fn terrain_benches(c: &mut Criterion) {
    let problem = terrain_problem();
    let v = problem.vertical.as_deref().expect("3-D");
    let config = PlannerConfig::default();
    c.bench_function("3-D/terrain field, goal-directed (160,000 cells)", |b| {
        b.iter(|| TerrainField::build(v, black_box(&problem.world), Some(problem.start), problem.goal, 0.0))
    });
    c.bench_function("3-D/guidance (field, departure, string-pulled guide)", |b| {
        b.iter(|| Guidance::build(black_box(&problem), &config, Until::NEVER))
    });
    // A block as the chain scores one: five legs of 1.4 km on a slight zigzag.
    let block: Vec<Point> = (0..6).map(|i| Point::new(1.0 + 1.4 * i as f64, 15.0 + 0.3 * (i % 2) as f64)).collect();
    let targets = vec![v.agl_low; block.len()];
    let mut scratch = DecodeScratch::default();
    c.bench_function("3-D/profile of a block (five legs, 7 km)", |b| {
        b.iter(|| v.decode(black_box(&block), v.start_altitude, None, &targets, 0.0, &mut scratch))
    });
    let mut group = c.benchmark_group("3-D");
    group.sample_size(20);
    group.bench_function("plan, cold (default configuration, seed 1)", |b| {
        b.iter(|| plan(black_box(&problem), &config, Some(1)).expect("plans"))
    });
    group.finish();
}

criterion_group!(planner, benches, ellipse_benches, terrain_benches);
criterion_main!(planner);
