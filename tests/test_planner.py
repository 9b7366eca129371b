"""The planner on the paper's scenario and on constructed maps."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from conftest import cup_scenario

import uavpso_rs as up


def test_twenty_seeds_feasible_within_five_percent(paper, paper_optimum):
    for seed in range(20):
        r = up.plan(paper, up.PlannerConfig(seed=seed))
        assert r.feasible, seed
        # Feasibility is re-checked here independently of the core's own flag.
        assert paper.world.path_clearance(r.path, 0.0, paper.uav_speed) >= 0.0
        assert paper.world.bounds_margin(r.path) >= 0.0
        assert r.gap(paper_optimum) < 0.05, (seed, r.length_km)
        assert r.control_points.shape == (22, 2)
        assert np.allclose(r.control_points[0], paper.start) and np.allclose(r.control_points[-1], paper.goal)


def _median_cost(scenario, config, seeds):
    return float(np.median([up.plan(scenario, config.replace(seed=s)).cost for s in seeds]))


@pytest.mark.parametrize("make", [up.PlannerConfig, up.PlannerConfig.paper])
def test_standard_pso_is_measurably_worse_on_the_same_seeds(paper, make):
    seeds = range(20)
    improved = _median_cost(paper, make(algorithm="improved"), seeds)
    standard = _median_cost(paper, make(algorithm="standard"), seeds)
    assert improved < standard


def test_same_seed_same_path_and_different_seeds_differ(paper):
    a = up.plan(paper, up.PlannerConfig(seed=11))
    b = up.plan(paper, up.PlannerConfig(seed=11))
    c = up.plan(paper, up.PlannerConfig(seed=12))
    assert np.array_equal(a.control_points, b.control_points) and a.evaluations == b.evaluations
    assert not np.array_equal(a.control_points, c.control_points)
    unseeded = up.plan(paper)
    again = up.plan(paper, up.PlannerConfig(seed=unseeded.seed))
    assert np.array_equal(unseeded.control_points, again.control_points)


def test_threads_give_the_same_results_as_sequential_runs(paper):
    seeds = list(range(8))
    sequential = [up.plan(paper, up.PlannerConfig(seed=s)).control_points for s in seeds]
    results: dict[int, np.ndarray] = {}

    def work(s: int) -> None:
        results[s] = up.plan(paper, up.PlannerConfig(seed=s)).control_points

    threads = [threading.Thread(target=work, args=(s,)) for s in seeds]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for s, expected in zip(seeds, sequential, strict=True):
        assert np.array_equal(results[s], expected)


def test_results_do_not_depend_on_the_number_of_worker_threads():
    from concurrent.futures import ThreadPoolExecutor

    from uavpso_rs.maps import random_map

    jobs = [
        (random_map(k, "dense"), up.PlannerConfig(seed=k, algorithm=a))
        for k in range(6)
        for a in ("improved", "immune")
    ]
    sequential = [up.plan(sc, cfg).path for sc, cfg in jobs]
    for workers in (2, 4, 16):
        with ThreadPoolExecutor(max_workers=workers) as pool:
            paths = list(pool.map(lambda job: up.plan(*job).path, jobs))
        assert all(np.array_equal(a, b) for a, b in zip(paths, sequential, strict=True)), workers


def test_greedy_straight_line_cost_to_go_walks_into_the_cup_and_the_field_does_not():
    sc = cup_scenario()
    optimum, _ = up.reference.shortest_path(sc)
    for seed in range(5):
        paper_mode = up.plan(sc, up.PlannerConfig.paper(seed=seed))
        assert not paper_mode.feasible or paper_mode.gap(optimum) > 0.2, seed
        default = up.plan(sc, up.PlannerConfig(seed=seed))
        assert default.feasible and default.gap(optimum) < 0.05, (seed, default.length_km, optimum)


def test_evaluation_budget_returns_best_so_far_with_its_status(paper):
    r = up.plan(paper, up.PlannerConfig(seed=1, max_evaluations=200))
    assert r.reason.startswith("evaluation_budget")
    assert r.status in (up.PlannerStatus.EXACT_SOLUTION, up.PlannerStatus.TIMEOUT)
    assert (r.status == up.PlannerStatus.EXACT_SOLUTION) == r.feasible
    assert r.evaluations <= 200
    # Honest either way: the flag agrees with an independent exact check.
    independent = paper.world.path_clearance(r.path, 0.0, paper.uav_speed) >= 0.0
    assert r.feasible == independent


def test_zero_deadline_still_returns_a_checked_path(paper):
    r = up.plan(paper, up.PlannerConfig(seed=1, deadline_ms=0.0))
    assert r.reason.startswith("deadline")
    assert r.feasible == (paper.world.path_clearance(r.path, 0.0, paper.uav_speed) >= 0.0)
    # Without the guide, the swarm's best after one evaluation per block is what comes back.
    bare = up.plan(
        paper, up.PlannerConfig(seed=1, deadline_ms=0.0, encoding="straight", cost_to_go="straight")
    )
    assert bare.reason == "deadline" and bare.source == "swarm"
    assert bare.status == (up.PlannerStatus.EXACT_SOLUTION if bare.feasible else up.PlannerStatus.TIMEOUT)
    assert bare.control_points.shape == (22, 2)
    assert bare.feasible == (paper.world.path_clearance(bare.path, 0.0, paper.uav_speed) >= 0.0)


def test_target_cost_stops_early(paper):
    r = up.plan(paper, up.PlannerConfig(seed=1, target_cost=1e9))
    assert r.reason == "target_cost"
    assert r.iterations == 0


def test_a_settled_block_stops_and_the_plan_keeps_its_quality(paper):
    # The default stall rule stops a block whose best improved by under 0.1% an iteration for 12
    # iterations; the paper's (1e-9 over 10) stops only a swarm that finds nothing. Over the same
    # seeds the default must spend fewer evaluations for plans as close to the exact optimum (its
    # guide-seeded swarm only polishes past that point), and each stalled block's curve really is
    # flat by the rule.
    optimum, _ = up.reference.shortest_path(paper)
    paper_mode = up.PlannerConfig.paper()
    default = up.PlannerConfig()
    strict = default.replace(
        stall_tolerance=paper_mode.stall_tolerance, stall_iterations=paper_mode.stall_iterations
    )
    assert default.stall_tolerance > strict.stall_tolerance
    loose_evals, strict_evals, loose_gaps, strict_gaps = [], [], [], []
    for seed in range(8):
        loose, tight = up.plan(paper, default.replace(seed=seed)), up.plan(paper, strict.replace(seed=seed))
        assert loose.feasible and tight.feasible
        loose_evals.append(loose.evaluations)
        strict_evals.append(tight.evaluations)
        loose_gaps.append(loose.gap(optimum))
        strict_gaps.append(tight.gap(optimum))
        if "stalled" in loose.reason:
            curve = loose.convergence[-(default.stall_iterations + 1) :]
            drops = -np.diff(curve)
            assert np.all(drops <= default.stall_tolerance * np.abs(curve[:-1]) + 1e-12)
    assert np.median(loose_evals) < 0.7 * np.median(strict_evals)
    assert np.median(loose_gaps) < np.median(strict_gaps) + 0.001


def test_convergence_never_worsens_within_a_block(paper):
    cfg = up.PlannerConfig(seed=4, stall_iterations=None, iterations=30)
    r = up.plan(paper, cfg)
    blocks = r.convergence.reshape(-1, cfg.iterations)
    assert np.all(np.diff(blocks, axis=1) <= 0)


def test_ablations_and_variants_all_run(paper):
    for change in (
        {"algorithm": "linear"},
        {"chaos": False},
        {"adaptive_inertia": False},
        {"adaptive_learning": False},
        {"chain": False},
        {"boundary": "reflect"},
        {"boundary": "random"},
    ):
        r = up.plan(paper, up.PlannerConfig(seed=2, **change))
        assert r.feasible, change


def test_safety_margin_is_respected(paper):
    r = up.plan(paper, up.PlannerConfig(seed=5, safety_margin=1.0))
    assert r.feasible and r.min_clearance_km >= 1.0
    optimum, _ = up.reference.shortest_path(paper, safety_margin=1.0)
    assert r.gap(optimum) < 0.05


def test_moving_obstacle_on_the_route_is_avoided_in_time(paper):
    # An obstacle crossing the nominal route at right angles, at the place and time the UAV gets there.
    base = up.plan(paper, up.PlannerConfig(seed=3), smooth=False)
    cp = base.control_points
    k = 4
    arrival = np.sum(np.linalg.norm(np.diff(cp[: k + 1], axis=0), axis=1)) / paper.uav_speed
    heading = cp[k + 1] - cp[k - 1]
    across = np.array([-heading[1], heading[0]]) / np.linalg.norm(heading)
    times = np.arange(0.0, 2 * arrival, 20.0)
    positions = cp[k] + np.outer(0.05 * (times - arrival), across)
    obstacle = up.MovingObstacle(positions, radius=2.0, t0=0.0, dt=20.0)
    sc = paper.replace(moving=[obstacle])
    assert sc.world.path_clearance(base.path, 0.0, sc.uav_speed) < 0  # the old path would collide
    r = up.plan(sc, up.PlannerConfig(seed=3))
    assert r.feasible
    assert sc.world.path_clearance(r.path, sc.start_time, sc.uav_speed) >= 0.0


def test_safety_net_returns_the_guide_when_the_swarm_cannot_succeed():
    sc = up.maps.random_map(5, "dense")
    # Four evaluations in all: each block scores one random particle and nothing else.
    cfg = up.PlannerConfig(seed=0, max_evaluations=4, seed_guess=False)
    r = up.plan(sc, cfg)
    assert r.reason == "evaluation_budget, guide_fallback" and r.source == "guide_fallback"
    assert r.status == up.PlannerStatus.EXACT_SOLUTION
    assert r.feasible
    assert sc.world.path_clearance(r.path, 0.0, sc.uav_speed) >= 0.0
    assert sc.world.bounds_margin(r.path) >= 0.0
    assert np.allclose(r.path[0], sc.start) and np.allclose(r.path[-1], sc.goal)


def test_no_route_is_reported_as_infeasible_never_as_a_path():
    ring = [
        up.CircleThreat(50 + 20 * np.cos(a), 50 + 20 * np.sin(a), 4.0)
        for a in np.linspace(0, 2 * np.pi, 24, endpoint=False)
    ]
    sc = up.Scenario(start=(50, 50), goal=(95, 95), threats=ring)
    r = up.plan(sc, up.PlannerConfig(seed=0))
    assert not r.feasible and not r.route_known
    assert sc.world.path_clearance(r.path, 0.0, sc.uav_speed) < 0.0


def test_only_route_doubles_back():
    sc = up.maps.random_map(3, "double_back")
    optimum, exact = up.reference.shortest_path(sc)
    # The optimal route first flies away from the goal.
    assert exact[:, 0].min() < sc.start[0] - 5.0
    for seed in range(3):
        paper_mode = up.plan(sc, up.PlannerConfig.paper(seed=seed))
        assert not paper_mode.feasible, seed
        default = up.plan(sc, up.PlannerConfig(seed=seed))
        assert default.feasible and default.gap(optimum) < 0.05, (seed, default.length_km, optimum)
