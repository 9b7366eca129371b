"""The exact reference planner against closed forms and the known values of the paper's map."""

from __future__ import annotations

import math

import numpy as np
import pytest

import uavpso_rs as up


def test_one_circle_on_the_line_two_tangents_and_an_arc():
    big_l, r = 80.0, 15.0
    sc = up.Scenario(start=(10, 50), goal=(10 + big_l, 50), threats=[up.CircleThreat(10 + big_l / 2, 50, r)])
    length, path = up.reference.shortest_path(sc)
    half = big_l / 2
    expected = 2 * math.sqrt(half**2 - r**2) + r * (math.pi - 2 * math.acos(r / half))
    assert length == pytest.approx(expected, abs=1e-9)
    assert np.allclose(path[0], sc.start) and np.allclose(path[-1], sc.goal)


@pytest.mark.parametrize(
    ("start", "goal", "margin", "expected"),
    [
        ((0, 0), (100, 100), 0.0, 146.2488),
        ((0, 0), (100, 100), 1.0, 147.3431),
        ((0, 50), (100, 50), 0.0, 101.3550),
    ],
)
def test_known_values_on_the_paper_map(paper, start, goal, margin, expected):
    length, path = up.reference.shortest_path(paper.replace(start=start, goal=goal), safety_margin=margin)
    assert length == pytest.approx(expected, abs=5e-5)
    # The sampled path is a chordal approximation of the arcs: it may cut them by at most the sagitta.
    assert paper.world.path_clearance(path, 0.0, 1.0) >= margin - 0.01


def test_reference_is_no_longer_than_any_clear_path(paper):
    # Any feasible polyline is an upper bound on the optimum.
    length, _ = up.reference.shortest_path(paper)
    for seed in range(3):
        r = up.plan(paper, up.PlannerConfig(seed=seed))
        assert r.feasible and r.length_km >= length


def test_blocked_goal_has_no_path():
    ring = [
        up.CircleThreat(50 + 20 * math.cos(a), 50 + 20 * math.sin(a), 4.0)
        for a in np.linspace(0, 2 * math.pi, 24, endpoint=False)
    ]
    sc = up.Scenario(start=(50, 50), goal=(95, 95), threats=ring)
    length, path = up.reference.shortest_path(sc)
    assert math.isinf(length) and len(path) == 0


def test_overlapping_circles_are_routed_around_as_one(paper):
    # Two overlapping discs across the line: the path must not slip through their lens.
    sc = up.Scenario(
        start=(0, 50), goal=(100, 50), threats=[up.CircleThreat(50, 42, 10), up.CircleThreat(50, 58, 10)]
    )
    length, path = up.reference.shortest_path(sc)
    assert sc.world.path_clearance(path, 0.0, 1.0) >= -0.01
    # Around the top: tangent to the upper disc from both ends, no shorter than the upper disc alone.
    upper_only, _ = up.reference.shortest_path(sc.replace(threats=[up.CircleThreat(50, 58, 10)]))
    assert length >= upper_only - 1e-9


def test_distance_field_against_exact_distances(paper):
    """The field's values against the exact shortest distance from 30 free points.

    Tolerance: from below, h (the grid step, 100/64 km): node values are lengths of real routes, so
    at least the true distance, and bilinear interpolation moves a value by at most h across a cell of
    a 1-Lipschitz function; from above, 1% (any-angle grid routes are within about 1% of taut ones)
    plus h for the interpolation.
    """
    rng = np.random.default_rng(3)
    queries = []
    while len(queries) < 30:
        q = rng.uniform(0, 100, 2)
        if all(math.hypot(q[0] - t.x, q[1] - t.y) > t.r + 0.5 for t in paper.threats):
            queries.append(q)
    cells = 64
    h = 100 / cells
    values, guide = paper.world.distance_field(paper.goal, 0.0, cells, np.array(queries), paper.start)
    for q, v in zip(queries, values, strict=True):
        exact, _ = up.reference.shortest_path(paper.replace(start=(float(q[0]), float(q[1]))))
        assert exact - h <= v <= 1.01 * exact + h, (q, v, exact)
    assert guide is not None and paper.world.path_clearance(guide, 0.0, 1.0) >= 0.0
