"""OMPL in three dimensions as a peer of the 3-D planner (issue 22): Informed RRT* and BIT* over
(x, y, z) on Jacksboro's DEM, with the exact check as their motion validator, against uavpso_rs's
3-D plan of the same problem, by CPU time.

    .venv/bin/pip install ompl
    .venv/bin/python benches/ompl_peer3d.py [--seeds 3] [--budgets 1,4,16] [--pairs 0,1]

The state space is ``RealVectorStateSpace(3)``: x and y in km over the map, z the altitude AMSL in
km (so OMPL's path length is the 3-D length uavpso_rs reports), between the lowest ground plus the
band's floor and the highest ground plus its ceiling. A state is valid when it lies in the band
over its cell and clear of the zones; a motion when the core's exact 3-D check of the segment holds
(``VerticalLimits.check``: the band over every cell crossed, the climb and descent limits, the
bounded zones) and the horizontal one too (``World.segment_clearances`` against the unbounded
zones): the same standard as uavpso_rs's own ``feasible``. Every path returned is then checked by
the independent numpy check (``reference3d.check_path``) before it counts. The start and goal
altitudes are the scenario's (the band's floor). Times are ``time.process_time`` of OMPL's
``solve`` (its Python callbacks included, a large share of its time) and of ``uavpso_rs.plan``
cold (a fresh scenario: the terrain field built) and warm (the scenario planned again).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from bench_terrain3d import PAIRS, independent_check, jacksboro, zones_of
from ompl_peer import OmplRun, make_planner

import uavpso_rs as up
from uavpso_rs import reference3d as ref
from uavpso_rs.planner import polyline_length_3d

PLANNERS = ("InformedRRT*", "BIT*")


def run(sc: up.Scenario, ends_m: tuple[float, float], planner: str, budget_s: float, seed: int) -> OmplRun:
    """Plans ``sc`` with an OMPL ``planner`` for ``budget_s`` s; ``ends_m`` are the start and goal
    altitudes (m AMSL)."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    config = up.PlannerConfig()
    vertical = sc.vertical_limits(config.vertical_margin_m, config.weight_climb)
    world, margin = sc.planning_world, config.safety_margin
    elevation = np.asarray(sc.terrain.elevation, dtype=float)
    low, high = sc.band_m
    space = ob.RealVectorStateSpace(3)
    bounds = ob.RealVectorBounds(3)
    xmin, xmax, ymin, ymax = sc.bounds
    for axis, (lo, hi) in enumerate(
        (
            (xmin, xmax),
            (ymin, ymax),
            ((np.nanmin(elevation) + low) / 1e3, (np.nanmax(elevation) + high) / 1e3),
        )
    ):
        bounds.setLow(axis, float(lo))
        bounds.setHigh(axis, float(hi))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    si = setup.getSpaceInformation()

    def valid(a: tuple[float, float, float], b: tuple[float, float, float]) -> bool:
        points = np.array([[a[0], a[1]], [b[0], b[1]]])
        if float(world.bounds_margin(points)) < 0.0 or float(world.segment_clearances(points)[0]) < margin:
            return False
        _, _, _, volumes, failure = vertical.check(points, np.array([a[2] * 1e3, b[2] * 1e3]), margin)
        return failure is None and volumes >= 0.0

    setup.setStateValidityChecker(lambda s: valid((s[0], s[1], s[2]), (s[0], s[1], s[2])))

    class ExactMotion(ob.MotionValidator):
        def checkMotion(self, s1: object, s2: object, *rest: object) -> bool:  # noqa: N802 - OMPL's name
            return valid((s1[0], s1[1], s1[2]), (s2[0], s2[1], s2[2]))

    validator = ExactMotion(si)
    si.setMotionValidator(validator)
    start, goal = space.allocState(), space.allocState()
    start[0], start[1], start[2] = sc.start[0], sc.start[1], ends_m[0] / 1e3
    goal[0], goal[1], goal[2] = sc.goal[0], sc.goal[1], ends_m[1] / 1e3
    setup.setStartAndGoalStates(start, goal)
    setup.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    setup.setPlanner(make_planner(planner, si))
    ou.RNG.setSeed(seed + 1)
    began = time.process_time()
    status = setup.solve(budget_s)
    cpu = time.process_time() - began
    if str(status) != "Exact solution":
        return OmplRun(False, float("nan"), cpu)
    path = setup.getSolutionPath()
    xyz = np.array([[path.getState(i)[k] for k in range(3)] for i in range(path.getStateCount())])
    report = ref.check_path(
        np.column_stack([xyz[:, :2], xyz[:, 2] * 1e3]),
        ref.Terrain3D(elevation, sc.terrain.cell_size_km),
        sc.band_m,
        sc.max_climb_deg,
        sc.max_descent_deg,
        zones_of(sc),
        sc.bounds,
        margin,
        config.vertical_margin_m,
    )
    length = polyline_length_3d(xyz[:, :2], xyz[:, 2] * 1e3)
    return OmplRun(bool(report.feasible), length if report.feasible else float("nan"), cpu)


