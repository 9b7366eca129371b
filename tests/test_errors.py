"""Bad input raises the package's ValueError subclasses, naming the field and the value."""

from __future__ import annotations

import math

import numpy as np
import pytest

import uavpso_rs as up


@pytest.mark.parametrize(
    ("build", "field"),
    [
        (lambda: up.CircleThreat(1, 2, "x"), "threat.r"),
        (
            lambda: up.Scenario(start=(0, 0), goal=(1, 1), threats=[up.CircleThreat(5, 5, -1)]),
            "threat.r = -1",
        ),
        (
            lambda: up.Scenario(start=(0, 0), goal=(1, 1), threats=[up.CircleThreat(5, 5, 0)]),
            "threat.r = 0",
        ),
        (
            lambda: up.Scenario(start=(0, 0), goal=(1, 1), threats=[up.EllipseThreat(5, 5, 2, -1)]),
            "threat.b",
        ),
        (lambda: up.Scenario(start=(math.nan, 0), goal=(1, 1)), "start[0] = NaN"),
        (lambda: up.Scenario(start=(0, 0), goal=(math.inf, 1)), "goal[0] = inf"),
        (lambda: up.Scenario(start=(-5, 0), goal=(1, 1)), "start"),
        (lambda: up.Scenario(start=(0, 0), goal=(0, 0)), "goal"),
        # Found by hypothesis: a goal 1e-306 km away passed construction and failed in planning.
        (lambda: up.Scenario(start=(0, 0), goal=(0, 1e-306)), "goal = (0, 1e-306): must differ from start"),
        (
            lambda: up.Scenario(start=(50, 50), goal=(1, 1), threats=[up.CircleThreat(50, 50, 5)]),
            "inside threats[0]",
        ),
        (lambda: up.Scenario(start=(0, 0), goal=(1, 1), uav_speed=0), "uav_speed = 0"),
        (lambda: up.Scenario(start=(0, 0), goal=(1, 1), uav_speed=-2), "uav_speed = -2"),
        (lambda: up.Scenario(start=(0, 0), goal=(1, 1), bounds=(0, -1, 0, 1)), "bounds.xmax"),
        (lambda: up.Scenario(start=(0, 0), goal=(1, 1), bounds=(0, 1)), "bounds"),
        (lambda: up.MovingObstacle(np.zeros((3, 4)), 1.0), "moving.positions"),
        (lambda: up.MovingObstacle(np.zeros((0, 2)), 1.0), "moving.positions"),
        (
            lambda: up.Scenario(start=(0, 0), goal=(1, 1), moving=[up.MovingObstacle([[5, 5]], -1.0)]),
            "moving.radius",
        ),
        (
            lambda: up.Scenario(start=(0, 0), goal=(1, 1), moving=[up.MovingObstacle([[5, math.nan]], 1.0)]),
            "moving.positions[0][1]",
        ),
        (lambda: up.named_scenario("nowhere"), "scenario = 'nowhere'"),
    ],
)
def test_bad_scenarios(build, field):
    with pytest.raises(up.InvalidScenarioError, match=None) as info:
        build()
    assert isinstance(info.value, ValueError)
    assert field in str(info.value), str(info.value)


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"particles": 0}, "particles = 0"),
        ({"particles": -3}, "particles = -3"),
        ({"iterations": 0}, "iterations = 0"),
        ({"control_points": 0}, "control_points = 0"),
        ({"block_size": 30}, "block_size = 30"),
        ({"algorithm": "genetic"}, "algorithm = 'genetic'"),
        ({"particles": 2.5}, "particles = 2.5"),
        ({"chaos": "yes"}, "chaos = 'yes'"),
        ({"safety_margin": -1.0}, "safety_margin = -1"),
        ({"deadline_ms": math.nan}, "deadline_ms = nan"),
        ({"w_min": 0.95}, "w_min = 0.95"),
        ({"mu": 5.0}, "mu = 5"),
        ({"danger_band": 0.0}, "danger_band = 0"),
        ({"seed": -1}, "seed = -1"),
        ({"field_cells": 1}, "field_cells = 1"),
    ],
)
def test_bad_configs(paper, changes, field):
    with pytest.raises(up.InvalidConfigError) as info:
        up.plan(paper, up.PlannerConfig(**changes))
    assert isinstance(info.value, ValueError)
    assert field in str(info.value), str(info.value)


def test_wrong_shapes_are_value_errors(paper):
    with pytest.raises(ValueError, match="points"):
        paper.world.path_clearance(np.zeros((3, 3)), 0.0, 1.0)
    with pytest.raises(ValueError, match="speed"):
        paper.world.path_clearance(np.zeros((3, 2)), 0.0, 0.0)


