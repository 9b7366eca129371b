"""The ``uavpso`` command: argument parsing and printing only."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from . import reference
from .config import PlannerConfig
from .errors import UavPsoError
from .planner import plan
from .scenario import SCENARIO_DESCRIPTIONS, Scenario, scenario_names


def _plan_command(args: argparse.Namespace) -> int:
    scenario = Scenario.named(args.scenario)
    make = PlannerConfig.paper if args.mode == "paper" else PlannerConfig
    overrides = {
        k: v
        for k, v in {
            "algorithm": args.algorithm,
            "seed": args.seed,
            "control_points": args.control_points,
            "block_size": args.block_size,
            "particles": args.particles,
            "iterations": args.iterations,
            "deadline_ms": args.deadline_ms,
            "safety_margin": args.safety_margin,
        }.items()
        if v is not None
    }
    config = make(**overrides)
    result = plan(scenario, config)
    ref_length, ref_path = reference.shortest_path(scenario, config.safety_margin)
    gap = result.gap(ref_length) if math.isfinite(ref_length) else math.nan
    summary = {
        "scenario": scenario.name,
        "algorithm": config.algorithm,
        "mode": args.mode,
        **result.summary(),
        "reference_length_km": ref_length,
        "gap": gap,
    }
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        np.savetxt(out / "path.csv", result.path, delimiter=",", header="x_km,y_km", comments="")
        from .plots import plot_plan, save

        save(plot_plan(scenario, result, ref_path), out / "plan.png")
        (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        summary["out"] = str(out)
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"scenario     {scenario.name} ({config.algorithm}, {args.mode} mode, seed {result.seed})")
        print(
            f"length       {result.length_km:.3f} km "
            f"(exact shortest {ref_length:.3f} km, gap {gap * 100:+.2f}%)"
        )
        print(f"clearance    {result.min_clearance_km:.3f} km (safety margin {config.safety_margin:g} km)")
        print(f"feasible     {'yes' if result.feasible else 'NO'}")
        print(f"status       {result.status}")
        print(f"time         {result.elapsed_ms:.2f} ms, {result.evaluations} evaluations")
        if args.out:
            print(f"wrote        {Path(args.out) / 'plan.png'}, {Path(args.out) / 'path.csv'}")
    return 0 if result.feasible else 3


def _scenarios_command(_: argparse.Namespace) -> int:
    for name in scenario_names():
        print(f"{name:14s} {SCENARIO_DESCRIPTIONS.get(name, '')}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests)."""
    parser = argparse.ArgumentParser(prog="uavpso", description="UAV path planning with an improved PSO")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plan", help="plan a path across a scenario")
    p.add_argument("--scenario", default="paper", help="scenario name (see `uavpso scenarios`)")
    p.add_argument("--algorithm", choices=["standard", "linear", "improved"])
    p.add_argument(
        "--mode",
        choices=["default", "paper"],
        default="default",
        help="paper: the paper's straight-line cost-to-go and random initial swarms",
    )
    p.add_argument("--seed", type=int)
    p.add_argument("--control-points", type=int)
    p.add_argument("--block-size", type=int)
    p.add_argument("--particles", type=int)
    p.add_argument("--iterations", type=int)
    p.add_argument("--deadline-ms", type=float)
    p.add_argument("--safety-margin", type=float)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", help="folder for path.csv, plan.png and summary.json")
    p.set_defaults(func=_plan_command)
    s = sub.add_parser("scenarios", help="list the shipped scenarios")
    s.set_defaults(func=_scenarios_command)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``uavpso``; returns the exit status (3 when no feasible path was found)."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except UavPsoError as exc:
        print(f"uavpso: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
