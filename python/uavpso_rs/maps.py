"""Seeded random maps for tests and benchmarks: overlapping circular threats that block the straight
line, always with a route (checked with the exact reference planner), in four families:

- ``standard``: 6-20 circles of radius 4-14 km on 100 x 100 km, start and goal near opposite edges;
- ``dense``: 20-40 circles of radius 3-10 km;
- ``narrow``: the standard family plus pairs of circles across the straight line with gaps of
  0.6-2 km between them;
- ``double_back``: the start inside a C of small circles that opens away from the goal, so every
  route first flies away from the goal, plus 4-10 random circles;
- ``polygons``: 6-16 polygonal zones (no-fly zones) of 4-14 km: random convex, star-shaped,
  U-shaped and bar-shaped, at random orientations, overlapping freely;
- ``thin_ellipses``: 6-16 ellipses of aspect 4-10 (the shapes terrain pre-treatment produces along
  ridges), semi-major axes 6-16 km;
- ``maze``: 40-160 circles of radius 1.5-3 km in 3-8 walls across the map, each wall with one gap
  of 0.8-2 km at a random place.

The same ``(seed, family)`` gives the same map (numpy's PCG64 ``Generator``).

``scattered(count, seed)`` is the scale family: ``count`` equal discs covering 10% of the map at
random, corner to corner (generated in the Rust core, so ``cargo bench`` plans the same maps).
"""

from __future__ import annotations

import math

import numpy as np

from . import _core
from .reference import shortest_path
from .scenario import CircleThreat, EllipseThreat, PolygonThreat, Scenario, Threat

FAMILIES = ("standard", "dense", "narrow", "double_back", "polygons", "thin_ellipses", "maze")


def _rotate(points: np.ndarray, angle: float, centre: np.ndarray) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return centre + points @ np.array([[c, s], [-s, c]])


def _zone(rng: np.random.Generator) -> PolygonThreat:
    """One random polygonal zone: convex, star-shaped, U-shaped or a bar, 4-14 km across."""
    size = rng.uniform(4.0, 14.0)
    centre = rng.uniform(12.0, 88.0, size=2)
    angle = rng.uniform(0.0, math.pi)
    kind = rng.integers(0, 4)
    if kind == 0:  # convex: points on an ellipse-ish ring at sorted angles
        th = np.sort(rng.uniform(0.0, 2 * math.pi, int(rng.integers(4, 9))))
        pts = np.column_stack([np.cos(th), np.sin(th) * rng.uniform(0.4, 1.0)]) * size / 2
    elif kind == 1:  # star: alternating radii
        k = int(rng.integers(4, 8))
        th = np.arange(2 * k) * math.pi / k
        r = np.where(np.arange(2 * k) % 2 == 0, 1.0, rng.uniform(0.3, 0.6)) * size / 2
        pts = np.column_stack([r * np.cos(th), r * np.sin(th)])
    elif kind == 2:  # U: a slot of width w cut into a square from one side
        h, w = size / 2, rng.uniform(0.25, 0.5) * size / 2
        floor = rng.uniform(-0.6, 0.2) * h
        pts = np.array([[-h, -h], [h, -h], [h, h], [w, h], [w, floor], [-w, floor], [-w, h], [-h, h]])
    else:  # bar
        pts = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]) * [
            size / 2,
            rng.uniform(0.4, 1.5),
        ]
    return PolygonThreat(tuple(map(tuple, _rotate(pts, angle, centre))))


def _clearances(threats: list[Threat], points: list[tuple[float, float]]) -> np.ndarray:
    """Exact clearance of each segment of ``points`` from the threats (a point as a zero segment)."""
    world = _core.World((-1e3, 1e3, -1e3, 1e3), np.zeros((0, 6)), [])
    if threats:
        world = Scenario((-999.0, -999.0), (999.0, 999.0), threats, (-1e3, 1e3, -1e3, 1e3)).world
    return world.segment_clearances(np.ascontiguousarray(points, dtype=np.float64))


def _blocks_line(threats: list[Threat], a: tuple[float, float], b: tuple[float, float]) -> bool:
    return bool(_clearances(threats, [a, b])[0] < 0.0)


def _clear_of(threats: list[Threat], p: tuple[float, float], gap: float) -> bool:
    return bool(_clearances(threats, [p, p])[0] > gap)


def _candidate(rng: np.random.Generator, family: str) -> tuple[list[Threat], tuple, tuple]:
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
    if family == "polygons":
        return [_zone(rng) for _ in range(int(rng.integers(6, 17)))], start, goal
    if family == "thin_ellipses":
        threats: list[Threat] = []
        for _ in range(int(rng.integers(6, 17))):
            a = rng.uniform(6.0, 16.0)
            x, y = rng.uniform(12.0, 88.0, size=2)
            threats.append(
                EllipseThreat(float(x), float(y), a, a / rng.uniform(4.0, 10.0), rng.uniform(0, math.pi))
            )
        return threats, start, goal
    if family == "maze":
        walls: list[Threat] = []
        count = int(rng.integers(3, 9))
        for k in range(count):
            x = 15.0 + 70.0 * (k + rng.uniform(0.2, 0.8)) / count
            r = rng.uniform(1.5, 3.0)
            gap = rng.uniform(0.8, 2.0)
            y_gap = rng.uniform(15.0, 85.0)
            # Overlapping discs from each map edge to the gap, the gap's edges exactly gap apart.
            for sign, y0 in ((-1.0, y_gap - gap / 2 - r), (1.0, y_gap + gap / 2 + r)):
                y = y0
                while -r < y < 100.0 + r:
                    walls.append(CircleThreat(float(x), float(y), float(r)))
                    y += sign * 1.5 * r
        if not 40 <= len(walls) <= 160:
            return [], start, goal  # out of the family's range: draw again
        return walls, start, goal
    raise ValueError(f"family = {family!r}: must be one of {', '.join(FAMILIES)}")


def random_map(seed: int, family: str = "standard") -> Scenario:
    """A feasible random map of ``family`` (see the module docstring); the straight line is blocked."""
    rng = np.random.default_rng([seed, FAMILIES.index(family) if family in FAMILIES else 99])
    for _ in range(1000):
        threats, start, goal = _candidate(rng, family)
        if not threats or not (_clear_of(threats, start, 1.5) and _clear_of(threats, goal, 1.5)):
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
