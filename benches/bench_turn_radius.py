"""Turn-radius planning measured: every family of random maps and the paper map with a turn radius,
and the paper's four encounter cases flown with it.

    .venv/bin/python benches/bench_turn_radius.py [--seeds 10] [--radius 1.8]

Per family: collision-free share (exact clearance), the smallest radius of curvature of any returned
path measured from its points (uavpso_rs.flyable.min_turn_radius), the largest relative difference
between the reported and the measured radius, the gap to the exact shortest path (without the
limit), plan time, and which candidate won (fillet of the planned track or the rounded route).
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections import Counter

import uavpso_rs as up
from uavpso_rs import flyable, maps, reference


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--radius", type=float, default=1.8)
    args = ap.parse_args()
    radius = args.radius
    print(
        "| map | plans | collision-free | min radius km | reported vs measured | median gap | worst gap "
        "| median ms | track |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    families = [("paper", [up.Scenario.paper()] * args.seeds)]
    families += [(f, [maps.random_map(s, f) for s in range(args.seeds)]) for f in maps.FAMILIES]
    for name, scenarios in families:
        gaps, times, radii, report, free = [], [], [], [], 0
        how: Counter[str] = Counter()
        for seed, sc in enumerate(scenarios):
            optimum, _ = reference.shortest_path(sc)
            limited = sc.replace(min_turn_radius_km=radius)
            t = time.perf_counter()
            r = up.plan(limited, up.PlannerConfig(seed=seed))
            times.append((time.perf_counter() - t) * 1e3)
            measured = flyable.min_turn_radius(r.path)
            free += (
                r.feasible and limited.world.path_clearance(r.path, 0.0, 1.0) >= 0.0 and measured >= radius
            )
            radii.append(measured)
            report.append(abs(r.min_turn_radius_km / measured - 1.0))
            gaps.append(r.gap(optimum))
            how[r.smoothing] += 1
        print(
            f"| {name} | {len(scenarios)} | {free}/{len(scenarios)} | {min(radii):.4f} | {max(report):.1e} "
            f"| {statistics.median(gaps):.2%} | {max(gaps):.2%} | {statistics.median(times):.0f} "
            f"| {', '.join(f'{k} {v}' for k, v in how.most_common())} |"
        )
    print(
        "\n| encounter | reached | min separation km | min static clearance km "
        "| flown min radius km | re-plans |"
    )
    print("|---|---|---|---|---|---|")
    for case in (1, 2, 3, 4):
        f = up.simulate(up.paper_case(case).replace(min_turn_radius_km=radius), seed=0)
        print(
            f"| paper case {case} | {f.reached_goal} | {f.min_separation_km:.3f} "
            f"| {f.min_static_clearance_km:.3f} | {f.min_turn_radius_km:.4f} | {len(f.replans)} |"
        )


if __name__ == "__main__":
    main()
