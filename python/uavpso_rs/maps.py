"""Seeded random maps for tests and benchmarks: overlapping circular threats that block the straight
line, always with a route (checked with the exact reference planner), in four families:

- ``standard``: 6-20 circles of radius 4-14 km on 100 x 100 km, start and goal near opposite edges;
- ``dense``: 20-40 circles of radius 3-10 km;
- ``narrow``: the standard family plus pairs of circles across the straight line with gaps of
  0.6-2 km between them;
- ``double_back``: the start inside a C of small circles that opens away from the goal, so every
  route first flies away from the goal, plus 4-10 random circles.

The same ``(seed, family)`` gives the same map (numpy's PCG64 ``Generator``).

``scattered(count, seed)`` is the scale family: ``count`` equal discs covering 10% of the map at
random, corner to corner (generated in the Rust core, so ``cargo bench`` plans the same maps).
"""

from __future__ import annotations

import math

import numpy as np

from . import _core
from .reference import shortest_path
from .scenario import CircleThreat, Scenario

FAMILIES = ("standard", "dense", "narrow", "double_back")


def _blocks_line(threats: list[CircleThreat], a: tuple[float, float], b: tuple[float, float]) -> bool:
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    den = dx * dx + dy * dy
    for t in threats:
        u = max(0.0, min(1.0, ((t.x - ax) * dx + (t.y - ay) * dy) / den))
        if math.hypot(ax + u * dx - t.x, ay + u * dy - t.y) < t.r:
            return True
    return False


def _clear_of(threats: list[CircleThreat], p: tuple[float, float], gap: float) -> bool:
    return all(math.hypot(p[0] - t.x, p[1] - t.y) > t.r + gap for t in threats)


def _candidate(rng: np.random.Generator, family: str) -> tuple[list[CircleThreat], tuple, tuple]:
    def circles(count: int, rmin: float, rmax: float) -> list[CircleThreat]:
        xy = rng.uniform(12.0, 88.0, size=(count, 2))
        r = rng.uniform(rmin, rmax, size=count)
        return [CircleThreat(float(x), float(y), float(rr)) for (x, y), rr in zip(xy, r, strict=True)]

    start = (float(rng.uniform(2.0, 8.0)), float(rng.uniform(10.0, 90.0)))
    goal = (float(rng.uniform(92.0, 98.0)), float(rng.uniform(10.0, 90.0)))
    if family == "standard":
        return circles(int(rng.integers(6, 21)), 4.0, 14.0), start, goal
    if family == "dense":
        return circles(int(rng.integers(20, 41)), 3.0, 10.0), start, goal
    if family == "narrow":
        threats = circles(int(rng.integers(6, 15)), 4.0, 12.0)
        for _ in range(int(rng.integers(1, 4))):
            u = rng.uniform(0.25, 0.75)
            cx, cy = start[0] + u * (goal[0] - start[0]), start[1] + u * (goal[1] - start[1])
            heading = math.atan2(goal[1] - start[1], goal[0] - start[0]) + math.pi / 2
            r1, r2, gap = rng.uniform(5.0, 10.0), rng.uniform(5.0, 10.0), rng.uniform(0.6, 2.0)
            # The pair straddles the line: the gap sits at a random offset across it.
            shift = rng.uniform(-4.0, 4.0)
            c1 = (
                cx + (shift + gap / 2 + r1) * math.cos(heading),
                cy + (shift + gap / 2 + r1) * math.sin(heading),
            )
            c2 = (
                cx + (shift - gap / 2 - r2) * math.cos(heading),
                cy + (shift - gap / 2 - r2) * math.sin(heading),
            )
            threats += [CircleThreat(*c1, r1), CircleThreat(*c2, r2)]
        return threats, start, goal
    if family == "double_back":
        sx, sy = float(rng.uniform(40.0, 50.0)), float(rng.uniform(35.0, 65.0))
        half, r = 14.0, 3.5
        cup = [CircleThreat(sx + 10.0, sy + y, r) for y in np.arange(-half, half + 0.1, 5.0)]
        for x in np.arange(sx - 12.0, sx + 10.0, 5.0):
            cup += [CircleThreat(float(x), sy + half, r), CircleThreat(float(x), sy - half, r)]
        others = [
            c
            for c in circles(int(rng.integers(4, 11)), 3.0, 8.0)
            if math.hypot(c.x - sx, c.y - sy) > c.r + 20
        ]
        return cup + others, (sx, sy), goal
    raise ValueError(f"family = {family!r}: must be one of {', '.join(FAMILIES)}")


def random_map(seed: int, family: str = "standard") -> Scenario:
    """A feasible random map of ``family`` (see the module docstring); the straight line is blocked."""
    rng = np.random.default_rng([seed, FAMILIES.index(family) if family in FAMILIES else 99])
    for _ in range(1000):
        threats, start, goal = _candidate(rng, family)
        if not (_clear_of(threats, start, 1.5) and _clear_of(threats, goal, 1.5)):
            continue
        if not _blocks_line(threats, start, goal):
            continue
        sc = Scenario(start=start, goal=goal, threats=threats, name=f"{family}-{seed}")
        length, path = shortest_path(sc)
        if math.isfinite(length) and sc.world.bounds_margin(path) >= 0.0:
            return sc
    raise RuntimeError(f"no feasible {family} map found for seed {seed}")  # pragma: no cover


def scattered(count: int, seed: int = 0, coverage: float = 0.1) -> Scenario:
    """``count`` equal discs at random on 100 x 100 km covering about ``coverage`` of it, from (0, 0)
    to (100, 100); none within 2 km of either corner. Not checked for a route (dense coverages may
    have none)."""
    rows = _core.scattered_threats(count, coverage, seed)
    threats = [CircleThreat(float(x), float(y), float(r)) for x, y, r in rows]
    return Scenario(start=(0.0, 0.0), goal=(100.0, 100.0), threats=threats, name=f"scattered-{count}-{seed}")
