"""``plan``: one call from a scenario to a checked path."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from enum import StrEnum
from functools import cached_property
from typing import Protocol

import numpy as np
import numpy.typing as npt

from . import _core
from .config import PlannerConfig
from .errors import InvalidConfigError
from .flyable import Flyable, check, flyable_from, min_turn_radius, rounded_route
from .polyline import arc_lengths, polyline_length
from .scenario import Scenario
from .spline import smooth_checked
from .validation import points_array


class PlannerStatus(StrEnum):
    """What a plan achieved, in the style of OMPL's ``PlannerStatus``; ``PlanResult.reason`` says why.

    ``EXACT_SOLUTION``: the track meets every constraint (margin, map, turn radius), checked exactly.
    ``APPROXIMATE_SOLUTION``: a track that does not, though a route clear of the static threats is
    known (the search ended in a pocket, or moving obstacles block every track it found).
    ``TIMEOUT``: the deadline or the evaluation budget ran out, or the plan was cancelled, before a
    track met the constraints.
    ``INFEASIBLE``: no track can: no route clear of the static threats exists (or none was found
    within the deadline past the route graph's limit), or none turns within the vehicle's radius.
    """

    EXACT_SOLUTION = "exact_solution"
    APPROXIMATE_SOLUTION = "approximate_solution"
    TIMEOUT = "timeout"
    INFEASIBLE = "infeasible"


#: ``PlanResult.reason`` when a turn radius is set and no track within it keeps the margin.
TURN_RADIUS_INFEASIBLE = "turn_radius_infeasible"
#: The core's stop reasons that mean a budget ran out.
_BUDGET_STOPS = ("deadline", "evaluation_budget", "cancelled")

#: The share of ``deadline_ms`` the core's search may use; the rest is for smoothing and its check.
SEARCH_SHARE = 0.8

#: How often a watcher of a ``threading.Event`` checks that its plan is still running (s); it passes
#: the event on at once, whatever this is.
_WATCH_S = 0.05


class Event(Protocol):
    """Anything set like ``threading.Event``: ``plan(..., cancel=)`` accepts one."""

    def is_set(self) -> bool: ...
    def wait(self, timeout: float | None = None) -> bool: ...


@contextmanager
def cancel_flag(cancel: _core.Cancel | Event | None) -> Iterator[_core.Cancel | None]:
    """The core's cancel flag for ``cancel``: itself if it is one (:class:`uavpso_rs.Cancel`); for a
    ``threading.Event`` (or anything with ``wait`` and ``is_set``), a flag that a watcher thread sets
    the moment the event is (the core never takes the GIL to look), until the plan returns."""
    if cancel is None or isinstance(cancel, _core.Cancel):
        yield cancel
        return
    if not (callable(getattr(cancel, "wait", None)) and callable(getattr(cancel, "is_set", None))):
        raise TypeError(
            f"cancel: expected uavpso_rs.Cancel or a threading.Event, got {type(cancel).__name__}"
        )
    flag = _core.Cancel()
    done = threading.Event()

    def watch() -> None:
        while not done.is_set():
            if cancel.wait(_WATCH_S):
                flag.set()
                return

    watcher = threading.Thread(target=watch, name="uavpso-cancel", daemon=True)
    watcher.start()
    try:
        yield flag
    finally:
        done.set()


FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class PlanResult:
    """A planned path and how it was found.

    ``control_points`` (n + 2, 2) runs from start to goal (the guide's vertices when the guide is
    returned); ``path`` (M, 2) is the track to fly: the control points' cubic B-spline, sampled every
    0.2 km, repaired where smoothing cut into a threat (``smoothing`` says how: ``bspline``,
    ``bspline+repair`` or ``polyline``). ``length_km``, ``min_clearance_km`` and ``feasible`` are of
    that track: ``min_clearance_km`` is the smallest exact distance from it to any threat boundary or
    moving obstacle (negative inside one); ``feasible`` means it stays in the map and never comes
    closer than the safety margin to anything, checked exactly (and, with a turn radius, turns no
    tighter). ``status`` (:class:`PlannerStatus`) says what the plan achieved and ``reason`` why:
    the search's stop (``max_iterations``, ``stalled``, ``target_cost``, ``evaluation_budget``,
    ``deadline`` or ``cancelled``; the last three return the best path found so far; or
    ``infeasible_prefix``: in 2-D, once the blocks searched so far had fixed a path into a threat,
    which no later block can undo, the rest were not searched and the feasible guide came back),
    followed by ``guide_fallback`` when the swarm's path was infeasible and the guide route (the exact route
    graph's, or the distance field's), feasible, is returned instead (``source`` says which path came back:
    ``swarm``, ``guide`` or ``guide_fallback``), or ``turn_radius_infeasible``.
    ``route_known`` is False when no guide route clear of the static threats was found: up to the
    route graph's limit (200 discs) that means none exists; past it the field's grid looked first and
    the exact graph was then built within the deadline, so False means none exists or the deadline
    ran out first.

    ``min_turn_radius_km`` is the track's smallest radius of curvature, measured from ``path`` as
    :func:`uavpso_rs.flyable.min_turn_radius` does (``inf`` for a straight track);
    ``turn_radius_limit_km`` the scenario's limit. With a limit, the track is the shortest of the
    candidates that keep the margin and turn no tighter, checked exactly (``smoothing`` is then
    ``fillet``: the planned track's corners replaced by arcs of the radius, or ``rounded route``: the
    exact route around the threats rounded to the radius); when none does, ``feasible`` is False,
    ``status`` is ``INFEASIBLE``, ``reason`` ends in ``turn_radius_infeasible`` and ``path`` is the
    unflyable track, for inspection.

    In 3-D (a scenario with terrain) ``altitude_m`` (N,) holds the altitude (m AMSL) of every point of
    ``path`` (linear between them), ``control_altitude_m`` (M,) that of every control point;
    ``length_km`` is the 3-D length; ``min_terrain_clearance_m`` the smallest clearance from the band
    (the least of the altitude above the ground plus the band's floor and below the ground plus its
    ceiling, over every cell the track crosses, exact); ``max_climb_deg`` and ``max_descent_deg`` the
    steepest segments; ``feasible`` adds to the horizontal checks the exact vertical one: the band
    over every cell, the climb and descent limits, and every zone's floor and ceiling. The track's
    points are the smoothed track's samples and every crossing of a terrain cell's edge (where the
    ground under it changes).
    """

    control_points: FloatArray
    path: FloatArray
    smoothing: str
    length_km: float
    min_clearance_km: float
    bounds_margin_km: float
    feasible: bool
    cost: float
    exposure_km: float
    turn_rad: float
    evaluations: int
    iterations: int
    elapsed_ms: float
    convergence: FloatArray
    status: PlannerStatus
    block_status: tuple[str, ...]
    seed: int
    safety_margin_km: float
    source: str
    guide: FloatArray | None
    reason: str
    turn_radius_limit_km: float | None = None
    altitude_m: FloatArray | None = None
    control_altitude_m: FloatArray | None = None
    min_terrain_clearance_m: float | None = None
    max_climb_deg: float | None = None
    max_descent_deg: float | None = None

    @property
    def is_3d(self) -> bool:
        """Whether the plan has altitudes (a 3-D scenario)."""
        return self.altitude_m is not None

    @cached_property
    def min_turn_radius_km(self) -> float:
        """The track's smallest radius of curvature (see the class docstring), measured on first use."""
        return min_turn_radius(self.path)

    @property
    def route_known(self) -> bool:
        """Whether a guide route clear of the static threats was found (see the class docstring)."""
        return self.guide is not None

    def __repr__(self) -> str:
        return (
            f"PlanResult(length_km={self.length_km:.3f}, feasible={self.feasible}, "
            f"min_clearance_km={self.min_clearance_km:.3f}, status={self.status.value!r}, "
            f"reason={self.reason!r}, source={self.source!r}, "
            f"evaluations={self.evaluations}, elapsed_ms={self.elapsed_ms:.2f}, seed={self.seed})"
        )

    def gap(self, reference_length_km: float) -> float:
        """Relative excess length over a reference (e.g. the exact shortest path): 0.02 is 2%."""
        return self.length_km / reference_length_km - 1.0

    def summary(self) -> dict[str, object]:
        """Scalars only, for printing or JSON (in 3-D with the altitude profile's too)."""
        vertical: dict[str, object] = {}
        if self.is_3d:
            vertical = {
                "min_altitude_m": float(np.min(self.altitude_m)),
                "max_altitude_m": float(np.max(self.altitude_m)),
                "min_terrain_clearance_m": self.min_terrain_clearance_m,
                "max_climb_deg": self.max_climb_deg,
                "max_descent_deg": self.max_descent_deg,
            }
        return {
            "length_km": self.length_km,
            "min_clearance_km": self.min_clearance_km,
            "feasible": self.feasible,
            "cost": self.cost,
            "status": self.status.value,
            "reason": self.reason,
            "source": self.source,
            "route_known": self.route_known,
            "min_turn_radius_km": self.min_turn_radius_km,
            "turn_radius_limit_km": self.turn_radius_limit_km,
            "evaluations": self.evaluations,
            "iterations": self.iterations,
            "elapsed_ms": self.elapsed_ms,
            "seed": self.seed,
            **vertical,
        }


