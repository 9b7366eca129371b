"""An independent numpy implementation of the cost terms, for comparison with the Rust core.

Exposure is integrated numerically (dense midpoint rule) rather than in closed form, violation uses
its own point-to-segment distance, so agreement checks the core's formulas, not a copy of them.
"""

from __future__ import annotations

import itertools

import numpy as np


def seg_point_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> float:
    ab = b - a
    den = float(ab @ ab)
    t = 0.0 if den == 0 else float(np.clip((p - a) @ ab / den, 0.0, 1.0))
    return float(np.linalg.norm(a + t * ab - p))


def terms(
    points: np.ndarray,
    circles: list[tuple[float, float, float]],
    margin: float,
    band: float,
    samples: int = 20000,
) -> dict[str, float]:
    pts = np.asarray(points, dtype=float)
    seg = np.diff(pts, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    headings = np.arctan2(seg[:, 1], seg[:, 0])
    turn = np.abs((np.diff(headings) + np.pi) % (2 * np.pi) - np.pi).sum()
    exposure = 0.0
    violation = 0.0
    s = (np.arange(samples) + 0.5) / samples
    for a, b, length in zip(pts[:-1], pts[1:], lengths, strict=True):
        q = a + np.outer(s, b - a)
        for cx, cy, r in circles:
            e = np.hypot(q[:, 0] - cx, q[:, 1] - cy) - (r + margin)
            w = np.where(e >= band, 0.0, np.where(e <= 0, 1.0, (1 - e / band) ** 2))
            exposure += w.mean() * length
            violation += max(0.0, margin - (seg_point_distance(a, b, np.array([cx, cy])) - r))
    return {"length": float(lengths.sum()), "turn": float(turn), "exposure": exposure, "violation": violation}


def path_clearance(threats: list, points: np.ndarray) -> float:
    """Smallest signed clearance of a polyline from circular threats, by this module's own
    point-to-segment distance (no call into the core)."""
    best = np.inf
    for a, b in itertools.pairwise(points):
        for t in threats:
            best = min(best, seg_point_distance(a, b, np.array([t.x, t.y])) - t.r)
    return float(best)
