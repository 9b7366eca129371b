"""The exact shortest collision-free path among circular threats: the tangent visibility graph
(tangent segments between circles, from the start and to the goal, joined by arcs along the
circles), searched with Dijkstra. Ellipses are replaced by a fine circumscribed polygon (which
contains the ellipse, so the route stays safe and its length is an upper bound within ~0.1%).

It is the tests' independent truth for optimality gaps, and a baseline for users. Map bounds are not
obstacles here: the result says whether the path stays inside them.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .scenario import CircleThreat, EllipseThreat, Scenario

FloatArray = npt.NDArray[np.float64]
_EPS = 1e-9
_POLYGON_SIDES = 96


@dataclass(frozen=True)
class _Circle:
    x: float
    y: float
    r: float


def _segment_distance(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    dx, dy = bx - ax, by - ay
    den = dx * dx + dy * dy
    t = 0.0 if den == 0 else max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / den))
    return math.hypot(ax + t * dx - px, ay + t * dy - py)


def _polygon_of(e: EllipseThreat, margin: float) -> FloatArray:
    """Vertices of a polygon containing the ellipse inflated by ``margin`` (CCW)."""
    k = _POLYGON_SIDES
    th = np.linspace(0.0, 2 * math.pi, k, endpoint=False)
    # A polygon through points at 1/cos(pi/k) times the (inflated) radii contains the inflated ellipse.
    scale = 1.0 / math.cos(math.pi / k)
    lx = (e.a + margin) * scale * np.cos(th)
    ly = (e.b + margin) * scale * np.sin(th)
    c, s = math.cos(e.angle), math.sin(e.angle)
    return np.column_stack([e.x + c * lx - s * ly, e.y + s * lx + c * ly])


def _segment_enters_polygon(a: tuple[float, float], b: tuple[float, float], poly: FloatArray) -> bool:
    """Does the open segment pass through the polygon's interior? (Cyrus-Beck clipping.)"""
    t0, t1 = 0.0, 1.0
    dx, dy = b[0] - a[0], b[1] - a[1]
    n = len(poly)
    for i in range(n):
        p, q = poly[i], poly[(i + 1) % n]
        # Outward normal of a CCW edge.
        nx, ny = q[1] - p[1], -(q[0] - p[0])
        num = nx * (a[0] - p[0]) + ny * (a[1] - p[1])
        den = nx * dx + ny * dy
        scale = math.hypot(nx, ny)
        if abs(den) < 1e-15:
            if num > -_EPS * scale:
                return False
            continue
        t = -num / den
        if den < 0:
            t0 = max(t0, t)
        else:
            t1 = min(t1, t)
        if t0 >= t1:
            return False
    return (t1 - t0) * math.hypot(dx, dy) > 1e-7