def plan(
    scenario: Scenario,
    config: PlannerConfig | None = None,
    restrictions: list[tuple[int, str, float]] | None = None,
    smooth: bool = True,
    cancel: _core.Cancel | Event | None = None,
    observer: Callable[[_core.Observation], bool | None] | None = None,
    observe: int | str = 1,
) -> PlanResult:
    """Plans a path across ``scenario`` with ``config`` (defaults if ``None``).

    ``observer``: a callable told of the search as it runs (argmin's observers): an
    ``Observation`` with ``kind`` ``"init"`` when a chain block's search begins, ``"iteration"``
    after its iterations (every ``observe``-th, or only those that found a new best with
    ``observe="new_best"``) and ``"final"`` when it ends (with ``status``), each with the block,
    the block's best estimate of the whole path's cost and the evaluations so far. It runs on the
    planning thread with the GIL taken back; returning ``False`` stops the search as a cancel does,
    and an exception it raises stops the search and is raised from ``plan``.

    ``cancel``: a :class:`uavpso_rs.Cancel` or a ``threading.Event``; set from another thread, it
    stops the search within one cost evaluation (and a guidance being built, which is then not
    kept) and the plan returns its best so far, unsmoothed (the checked control polygon; ``reason``
    ``cancelled``, ``status`` ``timeout`` unless that track meets every constraint).

    ``restrictions``: avoidance manoeuvres ``(moving obstacle index, "left" | "right", extra km)`` that
    narrow the search (see :mod:`uavpso_rs.avoidance`). ``smooth=False`` returns the control polygon as
    the track. The GIL is released while the Rust core searches. The same ``config.seed`` gives the
    same path.
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario: expected Scenario, got {type(scenario).__name__}")
    if config is not None and not isinstance(config, PlannerConfig):
        raise TypeError(f"config: expected PlannerConfig or None, got {type(config).__name__}")
    began = time.perf_counter()
    radius = scenario.min_turn_radius_km
    cfg = config or PlannerConfig()
    margin = cfg.safety_margin
    problem = scenario.problem(cfg)
    return plan_problem(
        problem,
        config,
        restrictions,
        smooth,
        turn_radius_km=radius,
        start_heading_rad=scenario.start_heading_rad,
        route_around=None
        if radius is None or scenario.is_3d
        else (lambda: rounded_route(scenario, radius, margin)),
        guidance=_scenario_guidance(scenario, problem, cfg, cancellable=cancel is not None),
        cancel=cancel,
        observer=observer,
        observe=observe,
        began=began,
    )


def _scenario_guidance(
    scenario: Scenario, problem: _core.Problem, config: PlannerConfig, cancellable: bool = False
) -> _core.CoreGuidance | None:
    """The scenario's guidance for ``config``, built once and kept with the scenario (it depends on
    nothing a plan changes: the same plan as building it anew). Under a deadline or a cancel a
    guidance not yet built is left to the plan, which builds it until either (and keeps nothing:
    a guidance cut short is never kept)."""
    key = (
        "guidance",
        config.cost_to_go,
        config.encoding,
        config.field_cells,
        config.safety_margin,
        config.danger_band,
        config.vertical_margin_m,
        config.weight_climb,
        config.weight_height,
    )
    if (config.deadline_ms is not None or cancellable) and not scenario.has_derived(key):
        return None
    return scenario.derived(key, lambda: problem.guidance(config.core, None))


def plan_problem(
    problem: _core.Problem,
    config: PlannerConfig | None = None,
    restrictions: list[tuple[int, str, float]] | None = None,
    smooth: bool = True,
    turn_radius_km: float | None = None,
    start_heading_rad: float | None = None,
    route_around: Callable[[], FloatArray | None] | None = None,
    guidance: _core.CoreGuidance | None = None,
    cancel: _core.Cancel | Event | None = None,
    observer: Callable[[_core.Observation], bool | None] | None = None,
    observe: int | str = 1,
    *,
    began: float | None = None,
) -> PlanResult:
    """:func:`plan` of a :class:`~uavpso_rs.Problem` already built and validated (the real-time loop
    re-plans ``problem.from_here(...).with_moving(...)`` instead of building a new scenario per
    re-plan). ``config`` (defaults if ``None``) must have the problem's margin and weights. With
    ``turn_radius_km`` the track turns no tighter and leaves the start on ``start_heading_rad`` when
    given; ``route_around`` (optional) gives one more candidate track, e.g. the rounded route
    (:func:`uavpso_rs.flyable.rounded_route`); ``guidance`` (``problem.guidance(config.core)``, or
    that of the same problem among other moving obstacles) is used instead of building it: the same
    plan, without the cost. A 3-D problem plans altitude too. ``began`` (a ``time.perf_counter()``
    instant, default now) is when the call began: its deadline and ``elapsed_ms`` count from then."""
    config = config or PlannerConfig()
    if config.safety_margin != problem.safety_margin or config.weights() != problem.weights:
        raise InvalidConfigError(
            f"config: safety_margin = {config.safety_margin!r}, weights = {config.weights()!r} must be the "
            f"problem's ({problem.safety_margin!r}, {problem.weights!r}): make the problem with this config"
        )
    began = time.perf_counter() if began is None else began
    deadline = None if config.deadline_ms is None else began + config.deadline_ms / 1e3
    core = config.core
    if config.deadline_ms is not None and smooth:
        # The deadline covers the whole call: the core gets most of it, smoothing and its exact check
        # the rest (and they give up for the checked control polygon when it runs out).
        core = core.with_deadline_ms(SEARCH_SHARE * config.deadline_ms)
    with cancel_flag(cancel) as flag:
        out = problem.plan(core, config.seed, list(restrictions or []), guidance, flag, observer, observe)
    points = out.control_points
    points.setflags(write=False)
    # A cancelled plan returns at once: its checked control polygon, not a smoothed track.
    if smooth and out.status != "cancelled":
        path, smoothing, clearance = smooth_checked(
            problem, points, deadline=deadline, control_clearance=float(out.min_clearance)
        )
    else:
        path, smoothing, clearance = points.copy(), "polyline", float(out.min_clearance)
    reasons = [str(out.status)]
    if out.source == "guide_fallback":
        reasons.append("guide_fallback")
    vertical = problem.vertical
    if turn_radius_km is not None:
        tracks = [path, points] if smooth else [points]
        # In 3-D a candidate is flyable only with a checked altitude profile of its own.
        admits_profile = (
            None
            if vertical is None
            else lambda track: _track_profile(vertical, track, points, out, config.safety_margin).ok
        )
        fly = _flyable(
            problem, tracks, turn_radius_km, start_heading_rad, route_around, deadline, admits_profile
        )
        if fly is None:
            reasons.append(TURN_RADIUS_INFEASIBLE)
        else:
            path, smoothing, clearance = fly.path, fly.how, fly.clearance
    profile: _Profile | None = None
    if vertical is not None:
        # The control polygon's corners break any turn radius: it stands in only without one.
        profile = _profile(vertical, path, points, out, config.safety_margin, polygon=turn_radius_km is None)
        path, smoothing = profile.points, smoothing if profile.of_track else "polyline"
    path.setflags(write=False)
    bounds_margin = float(problem.world.bounds_margin(path))
    flyable = TURN_RADIUS_INFEASIBLE not in reasons
    feasible = clearance >= config.safety_margin and bounds_margin >= 0.0 and flyable
    if profile is not None:
        feasible = feasible and profile.ok
    if feasible:
        status = PlannerStatus.EXACT_SOLUTION
    elif not flyable or (out.guide is None and _looks_for_routes(config) and not _cut_short(out)):
        status = PlannerStatus.INFEASIBLE
    elif out.status in _BUDGET_STOPS:
        status = PlannerStatus.TIMEOUT
    else:
        status = PlannerStatus.APPROXIMATE_SOLUTION
    return PlanResult(
        control_points=points,
        path=path,
        smoothing=smoothing,
        length_km=polyline_length(path) if profile is None else profile.length,
        min_clearance_km=clearance,
        bounds_margin_km=bounds_margin,
        feasible=feasible,
        cost=float(out.cost),
        exposure_km=float(out.exposure),
        turn_rad=float(out.turn),
        evaluations=int(out.evaluations),
        iterations=int(out.iterations),
        elapsed_ms=(time.perf_counter() - began) * 1e3,
        convergence=out.convergence,
        status=status,
        reason=", ".join(reasons),
        source=str(out.source),
        guide=out.guide,
        block_status=tuple(out.block_status),
        seed=int(out.seed),
        safety_margin_km=config.safety_margin,
        turn_radius_limit_km=turn_radius_km,
        **({} if profile is None else profile.fields(out)),
    )


@dataclass(frozen=True)
class _Profile:
    """A 3-D track: its points (the horizontal track's samples and cell-edge crossings) and their
    altitudes, its 3-D length, the exact vertical check, and whether it is the smoothed track's
    (else the control polygon's)."""

    points: FloatArray
    altitudes: FloatArray
    length: float
    band_clearance: float
    max_climb: float
    max_descent: float
    ok: bool
    of_track: bool

    def fields(self, out: _core.CoreOutcome) -> dict[str, object]:
        """The PlanResult fields of a 3-D plan."""
        self.altitudes.setflags(write=False)
        control = out.control_altitudes
        if control is not None:
            control.setflags(write=False)
        return {
            "altitude_m": self.altitudes,
            "control_altitude_m": control,
            "min_terrain_clearance_m": self.band_clearance,
            "max_climb_deg": self.max_climb,
            "max_descent_deg": self.max_descent,
        }


def _track_profile(
    vertical: _core.VerticalLimits,
    track: FloatArray,
    control: FloatArray,
    out: _core.CoreOutcome,
    margin: float,
) -> _Profile:
    """The altitudes of the horizontal ``track``: decoded along it, tracking the control points'
    targets above the ground (interpolated by arc fraction), from the start's altitude to the
    goal's, and checked exactly."""
    start, goal = float(out.profile_altitudes[0]), float(out.profile_altitudes[-1])
    arc, track_arc = arc_lengths(control), arc_lengths(track)
    fraction = track_arc / max(track_arc[-1], 1e-12)
    targets = np.interp(fraction, arc / max(arc[-1], 1e-12), out.control_targets)
    knots, altitudes, length, _, violation = vertical.profile(
        np.ascontiguousarray(track), start, goal, np.ascontiguousarray(targets), margin
    )
    return _checked(vertical, knots, altitudes, length, violation, margin, of_track=True)


def _profile(
    vertical: _core.VerticalLimits,
    track: FloatArray,
    control: FloatArray,
    out: _core.CoreOutcome,
    margin: float,
    polygon: bool,
) -> _Profile:
    """The track's checked profile (:func:`_track_profile`); when that fails and ``polygon`` allows
    it, the control polygon's own profile (the core's, decoded the same way) if it passes; else the
    track's, for inspection."""
    smoothed = _track_profile(vertical, track, control, out, margin)
    if smoothed.ok or not polygon:
        return smoothed
    points = np.asarray(out.profile_points)
    z = np.asarray(out.profile_altitudes)
    polygon = _checked(vertical, points, z, polyline_length_3d(points, z), 0.0, margin, of_track=False)
    return polygon if polygon.ok else smoothed


def _checked(
    vertical: _core.VerticalLimits,
    points: FloatArray,
    altitudes: FloatArray,
    length: float,
    violation: float,
    margin: float,
    of_track: bool,
) -> _Profile:
    band, climb, descent, volumes, failure = vertical.check(
        np.ascontiguousarray(points), np.ascontiguousarray(altitudes), margin
    )
    ok = violation == 0.0 and failure is None and volumes >= 0.0
    return _Profile(np.asarray(points), np.asarray(altitudes), length, band, climb, descent, ok, of_track)


def polyline_length_3d(points: npt.ArrayLike, altitudes_m: npt.ArrayLike) -> float:
    """Length (km) of the 3-D polyline of ``points`` (N, 2) km at ``altitudes_m`` (N,) m."""
    p = np.asarray(points, dtype=np.float64)
    z = np.asarray(altitudes_m, dtype=np.float64) / 1000.0
    return float(np.sum(np.sqrt(np.sum(np.diff(p, axis=0) ** 2, axis=1) + np.diff(z) ** 2)))


def _cut_short(out: _core.CoreOutcome) -> bool:
    """Whether a deadline or a cancel stopped the plan: its guidance may be unfinished, so a missing
    guide proves nothing about the map."""
    return out.status in ("deadline", "cancelled")


def _looks_for_routes(config: PlannerConfig) -> bool:
    """Whether the core searched for a route (the paper's mode, straight axis and straight-line
    cost-to-go, does not: its missing guide says nothing about the map)."""
    return not (config.cost_to_go == "straight" and config.encoding == "straight")


def _flyable(
    problem: _core.Problem,
    tracks: list[FloatArray],
    radius: float,
    heading: float | None,
    route_around: Callable[[], FloatArray | None] | None,
    deadline: float | None,
    vertical: Callable[[FloatArray], bool] | None = None,
) -> Flyable | None:
    """The shortest checked track within ``radius``: fillets of ``tracks``, and the route around
    (in 3-D, each with a checked profile: ``vertical``). Past the deadline nothing more is tried
    (and nothing unchecked is returned)."""
    found = []
    if deadline is None or time.perf_counter() < deadline:
        found.append(flyable_from(problem, tracks, radius, heading, deadline, vertical))
    if route_around is not None and (deadline is None or time.perf_counter() < deadline):
        route = route_around()
        ok = None if route is None else check(problem, route, radius, vertical=vertical)
        if ok is not None:
            found.append(Flyable(route, ok[0], ok[1], "rounded route", polyline_length(route)))
    return min((f for f in found if f is not None), key=lambda f: f.length, default=None)


def path_cost(
    scenario: Scenario, points: npt.ArrayLike, config: PlannerConfig | None = None
) -> dict[str, float]:
    """The core's cost terms of any polyline flown from ``scenario.start_time``: ``length``,
    ``exposure``, ``turn``, ``violation`` and the weighted ``cost``."""
    config = config or PlannerConfig()
    pts = np.ascontiguousarray(points_array("points", points))
    length, exposure, turn, violation, cost = scenario.problem(config).cost(pts)
    return {"length": length, "exposure": exposure, "turn": turn, "violation": violation, "cost": cost}
