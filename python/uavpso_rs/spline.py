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
from .polyline import arc_lengths

FloatArray = npt.NDArray[np.float64]


def bspline_track(
    control: npt.ArrayLike, spacing_km: float = 0.2, multiplicity: npt.ArrayLike | None = None
) -> FloatArray:
    """Samples, about ``spacing_km`` apart (at least two per control point), of the clamped cubic
    B-spline with control polygon ``control`` (K, 2); vertex ``i`` repeated ``multiplicity[i]`` times
    pulls the curve toward it (three times: through it). Starts and ends at the first and last
    control points and stays in their bounding box (the core's de Boor evaluation,
    ``rust/bspline.rs``)."""
    pts = np.ascontiguousarray(control, dtype=np.float64)
    repeats = None if multiplicity is None else [int(m) for m in np.asarray(multiplicity).ravel()]
    return _core.bspline_track(pts, float(spacing_km), repeats)


def smooth_checked(
    problem: _core.Problem,
    control: npt.ArrayLike,
    spacing_km: float = 0.2,
    rounds: int = 3,
    deadline: float | None = None,
    control_clearance: float | None = None,
) -> tuple[FloatArray, str, float]:
    """The smoothed track, how it was obtained, and its exact clearance (static threats and,
    time-indexed from the problem's start time at its speed, moving obstacles) against the
    problem's margin. ``"bspline"``; ``"bspline+repair"`` after pulling the curve toward
    the control points nearest to where it lost clearance (up to ``rounds`` times); or ``"polyline"``
    (the control polygon itself) when repair does not restore the clearance the polygon has.

    ``deadline`` (a ``time.perf_counter()`` instant): past it, smoothing stops and the control polygon
    is returned as ``"polyline (deadline)"`` with ``control_clearance``, its clearance as the core
    computed it exactly (checked here when not given), so a late smoothing never delays a re-plan and
    never reports an unchecked track."""
    pts = np.asarray(control, dtype=np.float64)
    margin = problem.safety_margin
    multiplicity = np.ones(len(pts), dtype=int)

    def check(track: FloatArray) -> tuple[float, npt.NDArray[np.intp]] | None:
        budget = None if deadline is None else max(0.0, (deadline - time.perf_counter()) * 1e3)
        return problem.check_track(np.ascontiguousarray(track), budget)

    def polygon(how: str) -> tuple[FloatArray, str, float]:
        clearance = control_clearance
        if clearance is None:
            done = problem.check_track(np.ascontiguousarray(pts), None)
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
