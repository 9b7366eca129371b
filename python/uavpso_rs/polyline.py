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
