"""The real-time loop on the four encounter cases."""

from __future__ import annotations

import dataclasses
import math
import multiprocessing
import time

import numpy as np
import pytest

import uavpso_rs as up
from uavpso_rs.budget import ADOPTION_SHARE, ATTEMPT_US, MIN_BUDGET_SHARE, evaluation_us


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
    sc = up.named_scenario(f"paper-case{case}")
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
    sc = up.named_scenario("paper-case2")
    blind = sc.replace(simulation=dataclasses.replace(sc.simulation, sensor_range_km=1e-3))
    r = up.simulate(blind, seed=0)
    assert not r.replans and r.min_separation_km < 0


def test_deadline_handling_with_an_evaluation_budget():
    sc = up.named_scenario("paper-case3")
    tight = sc.replace(simulation=dataclasses.replace(sc.simulation, max_evaluations=60))
    r = up.simulate(tight, seed=0)
    assert r.replans
    for p in r.replans:
        assert p.evaluations <= 60  # the budget covers every attempt of a re-plan
    assert {p.status for p in r.replans} <= {"evaluation_budget", "evaluation_budget, guide_fallback"}
    assert r.min_separation_km > 0 and r.reached_goal


def test_same_seed_same_flight():
    sc = up.named_scenario("paper-case4")
    a = up.simulate(sc, seed=5)
    b = up.simulate(sc, seed=5)
    assert np.array_equal(a.uav_trajectory, b.uav_trajectory)


def test_tracking_records_predictions_near_the_truth():
    r = up.simulate(up.named_scenario("paper-case1"), seed=2)
    rows = r.tracking[0]
    assert rows.shape[1] == 7 and len(rows) > 50
    err = np.hypot(rows[:, 5] - rows[:, 1], rows[:, 6] - rows[:, 2])
    assert np.median(err[10:]) < 0.1


def _busy(seconds):
    end = time.perf_counter() + seconds
    x = 0
    while time.perf_counter() < end:
        x += 1


def test_same_seed_same_flight_on_a_loaded_machine():
    # Re-plans are bounded by evaluations, not the clock: two cores kept busy change nothing.
    sc = up.named_scenario("paper-case2")
    quiet = up.simulate(sc, seed=7)
    ctx = multiprocessing.get_context("spawn")
    load = [ctx.Process(target=_busy, args=(30.0,)) for _ in range(2)]
    for p in load:
        p.start()
    try:
        loaded = up.simulate(sc, seed=7)
    finally:
        for p in load:
            p.terminate()
            p.join()
    assert np.array_equal(quiet.uav_trajectory, loaded.uav_trajectory)
    assert [r.evaluations for r in quiet.replans] == [r.evaluations for r in loaded.replans]
    assert quiet.separation_per_obstacle_km == loaded.separation_per_obstacle_km
    assert quiet.clock == "simulated"


def crossing_scenario(count=3, seed=0, popup_km=None):
    """``count`` straight crossings of the route (0, 50) -> (100, 50), timed onto the UAV."""
    rng = np.random.default_rng(seed)
    moving = []
    for k in range(count):
        xc = 30.0 + 40.0 * k / max(count - 1, 1)
        angle = math.radians(rng.uniform(40.0, 140.0)) * (1 if k % 2 else -1)
        v = rng.uniform(0.05, 0.15) * np.array([math.cos(angle), math.sin(angle)])
        t = xc / 0.1
        moving.append(
            up.MovingObstacle(
                [np.array([xc, 50.0]) - v * t, np.array([xc, 50.0]) + v * 3000], 2.0, 0.0, t + 3000
            )
        )
    return up.Scenario((0.0, 50.0), (100.0, 50.0), (), (-50.0, 150.0, -50.0, 150.0), 0.1, moving)


