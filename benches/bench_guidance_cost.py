"""The real-time loop's guidance cost model against measured guidance times.

The simulated clock charges each re-plan's guidance (``budget.guidance_us``). This script builds the
guidance of 42 maps (the paper's, Jacksboro's ellipses, 50-1,000 scattered discs, two of each random
family, at margins 0.1 and 0.5 km) five times each, takes the fastest, and prints it beside the
model's charge scaled to this machine. ``--scale`` is this machine's slowness against the reference
machine the model is fitted for (measure it as this machine's ``bench_plan.py`` paper/improved median
over the reference's, docs/benchmarks.md). The model is right when no ratio exceeds 1.

    .venv/bin/python benches/bench_guidance_cost.py --scale 2.2
"""

from __future__ import annotations

import argparse
import os
import time

import uavpso_rs as up
from uavpso_rs import _core, maps
from uavpso_rs.budget import guidance_us


def maps_measured() -> dict[str, up.Scenario]:
    scenarios = {"paper": up.Scenario.paper(), "jacksboro": up.named_scenario("jacksboro")}
    for n in (50, 100, 200, 400, 1000):
        scenarios[f"scattered{n}"] = maps.scattered(n, seed=3)
    for family in maps.FAMILIES:
        for seed in range(2):
            scenarios[f"{family}{seed}"] = maps.random_map(seed, family)
    return scenarios


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scale", type=float, default=1.0, help="this machine's slowness vs the reference")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    print(f"# {os.cpu_count()} cores, scale {args.scale}")
    print("| map | margin km | threats | discs | graphs | measured ms | model ms (scaled) | ratio |")
    print("|---|---|---|---|---|---|---|---|")
    worst = 0.0
    for margin in (0.1, 0.5):
        config = up.PlannerConfig(safety_margin=margin)
        for name, scenario in maps_measured().items():
            world = scenario.world
            problem = _core.Problem(
                world, scenario.start, scenario.goal, 0.0, scenario.uav_speed, margin, config.weights()
            )
            times = []
            for _ in range(args.repeats):
                began = time.perf_counter()
                guidance = problem.guidance(config.core)
                times.append(time.perf_counter() - began)
            measured_ms = min(times) * 1e3
            discs, threats = world.disc_count(), len(scenario.threats)
            model_ms = guidance_us(discs, threats, guidance.tangent_graphs) / 1e3 * args.scale
            worst = max(worst, measured_ms / model_ms)
            print(
                f"| {name} | {margin} | {threats} | {discs} | {guidance.tangent_graphs} "
                f"| {measured_ms:.2f} | {model_ms:.2f} | {measured_ms / model_ms:.2f} |",
                flush=True,
            )
    print(f"\nworst measured/model ratio: {worst:.2f} (load {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
