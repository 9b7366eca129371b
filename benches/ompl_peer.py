"""OMPL (the Open Motion Planning Library, Python package ``ompl`` 2.x) as a peer: sampling-based
planners on the same maps, with an exact motion validator.

OMPL's default motion check samples states along a motion at a resolution, which lets straight
motions cut into threats between samples; here every motion is checked exactly by the core's
segment clearance (``World.segment_clearances``), and every state by the same call on a point, so
OMPL's paths are collision-free by the same standard as uavpso_rs's. Times are CPU time
(``time.process_time``) of ``solve`` and, for RRTConnect, the path simplification; the Python
callbacks are a large share of OMPL's time and are counted.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

import uavpso_rs as up

PLANNERS = ("RRTConnect+simplify", "RRT*", "InformedRRT*", "BIT*")


@dataclass(frozen=True)
class OmplRun:
    """One OMPL run: whether it solved exactly (and its path passed the exact check afterwards), the
    path length, and the CPU seconds it took."""

    solved: bool
    length_km: float
    cpu_s: float


def make_planner(planner: str, si: object) -> object:
    """OMPL's planner called ``planner`` (one of :data:`PLANNERS`) over ``si``."""
    from ompl import geometric as og

    match planner:
        case "RRTConnect+simplify":
            return og.RRTConnect(si)
        case "RRT*":
            return og.RRTstar(si)
        case "InformedRRT*":
            return og.InformedRRTstar(si)
        case "BIT*":
            return og.BITstar(si)
    raise ValueError(planner)


def run(scenario: up.Scenario, planner: str, budget_s: float, seed: int) -> OmplRun:
    """Plans ``scenario`` (static threats, its bounds) with an OMPL ``planner`` for ``budget_s``
    seconds of its own clock; the path is checked exactly afterwards."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    world = scenario.world
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    xmin, xmax, ymin, ymax = scenario.bounds
    bounds.setLow(0, xmin)
    bounds.setHigh(0, xmax)
    bounds.setLow(1, ymin)
    bounds.setHigh(1, ymax)
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    si = setup.getSpaceInformation()

    def clear(points: np.ndarray) -> bool:
        return float(world.segment_clearances(points)[0]) >= 0.0

    setup.setStateValidityChecker(lambda s: clear(np.array([[s[0], s[1]], [s[0], s[1]]])))

    class ExactMotion(ob.MotionValidator):
        def checkMotion(self, s1: object, s2: object, *rest: object) -> bool:  # noqa: N802 - OMPL's name
            return clear(np.array([[s1[0], s1[1]], [s2[0], s2[1]]]))

    validator = ExactMotion(si)
    si.setMotionValidator(validator)
    start, goal = space.allocState(), space.allocState()
    start[0], start[1] = scenario.start
    goal[0], goal[1] = scenario.goal
    setup.setStartAndGoalStates(start, goal)
    setup.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    setup.setPlanner(make_planner(planner, si))
    ou.RNG.setSeed(seed + 1)
    began = time.process_time()
    status = setup.solve(budget_s)
    exact = str(status) == "Exact solution"
    if exact and planner == "RRTConnect+simplify":
        setup.simplifySolution()
    cpu = time.process_time() - began
    if not exact:
        return OmplRun(False, float("nan"), cpu)
    path = setup.getSolutionPath()
    pts = np.array([[path.getState(i)[0], path.getState(i)[1]] for i in range(path.getStateCount())])
    ok = world.path_clearance(np.ascontiguousarray(pts), 0.0, 1.0) >= 0.0
    return OmplRun(bool(ok), up.scenario.polyline_length(pts) if ok else float("nan"), cpu)


def compare(
    maps: list[up.Scenario], optima: list[float], budgets: tuple[float, ...], log: Callable[[str], None]
) -> None:
    """Prints, per planner and budget, the solved share, median gap and median CPU time, and the
    smallest budget at which each planner's median gap reaches uavpso_rs's."""
    ours_gap, ours_cpu = [], []
    for seed, (sc, opt) in enumerate(zip(maps, optima, strict=True)):
        began = time.process_time()
        r = up.plan(sc, up.PlannerConfig(seed=seed))
        ours_cpu.append(time.process_time() - began)
        ours_gap.append(r.gap(opt) if r.feasible else np.nan)
    target = float(np.nanmedian(ours_gap))
    log(
        f"| uavpso_rs (default) | - | {100 * np.mean(np.isfinite(ours_gap)):.0f}% | {100 * target:.2f}% "
        f"| {1e3 * np.median(ours_cpu):.1f} |"
    )
    reached: dict[str, str] = {}
    for planner in PLANNERS:
        for budget in budgets:
            runs = [run(sc, planner, budget, seed) for seed, sc in enumerate(maps)]
            gaps = np.array(
                [r.length_km / opt - 1 if r.solved else np.nan for r, opt in zip(runs, optima, strict=True)]
            )
            cpu = np.median([r.cpu_s for r in runs])
            med = float(np.nanmedian(gaps)) if np.isfinite(gaps).any() else np.nan
            log(
                f"| {planner} | {budget:g} | {100 * np.mean(np.isfinite(gaps)):.0f}% | {100 * med:.2f}% "
                f"| {1e3 * cpu:.1f} |"
            )
            if planner not in reached and np.isfinite(med) and med <= target and np.isfinite(gaps).all():
                reached[planner] = f"{1e3 * cpu:.0f} ms CPU (budget {budget:g} s)"
    log("")
    for planner in PLANNERS:
        when = reached.get(planner, "not within the budgets")
        log(f"- {planner} reaches uavpso_rs's median gap ({100 * target:.2f}%), every map solved: {when}")
