"""Quality and speed over the random map families, for the default planner and the paper's mode.

    .venv/bin/python benches/bench_maps.py [--maps 100] [--families standard,...]
        [--configs "default;paper mode"]

Per family and configuration: collision-free share (checked exactly and independently: every
segment's clearance and the map bounds), how often a path was reported feasible that is not (must
be 0), median / p90 / worst gap to the reference shortest path (over feasible runs), median and p99
plan time, and where the returned path came from (swarm, guide better, guide fallback). Per family
also the route graph's own time (``World.shortest_distance``, the core's tangent graph built once).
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
    parser.add_argument("--configs", default=";".join(CONFIGS), help="names of CONFIGS, separated by ';'")
    args = parser.parse_args()
    configs = {name: CONFIGS[name] for name in args.configs.split(";")}
    print(f"{args.maps} maps per family, seeds 0..{args.maps - 1}; plan seed = map seed")
    columns = ["family", "configuration", "collision-free", "median gap", "p90 gap", "worst gap"]
    columns += ["falsely feasible", "median ms", "p99 ms", "sources"]
    print("| " + " | ".join(columns) + " |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    graph_rows = []
    for family in args.families.split(","):
        maps = [random_map(s, family) for s in range(args.maps)]
        optima = [up.reference.shortest_path(m)[0] for m in maps]
        graph_ms = []
        for m in maps:
            t = time.perf_counter()
            m.world.shortest_distance(m.start, m.goal, 1e-6)
            graph_ms.append((time.perf_counter() - t) * 1e3)
        graph_rows.append((family, np.median(graph_ms), np.percentile(graph_ms, 99)))
        for name, config in configs.items():
            gaps, feasible, wall, sources, false_ok = [], [], [], Counter(), 0
            for seed, (sc, optimum) in enumerate(zip(maps, optima, strict=True)):
                t = time.perf_counter()
                r = up.plan(sc, config.replace(seed=seed))
                wall.append((time.perf_counter() - t) * 1e3)
                path = np.ascontiguousarray(r.path)
                clear = (
                    float(np.min(sc.world.segment_clearances(path))) >= r.safety_margin_km
                    and sc.world.bounds_margin(path) >= 0.0
                )
                false_ok += r.feasible and not clear
                ok = r.feasible and clear
                feasible.append(ok)
                sources[r.source] += 1
                if ok:
                    gaps.append(r.gap(optimum))
            g = 100 * np.array(gaps) if gaps else np.array([np.nan])
            src = ", ".join(f"{k} {v}" for k, v in sorted(sources.items()))
            print(
                f"| {family} | {name} | {100 * np.mean(feasible):.0f}% | {np.median(g):.2f}% "
                f"| {np.percentile(g, 90):.2f}% | {np.max(g):.2f}% | {false_ok} | {np.median(wall):.2f} "
                f"| {np.percentile(wall, 99):.2f} | {src} |",
                flush=True,
            )
    print("\n| family | route graph median ms | p99 ms |")
    print("|---|---|---|")
    for family, p50, p99 in graph_rows:
        print(f"| {family} | {p50:.2f} | {p99:.2f} |")


if __name__ == "__main__":
    main()
