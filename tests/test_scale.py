"""Many threats: the spatial index against brute force, the Rust tangent graph against the Python
reference, and the planner on the scale family (threat counts past the exact graph's limit)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import uavpso_rs as up
from uavpso_rs.maps import random_map, scattered


def brute_force_clearances(sc: up.Scenario, points: np.ndarray) -> np.ndarray:
    """Segment-to-disc clearances by numpy alone, the independent twin of the indexed query."""
    centres = np.array([(t.x, t.y) for t in sc.threats])
    radii = np.array([t.r for t in sc.threats])
    out = []
    for a, b in itertools.pairwise(points):
        d = b - a
        u = np.clip(((centres - a) @ d) / (d @ d), 0.0, 1.0)
        foot = a + u[:, None] * d
        out.append(np.min(np.linalg.norm(foot - centres, axis=1) - radii))
    return np.array(out)


def test_indexed_clearance_equals_brute_force_over_5000_threats():
    sc = scattered(5000, seed=3)
    rng = np.random.default_rng(0)
    points = rng.uniform(-5.0, 105.0, size=(400, 2))
    got = sc.world.segment_clearances(points)
    assert np.allclose(got, brute_force_clearances(sc, points), rtol=0, atol=1e-9)


def test_scattered_family_is_reproducible_and_covers_what_it_says():
    a, b = scattered(300, seed=5), scattered(300, seed=5)
    assert a.threats == b.threats and a.threats != scattered(300, seed=6).threats
    r = a.threats[0].r
    assert all(t.r == r for t in a.threats)
    assert 300 * math.pi * r**2 == pytest.approx(0.1 * 100 * 100)
    assert all(math.hypot(t.x, t.y) >= r + 2 and math.hypot(100 - t.x, 100 - t.y) >= r + 2 for t in a.threats)


@pytest.mark.parametrize("seed", range(12))
def test_rust_tangent_graph_matches_the_python_reference(seed):
    sc = random_map(seed, "dense" if seed % 2 else "standard")
    expected, _ = up.reference.shortest_path(sc)
    assert sc.world.shortest_distance(sc.start, sc.goal, 0.0) == pytest.approx(expected, rel=1e-9)


def test_planner_past_the_exact_graph_limit_is_safe_and_near_optimal():
    # 1,000 threats: the planner guides with the distance field alone; the exact optimum comes from
    # the tangent graph, built here once (about a second).
    sc = scattered(1000, seed=7)
    optimum = sc.world.shortest_distance(sc.start, sc.goal, 0.0)
    r = up.plan(sc, up.PlannerConfig(seed=1))
    assert r.feasible
    assert sc.world.path_clearance(r.path, 0.0, sc.uav_speed) >= 0.0
    assert r.gap(optimum) < 0.03, r.gap(optimum)