def test_several_crossing_obstacles_keep_separation_and_the_exact_check_agrees():
    for seed in range(2):
        r = up.simulate(crossing_scenario(3, seed), seed=seed)
        assert r.reached_goal and r.min_separation_km > 0.0, (seed, r.separation_per_obstacle_km)
        # The rows are the true motion: a dense independent check never finds less than reported,
        # and finds no more than the travel between its own samples.
        assert dense_separation(r) >= r.min_separation_km - 1e-9
        assert dense_separation(r) <= r.min_separation_km + 0.02
        # Every obstacle that came in range was tracked (the tracker never reads the labels).
        seen = {
            i
            for i, o in enumerate(r.obstacle_trajectories)
            if np.min(np.hypot(*(r.uav_trajectory[:, 1:] - o[:, 1:]).T))
            < r.scenario.simulation.sensor_range_km
        }
        assert seen and set(r.track_sources.values()) == seen


def test_flown_trajectory_holds_every_vertex_of_the_tracks_flown():
    r = up.simulate(up.named_scenario("paper-case3"), seed=0)
    first = r.replans[0].time_s
    path, t0 = r.initial_plan.path, r.scenario.start_time
    times = t0 + np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))]) / r.scenario.uav_speed
    flown = r.uav_trajectory
    for t, p in zip(times, path, strict=True):
        if t < first:
            k = np.searchsorted(flown[:, 0], t)
            assert flown[k, 0] == pytest.approx(t, abs=1e-9) and np.allclose(flown[k, 1:], p, atol=1e-9)


def test_a_pop_up_head_on_is_escaped_even_when_no_plan_can_be_made():
    # One evaluation per re-plan: no plan clears it, so the loop must fly an escape rather than keep
    # the colliding track.
    sc = head_on_popup()
    starved = sc.replace(simulation=dataclasses.replace(sc.simulation, max_evaluations=1))
    r = up.simulate(starved, seed=0)
    assert r.min_separation_km > 0.0
    assert any(p.flown == "escape" for p in r.replans)
    assert all(p.time_s >= 450.0 for p in r.replans)  # nothing seen before it pops up
    blind = sc.replace(simulation=dataclasses.replace(sc.simulation, sensor_range_km=1e-3))
    assert up.simulate(blind, seed=0).min_separation_km < 0.0  # the encounter is real


def head_on_popup():
    """Visible at 10 km, closing at 0.2 km/s."""
    obstacle = up.MovingObstacle([[100.0, 50.2], [-300.0, 50.2]], 2.0, 0.0, 4000.0, detectable_from_s=450.0)
    return up.Scenario((0.0, 50.0), (100.0, 50.0), (), (-50.0, 150.0, -50.0, 150.0), 0.1, [obstacle])


def test_an_infeasible_replan_spends_its_whole_budget():
    # On the simulated clock a re-plan charges ATTEMPT_US per attempt and evaluation_us per
    # evaluation; an infeasible one keeps trying until less than MIN_BUDGET_SHARE is left.
    sc = head_on_popup()
    planning_us = (1 - ADOPTION_SHARE) * sc.simulation.budget_fraction * sc.simulation.period_s * 1e6
    infeasible = 0
    for p in up.simulate(sc, seed=0).replans:
        spent_us = p.attempts * ATTEMPT_US + p.evaluations * evaluation_us(1)
        assert spent_us <= planning_us + 1e-6
        if not p.feasible:
            infeasible += 1
            assert p.attempts > 1
            assert spent_us >= (1 - MIN_BUDGET_SHARE) * planning_us - ATTEMPT_US - evaluation_us(1)
    assert infeasible


