"""B-spline reference track: the control points, as the control polygon of a clamped cubic B-spline,
sampled densely; the sampled track is checked exactly and repaired where smoothing cut a corner into a
threat (paper: "track control points are fitted to a curve with B-spline curve fit").

The track returned is the dense polyline of samples (what the UAV is told to fly), so the exact
clearance check of that polyline is the check of the track itself.
"""

from __future__ import annotations

import math
import time

import numpy as np
import numpy.typing as npt

from . import _core
from .polyline import arc_lengths, polyline_length

FloatArray = npt.NDArray[np.float64]


def bspline_track(
    control: npt.ArrayLike, spacing_km: float = 0.2, multiplicity: npt.ArrayLike | None = None
) -> FloatArray:
    """Samples, about ``spacing_km`` apart, of the clamped cubic B-spline with control polygon
    ``control`` (K, 2); vertex ``i`` repeated ``multiplicity[i]`` times pulls the curve toward it
    (three times: through it). Starts and ends at the first and last control points."""
    pts = np.asarray(control, dtype=np.float64)
    if multiplicity is not None:
        pts = np.repeat(pts, np.asarray(multiplicity, dtype=int), axis=0)
    n = len(pts)
    if n < 4:
        return pts.copy()
    k = 3
    inner = np.arange(1, n - k) / (n - k)
    knots = np.concatenate([np.zeros(k + 1), inner, np.ones(k + 1)])
    count = max(math.ceil(polyline_length(pts) / spacing_km) + 1, 2 * n)
    out = de_boor(knots, pts, k, np.linspace(0.0, 1.0, count))
    out[0], out[-1] = pts[0], pts[-1]
    # The curve lies in the control polygon's hull; clipping to its box only removes rounding that
    # would put a sample a hair outside a map edge the polygon touches.
    np.maximum(out, pts.min(axis=0), out=out)
    return np.minimum(out, pts.max(axis=0), out=out)


def de_boor(knots: FloatArray, control: FloatArray, k: int, u: FloatArray) -> FloatArray:
    """The B-spline of degree ``k`` with ``knots`` (clamped, non-decreasing, ``len(control) + k + 1``
    of them) and ``control`` points (n, 2), at the parameters ``u`` in [knots[k], knots[n]]: de
    Boor's algorithm, vectorised over ``u`` (what scipy's ``BSpline`` computes, without importing
    scipy, which takes 0.3 s: a first plan under a deadline would pay it)."""
    n = len(control)
    span = np.clip(np.searchsorted(knots, u, side="right") - 1, k, n - 1)
    d = control[span[:, None] - k + np.arange(k + 1)[None, :]].copy()  # (m, k + 1, 2)
    for r in range(1, k + 1):
        for j in range(k, r - 1, -1):
            i = span - k + j
            left, right = knots[i], knots[i + k + 1 - r]
            alpha = ((u - left) / (right - left))[:, None]
            d[:, j] = (1.0 - alpha) * d[:, j - 1] + alpha * d[:, j]
    return d[:, k]


def smooth_checked(
    world: _core.World,
    control: npt.ArrayLike,
    start_time: float,
    speed: float,
    margin: float,
    spacing_km: float = 0.2,
    rounds: int = 3,
    deadline: float | None = None,
    control_clearance: float | None = None,
) -> tuple[FloatArray, str, float]:
    """The smoothed track, how it was obtained, and its exact clearance (static threats and,
    time-indexed, moving obstacles). ``"bspline"``; ``"bspline+repair"`` after pulling the curve toward
    the control points nearest to where it lost clearance (up to ``rounds`` times); or ``"polyline"``
    (the control polygon itself) when repair does not restore the clearance the polygon has.

    ``deadline`` (a ``time.perf_counter()`` instant): past it, smoothing stops and the control polygon
    is returned as ``"polyline (deadline)"`` with ``control_clearance``, its clearance as the core
    computed it exactly (checked here when not given), so a late smoothing never delays a re-plan and
    never reports an unchecked track."""
    pts = np.asarray(control, dtype=np.float64)
    multiplicity = np.ones(len(pts), dtype=int)

    def check(track: FloatArray) -> tuple[float, npt.NDArray[np.intp]] | None:
        budget = None if deadline is None else max(0.0, (deadline - time.perf_counter()) * 1e3)
        return world.check_track(np.ascontiguousarray(track), start_time, speed, margin, budget)

    def polygon(how: str) -> tuple[FloatArray, str, float]:
        clearance = control_clearance
        if clearance is None:
            done = world.check_track(np.ascontiguousarray(pts), start_time, speed, margin, None)
            clearance = done[0] if done is not None else -math.inf
        return pts.copy(), how, float(clearance)

    polyline_clearance: float | None = control_clearance
    for attempt in range(rounds + 1):
        track = bspline_track(pts, spacing_km, multiplicity)
        done = check(track)
        if done is None:
            return polygon("polyline (deadline)")
        clearance, violating = done
        if clearance >= margin:
            return track, "bspline" if attempt == 0 else "bspline+repair", float(clearance)
        if polyline_clearance is None:
            polyline_clearance = polygon("polyline")[2]
        if polyline_clearance < margin:
            # The polygon itself is not clear (an infeasible plan): smoothing cannot be blamed.
            return track, "bspline", float(clearance)
        # Map the violating samples back to the control points that shape them (by arc fraction).
        arc, track_arc = arc_lengths(pts), arc_lengths(track)
        for i in violating:
            fraction = track_arc[i] / max(track_arc[-1], 1e-12)
            j = int(np.argmin(np.abs(arc / max(arc[-1], 1e-12) - fraction)))
            for jj in (j - 1, j, j + 1):
                if 0 < jj < len(pts) - 1:
                    multiplicity[jj] = min(multiplicity[jj] + 1, 3)
    return pts.copy(), "polyline", float(polyline_clearance)
