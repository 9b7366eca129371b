"""The Python fillet and curvature radii the core's (``rust/fillet.rs``) replaced, and thinning one
tolerance at a time: second implementations the tests hold the shipped ones to, bit for bit."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from uavpso_rs.flyable import ARC_STEP_RAD, MAX_CURVE_TURN_RAD, SPACING_KM, STRAIGHT_RAD

#: The core's limit on a merge's reach (``rust/fillet.rs``): the shipped Python had none, and ran
#: off to where nearly parallel legs meet.
MERGE_REACH = 10.0

FloatArray = npt.NDArray[np.float64]


def _distinct(points: npt.ArrayLike) -> FloatArray:
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(p) < 2:
        return p.copy()
    keep = np.r_[True, np.any(np.diff(p, axis=0) != 0, axis=1)]
    return p[keep]


def _unit(v: FloatArray) -> FloatArray:
    return v / np.linalg.norm(v)


def _arc(centre: FloatArray, radius: float, a0: float, sweep: float) -> FloatArray:
    """Points on the circle from angle ``a0`` through ``sweep`` (signed), ends included."""
    steps = max(1, math.ceil(abs(sweep) / ARC_STEP_RAD))
    a = a0 + sweep * np.linspace(0.0, 1.0, steps + 1)
    return centre + radius * np.column_stack([np.cos(a), np.sin(a)])


def _line(a: FloatArray, b: FloatArray) -> FloatArray:
    """``a`` to ``b`` in steps of at most :data:`SPACING_KM`, ``b`` excluded."""
    n = max(1, math.ceil(float(np.linalg.norm(b - a)) / SPACING_KM))
    return a + (b - a) * (np.arange(n) / n)[:, None]


def _turn(u: FloatArray, v: FloatArray) -> float:
    """Signed angle from direction ``u`` to ``v`` (counter-clockwise positive)."""
    return math.atan2(u[0] * v[1] - u[1] * v[0], float(u @ v))


@dataclass(frozen=True)
class _Entry:
    """How the track leaves the start: the turning arc's samples (start included) and the point where
    the straight leg toward ``aim`` begins."""

    arc: FloatArray
    leave: FloatArray


def _entry(start: FloatArray, heading: float, aim: FloatArray, radius: float) -> _Entry | None:
    """The shorter turn of ``radius`` from ``start`` on ``heading`` after which a straight line reaches
    ``aim`` tangentially (None when ``aim`` lies inside both turning circles)."""
    h = np.array([math.cos(heading), math.sin(heading)])
    best: tuple[float, _Entry] | None = None
    for side in (1.0, -1.0):  # left, right
        n = side * np.array([-h[1], h[0]])
        c = start + radius * n
        d = aim - c
        dist = float(np.linalg.norm(d))
        if dist < radius * (1 + 1e-12):
            continue
        # Tangent point T on the circle with (aim - T) tangent, in the direction of travel.
        base = math.atan2(d[1], d[0])
        half = math.acos(radius / dist)
        t_angle = base - side * half
        a0 = math.atan2(start[1] - c[1], start[0] - c[0])
        sweep = (t_angle - a0) * side % (2 * math.pi) * side
        arc = _arc(c, radius, a0, sweep)
        length = abs(sweep) * radius + math.sqrt(dist * dist - radius * radius)
        if best is None or length < best[0]:
            best = (length, _Entry(arc, arc[-1]))
    return None if best is None else best[1]


def fillet(polyline: npt.ArrayLike, radius: float, start_heading: float | None = None) -> FloatArray | None:
    """``polyline`` (K, 2) with every corner replaced by an arc of ``radius`` tangent to both legs,
    sampled every :data:`ARC_STEP_RAD` (straight legs every :data:`SPACING_KM`); with ``start_heading``
    (rad, counter-clockwise from +x) it leaves the start on that heading. Where two arcs would
    overlap, corners are merged or dropped; None when nothing is left to fly (the goal is inside
    both turning circles of the start)."""
    w = [np.asarray(p, dtype=np.float64) for p in _distinct(polyline)]
    if len(w) < 2:
        return None
    r = float(radius)
    for _ in range(4 * len(w) + 8):
        if len(w) < 2:
            return None  # merged down to one point (the shipped Python raised here; the core returns None)
        entry = None
        if start_heading is not None:
            entry = _entry(w[0], start_heading, w[1], r)
            if entry is None:
                if len(w) <= 2:
                    return None
                del w[1]
                continue
        first = entry.leave if entry is not None else w[0]
        pts = [first, *w[1:]]
        dirs = [_unit(b - a) if np.linalg.norm(b - a) > 0 else None for a, b in itertools.pairwise(pts)]
        if any(d is None for d in dirs):
            del w[1]
            continue
        turns = [_turn(dirs[i - 1], dirs[i]) for i in range(1, len(dirs))]
        tangent = (
            [0.0] + [r * math.tan(abs(t) / 2) if abs(t) < math.pi - 1e-9 else math.inf for t in turns] + [0.0]
        )
        legs = [float(np.linalg.norm(b - a)) for a, b in itertools.pairwise(pts)]
        excess = [tangent[j] + tangent[j + 1] - legs[j] for j in range(len(legs))]
        j = int(np.argmax(excess))
        if excess[j] <= 1e-12:
            return _filleted(pts, dirs, turns, tangent, r, entry)
        _merge(w, j, turns)
    return None


def _merge(w: list[FloatArray], leg: int, turns: list[float]) -> None:
    """Makes room on leg ``leg`` (from vertex ``leg`` to ``leg + 1``): two corners turning the same way
    become one where their outer legs meet; otherwise the smaller corner goes."""
    i, k = leg, leg + 1  # vertex indices in w; corner of vertex v is turns[v - 1]
    inner_i, inner_k = 0 < i < len(w) - 1, 0 < k < len(w) - 1
    if inner_i and inner_k and turns[i - 1] * turns[k - 1] > 0 and i >= 1 and k + 1 < len(w):
        p, d1 = w[i - 1], w[i] - w[i - 1]
        q, d2 = w[k + 1], w[k] - w[k + 1]
        den = d1[0] * d2[1] - d1[1] * d2[0]
        if abs(den) > 1e-15:
            s = ((q - p)[0] * d2[1] - (q - p)[1] * d2[0]) / den
            t = ((q - p)[0] * d1[1] - (q - p)[1] * d1[0]) / den
            if 0 < s <= MERGE_REACH and 0 < t <= MERGE_REACH:  # the shipped Python had no reach
                w[i : k + 1] = [p + s * d1]
                return
    if inner_i and inner_k:
        del w[i if abs(turns[i - 1]) <= abs(turns[k - 1]) else k]
    elif inner_k:
        del w[k]
    elif inner_i:
        del w[i]
    else:  # a single leg from start to goal with an entry turn that does not fit: nothing to drop
        del w[1:-1]


def _filleted(
    pts: list[FloatArray],
    dirs: list[FloatArray],
    turns: list[float],
    tangent: list[float],
    r: float,
    entry: _Entry | None,
) -> FloatArray:
    out: list[FloatArray] = [entry.arc[:-1]] if entry is not None else []
    cursor = pts[0]
    for v in range(1, len(pts) - 1):
        into, turn = dirs[v - 1], turns[v - 1]
        begin = pts[v] - tangent[v] * into
        out.append(_line(cursor, begin))
        if abs(turn) > 1e-12:
            side = 1.0 if turn > 0 else -1.0
            normal = side * np.array([-into[1], into[0]])
            centre = begin + r * normal
            a0 = math.atan2(begin[1] - centre[1], begin[0] - centre[0])
            out.append(_arc(centre, r, a0, turn)[:-1])
        cursor = pts[v] + tangent[v] * dirs[v]
    out.append(_line(cursor, pts[-1]))
    out.append(pts[-1][None, :])
    return _distinct(np.vstack(out))


def curvature_radii(path: npt.ArrayLike) -> FloatArray:
    """Radius (km) the vehicle needs at every vertex where ``path`` (K, 2) turns. Repeated points are
    dropped and points on a straight stretch (turning by less than :data:`STRAIGHT_RAD`, such as a
    position sampled on a leg) skipped, so sampling a track more densely does not change what it
    measures. A vertex turning by more than :data:`MAX_CURVE_TURN_RAD` is a corner: radius 0, however
    long its legs (their circumradius grows with them and would pass a right angle as a gentle turn).
    Any other has the circumradius of itself and the turning vertices before and after it, which is
    exact on any sampling of a circle that turns by at most that much per vertex. Empty when the path
    is straight."""
    p = _distinct(path)
    if len(p) < 3:
        return np.empty(0)
    turn = _vertex_turns(p)
    p = p[np.r_[True, turn > STRAIGHT_RAD, True]]
    if len(p) < 3:
        return np.empty(0)
    a, b, c = p[:-2], p[1:-1], p[2:]
    ab, bc, ca = (np.linalg.norm(u, axis=1) for u in (b - a, c - b, a - c))
    cross = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        r = ab * bc * ca / (2.0 * cross)
    r = np.where(cross > 0, r, np.inf)
    return np.where(_vertex_turns(p) > MAX_CURVE_TURN_RAD, 0.0, r)


def _vertex_turns(p: FloatArray) -> FloatArray:
    """Unsigned heading change (rad) at every interior vertex of ``p`` (K >= 3, no repeated points)."""
    d = np.diff(p, axis=0)
    return np.abs(np.arctan2(d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0], np.sum(d[:-1] * d[1:], axis=1)))


def douglas_peucker(points: FloatArray, tolerance: float) -> list[int]:
    """Indices of the vertices Douglas-Peucker keeps at ``tolerance``, one run per tolerance (the
    shipped version before one pass served every tolerance)."""
    keep = {0, len(points) - 1}
    stack = [(0, len(points) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = points[i], points[j]
        ab = b - a
        den = float(ab @ ab)
        rel = points[i + 1 : j] - a
        t = np.clip(rel @ ab / den, 0, 1) if den > 0 else np.zeros(len(rel))
        d = np.linalg.norm(rel - np.outer(t, ab), axis=1)
        k = int(np.argmax(d))
        if d[k] > tolerance:
            keep.add(i + 1 + k)
            stack += [(i, i + 1 + k), (i + 1 + k, j)]
    return sorted(keep)
