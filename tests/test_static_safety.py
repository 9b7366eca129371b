"""Terrain always wins: nothing the real-time loop flies enters a static threat, escapes are
searched turn-limited both ways, and every loss is reported as one."""

from __future__ import annotations

import math

import numpy as np
import pytest

import uavpso_rs as up
from uavpso_rs import escapes, routes
from uavpso_rs.adoption import Assessor, Candidate, choose, rank
from uavpso_rs.flown import FlownTrack
from uavpso_rs.prediction import Stacked
from uavpso_rs.simulation import losses_of

MARGIN = 0.5


SCALE = 2.45  # standard deviations at which a track keeps the margin


def candidate(kind="escape", near=1.0, full=1.0, static=1.0, length=10.0, sigmas=None):
    k = SCALE if sigmas is None else sigmas
    return Candidate(kind, np.zeros((2, 2)), near, full, static, length, k, k)


def test_a_track_into_a_static_threat_never_outranks_one_clear_of_them():
    # Whatever its separation from traffic, a track that enters a static threat ranks below one
    # that does not (even one that collides with the traffic).
    into_terrain = candidate(near=5.0, full=5.0, static=-0.01)
    collides = candidate(near=-2.0, full=-2.0, static=3.0, sigmas=-4.0)
    assert rank(collides, MARGIN, SCALE) > rank(into_terrain, MARGIN, SCALE)
    current = candidate("current", near=-1.0, full=-1.0, static=-0.5, sigmas=-1.0)
    assert choose(current, [into_terrain, collides], MARGIN, SCALE) is collides
    # Among tracks that all enter, the shallowest.
    deeper = candidate(static=-0.3, near=9.0, full=9.0)
    assert rank(candidate(static=-0.1, near=-5.0, full=-5.0, sigmas=-9.0), MARGIN, SCALE) > rank(
        deeper, MARGIN, SCALE
    )
    # Clear of both: the static margin counts with the traffic's confidence, up to the margin.
    assert rank(candidate(static=0.2), MARGIN, SCALE) < rank(candidate(static=0.4), MARGIN, SCALE)
    assert rank(candidate(static=0.6), MARGIN, SCALE) == rank(candidate(static=4.0), MARGIN, SCALE)
    # Half the static margin weighs as half the inflation's deviations.
    half = candidate(static=0.25).confidence(MARGIN, SCALE)
    assert half == pytest.approx((SCALE / 2, SCALE / 2))
    assert rank(candidate(static=0.25), MARGIN, SCALE) == rank(candidate(sigmas=SCALE / 2), MARGIN, SCALE)


def test_more_deviations_clear_wins_when_no_track_clears_the_inflated_region():
    # Two escapes both inside a fast obstacle's inflated region (negative km): the one farther from
    # its likely positions, in standard deviations, is chosen; a hair's gain does not switch.
    a = candidate(near=-8.0, full=-8.0, sigmas=0.8, length=30.0)
    b = candidate(near=-7.9, full=-7.9, sigmas=-0.2, length=10.0)
    current = candidate("current", near=-7.0, full=-7.0, sigmas=0.75)
    assert rank(a, MARGIN, SCALE) > rank(b, MARGIN, SCALE)
    assert choose(current, [a, b], MARGIN, SCALE) is current  # 0.05 deviations is no reason to switch
    assert choose(candidate("current", sigmas=0.5), [a, b], MARGIN, SCALE) is a


def test_the_fan_of_manoeuvres_is_where_the_polylines_say():
    # The closed-form positions of every manoeuvre match interpolation along its polyline.
    fan = escapes._Fan(np.array([3.0, 4.0]), np.array([0.6, 0.8]), 1.8)
    side, steps, _ = escapes._manoeuvres(fan.steps, 30.0)
    distance = np.linspace(0.0, 30.0, 301)
    positions = fan.positions(side, steps, distance)
    for k in range(0, len(side), 7):
        poly = fan.polyline(int(side[k]), int(steps[k]), 40.0)
        expected = FlownTrack(poly, 0.0, 1.0).at(distance)
        assert np.allclose(positions[k], expected, atol=1e-9)
    # Arcs turn on the radius, tangent to the heading, to the side asked.
    left = escapes.manoeuvre(np.zeros(2), np.array([1.0, 0.0]), 90.0, 2.0, 1.0)
    assert np.allclose(left[-2], [2.0, 2.0]) and np.allclose(left[-1], [2.0, 3.0])
    right = escapes.manoeuvre(np.zeros(2), np.array([1.0, 0.0]), -180.0, 2.0, 1.0)
    assert np.allclose(right[-2], [0.0, -4.0]) and np.allclose(right[-1], [-1.0, -4.0])
    assert len(escapes.turns_deg()) == 73 and {180.0, -180.0, 0.0} <= set(escapes.turns_deg())


