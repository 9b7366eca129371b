"""Flyable tracks: the vehicle's turn radius in planning and re-planning, checked against closed-form
geometry and an independent measure of the radius of curvature."""

from __future__ import annotations

import math
import pickle
import statistics

import numpy as np
import pytest
import reference_fillet

import uavpso_rs as up
from uavpso_rs import flyable, maps, reference
from uavpso_rs.polyline import douglas_peucker_levels

R = 1.8


def radii(path) -> np.ndarray:
    """A second measure: the circle through three consecutive turning points by solving for its centre
    (points on straight stretches, turning by under 1e-9 rad, skipped)."""
    p = np.asarray(path, dtype=float)
    p = p[np.r_[True, np.any(np.diff(p, axis=0) != 0, axis=1)]]
    keep = [0]
    for i in range(1, len(p) - 1):
        u, v = p[i] - p[keep[-1]], p[i + 1] - p[i]
        if abs(math.atan2(u[0] * v[1] - u[1] * v[0], u @ v)) > 1e-9:
            keep.append(i)
    keep.append(len(p) - 1)
    p = p[keep]
    out = []
    for a, b, c in zip(p[:-2], p[1:-1], p[2:], strict=True):
        m = np.array([b - a, c - b]) * 2.0
        rhs = np.array([b @ b - a @ a, c @ c - b @ b])
        if abs(np.linalg.det(m)) < 1e-300:
            continue
        centre = np.linalg.solve(m, rhs)
        out.append(np.linalg.norm(a - centre))
    return np.array(out)


def test_turn_radius_from_speed_and_bank():
    # r = v^2 / (g tan(bank)): 100 m/s at 30 degrees.
    assert flyable.turn_radius_km(0.1, 30.0) == pytest.approx(
        100.0**2 / (9.80665 * math.tan(math.pi / 6)) / 1000
    )
    assert flyable.turn_radius_km(0.1, 30.0) == pytest.approx(1.766, abs=1e-3)
    with pytest.raises(up.InvalidScenarioError, match="bank_deg"):
        flyable.turn_radius_km(0.1, 90.0)


def test_radius_measure_on_a_circle_and_on_sampled_legs():
    a = np.linspace(0, 2.0, 40)
    arc = np.column_stack([3 + 5 * np.cos(a), -1 + 5 * np.sin(a)])
    assert flyable.curvature_radii(arc) == pytest.approx(np.full(38, 5.0))
    # A position sampled in the middle of a leg does not change the measure.
    denser = np.insert(arc, 11, 0.5 * (arc[10] + arc[11]), axis=0)
    assert flyable.min_turn_radius(denser) == pytest.approx(5.0)
    assert flyable.min_turn_radius([[0, 0], [1, 0], [2, 0], [5, 0]]) == math.inf


def test_a_corner_measures_radius_zero_however_long_its_legs():
    # The circumradius of the turning points alone grows with the legs: 7.07 km for this right angle.
    for leg in (0.5, 10.0, 1000.0):
        corner = [[0.0, 0.0], [leg, 0.0], [leg, leg]]
        assert flyable.min_turn_radius(corner) == 0.0
        on_legs = [[0.0, 0.0], [0.3 * leg, 0.0], [0.9 * leg, 0.0], [leg, 0.0], [leg, 0.5 * leg], [leg, leg]]
        assert flyable.min_turn_radius(on_legs) == 0.0
    # Just over the curve bound is a corner, just under it a (very wide) turn.
    for turn, expected_zero in (
        (flyable.MAX_CURVE_TURN_RAD * 1.001, True),
        (flyable.MAX_CURVE_TURN_RAD * 0.999, False),
    ):
        bent = [[0.0, 0.0], [1.0, 0.0], [1.0 + math.cos(turn), math.sin(turn)]]
        assert (flyable.min_turn_radius(bent) == 0.0) == expected_zero


@pytest.mark.parametrize("seed", range(5))
def test_any_curve_sampling_of_a_circle_measures_its_radius(seed):
    # Random, uneven steps (each turning by at most the curve bound), points added on the chords.
    rng = np.random.default_rng(seed)
    radius = rng.uniform(0.2, 20.0)
    steps = rng.uniform(0.05, 1.0, 200) * flyable.MAX_CURVE_TURN_RAD
    a = rng.uniform(0, 2 * math.pi) + np.r_[0.0, np.cumsum(steps)]
    a = a[a < a[0] + 1.9 * math.pi]
    pts = np.column_stack([np.cos(a), np.sin(a)]) * radius + rng.uniform(-50, 50, 2)
    k = rng.integers(0, len(pts) - 1, 20)
    pts = np.insert(pts, k + 1, 0.5 * (pts[k] + pts[k + 1]), axis=0)
    assert flyable.min_turn_radius(pts) == pytest.approx(radius, rel=1e-6)


