"""Quality and speed over the random map families, for the default planner and the paper's mode.

    .venv/bin/python benches/bench_maps.py [--maps 100] [--families standard,dense,narrow,double_back]

Per family and configuration: collision-free share (checked exactly), median / p90 / worst gap to the
exact shortest path (over feasible runs), median and p99 plan time, and where the returned path came
from (swarm, guide better, guide fallback).
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import numpy as np

import uavpso_rs as up
from uavpso_rs.maps import FAMILIES, random_map

CONFIGS = {
    "default": up.PlannerConfig(),
    "default, straight axis": up.PlannerConfig(encoding="straight"),
    "paper mode": up.PlannerConfig.paper(),
    "paper mode, standard PSO": up.PlannerConfig.paper(algorithm="standard"),
}


def main() -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--maps", type=int, default=100)
    parser.add_argument("--families", default=",".join(FAMILIES))
    args = parser.parse_args()
    print(f"{args.maps} maps per family, seeds 0..{args.maps - 1}; plan seed = map seed")
    columns = ["family", "configuration", "collision-free", "median gap", "p90 gap", "worst gap"]
    columns += ["median ms", "p99 ms", "sources"]
    print("| " + " | ".join(columns) + " |")
    print("|---|---|---|---|---|---|---|---|---|")
    for family in args.families.split(","):
        maps = [random_map(s, family) for s in range(args.maps)]
        optima = [up.reference.shortest_path(m)[0] for m in maps]
        for name, config in CONFIGS.items():
            gaps, feasible, wall, sources = [], [], [], Counter()
            for seed, (sc, optimum) in enumerate(zip(maps, optima, strict=True)):
                t = time.perf_counter()
                r = up.plan(sc, config.replace(seed=seed))
                wall.append((time.perf_counter() - t) * 1e3)
                ok = r.feasible and sc.world.path_clearance(r.path, 0.0, sc.uav_speed) >= 0.0
                feasible.append(ok)
                sources[r.source] += 1
                if ok:
                    gaps.append(r.gap(optimum))
            g = 100 * np.array(gaps) if gaps else np.array([np.nan])
            src = ", ".join(f"{k} {v}" for k, v in sorted(sources.items()))
            print(
                f"| {family} | {name} | {100 * np.mean(feasible):.0f}% | {np.median(g):.2f}% "
                f"| {np.percentile(g, 90):.2f}% | {np.max(g):.2f}% | {np.median(wall):.2f} "
                f"| {np.percentile(wall, 99):.2f} | {src} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
