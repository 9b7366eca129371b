"""One planning query, built once (``uavpso_rs.Problem``): its values are the scenario's and the
config's, its methods answer as the scenario's plan, cost and exact check do, and it refuses bad
input where it is made, naming the field."""

from __future__ import annotations

import math

import numpy as np
import pytest

import uavpso_rs as up
from uavpso_rs.planner import plan_problem


def _disc_scenario() -> up.Scenario:
    return up.Scenario(start=(0.0, 0.0), goal=(100.0, 0.0), threats=[up.CircleThreat(50.0, 10.0, 4.0)])


def test_the_problem_holds_the_scenario_and_the_configs_values_and_is_built_once():
    sc = up.Scenario.paper()
    config = up.PlannerConfig(safety_margin=0.25, weight_turn=0.7)
    p = sc.problem(config)
    assert p is sc.problem(config.replace(seed=9, particles=11))  # search settings do not enter it
    assert p is not sc.problem()
    assert (p.start, p.goal, p.start_time, p.speed) == (sc.start, sc.goal, sc.start_time, sc.uav_speed)
    assert p.safety_margin == 0.25 and p.weights == config.weights() and p.vertical is None


def test_a_plan_of_the_problem_is_the_scenarios_plan():
    sc = up.Scenario.paper()
    config = up.PlannerConfig(seed=3)
    through_scenario = up.plan(sc, config)
    through_problem = plan_problem(sc.problem(config), config)
    assert np.array_equal(through_problem.path, through_scenario.path)
    assert through_problem.cost == through_scenario.cost
    assert through_problem.evaluations == through_scenario.evaluations


def test_check_track_and_cost_against_closed_form_geometry():
    sc = _disc_scenario()
    p = sc.problem(up.PlannerConfig(safety_margin=1.0))
    # A straight line at y = 0 passes the disc (centre (50, 10), radius 4) 10 - 4 = 6 km away.
    line = np.array([[0.0, 0.0], [50.0, 0.0], [100.0, 0.0]])
    clearance, violating = p.check_track(line)
    assert clearance == pytest.approx(6.0, abs=1e-12) and len(violating) == 0
    # Through the disc: 10 km deep at its centre's foot, inside by 4 - 0 = ... the centre itself.
    through = np.array([[0.0, 0.0], [50.0, 10.0], [100.0, 0.0]])
    clearance, violating = p.check_track(through)
    assert clearance == pytest.approx(-4.0, abs=1e-12) and set(violating) == {0, 1}
    cost = p.cost(line)
    assert cost[0] == pytest.approx(100.0, abs=1e-12)  # length
    assert cost[3] == 0.0  # no violation
    assert up.path_cost(sc, line, up.PlannerConfig(safety_margin=1.0))["cost"] == cost[4]


def test_with_moving_and_from_here_make_the_re_plans_problem():
    sc = _disc_scenario()
    static = sc.problem()
    here = static.from_here((20.0, 0.0), 100.0)
    assert (here.start, here.start_time, here.goal) == ((20.0, 0.0), 100.0, sc.goal)
    # An obstacle of radius 1 km parked at (60, 0): one position, held after its last sample.
    parked = np.array([[60.0, 0.0]])
    moving = here.with_moving([(parked, 1.0, 0.0, 1.0)])
    line = np.array([[20.0, 0.0], [100.0, 0.0]])
    assert here.check_track(line)[0] == pytest.approx(6.0, abs=1e-12)
    clearance, _ = moving.check_track(line)
    assert clearance == pytest.approx(-1.0, abs=1e-6)
    assert moving.world.has_moving() and not here.world.has_moving()
    assert (moving.start, moving.start_time, moving.safety_margin) == (here.start, here.start_time, 0.0)


def test_bad_problems_are_refused_naming_the_field():
    sc = _disc_scenario()
    p = sc.problem()
    with pytest.raises(up.InvalidScenarioError, match=r"start.*inside threats\[0\]"):
        p.from_here((50.0, 10.0), 0.0)
    with pytest.raises(up.InvalidScenarioError, match=r"start\[0\]"):
        p.from_here((math.nan, 0.0), 0.0)
    with pytest.raises(up.InvalidScenarioError, match="start_time"):
        p.from_here((1.0, 0.0), math.inf)
    with pytest.raises(up.InvalidScenarioError, match="uav_speed"):
        up.Problem(sc.world, sc.start, sc.goal, 0.0, 0.0)
    with pytest.raises(up.InvalidConfigError, match="safety_margin = -1"):
        up.Problem(sc.world, sc.start, sc.goal, 0.0, 0.1, -1.0)
    with pytest.raises(up.InvalidConfigError, match="margin = NaN"):
        p.check_track(np.array([[0.0, 0.0], [1.0, 0.0]]), None, math.nan)
    with pytest.raises(up.InvalidConfigError, match="safety_margin"):
        plan_problem(p, up.PlannerConfig(safety_margin=0.5))


def test_a_three_d_problem_carries_its_vertical_part_and_refuses_a_start_without_altitude():
    dem = up.terrain.Dem(np.full((4, 4), 100.0), 1.0)
    sc = up.Scenario(
        start=(0.5, 0.5),
        goal=(3.5, 3.5),
        threats=[],
        bounds=(0, 4, 0, 4),
        terrain=dem,
        agl_limits_m=(30.0, 120.0),
    )
    p = sc.problem()
    assert p.vertical is not None
    with pytest.raises(up.InvalidScenarioError, match="position"):
        p.from_here((1.0, 1.0), 10.0)