def test_re_plans_keep_the_static_plans_distance_field_and_their_own_start():
    # The field is the goal's, the same from any start: built once with the off-line plan, kept by
    # every re-plan; the graphs and the guide are each re-plan's own.
    from uavpso_rs.realtime import RealtimePlanner

    loop = RealtimePlanner(up.named_scenario("paper-case2"), None, 0)
    initial = loop.guidance
    assert initial is not None and initial.has_field and not initial.reused_field
    while not loop.done and not loop.replans:
        loop.step()
    assert loop.replans and loop.guidance is not initial and loop.guidance.reused_field
    first = loop.replans[0]
    search = first.search
    assert search.feasible and math.dist(search.path[0], first.position) < 1e-9
    # The binding keeps a field only for the same static threats, goal, margin and band.
    here = loop.static.from_here(first.position, first.time_s)
    assert here.guidance(loop.config.core, reuse=initial).reused_field
    other = up.Scenario.paper().problem(loop.config.replace(safety_margin=0.3))
    assert not other.guidance(loop.config.replace(safety_margin=0.3).core, reuse=initial).reused_field


def test_wall_clock_mode_keeps_deadlines():
    r = up.simulate(up.named_scenario("paper-case4"), seed=0, clock="wall")
    assert r.clock == "wall" and r.reached_goal and r.min_separation_km > 0.0
    with pytest.raises(up.InvalidConfigError, match="clock"):
        up.simulate(up.named_scenario("paper-case4"), seed=0, clock="sundial")


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("predictor", "particle"),
        ("confidence", 1.0),
        ("confidence", 0.2),
        ("imm_turn_rates_deg_s", (3.0, -1.0)),
        ("imm_turn_rates_deg_s", 5.0),
        ("imm_q", 0.0),
        ("track_timeout_s", math.inf),
        ("escape_turn_radius_km", -1.0),
    ],
)
def test_bad_tracking_settings_are_refused_naming_the_field(field, value):
    with pytest.raises(up.InvalidScenarioError, match=f"simulation.{field}"):
        up.SimulationSettings(**{field: value})


def test_a_pop_up_time_must_be_finite_and_survives_a_file_round_trip(tmp_path):
    with pytest.raises(up.InvalidScenarioError, match="detectable_from_s"):
        up.MovingObstacle([[0.0, 0.0]], 1.0, detectable_from_s=math.nan)
    ob = up.MovingObstacle([[10.0, 10.0], [20.0, 10.0]], 1.0, 0.0, 100.0, detectable_from_s=42.0)
    sc = up.Scenario(
        (0.0, 0.0), (100.0, 100.0), moving=[ob], simulation=up.SimulationSettings(predictor="kalman")
    )
    sc.to_file(tmp_path / "s.toml")
    back = up.Scenario.from_file(tmp_path / "s.toml")
    assert back.moving[0].detectable_from_s == 42.0 and back.simulation == sc.simulation


# The avoidable losses (issue 21), each an encounter of benches/bench_encounters.py on which
# the loop of the session before lost separation (by 0.22, 1.19 and 0.16 km) although a turn on the
# escape radius, then straight, cleared the obstacle's true motion from the first re-plan for it.
AVOIDABLE = {
    "headon_fast": ([[300.0, 49.56], [-1700.0, 49.56]], 2.77, None, (-60.0, 320.0, -60.0, 160.0), 1),
    "popup_headon15": ([[175.0, 49.95], [-825.0, 49.95]], 2.53, 457.14, (-60.0, 160.0, -60.0, 160.0), 0),
    "popup_cross6": (
        [[50.0, 110.21665805167592], [50.0, -371.5166063617314]],
        2.860658693238391,
        461.70000000000005,
        (-60.0, 160.0, -60.0, 160.0),
        4,
    ),
}


@pytest.mark.parametrize("case", sorted(AVOIDABLE))
def test_losses_a_turn_limited_escape_avoids_do_not_happen(case):
    positions, radius, seen_from_s, bounds, seed = AVOIDABLE[case]
    obstacle = up.MovingObstacle(positions, radius, t0=0.0, dt=4000.0, detectable_from_s=seen_from_s)
    sc = up.Scenario((0.0, 50.0), (100.0, 50.0), (), bounds, 0.1, [obstacle])
    r = up.simulate(sc, seed=seed)
    assert r.min_separation_km > 0.0 and not r.losses and r.safe and r.reached_goal
