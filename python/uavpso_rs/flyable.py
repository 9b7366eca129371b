"""Flyable tracks: the vehicle's turn radius.

A fixed-wing UAV in a coordinated turn at speed v and bank angle phi turns on a radius
r = v^2 / (g tan(phi)); a track it can follow has a radius of curvature of at least that everywhere.
The radius a sampled track asks of its vehicle is measured as a user would (:func:`curvature_radii`):
a sampled curve turns by little at each point, so a vertex turning by more than
:data:`MAX_CURVE_TURN_RAD` is a corner (radius 0), and a gentler one has the circumradius of itself and
its turning neighbours (points on straight legs are skipped).

Two ways to a track within the limit, both checked exactly afterwards (clearance to every threat and,
time-indexed, every moving obstacle; the map bounds; the radius measured from the samples):

* :func:`fillet`: a polyline's corners replaced by circular arcs of the turn radius, tangent to both
  legs; where two arcs would overlap on a short leg, the two corners become one (the legs extended
  to meet) or the smaller corner is dropped. From a planned track this keeps its route: the track is
  thinned (Douglas-Peucker) and filleted at several tolerances and the shortest clear result kept.
* :func:`rounded_route`: the exact shortest route among the threats rounded to the turn radius:
  circles smaller than the radius grown to it, every convex corner of a polygon (ellipses enter as
  circumscribed polygons) covered by a disc of the turn radius that holds the margin circle of the
  corner, touching it where the track passes. Every arc of that route has at least the turn radius,
  and its straight legs meet the arcs tangentially: the route is flyable by construction. Static
  threats only.

With an initial heading, the track leaves the start tangent to it: a turn of the limiting radius
toward the first leg (the shorter side), then the legs; :func:`rounded_route` models it with the two
turning circles at the start, and a disc behind it, as obstacles.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from . import _core
from .errors import InvalidScenarioError
from .polyline import douglas_peucker_levels, polyline_length
from .scenario import Scenario
from .threats import CircleThreat, EllipseThreat, PolygonThreat, Threat

FloatArray = npt.NDArray[np.float64]

STANDARD_GRAVITY = 9.80665  # m/s^2
#: Angular step of the sampled arcs (rad): their chords cut inside the arc by r (1 - cos(step / 2)),
#: under 0.1 m at a 1.8 km radius.
ARC_STEP_RAD: float = _core.FILLET_ARC_STEP_RAD
#: Longest straight step of a returned track (km), as the B-spline tracks are sampled.
SPACING_KM: float = _core.FILLET_SPACING_KM
#: Tracks are built on a radius this much (relative) above the limit, so that rounding never
#: measures one under it.
RADIUS_SLACK = 1e-7
#: A vertex turning by less than this (rad) is on a straight stretch (see :func:`curvature_radii`).
STRAIGHT_RAD: float = _core.STRAIGHT_RAD
#: A vertex turning by more than this (rad) is a corner, radius 0. A vehicle of radius R rounding a
#: vertex that turns by theta departs from it by R (sec(theta / 2) - 1): at this bound R / 800, 2.2 m at
#: 1.8 km, the most a track sampled as a curve may hide. The planner's arcs turn 0.02 rad per vertex,
#: escapes 5 degrees (0.087 rad).
MAX_CURVE_TURN_RAD: float = _core.MAX_CURVE_TURN_RAD
#: Sides of the polygon an ellipse enters :func:`rounded_route` as (circumscribed).
ELLIPSE_SIDES = 16
_THIN_TOLERANCES_KM = (0.01, 0.03, 0.1, 0.3, 1.0)


def turn_radius_km(speed_km_s: float, bank_deg: float) -> float:
    """The radius (km) of a coordinated level turn at ``speed_km_s`` and ``bank_deg`` of bank:
    v^2 / (g tan(bank)). 100 m/s at 30 degrees: 1.766 km."""
    v, bank = float(speed_km_s), float(bank_deg)
    if not (math.isfinite(v) and v > 0):
        raise InvalidScenarioError(f"speed_km_s = {speed_km_s!r}: must be finite and > 0")
    if not (0 < bank < 90):
        raise InvalidScenarioError(f"bank_deg = {bank_deg!r}: must be in (0, 90)")
    return (v * 1000.0) ** 2 / (STANDARD_GRAVITY * math.tan(math.radians(bank))) / 1000.0


def _distinct(points: npt.ArrayLike) -> FloatArray:
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(p) < 2:
        return p.copy()
    keep = np.r_[True, np.any(np.diff(p, axis=0) != 0, axis=1)]
    return p[keep]


def curvature_radii(path: npt.ArrayLike) -> FloatArray:
    """Radius (km) the vehicle needs at every vertex where ``path`` (K, 2) turns. Repeated points are
    dropped and points on a straight stretch (turning by less than :data:`STRAIGHT_RAD`, such as a
    position sampled on a leg) skipped, so sampling a track more densely does not change what it
    measures. A vertex turning by more than :data:`MAX_CURVE_TURN_RAD` is a corner: radius 0, however
    long its legs (their circumradius grows with them and would pass a right angle as a gentle turn).
    Any other has the circumradius of itself and the turning vertices before and after it, which is
    exact on any sampling of a circle that turns by at most that much per vertex. Empty when the path
    is straight. The core's (``rust/fillet.rs``)."""
    pts = np.ascontiguousarray(np.asarray(path, dtype=np.float64).reshape(-1, 2))
    return _core.curvature_radii(pts)


