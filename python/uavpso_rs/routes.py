"""Routes around the static threats for the real-time loop: the way back to the goal after an
emergency escape's manoeuvre (:mod:`~uavpso_rs.escapes`: the straight line where it keeps the static
margin, else the current track joined where a straight connector reaches it within the margin, else
the exact shortest route around the static threats, ``World.shortest_route``, so that an escape
never commits the UAV to a static threat later), and the loop's initial track when its plan is not
clear of them."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from . import _core
from .adoption import Assessor
from .config import PlannerConfig
from .flyable import check, rounded_route
from .planner import PlanResult, plan_problem
from .polyline import arc_lengths
from .scenario import Scenario

FloatArray = npt.NDArray[np.float64]

#: Arc vertices of the tails' routes, rad apart at most: their chords cut inside the inflated threat
#: by r (1 - cos(step / 2)), 5e-5 r ...
ROUTE_STEP_RAD = 0.02
#: ... so the routes keep the margin plus this (km): clear of the margin for threats up to 200 km.
TAIL_SLACK_KM = 0.01


def with_tail(
    assessor: Assessor, move: FloatArray, current: FloatArray, goal: FloatArray, margin: float
) -> FloatArray:
    """The manoeuvre, then to the goal: straight where that keeps the static margin, else by joining
    the current track (clear of the static threats) at the first point ahead that a straight
    connector reaches within the margin, else by the exact shortest route around the static threats
    (the straight line when there is none: the assessment then says how deep it goes)."""
    end = move[-1]
    world = assessor.world
    if assessor.static_clearance(np.vstack([end, goal])) >= margin:
        return np.vstack([move, goal])
    joined = _join(world, end, current, margin)
    if joined is not None:
        return np.vstack([move, joined])
    route = static_route(world, end, goal, margin)
    return np.vstack([move, goal]) if route is None else np.vstack([move, route[1:]])


def static_route(world: _core.World, start: FloatArray, goal: FloatArray, margin: float) -> FloatArray | None:
    """The exact shortest route from ``start`` to ``goal`` around the static threats that keeps
    ``margin`` (its sampled arcs included: :data:`TAIL_SLACK_KM`); None when there is none, or when
    ``start`` is off the map."""
    try:
        route = world.shortest_route(
            (float(start[0]), float(start[1])),
            (float(goal[0]), float(goal[1])),
            margin + TAIL_SLACK_KM,
            ROUTE_STEP_RAD,
        )
    except ValueError:
        return None
    return None if route is None else np.asarray(route)


#: Points of the current track a tail may join, this far apart (km).
JOIN_SPACING_KM = 2.0


def _join(world: _core.World, end: FloatArray, current: FloatArray, margin: float) -> FloatArray | None:
    """The rest of ``current`` from the first of its points (every :data:`JOIN_SPACING_KM`, from the
    one nearest ``end`` on) that a straight connector from ``end`` reaches keeping ``margin``."""
    arc = arc_lengths(current)
    if arc[-1] <= 0.0:
        return None
    nearest = int(np.argmin(np.linalg.norm(current - end, axis=1)))
    s = np.arange(arc[nearest], arc[-1], JOIN_SPACING_KM)
    if len(s) == 0:
        return None
    points = np.column_stack([np.interp(s, arc, current[:, 0]), np.interp(s, arc, current[:, 1])])
    zigzag = np.ascontiguousarray(
        np.stack([np.broadcast_to(end, points.shape), points], axis=1).reshape(-1, 2)
    )
    clear = np.asarray(world.segment_clearances(zigzag))[0::2] >= margin
    if not clear.any():
        return None
    j = int(np.argmax(clear))
    return np.vstack([points[j], current[arc > s[j]]])


def initial_track(scenario: Scenario, static: _core.Problem, plan: PlanResult) -> FloatArray:
    """The loop's first track: ``plan``'s when it is feasible (clear of the static threats by
    ``static``'s margin, in the map, flyable), else the exact route around the static threats (the
    rounded route under a turn radius) when that one is checked clear, else ``plan``'s for what it
    is (the loop then reports the flight as it goes): terrain always wins, from the first second."""
    if plan.feasible:
        return plan.path
    radius = scenario.min_turn_radius_km
    margin = static.safety_margin
    if radius is None:
        route = static_route(static.world, np.array(scenario.start), np.array(scenario.goal), margin)
    else:
        route = rounded_route(scenario, radius, margin)
    if route is None:
        return plan.path
    ok = check(static, route, radius or 0.0)
    return plan.path if ok is None else np.asarray(route)


def static_problem(scenario: Scenario, config: PlannerConfig) -> _core.Problem:
    """The loop's problem against the static threats only, from the scenario's start, with
    ``config``'s margin and weights: built once, every re-plan is this problem from where the UAV
    is, among the obstacles predicted then (``from_here``, ``with_moving``)."""
    return _core.Problem(
        scenario.world.with_moving([]),
        scenario.start,
        scenario.goal,
        scenario.start_time,
        scenario.uav_speed,
        config.safety_margin,
        config.weights(),
    )


def initial_plan(
    scenario: Scenario,
    static: _core.Problem,
    config: PlannerConfig,
    guidance: _core.CoreGuidance | None = None,
) -> tuple[PlanResult, FloatArray]:
    """The loop's plan of ``static`` (:func:`static_problem`; ``config`` with the loop's margin and
    the plan's seed), with ``guidance`` (``static.guidance(config.core)``) when given, and its first
    track (:func:`initial_track`)."""
    radius, margin = scenario.min_turn_radius_km, config.safety_margin
    plan = plan_problem(
        static,
        config,
        turn_radius_km=radius,
        start_heading_rad=scenario.start_heading_rad,
        route_around=None if radius is None else (lambda: rounded_route(scenario, radius, margin)),
        guidance=guidance,
    )
    return plan, initial_track(scenario, static, plan)
