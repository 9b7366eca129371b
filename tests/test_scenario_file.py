"""TOML scenario files: round trip, the shipped examples, and errors that name the field."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import uavpso_rs as up

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def test_round_trip(tmp_path):
    sc = up.named_scenario("paper-case3")
    path = tmp_path / "s.toml"
    sc.to_file(path)
    back = up.Scenario.from_file(path)
    assert back.threats == sc.threats and back.start == sc.start and back.goal == sc.goal
    assert np.array_equal(back.moving[0].positions, sc.moving[0].positions)
    assert back.simulation == sc.simulation and back.name == sc.name


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.toml")), ids=lambda p: p.name)
def test_shipped_scenarios_load_and_plan(path):
    sc = up.Scenario.from_file(path)
    assert up.plan(sc.replace(moving=()), up.PlannerConfig(seed=0)).feasible


def test_turning_obstacle_follows_a_circle(tmp_path):
    text = """
start = [0.0, 0.0]
goal = [100.0, 100.0]
[[moving]]
radius = 2.0
start = [50.0, 50.0]
velocity = [0.1, 0.0]
turn_rate = 0.01
duration = 600.0
"""
    (tmp_path / "turn.toml").write_text(text)
    m = up.Scenario.from_file(tmp_path / "turn.toml").moving[0]
    # Speed 0.1 km/s at 0.01 rad/s: a circle of radius 10 km centred at (50, 60).
    for t in (0.0, 100.0, 314.0, 500.0):
        assert np.hypot(*(m.position_at(t) - [50.0, 60.0])) == pytest.approx(10.0, abs=1e-3)


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("goal = [1, 1]", "scenario.start: missing"),
        ("start = [0, 0]\ngoal = [1, 1]\nspeed = 3", "scenario.speed: unknown key"),
        (
            "start = [0, 0]\ngoal = [1, 1]\n[[threats]]\nkind = 'circle'\nx = 5\ny = 5",
            "threats[0].r: missing",
        ),
        (
            "start = [0, 0]\ngoal = [1, 1]\n[[threats]]\nkind = 'circle'\nx = 5\ny = 5\nr = 'big'",
            "threats[0].r = 'big'",
        ),
        (
            "start = [0, 0]\ngoal = [1, 1]\n[[threats]]\nkind = 'circle'\nx = 5\ny = 5\nr = -2",
            "threats[0].r = -2",
        ),
        ("start = [0, 0]\ngoal = [1, 1]\n[[threats]]\nkind = 'square'\nx = 5", "threats[0].kind = 'square'"),
        (
            "start = [0, 0]\ngoal = [1, 1]\n[[moving]]\nradius = 1\nstart = [5, 5]",
            "moving[0].velocity: missing",
        ),
        (
            "start = [0, 0]\ngoal = [1, 1]\n[[moving]]\nradius = 1\npositions = [[1, 2, 3]]",
            "moving[0].positions[0]",
        ),
        ("start = [0, 0]\ngoal = [1, 1]\n[simulation]\nperiod_s = 0", "simulation.period_s = 0"),
        ("start = [0, 0]\ngoal = [1, 1]\n[simulation]\nwarp = 9", "simulation.warp: unknown key"),
        ("start = [0, 0]\ngoal = [1, 1]\nbounds = [0, 1]", "bounds"),
        ("start = [0, 0\ngoal = [1, 1]", "not valid TOML"),
        ("start = [0, 0]\ngoal = [1, 1]\nthreats = 5", "threats = 5"),
    ],
)
def test_bad_files_name_the_field(tmp_path, text, field):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(up.InvalidScenarioError) as info:
        up.Scenario.from_file(path)
    assert field in str(info.value), str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(up.InvalidScenarioError, match="file"):
        up.Scenario.from_file(tmp_path / "nope.toml")