def ours(
    pair: int, seeds: int
) -> tuple[list[float], list[float], list[float], tuple[float, float], up.Scenario]:
    """uavpso_rs's lengths (feasible plans only, by the independent check), cold and warm CPU s."""
    lengths, cold, warm, ends = [], [], [], (0.0, 0.0)
    config = up.PlannerConfig()
    for seed in range(seeds):
        sc = jacksboro(*PAIRS[pair])
        began = time.process_time()
        r = up.plan(sc, config.replace(seed=seed))
        cold.append(time.process_time() - began)
        began = time.process_time()
        up.plan(sc, config.replace(seed=seed + 100))
        warm.append(time.process_time() - began)
        if r.feasible and independent_check(sc, r, config).feasible:
            lengths.append(r.length_km)
        ends = (float(r.altitude_m[0]), float(r.altitude_m[-1]))
    return lengths, cold, warm, ends, sc


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--budgets", default="1,4,16", help="OMPL's time budgets, s, comma-separated")
    p.add_argument("--pairs", default="0,1", help="which of bench_terrain3d's start-goal pairs")
    args = p.parse_args()
    budgets = [float(b) for b in args.budgets.split(",")]
    print("| pair | planner | budget s | solved | median km | median CPU ms |")
    print("|---|---|---:|---:|---:|---:|")
    summary = []
    for pair in (int(k) for k in args.pairs.split(",")):
        lengths, cold, warm, ends, sc = ours(pair, args.seeds)
        target = float(np.median(lengths)) if lengths else float("nan")
        print(
            f"| {pair} | uavpso_rs cold / warm | - | {len(lengths)}/{args.seeds} | {target:.3f} "
            f"| {1e3 * np.median(cold):.0f} / {1e3 * np.median(warm):.0f} |",
            flush=True,
        )
        for planner in PLANNERS:
            reached = None
            for budget in budgets:
                runs = [run(sc, ends, planner, budget, seed) for seed in range(args.seeds)]
                solved = [r.length_km for r in runs if r.solved]
                med = float(np.median(solved)) if solved else float("nan")
                cpu = float(np.median([r.cpu_s for r in runs]))
                print(
                    f"| {pair} | {planner} | {budget:g} | {len(solved)}/{args.seeds} | {med:.3f} "
                    f"| {1e3 * cpu:.0f} |",
                    flush=True,
                )
                if reached is None and len(solved) == args.seeds and med <= target:
                    reached = cpu
            summary.append((pair, planner, target, reached, float(np.median(cold))))
    print()
    for pair, planner, target, reached, cold_s in summary:
        if reached is None:
            print(f"- pair {pair}: {planner} does not reach uavpso_rs's {target:.3f} km within the budgets")
        else:
            print(
                f"- pair {pair}: {planner} reaches {target:.3f} km at {reached:.1f} s CPU: "
                f"{reached / cold_s:.1f}x uavpso_rs's cold plan"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
