"""Polylines (K, 2) in km: lengths along them."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


def arc_lengths(points: npt.ArrayLike) -> FloatArray:
    """Distance along the polyline ``points`` (K, 2) from its first vertex to each vertex, km."""
    steps = np.diff(np.asarray(points, dtype=np.float64), axis=0)
    return np.concatenate([[0.0], np.cumsum(np.hypot(steps[:, 0], steps[:, 1]))])


def polyline_length(points: npt.ArrayLike) -> float:
    """Length of the polyline ``points`` (K, 2), km."""
    return float(arc_lengths(points)[-1])


def douglas_peucker(points: FloatArray, tolerance: float) -> list[int]:
    """Indices of the vertices Douglas-Peucker keeps at ``tolerance`` (first and last always)."""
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
