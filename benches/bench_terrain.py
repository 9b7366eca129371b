"""Terrain pre-treatment and terrain planning: the ellipse fit of the real Jacksboro DEM at three
altitudes, a jacksboro plan against a paper-map plan, and the cost of an ellipse evaluation against
a circle's (the same map with each ellipse replaced by the circle of equal area).

    .venv/bin/python benches/bench_terrain.py [--seeds 7]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import uavpso_rs as up
from uavpso_rs import terrain


def fit_table() -> None:
    dem = terrain.jacksboro_dem()
    origin = (*dem.origin_latlon, 0.0)
    print(
        "| flight altitude | danger cells | danger km² | regions | ellipses | ellipse km² "
        "| overhead | fit s |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for altitude in (700.0, 800.0, 900.0):
        t = time.perf_counter()
        _, r = terrain.terrain_report(
            dem.elevation, dem.cell_size_km, altitude, corner_map=dem.corner_map(origin)
        )
        s = time.perf_counter() - t
        print(
            f"| {altitude:.0f} m | {r.danger_cells} | {r.danger_area_km2:.1f} | {r.regions} | {r.ellipses} "
            f"| {r.ellipse_area_km2:.1f} | {r.overhead:.2f} | {s:.2f} |"
        )


def median_ms(sc: up.Scenario, config: up.PlannerConfig, seeds: int) -> float:
    up.plan(sc, config.replace(seed=10_000))  # warm-up
    times = []
    for seed in range(seeds):
        t = time.perf_counter()
        up.plan(sc, config.replace(seed=seed))
        times.append((time.perf_counter() - t) * 1e3)
    return statistics.median(times)


def per_evaluation_us(sc: up.Scenario, seeds: int) -> float:
    """The slope of the core's time over its evaluations between 50 and 400 iterations per block
    without the stall stop (about 4,500 and 34,000 evaluations; the fastest of 5 runs each): fixed
    costs (the guide, the field, smoothing) cancel, what is left is the evaluations'."""
    slopes = []
    for seed in range(seeds):
        runs = []
        for iterations in (50, 400):
            config = up.PlannerConfig(seed=seed, iterations=iterations, stall_iterations=None)
            r = min((up.plan(sc, config) for _ in range(5)), key=lambda r: r.elapsed_ms)
            runs.append((r.evaluations, r.elapsed_ms))
        (e1, t1), (e2, t2) = runs
        slopes.append((t2 - t1) * 1e3 / (e2 - e1))
    return statistics.median(slopes)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, default=7)
    args = ap.parse_args()
    fit_table()
    jacks = up.named_scenario("jacksboro")
    paper = up.Scenario.paper()
    j = median_ms(jacks, up.PlannerConfig(), args.seeds)
    p = median_ms(paper, up.PlannerConfig(), args.seeds)
    print(
        f"\njacksboro ({len(jacks.threats)} ellipses) plan median {j:.2f} ms, "
        f"paper map {p:.2f} ms: {j / p:.1f}x"
    )
    circles = jacks.replace(threats=[up.CircleThreat(t.x, t.y, math.sqrt(t.a * t.b)) for t in jacks.threats])
    e, c = per_evaluation_us(jacks, args.seeds), per_evaluation_us(circles, args.seeds)
    print(f"per evaluation: ellipses {e:.2f} us, equal-area circles {c:.2f} us: {e / c:.1f}x")


if __name__ == "__main__":
    main()
