"""Plan time against the number of threats, control points and particles, with quality.

    .venv/bin/python benches/bench_scale.py [--maps 3] [--seeds 5] [--plot docs/img/scale.png]

Threats: the scale family (``uavpso_rs.maps.scattered``: equal discs covering 10% of the map) from 8
to 10,000 threats, default planner, each plan cold (a fresh copy of the scenario: its guidance built
in the plan, as a first plan of a map builds it). Collision-free is checked exactly; the gap is to the exact
tangent-graph optimum, computed up to 1,000 threats (beyond, the graph itself takes minutes).
Control points and particles: the paper's map and the 1,000-threat map, one knob varied at a time.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import uavpso_rs as up
from uavpso_rs.maps import scattered

COUNTS = (8, 30, 100, 300, 1000, 3000, 10_000)
GAP_LIMIT = 1000


def timed(sc: up.Scenario, config: up.PlannerConfig) -> tuple[float, up.PlanResult]:
    """Wall time (ms) of one plan from Python, and its result."""
    t = time.perf_counter()
    r = up.plan(sc, config)
    return (time.perf_counter() - t) * 1e3, r


def threat_curve(maps: int, seeds: int) -> list[dict[str, float]]:
    """One row per threat count."""
    rows = []
    for count in COUNTS:
        wall, gaps, ok = [], [], []
        for m in range(maps):
            sc = scattered(count, seed=m)
            optimum = sc.world.shortest_distance(sc.start, sc.goal, 0.0) if count <= GAP_LIMIT else None
            up.plan(sc, up.PlannerConfig(seed=10_000))  # warm-up
            for s in range(seeds):
                # Cold: a fresh copy of the scenario, whose guidance the plan builds.
                ms, r = timed(sc.replace(), up.PlannerConfig(seed=s))
                wall.append(ms)
                safe = r.feasible and sc.world.path_clearance(r.path, 0.0, sc.uav_speed) >= 0.0
                ok.append(safe)
                if optimum is not None and safe:
                    gaps.append(r.gap(optimum))
        rows.append(
            {
                "threats": count,
                "median_ms": float(np.median(wall)),
                "p90_ms": float(np.percentile(wall, 90)),
                "collision_free": float(np.mean(ok)),
                "median_gap": float(np.median(gaps)) if gaps else float("nan"),
                "worst_gap": float(np.max(gaps)) if gaps else float("nan"),
            }
        )
        print(rows[-1], flush=True)
    return rows


def knob_curve(knob: str, values: tuple[int, ...], seeds: int) -> dict[str, list[float]]:
    """Median plan time per value of ``knob`` on the paper's map and the 1,000-threat map."""
    out: dict[str, list[float]] = {}
    for name, sc in (("paper map", up.Scenario.paper()), ("1,000 threats", scattered(1000, seed=0))):
        medians = []
        for v in values:
            config = up.PlannerConfig(**{knob: v})
            up.plan(sc, config.replace(seed=10_000))
            cold = [timed(sc.replace(), config.replace(seed=s))[0] for s in range(seeds)]
            medians.append(float(np.median(cold)))
        out[name] = medians
        print(knob, name, [f"{m:.2f}" for m in medians], flush=True)
    return out


def main() -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--maps", type=int, default=3)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--plot", default=None, help="write the three curves to this PNG")
    args = parser.parse_args()
    rows = threat_curve(args.maps, args.seeds)
    print("| threats | median ms | p90 ms | collision-free | median gap | worst gap |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        ok, gap, worst = (100 * r[k] for k in ("collision_free", "median_gap", "worst_gap"))
        print(
            f"| {r['threats']:,} | {r['median_ms']:.2f} | {r['p90_ms']:.2f} "
            f"| {ok:.0f}% | {gap:.2f}% | {worst:.2f}% |"
        )
    points = (5, 10, 20, 40, 80)
    particles = (10, 20, 40, 80)
    by_points = knob_curve("control_points", points, args.seeds)
    by_particles = knob_curve("particles", particles, args.seeds)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
        ax = axes[0]
        ax.loglog([r["threats"] for r in rows], [r["median_ms"] for r in rows], "o-", label="median")
        ax.loglog([r["threats"] for r in rows], [r["p90_ms"] for r in rows], "s--", label="p90")
        ax.axhline(10.0, color="grey", lw=0.8, ls=":", label="10 ms")
        ax.set(xlabel="threats", ylabel="plan time, ms", title="threats (scale family)")
        ax.set_xticks(COUNTS, [f"{c:,}" for c in COUNTS], rotation=45)
        ax.minorticks_off()
        ax.legend()
        for ax, (knob, values, curves) in zip(
            axes[1:],
            (("control points n", points, by_points), ("particles per block", particles, by_particles)),
            strict=True,
        ):
            for name, medians in curves.items():
                ax.loglog(values, medians, "o-", label=name)
            ax.set(xlabel=knob, ylabel="median plan time, ms", title=knob)
            ax.set_xticks(values, [str(v) for v in values])
            ax.minorticks_off()
            ax.legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)
        print("wrote", args.plot)


if __name__ == "__main__":
    main()