def min_turn_radius(path: npt.ArrayLike) -> float:
    """The smallest radius of curvature of ``path`` (:func:`curvature_radii`), ``inf`` when straight."""
    r = curvature_radii(path)
    return float(r.min()) if len(r) else math.inf


def _unit(v: FloatArray) -> FloatArray:
    return v / np.linalg.norm(v)


def fillet(polyline: npt.ArrayLike, radius: float, start_heading: float | None = None) -> FloatArray | None:
    """``polyline`` (K, 2) with every corner replaced by an arc of ``radius`` tangent to both legs,
    sampled every :data:`ARC_STEP_RAD` (straight legs every :data:`SPACING_KM`); with ``start_heading``
    (rad, counter-clockwise from +x) it leaves the start on that heading. Where two arcs would
    overlap, corners are merged or dropped; None when nothing is left to fly (the goal is inside
    both turning circles of the start). The core's (``rust/fillet.rs``)."""
    pts = np.ascontiguousarray(np.asarray(polyline, dtype=np.float64).reshape(-1, 2))
    return _core.fillet(pts, float(radius), None if start_heading is None else float(start_heading))


@dataclass(frozen=True)
class Flyable:
    """A checked track within the turn radius: ``path``, its exact ``clearance`` (km), measured
    ``radius`` (km) and ``length`` (km), and ``how`` it was made (``fillet``, ``rounded route``)."""

    path: FloatArray
    clearance: float
    radius: float
    how: str
    length: float


def check(
    problem: _core.Problem,
    path: FloatArray,
    radius: float,
    budget_ms: float | None = None,
    vertical: Callable[[FloatArray], bool] | None = None,
) -> tuple[float, float] | None:
    """``(clearance, measured radius)`` of ``path`` when it keeps the problem's margin (time-indexed
    from its start time at its speed), stays in the map, turns no tighter than ``radius`` and, in
    3-D, passes ``vertical`` (whether the track admits a checked altitude profile); else None."""
    r = min_turn_radius(path)
    if r < radius or problem.world.bounds_margin(path) < 0:
        return None
    done = problem.check_track(np.ascontiguousarray(path), budget_ms)
    if done is None or done[0] < problem.safety_margin:
        return None
    if vertical is not None and not vertical(path):
        return None
    return float(done[0]), r


def flyable_from(
    problem: _core.Problem,
    tracks: list[FloatArray],
    radius: float,
    start_heading: float | None = None,
    deadline: float | None = None,
    vertical: Callable[[FloatArray], bool] | None = None,
) -> Flyable | None:
    """The shortest checked fillet of any of ``tracks`` thinned at the tolerances in
    :data:`_THIN_TOLERANCES_KM` (the vertices kept are the tracks' own), or None; past ``deadline``
    (a ``time.perf_counter()`` instant) nothing more is tried. ``vertical``: as in :func:`check`."""
    best: Flyable | None = None
    tried: set[bytes] = set()
    for track in tracks:
        t = _distinct(track)
        for kept in douglas_peucker_levels(t, _THIN_TOLERANCES_KM):
            if deadline is not None and time.perf_counter() >= deadline:
                return best
            thin = t[kept]
            key = thin.tobytes()
            if key in tried:
                continue
            tried.add(key)
            path = fillet(thin, radius * (1 + RADIUS_SLACK), start_heading)
            if path is None:
                continue
            length = polyline_length(path)
            if best is not None and length >= best.length:
                continue  # no shorter: the exact check would buy nothing
            ok = check(problem, path, radius, vertical=vertical)
            if ok is not None:
                best = Flyable(path, ok[0], ok[1], "fillet", length)
    return best