class _Graph:
    def __init__(self, circles: list[_Circle], polygons: list[FloatArray]) -> None:
        self.circles = circles
        self.polygons = polygons
        self.nodes: list[tuple[float, float, int]] = []  # (x, y, circle index or -1)
        self.edges: dict[int, list[tuple[int, float, tuple[str, object]]]] = {}
        self.on_circle: dict[int, list[int]] = {i: [] for i in range(len(circles))}
        self.blocked = [self._blocked_intervals(i) for i in range(len(circles))]

    def add_node(self, x: float, y: float, circle: int) -> int:
        self.nodes.append((x, y, circle))
        k = len(self.nodes) - 1
        self.edges[k] = []
        if circle >= 0:
            self.on_circle[circle].append(k)
        return k

    def segment_free(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        for c in self.circles:
            if _segment_distance(c.x, c.y, a[0], a[1], b[0], b[1]) < c.r - 1e-7:
                return False
        return not any(_segment_enters_polygon(a, b, p) for p in self.polygons)

    def point_free(self, x: float, y: float, skip: int = -1) -> bool:
        for i, c in enumerate(self.circles):
            if i != skip and math.hypot(x - c.x, y - c.y) < c.r - 1e-7:
                return False
        return True

    def _blocked_intervals(self, i: int) -> list[tuple[float, float]]:
        """Angular intervals (centre, half-width) of circle i's boundary inside other circles."""
        ci = self.circles[i]
        out = []
        for j, cj in enumerate(self.circles):
            if j == i:
                continue
            d = math.hypot(cj.x - ci.x, cj.y - ci.y)
            if d >= ci.r + cj.r:
                continue  # disjoint
            if d + ci.r <= cj.r:
                out.append((0.0, math.pi + 1.0))  # wholly inside
                continue
            if d + cj.r <= ci.r:
                continue  # cj inside ci: ci's boundary untouched
            cos_half = (d * d + ci.r * ci.r - cj.r * cj.r) / (2 * d * ci.r)
            out.append((math.atan2(cj.y - ci.y, cj.x - ci.x), math.acos(max(-1.0, min(1.0, cos_half)))))
        return out

    def arc_free(self, i: int, a0: float, sweep: float) -> bool:
        """Is the CCW arc from angle a0 over ``sweep`` rad on circle i outside everything else?"""
        for centre, half in self.blocked[i]:
            if half > math.pi:
                return False
            # Blocked interval [centre - half, centre + half] relative to a0, mod 2 pi.
            lo = (centre - half - a0) % (2 * math.pi)
            if lo < sweep - 1e-9 or lo + 2 * half > 2 * math.pi + 1e-9:
                return False
        if self.polygons:
            c = self.circles[i]
            steps = max(2, int(sweep / 0.005))
            for s in np.linspace(0, sweep, steps):
                x, y = c.x + c.r * math.cos(a0 + s), c.y + c.r * math.sin(a0 + s)
                for p in self.polygons:
                    if _inside_polygon(x, y, p):
                        return False
        return True

    def connect(self, u: int, v: int) -> None:
        a = self.nodes[u][:2]
        b = self.nodes[v][:2]
        if self.segment_free(a, b):
            w = math.hypot(b[0] - a[0], b[1] - a[1])
            self.edges[u].append((v, w, ("line", None)))
            self.edges[v].append((u, w, ("line", None)))


def _inside_polygon(x: float, y: float, poly: FloatArray) -> bool:
    n = len(poly)
    for i in range(n):
        p, q = poly[i], poly[(i + 1) % n]
        if (q[0] - p[0]) * (y - p[1]) - (q[1] - p[1]) * (x - p[0]) <= 1e-9:
            return False
    return True


def _point_tangents(px: float, py: float, c: _Circle) -> list[tuple[float, float]]:
    d = math.hypot(px - c.x, py - c.y)
    if d <= c.r:
        return []
    base = math.atan2(py - c.y, px - c.x)
    half = math.acos(c.r / d)
    return [(c.x + c.r * math.cos(base + s * half), c.y + c.r * math.sin(base + s * half)) for s in (1, -1)]


def _bitangents(c1: _Circle, c2: _Circle) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    dx, dy = c2.x - c1.x, c2.y - c1.y
    d = math.hypot(dx, dy)
    out = []
    for sign1 in (1.0, -1.0):  # +1 external, -1 internal
        cos_t = (c1.r - sign1 * c2.r) / d if d > 0 else 2.0
        if abs(cos_t) > 1.0:
            continue
        base = math.atan2(dy, dx)
        half = math.acos(cos_t)
        for s in (1.0, -1.0):
            ang = base + s * half
            nx, ny = math.cos(ang), math.sin(ang)
            p1 = (c1.x + c1.r * nx, c1.y + c1.r * ny)
            p2 = (c2.x + sign1 * c2.r * nx, c2.y + sign1 * c2.r * ny)
            out.append((p1, p2))
    return out


def shortest_path(
    scenario: Scenario, safety_margin: float = 0.0, arc_step_km: float = 0.25
) -> tuple[float, FloatArray]:
    """Exact shortest path from ``scenario.start`` to ``scenario.goal`` keeping ``safety_margin``
    from every static threat. Returns ``(length_km, path)`` with arcs sampled every ``arc_step_km``;
    ``(inf, empty)`` when no path exists. Moving obstacles are ignored."""
    circles = [
        _Circle(t.x, t.y, t.r + safety_margin) for t in scenario.threats if isinstance(t, CircleThreat)
    ]
    polygons = [_polygon_of(t, safety_margin) for t in scenario.threats if isinstance(t, EllipseThreat)]
    g = _Graph(circles, polygons)
    s = g.add_node(*scenario.start, -1)
    t = g.add_node(*scenario.goal, -1)
    points = [s, t]
    for poly in polygons:
        for x, y in poly:
            if g.point_free(x, y) and not any(_inside_polygon(x, y, p) for p in polygons):
                points.append(g.add_node(float(x), float(y), -1))
    for i, u in enumerate(points):
        for v in points[i + 1 :]:
            g.connect(u, v)
    for ci, c in enumerate(circles):
        for u in points:
            for tx, ty in _point_tangents(g.nodes[u][0], g.nodes[u][1], c):
                if g.point_free(tx, ty, skip=ci):
                    g.connect(u, g.add_node(tx, ty, ci))
    for i in range(len(circles)):
        for j in range(i + 1, len(circles)):
            for p1, p2 in _bitangents(circles[i], circles[j]):
                if g.point_free(*p1, skip=i) and g.point_free(*p2, skip=j):
                    a, b = g.add_node(*p1, i), g.add_node(*p2, j)
                    g.connect(a, b)
    for ci, members in g.on_circle.items():
        c = circles[ci]
        ang = sorted(
            (math.atan2(g.nodes[k][1] - c.y, g.nodes[k][0] - c.x) % (2 * math.pi), k) for k in members
        )
        for idx, (a0, k0) in enumerate(ang):
            a1, k1 = ang[(idx + 1) % len(ang)]
            sweep = (a1 - a0) % (2 * math.pi)
            if len(ang) == 1 or sweep < 1e-12:
                if sweep < 1e-12 and k0 != k1:
                    g.edges[k0].append((k1, 0.0, ("line", None)))
                    g.edges[k1].append((k0, 0.0, ("line", None)))
                continue
            if g.arc_free(ci, a0, sweep):
                w = c.r * sweep
                g.edges[k0].append((k1, w, ("arc", (ci, a0, sweep))))
                g.edges[k1].append((k0, w, ("arc", (ci, a0 + sweep, -sweep))))
    dist = {s: 0.0}
    prev: dict[int, tuple[int, tuple[str, object]]] = {}
    heap = [(0.0, s)]
    done = set()
    while heap:
        d, u = heapq.heappop(heap)
        if u in done:
            continue
        done.add(u)
        if u == t:
            break
        for v, w, kind in g.edges[u]:
            nd = d + w
            if nd < dist.get(v, math.inf) - 1e-12:
                dist[v] = nd
                prev[v] = (u, kind)
                heapq.heappush(heap, (nd, v))
    if t not in dist:
        return math.inf, np.empty((0, 2))
    pts: list[tuple[float, float]] = [g.nodes[t][:2]]
    v = t
    while v != s:
        u, (kind, data) = prev[v]
        if kind == "arc":
            ci, a0, sweep = data  # type: ignore[misc]
            c = circles[ci]
            k = max(2, int(abs(sweep) * c.r / arc_step_km) + 1)
            for th in np.linspace(a0 + sweep, a0, k)[1:]:
                pts.append((c.x + c.r * math.cos(th), c.y + c.r * math.sin(th)))
        else:
            pts.append(g.nodes[u][:2])
        v = u
    path = np.array(pts[::-1], dtype=np.float64)
    return dist[t], path
