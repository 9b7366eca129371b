"""Checks the paper's claims with our numbers: improved PSO against standard and immune PSO, on the
static map (in the paper's mode and the default one) and on the four encounter cases with and without
the avoidance strategy. Prints the markdown tables of docs/results.md.

    .venv/bin/python benches/paper_claims.py [--runs 30] [--flights 10] [--jobs 2]
"""

from __future__ import annotations

import argparse
import dataclasses

import uavpso_rs as up
from uavpso_rs.compare import compare


def table(result: dict, title: str, extra: tuple[str, ...] = ()) -> None:
    """Prints one comparison as markdown."""
    print(f"\n### {title}\n")
    cols = [
        "success",
        "median length km",
        "median gap",
        "worst gap",
        "median evaluations",
        "median ms",
        *extra,
    ]
    print("| algorithm | " + " | ".join(cols) + " |")
    print("|---|" + "---|" * len(cols))
    for name, s in result["algorithms"].items():
        cells = [
            f"{s['success_rate']:.0%}",
            f"{s.get('median_length_km', float('nan')):.2f}",
            f"{100 * s.get('median_gap', float('nan')):.2f}%",
            f"{100 * s.get('worst_gap', float('nan')):.2f}%",
            f"{s.get('median_evaluations', float('nan')):.0f}",
            f"{s.get('median_ms', float('nan')):.1f}",
        ]
        cells += [f"{s.get(key, float('nan')):.2f}" for key in extra]
        print(f"| {name} | " + " | ".join(cells) + " |")
    if result["tests"]:
        print("\n| improved vs | Mann-Whitney p | Holm p | A12 (improved shorter) |")
        print("|---|---|---|---|")
        for t in result["tests"]:
            print(f"| {t['b']} | {t['p_value']:.2g} | {t['p_holm']:.2g} | {t['a12']:.2f} |")


def main() -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--flights", type=int, default=10)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    paper = up.Scenario.paper()
    algorithms = ["standard", "linear", "immune", "improved"]
    table(
        compare(paper, algorithms, args.runs, ablations=True, jobs=args.jobs, base=up.PlannerConfig.paper()),
        f"Static map, the paper's mode, {args.runs} seeds",
    )
    table(
        compare(paper, algorithms, args.runs, ablations=True, jobs=args.jobs),
        f"Static map, the default planner, {args.runs} seeds",
    )
    for case in (1, 2, 3, 4):
        sc = up.named_scenario(f"paper-case{case}")
        for avoidance in (True, False):
            variant = sc.replace(simulation=dataclasses.replace(sc.simulation, avoidance=avoidance))
            result = compare(variant, ["standard", "immune", "improved"], args.flights, jobs=args.jobs)
            label = "with" if avoidance else "without"
            table(
                result,
                f"paper-case{case}, {label} the avoidance strategy, {args.flights} flights",
                ("median_min_separation_km", "median_replan_p50_ms"),
            )


if __name__ == "__main__":
    main()
