"""Emergency escapes: the turn-limited manoeuvres the loop may fly when neither the current track nor
a new plan keeps the margin.

A manoeuvre turns from the current heading on the vehicle's radius, left or right, by 0 to 180
degrees in steps of :data:`TURN_STEP_DEG`, then holds the new heading for a share of the horizon's
distance (:data:`HOLD_SHARES`). What follows it is a tail to the goal (:mod:`~uavpso_rs.routes`):
the straight line where it keeps the static margin, otherwise the exact shortest route around the
static threats (``World.shortest_route``), so an escape never commits the UAV to a static threat
later either.
With a turn radius limit the whole escape is filleted to it.

Tails cost a route-graph query each, so the search is best-first with a bound: every manoeuvre is
first assessed alone (its predicted separation over the time it lasts, its static clearance, its
length plus the straight distance to the goal), which can only overstate the whole escape; escapes
are completed in that order and the search stops once the best complete one ranks at least as high
as the next manoeuvre's bound, or after :data:`MAX_TAILS` completions (the work stays bounded). The
bound reads every :data:`BOUND_STRIDE`-th prediction sample: it orders the search, and what the
search returns is assessed exactly.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from .adoption import Assessor, Candidate
from .flown import FlownTrack
from .flyable import RADIUS_SLACK, fillet
from .prediction import INFLATION_HORIZON_S
from .routes import with_tail
from .scenario import Scenario

FloatArray = npt.NDArray[np.float64]

#: Turn angles (deg) of the manoeuvres, in each direction: 0 to 180.
TURN_STEP_DEG = 5.0
#: How far each manoeuvre holds its new heading: these shares of the horizon's distance.
HOLD_SHARES = (1.0 / 3.0, 2.0 / 3.0, 1.0)
#: At most this many escapes are completed (a tail each) per re-plan.
MAX_TAILS = 8
#: The search's bound reads every this many prediction samples.
BOUND_STRIDE = 3


def turns_deg() -> tuple[float, ...]:
    """Every manoeuvre's turn, left positive: 0, then +-5, +-10, ..., +-180 (180 both ways: two
    different circles)."""
    steps = round(180.0 / TURN_STEP_DEG)
    return (0.0, *(s * TURN_STEP_DEG * d for s in range(1, steps + 1) for d in (1.0, -1.0)))


def manoeuvre(
    position: FloatArray, heading: FloatArray, turn_deg: float, turn_radius: float, hold_km: float
) -> FloatArray:
    """A turn of ``turn_deg`` (left positive, a multiple of :data:`TURN_STEP_DEG`) on a circle of
    ``turn_radius`` from ``position`` tangent to ``heading``, then ``hold_km`` on the new heading;
    arc vertices every :data:`TURN_STEP_DEG`."""
    fan = _Fan(np.asarray(position, dtype=np.float64), heading, turn_radius)
    steps = round(abs(turn_deg) / TURN_STEP_DEG)
    return fan.polyline(0 if turn_deg >= 0 else 1, steps, hold_km)


class _Fan:
    """Every manoeuvre from one position and heading at once: each direction's arcs are prefixes of
    its half circle (vertices every :data:`TURN_STEP_DEG`), so one polyline per direction serves all
    turns of that direction."""

    def __init__(self, position: FloatArray, heading: FloatArray, radius: float) -> None:
        h0 = math.atan2(heading[1], heading[0])
        steps = round(180.0 / TURN_STEP_DEG)
        step = math.radians(TURN_STEP_DEG)
        self.position, self.steps = position, steps
        self.chord = 2.0 * radius * math.sin(0.5 * step)
        vertices, directions = [], []
        for sign in (1.0, -1.0):  # left, right
            centre = position + sign * radius * np.array([-math.sin(h0), math.cos(h0)])
            angles = h0 - sign * math.pi / 2.0 + sign * step * np.arange(steps + 1)
            v = centre + radius * np.column_stack([np.cos(angles), np.sin(angles)])
            v[0] = position  # exactly where the UAV is
            vertices.append(v)
            h = h0 + sign * step * np.arange(steps + 1)
            directions.append(np.column_stack([np.cos(h), np.sin(h)]))
        self.vertices = np.stack(vertices)  # (2, steps + 1, 2)
        self.directions = np.stack(directions)  # the heading after k steps, (2, steps + 1, 2)

    def polyline(self, side: int, steps: int, hold_km: float) -> FloatArray:
        """The manoeuvre turning ``steps`` steps to ``side`` (0 left, 1 right), then holding."""
        arc = self.vertices[side, : steps + 1]
        return np.vstack([arc, arc[-1] + hold_km * self.directions[side, steps]])

    def positions(self, side: FloatArray, steps: FloatArray, distance: FloatArray) -> FloatArray:
        """Positions (E, K, 2) of manoeuvres ``(side, steps)`` (E,) after flying ``distance`` (K,) km
        along their polylines (the hold extended as far as asked)."""
        s = distance[None, :]
        n = steps[:, None]
        i = np.minimum(np.floor(s / self.chord).astype(np.int64), n)
        on_arc = s < n * self.chord
        side_k = np.broadcast_to(side[:, None], i.shape)
        a = self.vertices[side_k, i]
        b = self.vertices[side_k, np.minimum(i + 1, self.steps)]
        frac = (s - i * self.chord) / self.chord
        along_arc = a + frac[..., None] * (b - a)
        end = self.vertices[side, steps][:, None, :]
        hold = end + (s - n * self.chord)[..., None] * self.directions[side, steps][:, None, :]
        return np.where(on_arc[..., None], along_arc, hold)


def search(
    assessor: Assessor,
    position: FloatArray,
    heading: FloatArray,
    current: FloatArray,
    goal: tuple[float, float],
    turn_radius: float,
    horizon_km: float,
    finish: Callable[[FloatArray], FloatArray | None],
    stride: int = BOUND_STRIDE,
) -> list[Candidate]:
    """The escapes worth comparing with the other candidates: the completed ones, best first.
    ``current`` is the track the UAV flies now (from ``position``: clear of the static threats, a tail
    may join it); ``finish(polyline)`` turns a manoeuvre with its tail into the track to fly (a fillet
    to the turn radius, say; None when it cannot). ``stride``: the bound's (1: every sample, and the
    search then finds the best completed escape exactly)."""
    fan = _Fan(np.asarray(position, dtype=np.float64), heading, turn_radius)
    side, steps, hold = _manoeuvres(fan.steps, horizon_km)
    arc_km = steps * fan.chord
    near, full, near_k, full_k = _bounds(assessor, fan, side, steps, (arc_km + hold) / assessor.speed, stride)
    static = _static_clearances(assessor, fan, side, steps, hold)
    ends = fan.vertices[side, steps] + hold[:, None] * fan.directions[side, steps]
    goal_xy = np.asarray(goal, dtype=np.float64)
    lengths = arc_km + hold + np.linalg.norm(goal_xy - ends, axis=1)
    bounds = []
    for k in range(len(side)):
        values = (near[k], full[k], static[k], lengths[k], near_k[k], full_k[k])
        bound = Candidate("escape", ends[k : k + 1], *(float(v) for v in values))
        bounds.append((assessor.escape_rank(bound), k))
    bounds.sort(key=lambda b: b[0], reverse=True)
    done: list[Candidate] = []
    for key, k in bounds:
        if len(done) >= MAX_TAILS or (done and assessor.escape_rank(done[0]) >= key):
            break
        move = fan.polyline(int(side[k]), int(steps[k]), float(hold[k]))
        path = finish(with_tail(assessor, move, current, goal_xy, assessor.margin))
        if path is None:
            continue
        done.append(assessor.assess("escape", path))
        done.sort(key=assessor.escape_rank, reverse=True)
    return done


#: The vertical escapes' altitude changes (m), each way from the altitude now.
VERTICAL_STEPS_M = (40.0, 80.0, 120.0)


def vertical(
    assessor: Assessor, current: FloatArray, limits: tuple[float, float], rate_m_s: float
) -> list[Candidate]:
    """The climbs and descents that keep the current track: from the flight's altitude now by each
    of :data:`VERTICAL_STEPS_M` up and down (clipped to ``limits``, m), at ``rate_m_s``, then held;
    smallest change first (the policy keeps the first of equals). None in a level 2-D flight."""
    profile = assessor.altitude
    if profile is None:
        return []
    now = float(profile.at(assessor.t))
    lo, hi = limits
    targets = {min(max(now + sign * step, lo), hi) for step in VERTICAL_STEPS_M for sign in (1.0, -1.0)}
    targets.discard(now)
    return [
        assessor.assess("escape", current, profile.then(assessor.t, target, rate_m_s))
        for target in sorted(targets, key=lambda a: (abs(a - now), a))
    ]


def escape_candidates(
    assessor: Assessor, scenario: Scenario, track: FlownTrack, position: FloatArray
) -> list[Candidate]:
    """Every escape worth comparing from ``position`` on ``track`` at the assessor's time: the turns
    (:func:`search`, on the escape radius or the vehicle's if larger, the turn back toward the goal
    rounded to the vehicle's radius) and, in a flight at an altitude that may leave it, the climbs
    and descents (:func:`vertical`)."""
    t, settings = assessor.t, scenario.simulation
    heading = track.heading(t)
    limit = scenario.min_turn_radius_km
    escape_radius = settings.escape_turn_radius_km
    radius = escape_radius if limit is None else max(limit, escape_radius)
    h0 = math.atan2(heading[1], heading[0])

    def finish(path: FloatArray) -> FloatArray | None:
        # The turn back toward the goal after the hold is a corner: round it to the vehicle's radius.
        return path if limit is None else fillet(path, limit * (1 + RADIUS_SLACK), h0)

    horizon_km = scenario.uav_speed * settings.horizon_s
    ahead = track.remainder(t)
    turns = search(assessor, position, heading, ahead, scenario.goal, radius, horizon_km, finish)
    limits = settings.escape_altitudes_m
    if limits is None or assessor.altitude is None:
        return turns
    return turns + vertical(assessor, ahead, limits, settings.escape_vertical_rate_m_s)


def _within_reach(assessor: Assessor, position: FloatArray) -> npt.NDArray[np.bool_]:
    """The predictions that some track from ``position`` could bring within the margin: the UAV is
    within its speed times the time elapsed of where it is now, so a region that stays farther
    (with each interval's travel of both as slack) keeps every track clear by more than the
    inflation, which is all the policy counts."""
    s = assessor.stacked
    reach = assessor.speed * (s.times - assessor.t)  # (K,)
    gap = np.linalg.norm(s.centres - position, axis=-1) - s.radii - reach  # (P, K)
    step = np.linalg.norm(np.diff(s.centres, axis=1), axis=-1).max(axis=1, initial=0.0)
    slack = step + assessor.speed * float(np.max(np.diff(s.times), initial=0.0))
    return gap.min(axis=1) < assessor.margin + slack


def _bounds(
    assessor: Assessor, fan: _Fan, side: FloatArray, steps: FloatArray, duration_s: FloatArray, stride: int
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``(near, full, near_sigmas, full_sigmas)`` of each manoeuvre over the intervals it lasts (later
    ones are the tail's: not counted, so this bounds the whole escape's from above), from the
    predictions within reach (the others keep the margin whatever the UAV does). Holds of one turn
    share a prefix: one pass per turn (its longest hold), then running minima."""
    near_ones = _within_reach(assessor, fan.position)
    if not near_ones.any():
        inf = np.full(len(side), math.inf)
        return inf, inf, inf, inf
    # Every stride-th prediction sample: the bound only orders the search (the escapes it completes
    # are assessed exactly), and a manoeuvre turns by 10 degrees at most in 3 s.
    s = assessor.stacked
    k = np.r_[np.arange(0, len(s.times) - 1, stride), len(s.times) - 1]
    coarse = s.at_samples(k)
    bound = Assessor(
        assessor.world,
        assessor.bounds,
        coarse,
        assessor.t,
        assessor.speed,
        assessor.margin,
        assessor.altitude,
    )
    times = coarse.times
    turns, which = np.unique(np.column_stack([side, steps]), axis=0, return_inverse=True)
    flown = (times - assessor.t) * assessor.speed
    positions = fan.positions(turns[:, 0], turns[:, 1], flown)
    sep, kept = bound.intervals(positions, near_ones, bound.altitudes(len(turns)))  # (T, K - 1)
    soon = times[1:] <= assessor.t + INFLATION_HORIZON_S
    # The intervals each manoeuvre lasts: those ending by its end (a tiny allowance for rounding).
    last = np.searchsorted(times[1:], assessor.t + duration_s + 1e-9, side="right") - 1
    rows, ok, at = which.ravel(), last >= 0, np.maximum(last, 0)
    out = []
    for values in (sep, kept):
        full = np.minimum.accumulate(values, axis=1)
        near = np.minimum.accumulate(np.where(soon[None], values, math.inf), axis=1)
        out += [np.where(ok, near[rows, at], math.inf), np.where(ok, full[rows, at], math.inf)]
    return out[0], out[1], out[2], out[3]


def _manoeuvres(half_steps: int, horizon_km: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(side, steps, hold_km)`` of every manoeuvre: the straight one, then each turn both ways,
    each with every hold."""
    turns = [(0, 0)] + [(d, k) for k in range(1, half_steps + 1) for d in (0, 1)]
    rows = [(d, k, share * horizon_km) for d, k in turns for share in HOLD_SHARES]
    side, steps, hold = (np.array(c) for c in zip(*rows, strict=True))
    return side.astype(np.int64), steps.astype(np.int64), hold.astype(np.float64)


def _static_clearances(
    assessor: Assessor, fan: _Fan, side: FloatArray, steps: FloatArray, hold: FloatArray
) -> FloatArray:
    """Each manoeuvre's exact static clearance (outside the map: how far out, negative), from two
    queries: each direction's half circle (an arc's clearance is its prefix's minimum) and every
    hold segment at once."""
    world = assessor.world
    arcs = []
    for d in (0, 1):
        segments = np.asarray(world.segment_clearances(np.ascontiguousarray(fan.vertices[d])))
        arcs.append(np.concatenate([[math.inf], np.minimum.accumulate(segments)]))
    arc = np.stack(arcs)[side, steps]
    starts = fan.vertices[side, steps]
    ends = starts + hold[:, None] * fan.directions[side, steps]
    # One polyline start, end, start, end, ...: its even segments are the holds.
    zigzag = np.ascontiguousarray(np.stack([starts, ends], axis=1).reshape(-1, 2))
    holds = np.asarray(world.segment_clearances(zigzag))[0::2]
    static = np.minimum(arc, holds)
    xmin, xmax, ymin, ymax = assessor.bounds
    edge = np.minimum.reduce([ends[:, 0] - xmin, xmax - ends[:, 0], ends[:, 1] - ymin, ymax - ends[:, 1]])
    for d in (0, 1):  # the arcs' vertices too (the map is convex: vertices decide)
        v = fan.vertices[d]
        inside = np.minimum.reduce([v[:, 0] - xmin, xmax - v[:, 0], v[:, 1] - ymin, ymax - v[:, 1]])
        edge = np.where(side == d, np.minimum(edge, np.minimum.accumulate(inside)[steps]), edge)
    return np.where(edge < 0.0, np.minimum(static, edge), static)
