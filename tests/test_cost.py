"""The Rust cost terms against hand computation and an independent numpy implementation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from independent_cost import seg_point_distance, terms

import uavpso_rs as up


def test_cost_matches_numpy_reference_on_random_paths(paper):
    rng = np.random.default_rng(42)
    config = up.PlannerConfig(safety_margin=0.5)
    circles = [(t.x, t.y, t.r) for t in paper.threats]
    for _ in range(15):
        inner = rng.uniform(0, 100, size=(6, 2))
        pts = np.vstack([paper.start, inner, paper.goal])
        core = up.path_cost(paper, pts, config)
        ref = terms(pts, circles, margin=0.5, band=config.danger_band)
        assert np.allclose(
            [core["length"], core["turn"], core["exposure"], core["violation"]],
            [ref["length"], ref["turn"], ref["exposure"], ref["violation"]],
            rtol=1e-4,
            atol=1e-4,
        ), (core, ref)


def test_hand_computed_cost():
    # One disc of radius 10 at (50, 50); the path goes up 20 km, across at y = 70 (20 km from the
    # centre: outside the 1 km band), down: length 140, two right angles, no exposure.
    sc = up.Scenario(start=(0, 50), goal=(100, 50), threats=[up.CircleThreat(50, 50, 10)])
    cfg = up.PlannerConfig()
    c = up.path_cost(sc, [(0, 50), (0, 70), (100, 70), (100, 50)], cfg)
    assert c["length"] == pytest.approx(140.0)
    assert c["turn"] == pytest.approx(math.pi)
    assert c["exposure"] == 0.0 and c["violation"] == 0.0
    assert c["cost"] == pytest.approx(cfg.weight_length * 140 + cfg.weight_turn * math.pi)


def test_exposure_along_a_radial_segment_is_a_third_of_the_band():
    # Integral over e in [0, band] of (1 - e / band)^2 is band / 3.
    sc = up.Scenario(start=(0, 50), goal=(100, 50), threats=[up.CircleThreat(50, 50, 10)])
    c = up.path_cost(sc, [(60, 50), (80, 50)], up.PlannerConfig(danger_band=3.0))
    assert c["exposure"] == pytest.approx(1.0, abs=1e-12)


def test_collision_costs_more_than_any_clear_path(paper):
    clear = [(0, 0), (0, 100), (100, 100)]  # the longest sensible clear route, along two edges
    grazing = [(0, 0), (45, 44.5), (100, 100)]  # cuts 0.5 km into the disc at (45, 55), r = 11
    cfg = up.PlannerConfig()
    c_clear = up.path_cost(paper, clear, cfg)
    c_hit = up.path_cost(paper, grazing, cfg)
    assert c_clear["violation"] == 0 and c_hit["violation"] > 0
    assert c_hit["cost"] > c_clear["cost"]


def test_segment_clearance_is_exact_between_vertices(paper):
    # Endpoints far from the disc at (45, 55), r = 11; the segment's middle passes 1 km from its centre.
    a, b = np.array([20.0, 54.0]), np.array([70.0, 54.0])
    got = paper.world.segment_clearances(np.vstack([a, b]))[0]
    expected = min(seg_point_distance(a, b, np.array([t.x, t.y])) - t.r for t in paper.threats)
    assert expected == pytest.approx(1.0 - 11.0)
    assert got == pytest.approx(expected, abs=1e-12)


def test_ellipse_clearance_against_dense_boundary():
    e = up.EllipseThreat(50, 50, 12, 4, 0.6)
    sc = up.Scenario(start=(0, 0), goal=(100, 100), threats=[e])
    th = np.linspace(0, 2 * np.pi, 400_000, endpoint=False)
    c, s = math.cos(e.angle), math.sin(e.angle)
    bx = e.x + c * e.a * np.cos(th) - s * e.b * np.sin(th)
    by = e.y + s * e.a * np.cos(th) + c * e.b * np.sin(th)
    a, b = np.array([30.0, 70.0]), np.array([75.0, 62.0])
    t = np.linspace(0, 1, 4001)
    seg = a + np.outer(t, b - a)
    # Outside the ellipse everywhere on this segment (checked below), so clearance is the distance.
    dense = min(np.min(np.hypot(bx - x, by - y)) for x, y in seg[::4])
    got = sc.world.segment_clearances(np.vstack([a, b]))[0]
    assert got > 0
    assert got == pytest.approx(dense, abs=2e-3)
    assert got <= dense + 1e-9