def brute_force_best(assessor, position, heading, current, goal, radius, horizon_km):
    """Every manoeuvre completed with its tail and assessed exactly: the best by the policy's rank."""
    fan = escapes._Fan(position, heading, radius)
    side, steps, hold = escapes._manoeuvres(fan.steps, horizon_km)
    out = []
    for k in range(len(side)):
        move = fan.polyline(int(side[k]), int(steps[k]), float(hold[k]))
        out.append(assessor.assess("escape", routes.with_tail(assessor, move, current, goal, MARGIN)))
    return max(out, key=assessor.escape_rank)


@pytest.mark.parametrize("seed", range(4))
def test_the_bounded_escape_search_finds_the_best_completed_escape(seed):
    # The best-first search with its bound completes a handful of escapes; the best of all 219,
    # each completed and assessed, is found (a second implementation: brute force).
    rng = np.random.default_rng(seed)
    sc = up.Scenario.paper()
    world = sc.world.with_moving([])
    position = np.array([rng.uniform(30, 40), rng.uniform(30, 40)])
    while world.path_clearance(np.vstack([position, position]), 0.0, 1.0) < 2 * MARGIN:
        position = np.array([rng.uniform(30, 40), rng.uniform(30, 40)])
    heading = rng.normal(size=2)
    heading /= np.linalg.norm(heading)
    times = np.arange(0.0, 301.0)
    obstacles = []
    for _ in range(3):
        start = position + rng.uniform(-15, 15, 2)
        v = rng.uniform(-0.15, 0.15, 2)
        obstacles.append(start + v * times[:, None])
    # Regions of 1 km plus 2.45 standard deviations growing from 0.05 to 3 km.
    sigmas = np.tile(np.linspace(0.05, 3.0, len(times)), (3, 1))
    radii = 1.0 + SCALE * sigmas
    stacked = Stacked(times, np.stack(obstacles), radii, np.ones(3), sigmas, SCALE)
    assessor = Assessor(world, sc.bounds, stacked, 0.0, 0.1, MARGIN)
    goal = np.array(sc.goal)
    # The track flown now: clear of the static threats, as the loop's always is.
    current = world.shortest_route(
        tuple(position), sc.goal, MARGIN + routes.TAIL_SLACK_KM, routes.ROUTE_STEP_RAD
    )
    best = brute_force_best(assessor, position, heading, current, goal, 1.8, 30.0)
    # With a bound from every sample the search finds the best exactly ...
    found = escapes.search(assessor, position, heading, current, sc.goal, 1.8, 30.0, lambda p: p, stride=1)
    assert len(found) <= escapes.MAX_TAILS
    assert assessor.escape_rank(found[0]) == assessor.escape_rank(best)
    # ... and with the loop's coarser bound an escape as safe, at most a few per cent longer.
    fast = escapes.search(assessor, position, heading, current, sc.goal, 1.8, 30.0, lambda p: p)
    assert assessor.escape_rank(fast[0])[:3] == assessor.escape_rank(best)[:3]
    assert fast[0].length <= 1.03 * best.length


def corridor(walls_both_sides: bool, radius: float = 1.5, seen_from_s: float = 0.0) -> up.Scenario:
    """(0, 50) -> (100, 50) through a 4 km corridor between walls from x = 30 to 70 (the northern
    wall only when ``walls_both_sides`` is False), a head-on obstacle (closing at 0.3 km/s) in it."""
    north = up.PolygonThreat([[30.0, 52.0], [70.0, 52.0], [70.0, 60.0], [30.0, 60.0]])
    south = up.PolygonThreat([[30.0, 40.0], [70.0, 40.0], [70.0, 48.0], [30.0, 48.0]])
    threats = [north, south] if walls_both_sides else [north]
    obstacle = up.MovingObstacle(
        [[150.0, 50.0], [-650.0, 50.0]], radius, t0=0.0, dt=4000.0, detectable_from_s=seen_from_s
    )
    return up.Scenario((0.0, 50.0), (100.0, 50.0), threats, (-20.0, 120.0, 0.0, 100.0), 0.1, [obstacle])


