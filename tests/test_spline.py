"""The B-spline reference track, its exact check and repair."""

from __future__ import annotations

import re

import numpy as np
import pytest
import reference_spline

import uavpso_rs as up
from uavpso_rs.spline import bspline_track, smooth_checked


def test_track_starts_and_ends_at_the_ends_and_stays_in_the_hull():
    control = np.array([[0.0, 0.0], [10.0, 20.0], [30.0, -5.0], [45.0, 10.0], [60.0, 0.0]])
    track = bspline_track(control, spacing_km=0.1)
    assert np.allclose(track[0], control[0]) and np.allclose(track[-1], control[-1])
    assert track[:, 1].max() < 20.0 and track[:, 1].min() > -5.0  # strictly inside the hull's extent
    steps = np.linalg.norm(np.diff(track, axis=0), axis=1)
    assert steps.max() < 0.2


def test_smoothing_that_cuts_a_corner_into_a_threat_is_repaired():
    # The polygon clears the disc (its corner vertex is 12.5 km from the centre, r = 11), but the
    # spline cuts the corner to about 10.3 km from it.
    sc = up.Scenario(start=(0, 50), goal=(100, 50), threats=[up.CircleThreat(50, 50, 11)])
    control = np.array([[0, 50], [25, 56], [50, 62.5], [75, 56], [100, 50]], dtype=float)
    assert sc.world.path_clearance(control, 0, 1) > 0
    raw = bspline_track(control)
    assert sc.world.path_clearance(raw, 0, 1) < 0
    track, how, clearance = smooth_checked(up._core.Problem(sc.world, sc.start, sc.goal, 0.0, 1.0), control)
    assert how in ("bspline+repair", "polyline")
    assert clearance >= 0 and sc.world.path_clearance(track, 0, 1) == clearance


def test_plan_result_path_is_the_checked_smooth_track(paper):
    r = up.plan(paper, up.PlannerConfig(seed=3, safety_margin=0.5))
    assert r.smoothing.startswith("bspline")
    assert len(r.path) > 10 * len(r.control_points)
    assert r.feasible and paper.world.path_clearance(r.path, 0, paper.uav_speed) >= 0.5
    assert r.length_km == pytest.approx(np.sum(np.linalg.norm(np.diff(r.path, axis=0), axis=1)), rel=1e-12)


def test_track_along_a_map_edge_stays_in_the_map():
    # Control points on the map's edge: rounding in the spline must not put samples outside it.
    sc = up.Scenario(start=(0, 0), goal=(100, 0), threats=[up.CircleThreat(50, 50, 5)])
    control = np.array([[0, 0], [10, 0], [30, 0.0], [55, 0], [80, 3], [100, 0]], dtype=float)
    track = bspline_track(control, spacing_km=0.05)
    assert sc.world.bounds_margin(track) >= 0.0


def test_check_track_agrees_with_per_segment_clearances(paper):
    # With a moving obstacle too: the one-call check against the segment-by-segment queries.
    mover = up.MovingObstacle(np.array([[60.0, 0.0], [60.0, 100.0]]), 3.0, t0=0.0, dt=1500.0)
    sc = paper.replace(moving=[mover])
    rng = np.random.default_rng(2)
    for _ in range(20):
        pts = np.vstack([sc.start, rng.uniform(0, 100, size=(30, 2)), sc.goal])
        times = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))]) / 0.1
        per_segment = np.minimum(
            sc.world.segment_clearances(pts), sc.world.moving_segment_clearances(pts, times)
        )
        for margin in (0.0, 2.0):
            clearance, violating = sc.world.check_track(pts, 0.0, 0.1, margin, None)
            assert clearance == per_segment.min()
            assert list(violating) == list(np.flatnonzero(per_segment < margin))


def test_a_spent_deadline_returns_the_checked_control_polygon(paper):
    # deadline_ms = 0: no time to smooth, so the track is the control polygon with the core's
    # exact clearance, and feasibility is what an independent check of that polygon says.
    r = up.plan(paper, up.PlannerConfig(seed=1, deadline_ms=0.0))
    assert r.smoothing == "polyline (deadline)" and r.reason.startswith("deadline")
    assert np.array_equal(r.path, r.control_points)
    exact = paper.world.path_clearance(r.path, 0.0, paper.uav_speed)
    assert r.min_clearance_km == exact and r.feasible == (exact >= 0.0 and r.bounds_margin_km >= 0.0)


def test_reference_de_boor_matches_scipys_bspline():
    # A second implementation of the second implementation: scipy's BSpline (imported only here;
    # the package evaluates the spline itself so that a first plan does not pay scipy's import).
    from scipy.interpolate import BSpline

    rng = np.random.default_rng(0)
    for n in range(4, 40):
        control = rng.uniform(0, 100, (n, 2))
        knots = np.concatenate([np.zeros(4), np.arange(1, n - 3) / (n - 3), np.ones(4)])
        u = np.concatenate([np.linspace(0, 1, 997), knots[3 : n + 1]])  # the knots themselves too
        np.testing.assert_allclose(
            reference_spline.de_boor(knots, control, 3, u), BSpline(knots, control, 3)(u), atol=1e-11
        )


def test_core_track_is_the_reference_bit_for_bit():
    # The core's sampling (rust/bspline.rs) against the Python it replaced, on random polygons of
    # every size, with repeated vertices, collinear runs, repeated points and a map edge touched.
    rng = np.random.default_rng(7)
    for trial in range(400):
        n = int(rng.integers(1, 30))
        control = rng.uniform(-50, 150, (n, 2))
        if trial % 5 == 1 and n > 2:
            control[1] = control[0]  # a repeated point: a zero-length leg
        if trial % 5 == 2:
            control[:, 1] = np.round(control[:, 1] / 40) * 40  # horizontal runs, an edge at y = 0
        multiplicity = rng.integers(1, 4, n) if trial % 2 else None
        spacing = float(rng.choice([0.05, 0.2, 1.0, 7.5]))
        expected = reference_spline.bspline_track(control, spacing, multiplicity)
        got = bspline_track(control, spacing, multiplicity)
        assert got.shape == expected.shape and np.array_equal(got, expected), trial


def test_core_track_matches_scipy_at_its_own_parameters():
    from scipy.interpolate import BSpline

    control = np.array([[0.0, 0.0], [3.0, 4.0], [7.0, -2.0], [9.0, 5.0], [12.0, 1.0], [15.0, 0.0]])
    track = bspline_track(control, spacing_km=0.3)
    n = len(control)
    knots = np.concatenate([np.zeros(4), np.arange(1, n - 3) / (n - 3), np.ones(4)])
    u = np.linspace(0, 1, len(track))
    np.testing.assert_allclose(track, BSpline(knots, control, 3)(u), atol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"spacing_km": 0.0}, "spacing_km"),
        ({"spacing_km": float("nan")}, "spacing_km"),
        ({"spacing_km": 1e-12}, "spacing_km"),
        ({"multiplicity": [1, 1]}, "multiplicity"),
        ({"multiplicity": [1, -1, 1, 1]}, "multiplicity[1]"),
    ],
)
def test_bad_sampling_is_refused_naming_the_field(kwargs, field):
    control = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [3.0, 1.0]])
    with pytest.raises(up.InvalidScenarioError, match=re.escape(field)):
        bspline_track(control, **kwargs)
