"""The stall rule's trade: evaluations against gaps, over the map families and several seeds.

    .venv/bin/python benches/bench_stall.py [--maps 50] [--seeds 2]
        [--rules "1e-9/10,3e-4/10,1e-3/12,1e-3/15"]

Each rule is ``stall_tolerance/stall_iterations`` on top of the default configuration (1e-9/10 is
the paper's mode's rule, the default's before 2026-12-17). Per family and rule: collision-free
share, median / p90 / p99 / worst gap to the reference shortest path over ``maps`` maps times
``seeds`` planner seeds, how many plans are over 8% (issue 13's worst-case target on mazes), and
the median evaluation count ("evaluations"); and the same over 50 seeds of the paper's scenario.
"""

from __future__ import annotations

import argparse

import numpy as np

import uavpso_rs as up
from uavpso_rs.maps import FAMILIES, random_map


def rows(scenarios: list[up.Scenario], optima: list[float], config: up.PlannerConfig, seeds: int) -> str:
    """One table row's figures for ``config`` over every scenario and seed."""
    results = [
        (up.plan(sc, config.replace(seed=1000 * k + i)), optimum)
        for k in range(seeds)
        for i, (sc, optimum) in enumerate(zip(scenarios, optima, strict=True))
    ]
    gaps = np.array([100 * r.gap(o) for r, o in results if r.feasible])
    feasible = np.mean([r.feasible for r, _ in results])
    evaluations = np.median([r.evaluations for r, _ in results])
    return (
        f"{100 * feasible:.0f}% | {np.median(gaps):.2f}% | {np.percentile(gaps, 90):.2f}% "
        f"| {np.percentile(gaps, 99):.2f}% | {gaps.max():.2f}% | {int((gaps > 8).sum())} | {evaluations:.0f}"
    )


def main() -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--maps", type=int, default=50)
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--rules", default="1e-9/10,3e-4/10,1e-3/12,1e-3/15")
    args = parser.parse_args()
    rules = [(float(t), int(n)) for t, n in (r.split("/") for r in args.rules.split(","))]
    print(f"{args.maps} maps x {args.seeds} seeds per family; the paper's scenario over 50 seeds")
    columns = "map | stall rule | collision-free | median gap | p90 | p99 | worst | over 8% | evaluations"
    print(f"| {columns} |")
    print("|---|---|---|---|---|---|---|---|---|")
    paper = up.Scenario.paper()
    families = [("paper's scenario", [paper], [up.reference.shortest_path(paper)[0]], 50)]
    for family in FAMILIES:
        maps = [random_map(s, family) for s in range(args.maps)]
        families.append((family, maps, [up.reference.shortest_path(m)[0] for m in maps], args.seeds))
    for name, scenarios, optima, seeds in families:
        for tolerance, iterations in rules:
            config = up.PlannerConfig(stall_tolerance=tolerance, stall_iterations=iterations)
            figures = rows(scenarios, optima, config, seeds)
            print(f"| {name} | {tolerance:g} / {iterations} | {figures} |", flush=True)


if __name__ == "__main__":
    main()