def test_fillet_of_a_right_angle_is_the_closed_form_arc():
    path = flyable.fillet([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]], R)
    centre = np.array([10.0 - R, R])  # tangent to both legs, R from each
    on_arc = (path[:, 0] >= 10.0 - R - 1e-12) & (path[:, 1] <= R + 1e-12)
    assert np.allclose(np.linalg.norm(path[on_arc] - centre, axis=1), R)
    assert any(np.allclose(p, (10.0 - R, 0.0)) for p in path) and any(np.allclose(p, (10.0, R)) for p in path)
    assert radii(path).min() == pytest.approx(R)
    length = 10 - R + 10 - R + 0.5 * math.pi * R
    assert np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)) == pytest.approx(length, rel=1e-4)


def test_fillet_leaves_the_start_on_its_heading():
    path = flyable.fillet([[0.0, 0.0], [20.0, 20.0]], R, start_heading=0.0)
    first = path[1] - path[0]
    assert abs(math.atan2(first[1], first[0])) < 0.02
    assert radii(path).min() >= R * (1 - 1e-9)
    # A goal inside the left turning circle is reached by the right turn, the long way round.
    loop = flyable.fillet([[0.0, 0.0], [0.5, 1.0]], R, start_heading=0.0)
    assert np.allclose(loop[-1], (0.5, 1.0)) and radii(loop).min() >= R * (1 - 1e-9)
    assert loop[:, 1].min() < -2 * R + 0.01  # it went round the right circle (centre (0, -R))


def test_paper_map_with_a_turn_radius():
    sc = up.Scenario.paper().replace(min_turn_radius_km=R)
    optimum, _ = reference.shortest_path(sc)
    for seed in range(3):
        r = up.plan(sc, up.PlannerConfig(seed=seed))
        assert r.feasible and sc.world.path_clearance(r.path, 0.0, sc.uav_speed) >= 0.0
        assert radii(r.path).min() >= R
        assert r.min_turn_radius_km == pytest.approx(radii(r.path).min(), rel=0.02)
        assert r.gap(optimum) <= 0.03
    paper = up.plan(sc, up.PlannerConfig.paper().replace(seed=1))
    assert paper.feasible and radii(paper.path).min() >= R
    loose = up.plan(up.Scenario.paper(), up.PlannerConfig.paper().replace(seed=1))
    assert loose.turn_radius_limit_km is None and loose.min_turn_radius_km < R  # the paper's own corners


@pytest.mark.parametrize("family", maps.FAMILIES)
def test_random_families_with_a_turn_radius(family):
    gaps = []
    for seed in range(2):
        sc = maps.random_map(seed, family)
        optimum, _ = reference.shortest_path(sc)
        sc = sc.replace(min_turn_radius_km=R)
        r = up.plan(sc, up.PlannerConfig(seed=0))
        assert r.feasible, (seed, r.status)
        assert sc.world.path_clearance(r.path, 0.0, sc.uav_speed) >= 0.0
        assert radii(r.path).min() >= R
        gaps.append(r.gap(optimum))
    assert statistics.median(gaps) <= 0.03


def test_a_start_heading_is_kept_and_an_impossible_turn_is_reported():
    sc = up.Scenario.paper().replace(min_turn_radius_km=R, start_heading_rad=math.pi / 2)
    r = up.plan(sc, up.PlannerConfig(seed=0))
    first = r.path[1] - r.path[0]
    assert r.feasible and abs(math.atan2(first[1], first[0]) - math.pi / 2) < 0.02
    assert radii(r.path).min() >= R
    # Heading west 1 km from the map's west edge: no turn of 1.8 km stays on the map.
    blocked = up.Scenario(
        (1.0, 50.0), (90.0, 50.0), bounds=(0, 100, 0, 100), min_turn_radius_km=R, start_heading_rad=math.pi
    )
    r = up.plan(blocked, up.PlannerConfig(seed=0))
    assert not r.feasible and r.status == up.PlannerStatus.INFEASIBLE
    assert r.reason.endswith("turn_radius_infeasible")


