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
