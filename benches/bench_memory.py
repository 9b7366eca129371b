"""Memory over many re-plans: resident set size every 500 of 10,000 re-plans of the kind the
real-time loop makes (predicted obstacle tracks added to the one static world with
``World.with_moving``, the guidance built from each new start keeping the static plan's distance
field, a deadline, and an avoidance restriction on every other one).

    .venv/bin/python benches/bench_memory.py [--replans 10000]

Prints the RSS series and the growth between the first and the last thousand (after warm-up).
"""

from __future__ import annotations

import argparse
import resource

import numpy as np

import uavpso_rs as up
from uavpso_rs import _core
from uavpso_rs.planner import plan_problem


def rss_mib() -> float:
    """Current resident set size, MiB (Linux /proc)."""
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * resource.getpagesize() / 2**20


def main() -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--replans", type=int, default=10_000)
    args = parser.parse_args()
    base = up.named_scenario("paper-case1")
    rng = np.random.default_rng(0)
    # The UAV somewhere on its first track (clear of the static threats), as in the loop.
    first = up.plan(base.replace(moving=()), up.PlannerConfig(seed=0)).path
    config = up.PlannerConfig()
    static = _core.Problem(
        base.world.with_moving([]),
        base.start,
        base.goal,
        0.0,
        base.uav_speed,
        config.safety_margin,
        config.weights(),
    )
    kept = static.guidance(config.core)  # the off-line plan's, whose field every re-plan keeps
    series = []
    for k in range(args.replans):
        here = first[int(rng.integers(0, len(first) // 3))]
        track = np.column_stack([np.linspace(60, 20, 61), np.full(61, 50.0) + rng.normal(0, 1)])
        start = (float(here[0]), float(here[1]))
        moving = [(np.ascontiguousarray(track), 3.0, 10.0 * k, 1.0)]
        replan = static.from_here(start, 10.0 * k)
        guidance = replan.guidance(config.core, reuse=kept)
        restrictions = [(0, "left" if k % 4 else "right", 0.0)] if k % 2 else []
        plan_config = config.replace(seed=k, deadline_ms=40.0)
        plan_problem(replan.with_moving(moving), plan_config, restrictions, guidance=guidance)
        if (k + 1) % 500 == 0:
            series.append((k + 1, rss_mib()))
            print(f"{k + 1:6d} re-plans: RSS {series[-1][1]:.1f} MiB", flush=True)
    early = np.mean([m for n, m in series if n <= 1000])
    late = np.mean([m for n, m in series if n > args.replans - 1000])
    print(
        f"RSS: {early:.1f} MiB over the first 1,000 re-plans, {late:.1f} MiB over the last 1,000 "
        f"({late - early:+.1f} MiB)"
    )


if __name__ == "__main__":
    main()
