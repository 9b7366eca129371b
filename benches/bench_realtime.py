"""Re-plan latency inside the real-time loop, and what the avoidance strategy saves.

    .venv/bin/python benches/bench_realtime.py [--seeds 10] [--clock simulated|wall]

1. Latency: ``simulate`` on paper-case1..4 over seeds; p50, p99 and max re-plan latency (Python end to
   end: the predicted obstacles added to the static world, planning, smoothing, checking and the
   adoption policy) against the budget (5% of T = 1 s); then the median re-plan against the median
   plan of the same static map (the paper's, at the loop's safety margin), warm (the scenario's
   guidance kept) and cold (built, as each re-plan builds its own from its new start).
   ``--parts``: only where a re-plan's time goes (its plan attempts, its guidance and problem, the
   adoption policy and the rest).
2. Saving: at the loop's first re-plan of each case, the smallest evaluation budget (doubling from 50)
   at which the planner returns a safe track, with and without the case's search restriction, and the
   length of that track (equal quality: both are checked safe; the lengths are compared).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import uavpso_rs as up
from uavpso_rs.planner import plan_problem
from uavpso_rs.realtime import RealtimePlanner


def latency(seeds: int, clock: str) -> None:
    """Prints the latency table, and the median re-plan against a plan of the same static map."""
    print(
        "| case | flights | re-plans | p50 ms | p99 ms | max ms | budget ms | overruns | min separation km |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    static = up.Scenario.paper()
    config = up.PlannerConfig(safety_margin=static.simulation.safety_margin_km)
    up.plan(static, config)  # the warm plans' guidance, kept with the scenario
    every, warm, cold = [], [], []
    for case in (1, 2, 3, 4):
        sc = up.named_scenario(f"paper-case{case}")
        lat, seps, budget, overruns = [], [], 0.0, 0
        for seed in range(seeds):
            r = up.simulate(sc, seed=seed, clock=clock)
            lat += [p.latency_ms for p in r.replans]
            overruns += sum(p.latency_ms > p.budget_ms for p in r.replans)
            budget = r.replans[0].budget_ms if r.replans else budget
            seps.append(r.min_separation_km)
            # The plans it is measured against, between the flights, so that a load that comes and
            # goes falls on both. Warm: the scenario's guidance kept. Cold: a fresh scenario, whose
            # guidance is built (a re-plan builds its graphs and guide from its new start).
            t = time.perf_counter()
            up.plan(static, config.replace(seed=seed))
            warm.append((time.perf_counter() - t) * 1e3)
            fresh = static.replace()
            t = time.perf_counter()
            up.plan(fresh, config.replace(seed=seed))
            cold.append((time.perf_counter() - t) * 1e3)
        every += lat
        print(
            f"| {case} | {seeds} | {len(lat)} | {np.percentile(lat, 50):.1f} | {np.percentile(lat, 99):.1f} "
            f"| {max(lat):.1f} | {budget:.0f} | {overruns} | {min(seps):.2f} |"
        )
    replan = float(np.median(every))
    print(
        f"\nmedian re-plan {replan:.2f} ms; median plan of the static paper map (same margin): "
        f"warm {np.median(warm):.2f} ms (ratio {replan / np.median(warm):.2f}), "
        f"cold {np.median(cold):.2f} ms (ratio {replan / np.median(cold):.2f})"
    )


def parts(seeds: int) -> None:
    """Where a re-plan's time goes: its plan attempts, its guidance and problem (the rest of
    ``_attempts``), and the adoption policy with the rest of ``_replan``, over the four cases."""
    import uavpso_rs.realtime as rt

    spent: dict[str, list[float]] = {"replan": [], "attempts": [], "plans": []}
    now: dict[str, float] = {}
    plan_problem_ = rt.plan_problem

    def timed_plan(*args: object, **kwargs: object) -> object:
        t = time.perf_counter()
        out = plan_problem_(*args, **kwargs)
        now["plans"] += time.perf_counter() - t
        return out

    class Timed(RealtimePlanner):
        def _attempts(self, *args, **kwargs):  # type: ignore[no-untyped-def]
            t = time.perf_counter()
            out = super()._attempts(*args, **kwargs)
            now["attempts"] = time.perf_counter() - t
            return out

        def _replan(self, *args, **kwargs):  # type: ignore[no-untyped-def]
            now.update(plans=0.0, attempts=0.0)
            t = time.perf_counter()
            super()._replan(*args, **kwargs)
            spent["replan"].append(time.perf_counter() - t)
            spent["attempts"].append(now["attempts"])
            spent["plans"].append(now["plans"])

    rt.plan_problem = timed_plan
    try:
        for case in (1, 2, 3, 4):
            for seed in range(seeds):
                loop = Timed(up.named_scenario(f"paper-case{case}"), None, seed)
                while not loop.done:
                    loop.step()
    finally:
        rt.plan_problem = plan_problem_
    ms = {k: np.array(v) * 1e3 for k, v in spent.items()}
    guidance = np.median(ms["attempts"] - ms["plans"])
    rest = np.median(ms["replan"] - ms["attempts"])
    print(
        f"\n{len(ms['replan'])} re-plans: median {np.median(ms['replan']):.2f} ms; its plan attempts "
        f"{np.median(ms['plans']):.2f} ms, its guidance and problem {guidance:.2f} ms, the adoption "
        f"policy and the rest {rest:.2f} ms"
    )


def first_replan_problem(case: int, seed: int) -> tuple[RealtimePlanner, object, list, up.PlannerConfig]:
    """The loop (stopped at its first re-plan), that re-plan's problem, restriction and config."""
    loop = RealtimePlanner(up.named_scenario(f"paper-case{case}"), None, seed)
    captured = []

    def capture(predictions: list, encounters: list) -> None:
        here = loop.static.from_here((float(loop.position[0]), float(loop.position[1])), loop.t)
        captured.append(loop.replan_problem(here, predictions, encounters))

    loop._replan = capture  # stop at the first re-plan instead of running it
    while not loop.done and not captured:
        loop.step()
    problem, restrictions = captured[0]
    return loop, problem, restrictions[:1], loop.config


def saving(seeds: int) -> None:
    """Prints the strategy's saving table."""
    print("| case | strategy | median evaluations to a safe track | median ms | median length km | safe |")
    print("|---|---|---|---|---|---|")
    for case in (1, 2, 3, 4):
        _, problem, restriction, config = first_replan_problem(case, 0)
        for name, restr in (("with avoidance", restriction), ("without", [])):
            needed, ms, lengths, safe = [], [], [], 0
            for seed in range(seeds):
                budget = 50
                while budget <= 6400:
                    t = time.perf_counter()
                    r = plan_problem(
                        problem,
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
    parser.add_argument("--clock", default="simulated", choices=("simulated", "wall"))
    parser.add_argument("--parts", action="store_true", help="only where a re-plan's time goes")
    args = parser.parse_args()
    if args.parts:
        parts(args.seeds)
        return
    latency(args.seeds, args.clock)
    print()
    saving(args.seeds)


if __name__ == "__main__":
    main()