@pytest.mark.parametrize(
    ("build", "field"),
    [
        (lambda: up.Scenario(start=(0, 0), goal=(1, 1), threats=None), "threats = None"),
        (lambda: up.Scenario(start=(0, 0), goal=(1, 1), threats="abc"), "threats = 'abc'"),
        (lambda: up.Scenario(start=(0, 0), goal=(1, 1), moving=3), "moving = 3"),
        (
            lambda: up.Scenario(start=(0, 0), goal=(1, 1), threats=[up.CircleThreat(1e300, 5, 1)]),
            "threat.x = 1e300",
        ),
        (
            lambda: up.Scenario(start=(0, 0), goal=(1, 1), threats=[up.CircleThreat(50, 50, 1e7)]),
            "threat.r = 10000000: must not exceed",
        ),
        (lambda: up.Scenario(start=(0, 0), goal=(1, 1), bounds=(0, 1e300, 0, 100)), "bounds.xmax = 1e300"),
        (lambda: up.MovingObstacle([[0, 0], [1]], 1.0), "moving.positions"),
        (lambda: up.MovingObstacle("ab", 1.0), "moving.positions"),
    ],
)
def test_bad_containers_and_magnitudes(build, field):
    with pytest.raises(up.InvalidScenarioError) as info:
        build()
    assert field in str(info.value), str(info.value)


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"particles": 10**12}, "particles = 1000000000000: must be <= 100000"),
        ({"control_points": 10**9, "block_size": 5}, "control_points = 1000000000"),
        ({"iterations": 10**15}, "iterations = 1000000000000000"),
        ({"chaos_candidates": 10**9}, "chaos_candidates = 1000000000"),
        ({"deadline_ms": 1e300}, "deadline_ms = 1e+300"),
        ({"corridor": 1e300}, "corridor"),
        ({"safety_margin": 1e9}, "safety_margin"),
        ({"danger_band": 1e9}, "danger_band"),
        ({"weight_length": 1e300}, "weights.length = 1e300"),
    ],
)
def test_absurd_sizes_are_refused_before_anything_is_allocated(paper, changes, field):
    with pytest.raises(up.InvalidConfigError) as info:
        up.plan(paper, up.PlannerConfig(**changes))
    assert field in str(info.value), str(info.value)


@pytest.mark.parametrize(
    ("points", "field"),
    [
        ([["a", "b"]], "points = [['a', 'b']]"),
        ([[0, 0], [1]], "points"),
        (np.zeros((3, 3)), "points: shape (3, 3)"),
        ([[0, 0], [math.nan, 1]], "points[1][0] = nan"),
        ([[0, 0], [math.inf, 1]], "points[1][0] = inf"),
    ],
)
def test_bad_point_arrays(paper, points, field):
    with pytest.raises(up.InvalidScenarioError) as info:
        up.path_cost(paper, points)
    assert field in str(info.value), str(info.value)


def test_core_queries_refuse_non_finite_values(paper):
    pts = np.array([[0.0, 0.0], [10.0, 10.0]])
    with pytest.raises(up.InvalidScenarioError, match=r"points\[1\]\[1\] = NaN"):
        paper.world.segment_clearances(np.array([[0.0, 0.0], [1.0, math.nan]]))
    with pytest.raises(up.InvalidScenarioError, match="start_time = NaN"):
        paper.world.path_clearance(pts, math.nan, 1.0)
    with pytest.raises(up.InvalidScenarioError, match=r"times\[1\] = inf"):
        paper.world.moving_segment_clearances(pts, np.array([0.0, math.inf]))
    with pytest.raises(up.InvalidConfigError, match="budget_ms = -1"):
        paper.world.check_track(pts, 0.0, 1.0, 0.0, -1.0)
    with pytest.raises(up.InvalidConfigError, match="inflation = NaN"):
        paper.world.shortest_distance((0, 0), (1, 1), math.nan)


def test_other_entry_points_name_the_field(tmp_path):
    from uavpso_rs import export, terrain

    with pytest.raises(up.InvalidScenarioError, match=r"points_km\[0\]\[0\] = nan"):
        export.to_geodetic([[math.nan, 0.0]], (10.0, 0.0, 0.0))
    with pytest.raises(up.InvalidScenarioError, match="elevation"):
        terrain.threats_from_dem([["a"]], 1.0, 1.0)
    with pytest.raises(up.InvalidConfigError, match="seed = -1"):
        up.simulate(up.named_scenario("paper-case1"), seed=-1)
    with pytest.raises(up.InvalidScenarioError, match="file"):
        up.Scenario.from_file(tmp_path)  # a directory
    deep = tmp_path / "deep.toml"
    deep.write_text("x = " + "[" * 50_000 + "]" * 50_000 + "\n")
    with pytest.raises(up.InvalidScenarioError, match="not valid TOML"):
        up.Scenario.from_file(deep)


def test_a_3d_flight_check_names_its_altitude_profile():
    from uavpso_rs import flight

    sc = up.named_scenario("jacksboro-3d")
    track = [sc.start, sc.goal]
    with pytest.raises(up.InvalidConfigError, match="altitude_profile_m = None: a 3-D scenario"):
        flight.fly(track, sc)
    with pytest.raises(up.InvalidConfigError, match=r"altitude_profile_m: shape \(1,\): must be \(2,\)"):
        flight.fly(track, sc, altitude_profile_m=[900.0])
    with pytest.raises(up.InvalidConfigError, match=r"altitude_profile_m\[1\] = inf: must be finite"):
        flight.fly(track, sc, altitude_profile_m=[900.0, math.inf])


def test_the_problem_and_its_plans_name_the_field():
    from uavpso_rs.planner import plan_problem
    from uavpso_rs.spline import bspline_track

    sc = up.Scenario(start=(0.0, 0.0), goal=(100.0, 0.0), threats=[up.CircleThreat(50.0, 10.0, 4.0)])
    with pytest.raises(up.InvalidConfigError, match="observer = 42: must be callable"):
        up.plan(sc, up.PlannerConfig(seed=1), observer=42)
    with pytest.raises(up.InvalidConfigError, match="observe = 0: must be a count >= 1 or 'new_best'"):
        up.plan(sc, up.PlannerConfig(seed=1), observer=print, observe=0)
    with pytest.raises(
        up.InvalidConfigError, match=r"safety_margin = 0\.5.*make the problem with this config"
    ):
        plan_problem(sc.problem(), up.PlannerConfig(safety_margin=0.5))
    with pytest.raises(up.InvalidScenarioError, match=r"start = \(50, 10\): lies inside threats\[0\]"):
        sc.problem().from_here((50.0, 10.0), 0.0)
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    with pytest.raises(up.InvalidScenarioError, match="spacing_km = 1e-12: asks for"):
        bspline_track(square, spacing_km=1e-12)
