"""The real-time loop on the four encounter cases."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import uavpso_rs as up


def dense_separation(result):
    """An independent check: UAV and true obstacle positions at 20 points per period."""
    uav = result.uav_trajectory
    t = np.linspace(uav[0, 0], uav[-1, 0], 20 * len(uav))
    ux, uy = np.interp(t, uav[:, 0], uav[:, 1]), np.interp(t, uav[:, 0], uav[:, 2])
    seps = []
    for obstacle, radius in zip(result.scenario.moving, result.obstacle_radii, strict=True):
        o = np.array([obstacle.position_at(tk) for tk in t])
        seps.append(np.min(np.hypot(ux - o[:, 0], uy - o[:, 1])) - radius)
    return min(seps)


@pytest.mark.parametrize("case", [1, 2, 3, 4])
def test_loop_keeps_separation_and_reaches_the_goal(case):
    sc = up.Scenario.named(f"paper-case{case}")
    for seed in range(3):
        r = up.simulate(sc, seed=seed)
        assert r.reached_goal, (case, seed)
        assert r.min_separation_km > 0.0, (case, seed)
        assert dense_separation(r) >= r.min_separation_km - 1e-6
        assert r.min_static_clearance_km >= 0.0
        assert r.replans and r.replans[0].encounters[0].case == case
        assert r.uav_trajectory.shape[1] == 3 and r.obstacle_trajectories[0].shape == r.uav_trajectory.shape


def test_without_re_planning_the_original_track_collides():
    # Blind sensor: the loop flies the static plan, which the obstacle crosses.
    sc = up.Scenario.named("paper-case2")
    blind = sc.replace(simulation=dataclasses.replace(sc.simulation, sensor_range_km=1e-3))
    r = up.simulate(blind, seed=0)
    assert not r.replans and r.min_separation_km < 0


def test_deadline_handling_with_an_evaluation_budget():
    sc = up.Scenario.named("paper-case3")
    tight = sc.replace(simulation=dataclasses.replace(sc.simulation, max_evaluations=60))
    r = up.simulate(tight, seed=0)
    assert r.replans
    for p in r.replans:
        assert p.evaluations <= 60 * 2  # a restricted attempt and an unrestricted one at most
    assert {p.status for p in r.replans} <= {"evaluation_budget", "guide_fallback"}
    assert r.min_separation_km > 0 and r.reached_goal


def test_same_seed_same_flight():
    sc = up.Scenario.named("paper-case4")
    a = up.simulate(sc, seed=5)
    b = up.simulate(sc, seed=5)
    assert np.array_equal(a.uav_trajectory, b.uav_trajectory)


def test_tracking_records_predictions_near_the_truth():
    r = up.simulate(up.Scenario.named("paper-case1"), seed=2)
    rows = r.tracking[0]
    assert rows.shape[1] == 7 and len(rows) > 50
    err = np.hypot(rows[:, 5] - rows[:, 1], rows[:, 6] - rows[:, 2])
    assert np.median(err[10:]) < 0.1
