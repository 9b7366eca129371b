"""The exact shortest collision-free path among circular and polygonal threats: the tangent
visibility graph (tangent segments between circles, from the start and to the goal, joined by arcs
along the circles, and straight segments between polygon vertices), searched with Dijkstra.

A polygon threat inflated by the margin is the union of the polygon, a rectangle on each edge (the
edge offset outward by the margin) and a circle of the margin's radius on each convex vertex: the
circles enter the tangent graph, the polygon (as ear-clipped triangles) and the rectangles block. At
zero margin the polygon's vertices are graph nodes. Ellipses are replaced by a fine circumscribed
polygon (which contains the ellipse, so the route stays safe and its length is an upper bound within
~0.1%). Map bounds are obstacles: no node, segment or arc leaves them.

It is the tests' independent truth for optimality gaps, and a baseline for users. It shares no code
with the core's graph (``rust/visibility.rs``).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .scenario import CircleThreat, EllipseThreat, PolygonThreat, Scenario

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


def _triangles(vertices: FloatArray) -> list[FloatArray]:
    """Ear-clipping triangulation of a simple counter-clockwise polygon (CCW triangles)."""
    idx = list(range(len(vertices)))
    out = []

    def cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    guard = 0
    while len(idx) > 3 and guard < 10 * len(vertices) ** 2:
        guard += 1
        for k in range(len(idx)):
            i0, i1, i2 = idx[k - 1], idx[k], idx[(k + 1) % len(idx)]
            a, b, c = vertices[i0], vertices[i1], vertices[i2]
            if cross(a, b, c) <= 0:
                continue  # reflex or flat: not an ear
            inside = False
            for j in idx:
                if j in (i0, i1, i2):
                    continue
                p = vertices[j]
                if cross(a, b, p) >= 0 and cross(b, c, p) >= 0 and cross(c, a, p) >= 0:
                    inside = True
                    break
            if not inside:
                out.append(np.array([a, b, c]))
                del idx[k]
                break
    out.append(vertices[idx])
    return out


def _inflated_polygon(t: PolygonThreat, margin: float) -> tuple[list[_Circle], list[FloatArray]]:
    """The circles (on convex vertices) and convex blocking pieces (triangles, edge rectangles) whose
    union is the polygon inflated by ``margin``."""
    v = t.array
    n = len(v)
    pieces = _triangles(v)
    circles = []
    if margin > 0:
        for i in range(n):
            prev, here, nxt = v[i - 1], v[i], v[(i + 1) % n]
            e_in, e_out = here - prev, nxt - here
            if e_in[0] * e_out[1] - e_in[1] * e_out[0] > 0:
                circles.append(_Circle(float(here[0]), float(here[1]), margin))
            normal = np.array([e_out[1], -e_out[0]]) / math.hypot(*e_out)
            pieces.append(np.array([here, here + margin * normal, nxt + margin * normal, nxt]))
    return circles, pieces


class _Graph:
    def __init__(
        self,
        circles: list[_Circle],
        polygons: list[FloatArray],
        bounds: tuple[float, float, float, float],
        whole: list[FloatArray] = (),  # type: ignore[assignment]
    ) -> None:
        self.circles = circles
        self.polygons = polygons
        self.bounds = bounds
        self.whole = list(whole)  # simple polygons whose interior blocks (non-convex ones too)
        self.boxes = [(p[:, 0].min(), p[:, 0].max(), p[:, 1].min(), p[:, 1].max()) for p in polygons]
        self.centres = np.array([(c.x, c.y) for c in circles]).reshape(-1, 2)
        self.radii = np.array([c.r for c in circles])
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

    def in_bounds(self, x: float, y: float) -> bool:
        xmin, xmax, ymin, ymax = self.bounds
        return xmin - 1e-9 <= x <= xmax + 1e-9 and ymin - 1e-9 <= y <= ymax + 1e-9

    def segment_free(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        if len(self.circles):
            # Distances from every centre to the segment at once.
            d = np.array([b[0] - a[0], b[1] - a[1]])
            den = float(d @ d)
            rel = self.centres - np.array(a)
            t = np.clip(rel @ d / den, 0.0, 1.0) if den > 0 else np.zeros(len(rel))
            dist = np.hypot(*(rel - t[:, None] * d).T)
            if np.any(dist < self.radii - 1e-7):
                return False
        lo_x, hi_x, lo_y, hi_y = min(a[0], b[0]), max(a[0], b[0]), min(a[1], b[1]), max(a[1], b[1])
        for p, (x0, x1, y0, y1) in zip(self.polygons, self.boxes, strict=True):
            if x1 < lo_x or x0 > hi_x or y1 < lo_y or y0 > hi_y:
                continue
            if _segment_enters_polygon(a, b, p):
                return False
        # A segment along a diagonal between two pieces enters neither: its midpoint settles it.
        mid = (0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]))
        return not any(_strictly_inside_simple(mid[0], mid[1], w) for w in self.whole)

    def point_free(self, x: float, y: float, skip: int = -1) -> bool:
        if not self.in_bounds(x, y):
            return False
        for i, c in enumerate(self.circles):
            if i != skip and math.hypot(x - c.x, y - c.y) < c.r - 1e-7:
                return False
        return not any(_inside_polygon(x, y, p) for p in self.polygons)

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
        c = self.circles[i]
        steps = max(2, int(sweep / 0.005))
        for s in np.linspace(0, sweep, steps):
            x, y = c.x + c.r * math.cos(a0 + s), c.y + c.r * math.sin(a0 + s)
            if not self.in_bounds(x, y):
                return False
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


def _strictly_inside_simple(x: float, y: float, poly: FloatArray) -> bool:
    """Crossing-number test for any simple polygon; points within 1e-9 km of an edge are outside."""
    n = len(poly)
    inside = False
    for i in range(n):
        p, q = poly[i], poly[(i + 1) % n]
        if _segment_distance(x, y, p[0], p[1], q[0], q[1]) < 1e-9:
            return False
        if (p[1] > y) != (q[1] > y) and p[0] + (y - p[1]) / (q[1] - p[1]) * (q[0] - p[0]) > x:
            inside = not inside
    return inside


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
    ellipses = [_polygon_of(t, safety_margin) for t in scenario.threats if isinstance(t, EllipseThreat)]
    polygons = list(ellipses)
    corners = list(ellipses)  # polygons whose vertices are graph nodes
    whole = []
    for threat in scenario.threats:
        if isinstance(threat, PolygonThreat):
            more, pieces = _inflated_polygon(threat, safety_margin)
            circles += more
            polygons += pieces
            whole.append(threat.array)
            if safety_margin == 0:
                corners.append(threat.array)
    g = _Graph(circles, polygons, scenario.bounds, whole)
    s = g.add_node(*scenario.start, -1)
    t = g.add_node(*scenario.goal, -1)
    points = [s, t]
    neighbours: dict[int, tuple[FloatArray, FloatArray]] = {}
    for poly in corners:
        for k, (x, y) in enumerate(poly):
            if g.point_free(x, y):
                node = g.add_node(float(x), float(y), -1)
                points.append(node)
                neighbours[node] = (poly[k - 1], poly[(k + 1) % len(poly)])

    def tangent_at(u: int, v: int) -> bool:
        # A shortest path bends round a polygon's vertex only along a line that keeps both of the
        # vertex's neighbours on one side: any other edge from it can be shortened.
        if u not in neighbours:
            return True
        (ux, uy, _), (vx, vy, _) = g.nodes[u], g.nodes[v]
        sides = [(vx - ux) * (q[1] - uy) - (vy - uy) * (q[0] - ux) for q in neighbours[u]]
        return sides[0] * sides[1] >= -1e-12

    for i, u in enumerate(points):
        for v in points[i + 1 :]:
            if tangent_at(u, v) and tangent_at(v, u):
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
