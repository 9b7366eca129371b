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
            "threats[0].r = -1",
        ),
        (
            lambda: up.Scenario(start=(0, 0), goal=(1, 1), threats=[up.CircleThreat(5, 5, 0)]),
            "threats[0].r = 0",
        ),
        (
            lambda: up.Scenario(start=(0, 0), goal=(1, 1), threats=[up.EllipseThreat(5, 5, 2, -1)]),
            "threats[0].b",
        ),
        (lambda: up.Scenario(start=(math.nan, 0), goal=(1, 1)), "start[0] = NaN"),
        (lambda: up.Scenario(start=(0, 0), goal=(math.inf, 1)), "goal[0] = inf"),
        (lambda: up.Scenario(start=(-5, 0), goal=(1, 1)), "start"),
        (lambda: up.Scenario(start=(0, 0), goal=(0, 0)), "goal"),
        (
            lambda: up.Scenario(start=(50, 50), goal=(1, 1), threats=[up.CircleThreat(50, 50, 5)]),
            "inside threats[0]",
        ),
        (lambda: up.Scenario(start=(0, 0), goal=(1, 1), uav_speed=0), "uav_speed = 0"),
        (lambda: up.Scenario(start=(0, 0), goal=(1, 1), uav_speed=-2), "uav_speed = -2"),
        (lambda: up.Scenario(start=(0, 0), goal=(1, 1), bounds=(0, -1, 0, 1)), "bounds.xmax"),
        (lambda: up.Scenario(start=(0, 0), goal=(1, 1), bounds=(0, 1)), "bounds"),
        (lambda: up.MovingObstacle(np.zeros((3, 3)), 1.0), "moving.positions"),
        (lambda: up.MovingObstacle(np.zeros((0, 2)), 1.0), "moving.positions"),
        (
            lambda: up.Scenario(start=(0, 0), goal=(1, 1), moving=[up.MovingObstacle([[5, 5]], -1.0)]),
            "moving[0].radius",
        ),
        (
            lambda: up.Scenario(start=(0, 0), goal=(1, 1), moving=[up.MovingObstacle([[5, math.nan]], 1.0)]),
            "moving[0].positions[0][1]",
        ),
        (lambda: up.Scenario.named("nowhere"), "scenario = 'nowhere'"),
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
        ({"deadline_ms": math.nan}, "deadline_ms = NaN"),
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