def test_with_no_escape_clear_of_the_walls_the_loss_is_taken_and_reported():
    # Seen 15 km ahead when the UAV is 15 km into the corridor, the obstacle (3 km) fills it and
    # closes at 0.3 km/s: every escape that keeps its separation would enter a wall (the 1.9 km of
    # room each side of the axis is less than its radius, and it outruns a UAV that turns back).
    # Terrain wins: the UAV keeps clear of the walls, loses separation, and the result says so.
    r = up.simulate(corridor(walls_both_sides=True, radius=3.0, seen_from_s=450.0), seed=0)
    assert r.deepest_static_entry_km == 0.0 and r.min_static_clearance_km >= 0.0
    assert all(p.decision.static_clearance_km >= 0.0 for p in r.replans)
    lost = [loss for loss in r.losses if loss.kind == "separation"]
    assert r.min_separation_km < 0.0 and lost and not r.safe
    assert min(loss.depth_km for loss in lost) == pytest.approx(r.min_separation_km, abs=1e-9)
    assert r.reached_goal  # ... which alone says nothing of safety
    assert r.summary()["safe"] is False and r.summary()["losses"]


def test_an_escape_clear_of_the_wall_is_taken_where_one_exists():
    # One wall: the escape toward it would gain more room; the one away from it keeps clear of both.
    r = up.simulate(corridor(walls_both_sides=False), seed=0)
    assert r.deepest_static_entry_km == 0.0 and r.min_static_clearance_km >= 0.0
    assert r.min_separation_km > 0.0 and r.safe and r.reached_goal
    assert any(p.flown == "escape" for p in r.replans)


def test_losses_are_exact_on_hand_made_flights():
    # A straight flight through a circle of radius 2 at distance 1 from its centre: inside between
    # x = 10 -/+ sqrt(3), deepest 1 km inside; and past an obstacle crossing its path.
    sc = up.Scenario(
        (0.0, 0.0), (20.0, 0.0), [up.CircleThreat(10.0, 1.0, 2.0)], (-5.0, 25.0, -5.0, 25.0), 1.0
    )
    world = sc.world.with_moving([])
    t = np.arange(0.0, 21.0)
    uav = np.column_stack([t, t, np.zeros_like(t)])
    obstacle = np.column_stack([t, np.full_like(t, 15.0), 10.0 - t])  # at (15, 0) at t = 10
    losses = losses_of(uav, [obstacle], [0.5], world, sc.bounds)
    static = [loss for loss in losses if loss.kind == "static"]
    assert len(static) == 1
    assert static[0].depth_km == pytest.approx(-1.0, abs=1e-9)
    assert static[0].start_s == 8.0 and static[0].end_s == 12.0  # the segments concerned
    separation = [loss for loss in losses if loss.kind == "separation"]
    # Relative motion (t - 15, t - 10): closest at t = 12.5, sqrt(2 * 2.5^2) = 3.54 km: no loss.
    assert not separation
    close = np.column_stack([t, np.full_like(t, 15.0), 15.0 - t])  # meets the UAV at t = 15
    losses = losses_of(uav, [close], [0.5], world, sc.bounds)
    hit = [loss for loss in losses if loss.kind == "separation"]
    assert len(hit) == 1 and hit[0].depth_km == pytest.approx(-0.5) and hit[0].obstacle == 0
    off_map = np.column_stack([t, t, t * 1.5])  # leaves the map at y = 25, t = 16.7
    out = [loss for loss in losses_of(off_map, [], [], world, sc.bounds) if loss.kind == "bounds"]
    assert len(out) == 1 and out[0].start_s == 16.0 and out[0].depth_km == pytest.approx(25.0 - 30.0)


def test_an_initial_plan_into_a_static_threat_is_not_flown():
    # The paper's mode, seeded to a plan that cuts a threat: the loop flies the exact route instead.
    sc = up.Scenario.paper()
    config = up.PlannerConfig.paper(seed=0)
    bad = next(
        s
        for s in range(300)
        if not up.plan(sc, config.replace(seed=s, safety_margin=sc.simulation.safety_margin_km)).feasible
    )
    margin = sc.simulation.safety_margin_km
    initial = up.plan(sc, config.replace(seed=bad, safety_margin=margin))
    path = routes.initial_track(sc, routes.static_problem(sc, config.replace(safety_margin=margin)), initial)
    assert not initial.feasible
    clearance = sc.world.with_moving([]).path_clearance(np.ascontiguousarray(path), 0.0, 1.0)
    assert clearance >= sc.simulation.safety_margin_km * (1 - 1e-6)
    assert math.dist(path[0], sc.start) < 1e-9 and math.dist(path[-1], sc.goal) < 1e-9
