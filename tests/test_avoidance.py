"""Encounter geometry: closest approach, the four cases and their manoeuvres."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uavpso_rs.avoidance import classify, closest_approach, detect, manoeuvre, relative_angle


def rotate(v, degrees):
    a = math.radians(degrees)
    return np.array([v[0] * math.cos(a) - v[1] * math.sin(a), v[0] * math.sin(a) + v[1] * math.cos(a)])


@pytest.mark.parametrize(
    ("alpha", "case"),
    [
        (0, 1),
        (45, 1),
        (89.9, 1),
        (90, 2),
        (135, 2),
        (180, 2),
        (180.1, 3),
        (225, 3),
        (269.9, 3),
        (270, 4),
        (315, 4),
        (359.9, 4),
        (360, 1),
    ],
)
def test_classify_boundaries(alpha, case):
    assert classify(alpha) == case


@pytest.mark.parametrize("heading_deg", [0, 37, 180, 290])
@pytest.mark.parametrize(
    ("alpha", "case", "side"), [(45, 1, "right"), (135, 2, "right"), (225, 3, "left"), (315, 4, "left")]
)
def test_constructed_encounters_are_classified_and_passed_behind(heading_deg, alpha, case, side):
    # UAV flying along `heading` at 0.1 km/s; obstacle at 0.05 km/s, reaching the same point at the
    # same time (t = 300 s): a collision course.
    heading = rotate(np.array([1.0, 0.0]), heading_deg)
    velocity = rotate(heading, alpha) * 0.05
    meet = np.array([50.0, 50.0])
    times = np.arange(0.0, 601.0, 1.0)
    uav = meet + np.outer(times - 300.0, heading * 0.1)
    obstacle = meet + np.outer(times - 300.0, velocity)
    assert relative_angle(heading, velocity) == pytest.approx(alpha)
    [e] = detect(times, uav, [(0, obstacle, 3.0)], margin=0.5)
    assert e.case == case and e.side == side and e.behind
    # Centres meet: the separation from the 3 km disc is -3 km.
    assert e.time_s == pytest.approx(300.0, abs=1e-6) and e.distance_km == pytest.approx(-3.0, abs=1e-9)
    # Passing behind means crossing the obstacle's track after it: the side it came from.
    came_from = -velocity  # relative to the UAV's heading, left is a positive cross product
    cross = heading[0] * came_from[1] - heading[1] * came_from[0]
    assert (cross > 0) == (side == "left")


def test_ahead_when_the_uav_gets_there_well_first():
    side, behind = manoeuvre(1, (0, 0), (0.1, 0), (50, -40), (0, 0.02), ahead_lead_s=60.0)
    # The UAV reaches (50, 0) at 500 s, the obstacle at 2000 s: pass ahead, on the side it moves toward.
    assert not behind and side == "left"


def test_no_conflict_when_far():
    times = np.arange(0.0, 100.0)
    uav = np.column_stack([times * 0.1, np.zeros_like(times)])
    far = np.column_stack([times * 0.1, np.full_like(times, 10.0)])
    assert detect(times, uav, [(0, far, 3.0)], margin=0.5) == []


def test_closest_approach_between_samples():
    # Head-on along x, offset 1 km in y, meeting between samples at t = 2.5.
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    a = np.column_stack([t, np.zeros(5)])
    b = np.column_stack([5.0 - t, np.ones(5)])
    tc, d = closest_approach(t, a, b)
    assert tc == pytest.approx(2.5) and d == pytest.approx(1.0)
