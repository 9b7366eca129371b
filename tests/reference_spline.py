"""The Python B-spline sampling the core's (``rust/bspline.rs``) replaced: the second implementation
the tests hold the shipped one to, bit for bit (and, itself, to scipy's ``BSpline``)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from uavpso_rs.polyline import polyline_length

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