@pytest.mark.parametrize("case", [1, 2, 3, 4])
def test_encounters_with_a_turn_radius_keep_it_across_replans(case):
    sc = up.paper_case(case).replace(min_turn_radius_km=R)
    flight = up.simulate(sc, seed=0)
    assert flight.reached_goal and flight.min_separation_km >= 0.0 and flight.min_static_clearance_km >= 0.0
    assert flight.replans  # the obstacle was met and re-planned around
    assert radii(flight.uav_trajectory[:, 1:]).min() >= R
    assert flight.min_turn_radius_km == pytest.approx(radii(flight.uav_trajectory[:, 1:]).min(), rel=1e-6)


def test_turn_radius_fields_are_values(tmp_path):
    sc = up.Scenario.paper().replace(min_turn_radius_km=R, start_heading_rad=0.5)
    sc.to_file(tmp_path / "t.toml")
    assert up.Scenario.from_file(tmp_path / "t.toml") == sc
    assert pickle.loads(pickle.dumps(sc)) == sc and sc != up.Scenario.paper()
    for kwargs, field in [
        ({"min_turn_radius_km": 0.0}, "min_turn_radius_km"),
        ({"min_turn_radius_km": math.inf}, "min_turn_radius_km"),
        ({"start_heading_rad": 7.0}, "start_heading_rad"),
        ({"start_heading_rad": "north"}, "start_heading_rad"),
    ]:
        with pytest.raises(up.InvalidScenarioError, match=field):
            up.Scenario.paper().replace(**kwargs)


def _random_polylines(rng: np.random.Generator, count: int) -> list[np.ndarray]:
    out = []
    for _ in range(count):
        k = int(rng.integers(2, 12))
        pts = np.cumsum(rng.normal(size=(k, 2)) * rng.choice([0.05, 0.5, 3.0]), axis=0)
        if rng.random() < 0.2:
            pts[rng.integers(0, k)] = pts[rng.integers(0, k)]  # repeats, some not consecutive
        out.append(pts)
    return out


def test_the_core_fillet_is_the_python_reference_bit_for_bit():
    rng = np.random.default_rng(7)
    flown = 0
    for pts in _random_polylines(rng, 600):
        radius = float(rng.choice([0.01, 0.16, 0.5, 1.8, 5.0]))
        heading = None if rng.random() < 0.3 else float(rng.uniform(-4.0, 4.0))
        expected = reference_fillet.fillet(pts, radius, heading)
        got = flyable.fillet(pts, radius, heading)
        assert (expected is None) == (got is None)
        if got is not None:
            flown += 1
            assert got.shape == expected.shape and np.array_equal(got, expected)
    assert flown > 400


def test_the_core_curvature_is_the_python_reference_bit_for_bit():
    rng = np.random.default_rng(8)
    for pts in _random_polylines(rng, 300):
        assert np.array_equal(flyable.curvature_radii(pts), reference_fillet.curvature_radii(pts))
    for k in (3, 10, 60):
        a = np.linspace(0.0, rng.uniform(0.1, 6.0), k)
        circle = 1.7 * np.column_stack([np.cos(a), np.sin(a)])
        assert np.array_equal(flyable.curvature_radii(circle), reference_fillet.curvature_radii(circle))


def test_fillet_refuses_bad_input_naming_the_field():
    with pytest.raises(up.InvalidScenarioError, match=r"polyline\[1\]\[0\]"):
        flyable.fillet([[0.0, 0.0], [math.nan, 1.0]], 1.0)
    with pytest.raises(up.InvalidScenarioError, match="radius"):
        flyable.fillet([[0.0, 0.0], [1.0, 1.0]], 0.0)
    with pytest.raises(up.InvalidScenarioError, match="start_heading"):
        flyable.fillet([[0.0, 0.0], [1.0, 1.0]], 1.0, math.inf)


def test_thinning_at_several_tolerances_is_thinning_at_each():
    rng = np.random.default_rng(9)
    tolerances = (0.01, 0.03, 0.1, 0.3, 1.0)
    for _ in range(200):
        pts = np.cumsum(rng.normal(size=(int(rng.integers(1, 80)), 2)) * 0.1, axis=0)
        levels = douglas_peucker_levels(pts, tolerances)
        assert levels == [reference_fillet.douglas_peucker(pts, tol) for tol in tolerances]
