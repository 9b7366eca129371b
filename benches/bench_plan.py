"""End-to-end timing of ``uavpso_rs.plan`` from Python, with path quality, over 50 seeds.

    .venv/bin/python benches/bench_plan.py [--seeds 50] [--json]

Reports median and p99 plan time, the core's own search of the same plans (``Problem.plan`` with
the scenario's guidance: what ``plan`` adds is the difference), and the gap to the exact shortest
path, for the default planner and the paper's mode, each with the improved and the standard PSO.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import numpy as np

import uavpso_rs as up


def run(seeds: int) -> dict[str, dict[str, float]]:
    """Times ``plan`` on the paper's scenario for each configuration."""
    scenario = up.Scenario.paper()
    optimum, _ = up.reference.shortest_path(scenario)
    configs = {
        "default/improved": up.PlannerConfig(),
        "default/standard": up.PlannerConfig(algorithm="standard"),
        "paper/improved": up.PlannerConfig.paper(),
        "paper/standard": up.PlannerConfig.paper(algorithm="standard"),
    }
    out = {}
    for name, config in configs.items():
        up.plan(scenario, config.replace(seed=10_000))  # warm-up
        problem = scenario.problem(config)
        guidance = problem.guidance(config.core)
        wall, core, gaps, feasible, evals = [], [], [], [], []
        for seed in range(seeds):
            c = config.replace(seed=seed)
            t = time.perf_counter()
            r = up.plan(scenario, c)
            wall.append((time.perf_counter() - t) * 1e3)
            # The core's own search of the same plan (what plan() adds on top: smoothing, its exact
            # check, the result).
            t = time.perf_counter()
            problem.plan(c.core, seed, [], guidance)
            core.append((time.perf_counter() - t) * 1e3)
            gaps.append(r.gap(optimum))
            feasible.append(r.feasible)
            evals.append(r.evaluations)
        out[name] = {
            "median_ms": float(np.median(wall)),
            "core_median_ms": float(np.median(core)),
            "p99_ms": float(np.percentile(wall, 99)),
            "median_gap_pct": 100 * float(np.median(gaps)),
            "worst_gap_pct": 100 * float(np.max(gaps)),
            "feasible_pct": 100 * float(np.mean(feasible)),
            "median_evaluations": float(np.median(evals)),
        }
    return out


def main() -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    results = run(args.seeds)
    if args.json:
        print(json.dumps(results, indent=2))
        return
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, {args.seeds} seeds")
    print(
        "| configuration | median ms | p99 ms | core's search ms | median gap | worst gap | feasible "
        "| median evaluations |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name, r in results.items():
        print(
            f"| {name} | {r['median_ms']:.2f} | {r['p99_ms']:.2f} | {r['core_median_ms']:.2f} "
            f"| {r['median_gap_pct']:.2f}% | {r['worst_gap_pct']:.2f}% | {r['feasible_pct']:.0f}% "
            f"| {r['median_evaluations']:.0f} |"
        )


if __name__ == "__main__":
    main()
