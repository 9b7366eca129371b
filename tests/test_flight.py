"""The closed-loop flight check: short scaled tracks flown by JSBSim's c172x (seconds each)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import uavpso_rs as up
from uavpso_rs import flight, flyable

# A 12 km map flown at 51.4 m/s (100 kt) with uav_speed 0.0514 km/s: scale 1, no scaling at all.
SPEED = 100 * flight.KNOT_MS / 1000.0
RADIUS = flyable.turn_radius_km(SPEED, 10.0)  # 1.53 km: a 10 degree bank


def scenario(threats=()):
    return up.Scenario((0.5, 0.5), (11.5, 11.5), threats, bounds=(0, 12, 0, 12), uav_speed=SPEED)


def test_a_smooth_track_is_followed_within_metres():
    track = flyable.fillet([[0.5, 0.5], [9.0, 0.5], [11.5, 11.5]], RADIUS)
    check = flight.fly(track, scenario())
    assert check.scale == pytest.approx(1.0)
    assert check.reached_goal
    assert check.max_cross_track_m <= 5.0
    assert 8.0 <= np.abs(check.bank_deg).max() <= 15.0  # the turn is flown at about its 10 degrees


def test_a_corner_costs_cross_track_error_and_saturates_the_bank():
    check = flight.fly(np.array([[0.5, 0.5], [9.0, 0.5], [11.5, 11.5]]), scenario())
    assert check.max_cross_track_m > 20.0
    assert np.abs(check.bank_deg).max() > 29.0


def test_flown_clearance_against_closed_form_distances():
    threat = up.CircleThreat(6.0, 3.0, 1.5)
    track = flyable.fillet([[0.5, 0.5], [9.0, 0.5], [11.5, 11.5]], RADIUS)
    check = flight.fly(track, scenario([threat]))
    flown = check.flown_km[:, 1:]
    # Vertices' distances bound the polyline's from above; dense rows make them close.
    vertex = np.min(np.hypot(flown[:, 0] - 6.0, flown[:, 1] - 3.0)) - 1.5
    assert check.clearance_km[0] <= vertex + 1e-12
    assert check.clearance_km[0] == pytest.approx(vertex, abs=0.01)
    assert check.min_clearance_km > 0


def test_scaling_matches_bank_angles():
    # Planned at 100 m/s: the track is scaled by (51.4 / 100)^2 and the same turn needs the same bank.
    sc = up.Scenario((1.0, 1.0), (40.0, 40.0), bounds=(0, 45, 0, 45), uav_speed=0.1)
    r = flyable.turn_radius_km(0.1, 10.0)
    track = flyable.fillet([[1.0, 1.0], [38.0, 1.0], [40.0, 40.0]], r)
    check = flight.fly(track, sc)
    assert check.scale == pytest.approx((100 * flight.KNOT_MS / 100.0) ** 2)
    assert abs(np.abs(check.bank_deg).max() - 10.0) < 3.0
    assert check.max_cross_track_m <= 5.0


def test_bad_values():
    with pytest.raises(up.InvalidConfigError, match="speed_kts"):
        flight.fly([[0.5, 0.5], [5, 5]], scenario(), speed_kts=-1.0)
    with pytest.raises(up.InvalidConfigError, match="aircraft"):
        flight.fly([[0.5, 0.5], [5, 5]], scenario(), aircraft="no-such-plane")
    assert math.isfinite(flyable.turn_radius_km(SPEED, 20.0))


def test_a_flight_writes_nothing_into_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    flight.fly(np.array([[0.5, 0.5], [3.0, 0.5]]), scenario())
    assert list(tmp_path.iterdir()) == []  # JSBSim's models log a CSV there unless told not to


# Three dimensions: a 12 x 12 km DEM of 0.1 km cells, ground at 200 m, flown along y = 6 km.
GROUND_M = 200.0
LINE = np.column_stack([np.linspace(0.5, 11.5, 111), np.full(111, 6.0)])


def scenario_3d(ground: np.ndarray | None = None) -> up.Scenario:
    z = np.full((120, 120), GROUND_M) if ground is None else ground
    return up.Scenario(
        (0.5, 6.0),
        (11.5, 6.0),
        bounds=(0, 12, 0, 12),
        uav_speed=SPEED,
        terrain=up.terrain.Dem(z, 0.1),
        agl_limits_m=(30.0, 600.0),
        max_climb_deg=15.0,
        max_descent_deg=15.0,
    )


def climbing(x: np.ndarray, start_m: float, begin_km: float, end_km: float, deg: float) -> np.ndarray:
    """Level at ``start_m`` until ``begin_km``, climbing at ``deg`` until ``end_km``, then level."""
    return start_m + 1000.0 * np.tan(math.radians(deg)) * (np.clip(x, begin_km, end_km) - begin_km)


def test_a_gentle_climb_is_flown_along_the_profile_above_flat_ground():
    profile = climbing(LINE[:, 0], 300.0, 2.0, 6.0, 2.0)  # 140 m up at 2 degrees: 1.8 m/s at 100 kt
    check = flight.fly(LINE, scenario_3d(), altitude_profile_m=profile)
    assert check.reached_goal and check.scale == pytest.approx(1.0)
    assert check.max_vertical_error_m <= 15.0
    assert check.flown_altitude_m[-1] == pytest.approx(profile[-1], abs=10.0)
    # Over flat ground the clearance is the flown altitude less the ground, row by row.
    np.testing.assert_allclose(check.terrain_clearance_m, check.flown_altitude_m - GROUND_M)
    assert check.above_ground and check.min_terrain_clearance_m > 90.0
    s = check.summary()
    assert s["above_ground"] is True and s["max_vertical_error_m"] == check.max_vertical_error_m


def test_a_profile_steeper_than_the_aircraft_climbs_is_reported_flown_into_the_ridge():
    # A 700 m ridge over x = 5-6 km, the profile climbing 12 degrees to clear it by 60 m: a c172 at
    # 100 kt climbs at about 3.5 degrees at best, so it meets the ridge's face.
    z = np.full((120, 120), GROUND_M)
    z[:, 50:60] = 700.0
    up_, down = climbing(LINE[:, 0], 300.0, 2.0, 3.9, 12.0), climbing(LINE[:, 0], 0.0, 7.0, 8.9, 12.0)
    profile = up_ - down
    check = flight.fly(LINE, scenario_3d(z), altitude_profile_m=profile)
    assert check.above_ground is False and check.min_terrain_clearance_m < 0.0
    below = check.terrain_clearance_m < 0.0
    x = check.flown_km[below, 1]
    assert x.min() >= 5.0 - 1e-9 and x.max() < 6.0  # only over the ridge's cells
    np.testing.assert_allclose(check.terrain_clearance_m[below], check.flown_altitude_m[below] - 700.0)
    assert check.max_vertical_error_m > 100.0


def test_a_3d_flight_needs_its_profile_and_checks_it():
    sc = scenario_3d()
    with pytest.raises(up.InvalidConfigError, match="altitude_profile_m = None"):
        flight.fly(LINE, sc)
    with pytest.raises(up.InvalidConfigError, match=r"altitude_profile_m: shape \(3,\)"):
        flight.fly(LINE, sc, altitude_profile_m=[300.0, 300.0, 300.0])
    with pytest.raises(up.InvalidConfigError, match=r"altitude_profile_m\[4\] = nan"):
        flight.fly(LINE, sc, altitude_profile_m=np.where(np.arange(111) == 4, np.nan, 300.0))
    with pytest.raises(up.InvalidConfigError, match=r"altitude_m = 300\.0"):
        flight.fly(LINE, sc, altitude_m=300.0, altitude_profile_m=np.full(111, 300.0))
    with pytest.raises(up.InvalidConfigError, match="altitude_lead_s"):
        flight.fly(LINE, sc, altitude_profile_m=np.full(111, 300.0), altitude_lead_s=0.0)


def test_heights_scale_with_the_track_so_climb_angles_are_kept():
    # Planned at 100 m/s: the track and the heights above the profile's lowest point are scaled by
    # (51.4 / 100)^2; the flown altitude, scaled back, follows the planned profile.
    sc = scenario_3d().replace(uav_speed=0.1)
    profile = climbing(LINE[:, 0], 300.0, 2.0, 6.0, 2.0)
    check = flight.fly(LINE, sc, altitude_profile_m=profile)
    k = check.scale
    assert k == pytest.approx((100 * flight.KNOT_MS / 100.0) ** 2)
    assert check.flown_altitude_m[-1] == pytest.approx(profile[-1], abs=10.0 / k)
    assert check.max_vertical_error_m <= 15.0


def test_a_zone_counts_only_where_the_flight_is_within_its_floor_and_ceiling():
    # A 1 km zone astride a 5 km line at x = 3 km: a ceiling at 250 m is flown over at 300 m, a
    # floor at 250 m is flown into; unbounded, the zone is crossed (its clearance negative).
    line = LINE[:51]
    profile = np.full(len(line), 300.0)
    cases = {"ceiling": {"ceiling_m": 250.0}, "floor": {"floor_m": 250.0}, "unbounded": {}}
    got = {}
    for name, limits in cases.items():
        sc = scenario_3d().replace(threats=(up.CircleThreat(3.0, 6.0, 1.0, **limits),))
        got[name] = flight.fly(line, sc, altitude_profile_m=profile).clearance_km[0]
    assert got["ceiling"] == math.inf
    # Crossing the centre: the clearance is about minus the radius, as unbounded.
    assert got["floor"] == pytest.approx(-1.0, abs=0.02) and got["unbounded"] == pytest.approx(-1.0, abs=0.02)
