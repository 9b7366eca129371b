"""Polygon threats and the exact route graph, against independent truths: shapely's geometry, the
Python reference planner (a second implementation of the visibility graph), hand-computed routes,
and a fine polygonal envelope of ellipses."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import LineString, Polygon

import uavpso_rs as up
from uavpso_rs.maps import random_map

U = [(40, 20), (60, 20), (60, 80), (55, 80), (55, 30), (45, 30), (45, 80), (40, 80)]


def random_polygon(rng, k=8):
    """A random star-shaped (hence simple) polygon about a random centre."""
    th = np.sort(rng.uniform(0, 2 * math.pi, k))
    r = rng.uniform(3.0, 12.0, k)
    c = rng.uniform(20, 80, 2)
    return [
        (float(c[0] + rr * math.cos(t)), float(c[1] + rr * math.sin(t))) for t, rr in zip(th, r, strict=True)
    ]


def test_vertices_are_kept_counter_clockwise_and_compare_by_value():
    clockwise = [(0, 0), (0, 10), (10, 10), (10, 0), (0, 0)]  # closing vertex repeated
    p = up.PolygonThreat(clockwise)
    assert len(p.vertices) == 4 and p.area == pytest.approx(100.0)
    # Normalised: counter-clockwise from the lowest vertex, so equal polygons compare equal.
    assert p.vertices == ((0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0))
    assert p == up.PolygonThreat([(10, 10), (0, 10), (0, 0), (10, 0)]) and hash(p) == hash(
        up.PolygonThreat(p.vertices)
    )
    assert up.PolygonThreat(np.array(U, float)).area == pytest.approx(20 * 60 - 10 * 50)


@pytest.mark.parametrize(
    ("vertices", "message"),
    [
        ([(0, 0), (1, 1)], "distinct vertices"),
        ([(0, 0), (1, 1), (0, 0)], "needs at least 3"),
        ([(0, 0), (1, 1), (2, 2)], "area"),
        ([(0, 0), (10, 10), (10, 0), (0, 5)], "not a simple polygon"),
        ([(0, 0), (math.nan, 1), (2, 0)], r"threat.vertices\[1\]\[0\]"),
        ([(0, 0), (1, math.inf), (2, 0)], r"threat.vertices\[1\]\[1\]"),
        ("square", "shape"),
        ([(0, 0, 0), (1, 0, 0), (0, 1, 0)], "shape"),
    ],
)
def test_bad_polygons_are_refused_at_construction(vertices, message):
    with pytest.raises(up.InvalidScenarioError, match=message):
        up.PolygonThreat(vertices)


def test_segment_clearance_agrees_with_shapely():
    rng = np.random.default_rng(0)
    checked = {"crossing": 0, "clear": 0}
    for _ in range(30):
        poly = up.PolygonThreat(random_polygon(rng))
        sc = up.Scenario((1.0, 1.0), (99.0, 99.0), [poly])
        shape = Polygon(poly.vertices)
        for a, b in rng.uniform(0, 100, size=(40, 2, 2)):
            got = float(sc.world.segment_clearances(np.ascontiguousarray([a, b]))[0])
            line = LineString([a, b])
            if line.relate_pattern(shape, "T********"):  # the interiors meet: a collision
                assert got < 0, (poly, a, b, got)
                # The depth is a lower bound on the deepest point's (sampled densely here).
                inside = [line.interpolate(t, normalized=True) for t in np.linspace(0, 1, 2001)]
                depth = max((shape.exterior.distance(q) for q in inside if shape.contains(q)), default=0.0)
                assert -got <= depth + 0.5 * line.length / 2000 + 1e-9  # within half a sample step
                checked["crossing"] += 1
            else:
                assert got == pytest.approx(line.distance(shape.exterior), abs=1e-9), (poly, a, b)
                checked["clear"] += 1
        # Along an edge, end to end: touching only.
        v = np.array(poly.vertices)
        assert abs(sc.world.segment_clearances(np.ascontiguousarray(v[:2]))[0]) <= 1e-9
    assert checked["crossing"] > 100 and checked["clear"] > 100


def test_running_along_an_edge_touches_and_cutting_a_corner_collides():
    sq = up.Scenario((0.0, 0.0), (100.0, 100.0), [up.PolygonThreat([(30, 30), (70, 30), (70, 70), (30, 70)])])
    clear = sq.world.segment_clearances
    assert clear(np.array([[20.0, 30.0], [80.0, 30.0]]))[0] == 0.0  # along the bottom edge
    assert clear(np.array([[20.0, 80.0], [80.0, 20.0]]))[0] < 0.0  # through the middle
    assert clear(np.array([[60.0, 80.0], [80.0, 60.0]]))[0] == 0.0  # grazes the corner (70, 70)
    assert clear(np.array([[60.0, 75.0], [75.0, 60.0]]))[0] < 0.0  # cuts it
    assert clear(np.array([[70.0, 80.0], [80.0, 70.0]]))[0] == pytest.approx(10 / math.sqrt(2), abs=1e-12)


@pytest.mark.parametrize("margin", [0.0, 0.5, 2.0])
def test_route_graph_matches_the_reference_on_polygon_maps(margin):
    # (The reference is pure Python: with a margin every convex vertex is a circle, so fewer maps.)
    for seed in range(6 if margin == 0 else 2):
        sc = random_map(seed, "polygons")
        core = sc.world.shortest_distance(sc.start, sc.goal, margin)
        ref, path = up.reference.shortest_path(sc, margin)
        assert core == pytest.approx(ref, rel=1e-9, abs=1e-9), seed
        assert sc.world.bounds_margin(np.ascontiguousarray(path)) >= -1e-9


def test_hand_computed_routes_around_a_square_and_out_of_a_u():
    sq = up.Scenario((0.0, 0.0), (100.0, 100.0), [up.PolygonThreat([(30, 30), (70, 30), (70, 70), (30, 70)])])
    assert sq.world.shortest_distance(sq.start, sq.goal, 0.0) == pytest.approx(
        2 * math.hypot(30, 70), abs=1e-9
    )
    # With a margin m the route bends on a circle of radius m about the corner (30, 70): two
    # tangents and the arc between them.
    # tangents and the arc between them; each tangent turns alpha = asin(m / d) more than the line
    # to the corner, so the arc's angle is the corner's heading change plus 2 alpha.
    m = 2.0
    d = math.hypot(30, 70)
    corner_turn = math.atan2(70, 30) - math.atan2(30, 70)
    want = 2 * math.sqrt(d * d - m * m) + m * (corner_turn + 2 * math.asin(m / d))
    assert sq.world.shortest_distance(sq.start, sq.goal, m) == pytest.approx(want, abs=1e-9)
    assert up.reference.shortest_path(sq, m)[0] == pytest.approx(want, abs=1e-6)
    # Out of the U's slot: up the slot, over an arm's top corner, down its outside, to the goal.
    u = up.Scenario((50.0, 60.0), (50.0, 10.0), [up.PolygonThreat(U)])
    # Up the slot to the right arm's top inner corner (55, 80), along its top to (60, 80), down its
    # outside to (60, 20), then to the goal (the left side is the mirror image).
    want = math.hypot(5, 20) + 5 + 60 + math.hypot(10, 10)
    assert u.world.shortest_distance(u.start, u.goal, 0.0) == pytest.approx(want, abs=1e-9)
    assert up.reference.shortest_path(u, 0.0)[0] == pytest.approx(want, abs=1e-9)


def test_a_61_circle_maze_with_a_narrow_passage_is_planned():
    # A wall of 60 overlapping circles across the map with one 1.08 km passage, and a circle
    # guarding the passage from the straight line: the field's 64 cells cannot see the gap.
    r = 1.6
    wall = []
    for y0, sign in ((50.0 - 0.54 - r, -1.0), (50.0 + 0.54 + r, 1.0)):
        y = y0
        for _ in range(30):  # to beyond the map's edge: the passage is the only way through
            wall.append(up.CircleThreat(50.0, y, r))
            y += sign * 1.6
    wall.append(up.CircleThreat(30.0, 65.0, 4.0))
    assert len(wall) == 61
    sc = up.Scenario((10.0, 80.0), (90.0, 20.0), wall, bounds=(0.0, 100.0, 0.0, 100.0))
    exact, _ = up.reference.shortest_path(sc)
    assert math.isfinite(exact)
    assert sc.world.shortest_distance(sc.start, sc.goal, 1e-6) == pytest.approx(exact, rel=1e-6)
    for seed in range(3):
        result = up.plan(sc, up.PlannerConfig(seed=seed))
        assert result.route_known and result.feasible, seed
        assert sc.world.path_clearance(np.ascontiguousarray(result.path), 0.0, 0.1) >= 0.0
        assert result.gap(exact) < 0.08


def _ellipse_polygon(t: up.EllipseThreat, sides: int, scale: float) -> up.PolygonThreat:
    th = np.linspace(0, 2 * math.pi, sides, endpoint=False)
    lx, ly = t.a * scale * np.cos(th), t.b * scale * np.sin(th)
    c, si = math.cos(t.angle), math.sin(t.angle)
    return up.PolygonThreat(np.column_stack([t.x + c * lx - si * ly, t.y + si * lx + c * ly]))


@pytest.mark.parametrize("margin", [1e-6, 0.5])
def test_ellipse_routes_are_exact_between_the_inscribed_and_circumscribed_polygons(margin):
    # Truth: each ellipse replaced by a 96-gon on its boundary (inside it) and by one around it
    # (containing it). Inflation keeps the inclusions, so the exact route's length lies between
    # those two maps' (polygon routes are exact: checked against the reference above), which meet
    # within 1 / cos(pi / 96) - 1 = 0.05%.
    for seed in range(4):
        sc = random_map(seed, "thin_ellipses")
        core = sc.world.shortest_distance(sc.start, sc.goal, margin)
        inner = sc.replace(threats=[_ellipse_polygon(t, 96, 1.0) for t in sc.threats])
        outer = sc.replace(threats=[_ellipse_polygon(t, 96, 1 / math.cos(math.pi / 96)) for t in sc.threats])
        lower = inner.world.shortest_distance(sc.start, sc.goal, margin)
        upper = outer.world.shortest_distance(sc.start, sc.goal, margin)
        assert lower - 1e-9 <= core <= upper + 1e-9, seed
        route = sc.world.shortest_route(sc.start, sc.goal, margin, 0.02)
        length = float(np.sum(np.linalg.norm(np.diff(route, axis=0), axis=1)))
        assert length == pytest.approx(core, rel=1e-4)


def test_polygon_scenarios_round_trip_through_files_and_export(tmp_path):
    sc = up.Scenario((50.0, 90.0), (50.0, 10.0), [up.PolygonThreat(U), up.CircleThreat(20, 20, 5)])
    sc.to_file(tmp_path / "u.toml")
    back = up.Scenario.from_file(tmp_path / "u.toml")
    assert back.threats == sc.threats
    text = (tmp_path / "u.toml").read_text()
    assert 'kind = "polygon"' in text
    bad = text.replace("[40.0, 20.0]", "[50.0, 90.0]")  # an edge now crosses another
    with pytest.raises(up.InvalidScenarioError, match=r"threats\[0\].vertices"):
        up.Scenario.from_text(bad)
    gj = up.export.to_geojson(np.array([sc.start, sc.goal]), sc, origin=(47.0, 8.0, 400.0))
    rings = [f["geometry"]["coordinates"][0] for f in gj["features"] if f["geometry"]["type"] == "Polygon"]
    assert len(rings[0]) == len(U) + 1  # the polygon itself, closed
    result = up.plan(sc, up.PlannerConfig(seed=0, safety_margin=0.5))
    assert result.feasible and result.min_clearance_km >= 0.5


def test_past_the_graph_limit_the_field_does_not_decide_alone():
    # Seven walls of overlapping 3 km circles across the map, each with one 1 km gap at a random
    # height: 238 discs, past the tangent graph's limit, so the field guides. Its 1.56 km grid
    # cannot thread the gaps (checked: it finds no route), so the exact graph must decide.
    rng = np.random.default_rng(0)
    threats = []
    for k in range(7):
        x, y_gap = 15 + 70 * k / 6, rng.uniform(20, 80)
        for y0, sign in ((y_gap - 0.5 - 3.0, -1.0), (y_gap + 0.5 + 3.0, 1.0)):
            y = y0
            while -3.0 < y < 103.0:
                threats.append(up.CircleThreat(float(x), float(y), 3.0))
                y += sign * 3.0
    sc = up.Scenario((5.0, 50.0), (95.0, 50.0), threats)
    assert len(threats) > 200
    _, field_route = sc.world.distance_field(sc.goal, 0.0, 64, np.zeros((1, 2)), sc.start)
    assert field_route is None
    for seed in range(2):
        result = up.plan(sc, up.PlannerConfig(seed=seed))
        assert result.route_known and result.feasible
        assert sc.world.path_clearance(np.ascontiguousarray(result.path), 0.0, 0.1) >= 0.0
        assert sc.world.bounds_margin(np.ascontiguousarray(result.path)) >= 0.0
