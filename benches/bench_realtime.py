"""Re-plan latency inside the real-time loop, and what the avoidance strategy saves.

    .venv/bin/python benches/bench_realtime.py [--seeds 10]

1. Latency: ``simulate`` on paper-case1..4 over seeds; p50, p99 and max re-plan latency (Python end to
   end: building the world, planning, smoothing and checking) against the budget (5% of T = 1 s).
2. Saving: at the loop's first re-plan of each case, the smallest evaluation budget (doubling from 50)
   at which the planner returns a safe track, with and without the case's search restriction, and the
   length of that track (equal quality: both are checked safe; the lengths are compared).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import uavpso_rs as up
from uavpso_rs.realtime import RealtimePlanner


def latency(seeds: int) -> None:
    """Prints the latency table."""
    print(
        "| case | flights | re-plans | p50 ms | p99 ms | max ms | budget ms | overruns | min separation km |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for case in (1, 2, 3, 4):
        sc = up.Scenario.named(f"paper-case{case}")
        lat, seps, budget, overruns = [], [], 0.0, 0
        for seed in range(seeds):
            r = up.simulate(sc, seed=seed)
            lat += [p.latency_ms for p in r.replans]
            overruns += sum(p.latency_ms > p.budget_ms for p in r.replans)
            budget = r.replans[0].budget_ms if r.replans else budget
            seps.append(r.min_separation_km)
        print(
            f"| {case} | {seeds} | {len(lat)} | {np.percentile(lat, 50):.1f} | {np.percentile(lat, 99):.1f} "
            f"| {max(lat):.1f} | {budget:.0f} | {overruns} | {min(seps):.2f} |"
        )


def first_replan_problem(case: int, seed: int) -> tuple[up.Scenario, list, up.PlannerConfig]:
    """The scenario, restriction and config of the loop's first re-plan."""
    loop = RealtimePlanner(up.Scenario.named(f"paper-case{case}"), None, seed)
    captured = []

    def capture(times: np.ndarray, predictions: list, encounters: list) -> None:
        captured.append((times, predictions, encounters))

    loop._replan = capture  # stop at the first re-plan instead of running it
    while not loop.done and not captured:
        loop.step()
    times, predictions, encounters = captured[0]
    ahead = {e.obstacle: e.time_s - loop.t for e in encounters}
    moving = [
        up.MovingObstacle(f, loop._inflated_radius(i, ahead.get(i, 0.0)), t0=float(times[0]), dt=1.0)
        for i, f, _ in predictions
    ]
    local = loop.scenario.replace(start=tuple(map(float, loop.position)), start_time=loop.t, moving=moving)
    return local, [(0, encounters[0].side, 0.0)], loop.config


def saving(seeds: int) -> None:
    """Prints the strategy's saving table."""
    print("| case | strategy | median evaluations to a safe track | median ms | median length km | safe |")
    print("|---|---|---|---|---|---|")
    for case in (1, 2, 3, 4):
        local, restriction, config = first_replan_problem(case, 0)
        for name, restr in (("with avoidance", restriction), ("without", [])):
            needed, ms, lengths, safe = [], [], [], 0
            for seed in range(seeds):
                budget = 50
                while budget <= 6400:
                    t = time.perf_counter()
                    r = up.plan(
                        local,
                        config.replace(
                            seed=seed,
                            max_evaluations=budget,
                            encoding="straight",
                            cost_to_go="field",
                            seed_guess=False,
                        ),
                        restrictions=restr,
                    )
                    if r.feasible and r.source == "swarm":
                        needed.append(r.evaluations)
                        ms.append((time.perf_counter() - t) * 1e3)
                        lengths.append(r.length_km)
                        safe += 1
                        break
                    budget *= 2

            def median(x: list, fmt: str) -> str:
                return format(float(np.median(x)), fmt) if x else "-"

            print(
                f"| {case} | {name} | {median(needed, '.0f')} | {median(ms, '.2f')} "
                f"| {median(lengths, '.2f')} | {safe}/{seeds} |"
            )


def main() -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, default=10)
    args = parser.parse_args()
    latency(args.seeds)
    print()
    saving(args.seeds)


if __name__ == "__main__":
    main()