def _convex_corner_discs(vertices: FloatArray, grow: float) -> list[CircleThreat]:
    """A disc of radius ``grow`` per convex corner of the counter-clockwise polygon, its centre
    just under ``grow`` inside along the corner's bisector: inflated by the margin m it has the turn
    radius (grow = R - m) and holds the corner's margin circle, a millimetre inside it where the
    track passes (so the track wraps the disc, not the corner)."""
    out = []
    k = len(vertices)
    for i in range(k):
        a, v, b = vertices[i - 1], vertices[i], vertices[(i + 1) % k]
        e1, e2 = _unit(v - a), _unit(b - v)
        if e1[0] * e2[1] - e1[1] * e2[0] <= 0:  # reflex (or straight): a track never wraps it
            continue
        inward = _unit(e2 - e1)
        c = v + (grow - 1e-6) * inward
        out.append(CircleThreat(float(c[0]), float(c[1]), grow))
    return out


def rounded_threats(threats: tuple[Threat, ...], radius: float, margin: float) -> list[Threat]:
    """The threats rounded to the turn ``radius`` (see the module docstring), for a route that keeps
    ``margin`` from them: the result, inflated by ``margin``, contains every threat's margin region,
    and where a route wraps it, it turns no tighter than ``radius``."""
    grow = radius - margin
    if grow <= 0:  # the margin's own arcs already turn wider than the radius
        return list(threats)
    out: list[Threat] = []
    for t in threats:
        if isinstance(t, CircleThreat):
            out.append(t if t.r >= grow else CircleThreat(t.x, t.y, grow))
            continue
        if isinstance(t, EllipseThreat):
            poly = PolygonThreat(t.outline(ELLIPSE_SIDES))
        else:
            poly = t
        out.append(poly)
        out += _convex_corner_discs(poly.array, grow)
    return out


def rounded_route(scenario: Scenario, radius: float, margin: float) -> FloatArray | None:
    """The exact shortest route of ``scenario`` (its start, goal, bounds and static threats) around its
    threats rounded to ``radius`` keeping ``margin``, leaving the start on ``scenario.start_heading_rad``
    when set; None when the rounded threats leave no route. Its arcs are sampled on their circles;
    the route keeps a little more than ``margin`` (the sampled chords' sagitta at the largest circle)
    so that the chords keep ``margin`` too."""
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario = {scenario!r}: must be a Scenario")
    half = 0.5 * ARC_STEP_RAD
    largest = max([radius, *(t.r for t in scenario.threats if isinstance(t, CircleThreat))]) + margin
    inflation = margin + largest * (1 - math.cos(half)) / math.cos(half)
    radius *= 1 + RADIUS_SLACK
    threats = rounded_threats(scenario.threats, radius, inflation)
    grow = radius - inflation
    heading = scenario.start_heading_rad
    if heading is not None and grow > 0:
        h = np.array([math.cos(heading), math.sin(heading)])
        n = np.array([-h[1], h[0]])
        p = np.array(scenario.start)
        away = radius + 1e-6  # the discs' inflated edges pass a micrometre from the start
        for c in (p + away * n, p - away * n, p - away * h):
            threats.append(CircleThreat(float(c[0]), float(c[1]), grow))
    try:
        rounded = scenario.replace(threats=threats, moving=(), start_heading_rad=None)
    except InvalidScenarioError:  # the start or goal inside a rounded threat: no route of this kind
        return None
    # Not densified: a point added on one of an arc's chords would measure a tighter radius there.
    route = rounded.world.shortest_route(scenario.start, scenario.goal, inflation, ARC_STEP_RAD)
    return None if route is None else _distinct(route)
