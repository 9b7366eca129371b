"""Polylines (K, 2) in km: lengths along them."""

from __future__ import annotations

from collections.abc import Sequence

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
    return douglas_peucker_levels(points, [tolerance])[0]


def douglas_peucker_levels(points: FloatArray, tolerances: Sequence[float]) -> list[list[int]]:
    """:func:`douglas_peucker` at each of ``tolerances``, from one pass: the recursion splits every
    segment at its farthest vertex whatever the tolerance and stops where that vertex is within it,
    so a vertex is kept at a tolerance exactly when it and every split above it are farther. The
    pass runs to the smallest tolerance; the same distances decide the others."""
    n = len(points)
    if n == 0:
        return [[] for _ in tolerances]
    finest = min(tolerances)
    # For each split vertex, the smallest distance along its chain of splits (itself included).
    reach: dict[int, float] = {}
    stack: list[tuple[int, int, float]] = [(0, n - 1, np.inf)]
    while stack:
        i, j, above = stack.pop()
        if j <= i + 1:
            continue
        a, b = points[i], points[j]
        ab = b - a
        den = float(ab @ ab)
        rel = points[i + 1 : j] - a
        t = np.clip(rel @ ab / den, 0, 1) if den > 0 else np.zeros(len(rel))
        d = np.linalg.norm(rel - np.outer(t, ab), axis=1)
        k = int(np.argmax(d))
        if d[k] > finest:
            chain = min(above, float(d[k]))
            reach[i + 1 + k] = chain
            stack += [(i, i + 1 + k, chain), (i + 1 + k, j, chain)]
    ends = {0, n - 1}
    return [sorted(ends | {v for v, r in reach.items() if r > tol}) for tol in tolerances]
