"""Traffic in three dimensions: obstacles with altitudes and a half-height, the sensor and the
altitude filter, vertical gating in the loop, exact cylinder separations."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import uavpso_rs as up
from uavpso_rs.adoption import Candidate, choose
from uavpso_rs.errors import InvalidScenarioError
from uavpso_rs.flown import AltitudeProfile, cylinder_clearances
from uavpso_rs.moving import MovingObstacle
from uavpso_rs.prediction import depth_or_sigmas
from uavpso_rs.scenario_file import write
from uavpso_rs.tracking import VerticalFilter

ORIGIN = (42.0, -71.5, 0.0)


def head_on(altitude_m: float | None, half_height_m: float | None = 76.0) -> up.Scenario:
    """A UAV flying east at 120 m meets traffic head-on along its track, at ``altitude_m``."""
    positions = np.array([[20.0, 10.0], [0.0, 10.0]])
    if altitude_m is None:
        obstacle = MovingObstacle(positions, 0.6, dt=200.0)
    else:
        obstacle = MovingObstacle(
            positions, 0.6, dt=200.0, altitudes_m=[altitude_m, altitude_m], half_height_m=half_height_m
        )
    return up.Scenario(
        (0.0, 10.0),
        (20.0, 10.0),
        [],
        bounds=(-5, 25, 0, 20),
        uav_speed=0.05,
        moving=[obstacle],
        origin=ORIGIN,
        altitude_amsl_m=120.0,
        simulation=up.SimulationSettings(
            sensor_range_km=8.0, sensor_noise_km=0.02, horizon_s=120, safety_margin_km=0.2
        ),
    )


def test_altitudes_as_a_third_column_or_a_field_are_the_same_obstacle():
    a = MovingObstacle([[0, 0, 100], [1, 0, 200]], 0.5, dt=10, half_height_m=50)
    b = MovingObstacle([[0, 0], [1, 0]], 0.5, dt=10, altitudes_m=[100, 200], half_height_m=50)
    assert a == b and hash(a) == hash(b)
    assert a.has_altitude and not MovingObstacle([[0, 0], [1, 0]], 0.5).has_altitude
    assert pickle.loads(pickle.dumps(a)) == a


def test_altitudes_move_by_the_horizontal_model():
    # Before the first sample: the first; between: linear; after the last: the last rate goes on.
    m = MovingObstacle([[0, 0, 100], [1, 0, 200], [2, 0, 150]], 0.5, t0=5.0, dt=10)
    np.testing.assert_allclose(
        m.altitudes_at([0, 5, 10, 15, 20, 25, 35]), [100, 100, 150, 200, 175, 150, 100]
    )


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"altitudes_m": [1.0]}, "moving.altitudes_m"),
        ({"altitudes_m": [1.0, math.nan]}, "moving.altitudes_m[1]"),
        ({"half_height_m": 50.0}, "moving.half_height_m"),
        ({"altitudes_m": [1.0, 2.0], "half_height_m": 0.0}, "moving.half_height_m"),
    ],
)
def test_bad_altitudes_are_refused_naming_the_field(kwargs, field):
    with pytest.raises(InvalidScenarioError, match=field.replace("[", r"\[").replace("]", r"\]")):
        MovingObstacle([[0, 0], [1, 0]], 0.5, **kwargs)


def test_scenario_files_keep_altitudes(tmp_path):
    sc = head_on(300.0)
    back = up.Scenario.from_file(write(sc, tmp_path / "s.toml"))
    assert back.moving == sc.moving
    assert back.moving[0].half_height_m == 76.0


def test_cylinder_clearance_is_exact_on_hand_made_cases():
    t = np.array([0.0, 10.0])
    uav = np.column_stack([t, [0.0, 10.0], [0.0, 0.0], [100.0, 100.0]])  # east along y = 0 at 100 m
    # A parked obstacle at (5, 0.5), radius 1: 0.5 km from the track, so 0.5 km inside.
    level = np.column_stack([t, [5.0, 5.0], [0.5, 0.5], [100.0, 100.0]])
    assert cylinder_clearances(uav, level, 1.0, 50.0)[0] == pytest.approx(-0.5)
    high = level.copy()
    high[:, 3] = 151.0
    assert cylinder_clearances(uav, high, 1.0, 50.0)[0] == math.inf
    # Climbing from 0 to 400 m: within 50 m of 100 m for s in [0.125, 0.375], i.e. x in [1.25, 3.75]:
    # the nearest point of that stretch to (5, 0.5) is x = 3.75, at hypot(1.25, 0.5) - 1.
    climbing = level.copy()
    climbing[:, 3] = [0.0, 400.0]
    assert cylinder_clearances(uav, climbing, 1.0, 50.0)[0] == pytest.approx(math.hypot(1.25, 0.5) - 1.0)
    # Unbounded in height (2-D traffic): the plain horizontal clearance.
    assert cylinder_clearances(uav, climbing, 1.0, None)[0] == pytest.approx(-0.5)


def test_the_altitude_filter_learns_a_climb():
    rng = np.random.default_rng(1)
    f = VerticalFilter(0.0, 100.0 + rng.normal(0, 10.0), 10.0)
    for t in range(1, 31):
        f.update(float(t), 100.0 + 3.0 * t + rng.normal(0, 10.0))
    alt, sigma = f.forecast(np.array([30.0, 60.0]))
    # True altitude 190 m now and 280 m in 30 s: within three standard deviations.
    assert abs(alt[0] - 190.0) < 3 * sigma[0] and abs(alt[1] - 280.0) < 3 * sigma[1]
    assert sigma[1] > sigma[0]


def test_the_vertical_rate_prior_is_the_filters_first_rate_uncertainty():
    # Two altitudes, the second 10 m higher a second later, measured with 10 m of noise: the rate's
    # posterior by hand (prior rate 0 with variance s^2; the altitude's prior is the first
    # measurement, variance r) is a Kalman gain of s^2 / (s^2 + 2r) on the 10 m/s the data say.
    r = 100.0
    for s in (30.0, 1.65):
        f = VerticalFilter(0.0, 100.0, 10.0, q=1e-12, rate_sigma_m_s=s)
        f.update(1.0, 110.0)
        assert f.x[1] == pytest.approx(10.0 * s * s / (s * s + 2 * r), rel=1e-6)
    with pytest.raises(ValueError, match="rate_sigma_m_s"):
        VerticalFilter(0.0, 100.0, 10.0, rate_sigma_m_s=0.0)
    with pytest.raises(up.InvalidScenarioError, match=r"simulation\.vertical_rate_sigma_m_s"):
        up.SimulationSettings(vertical_rate_sigma_m_s=-1.0)


def test_inside_a_volume_the_depth_counts_not_the_deviations():
    gap = np.array([0.3, 0.0, -0.2, -0.7])
    sigma = np.array([0.1, 0.1, 0.01, 10.0])
    # Outside: deviations (3); on the boundary 0; inside: the share of the 0.7 extent, whatever sigma.
    np.testing.assert_allclose(depth_or_sigmas(gap, sigma, 0.7), [3.0, 0.0, -0.2 / 0.7, -1.0])


def test_a_track_already_inside_leaves_rather_than_going_deeper():
    def inside(kind, worst, intrusion):
        return Candidate(kind, np.zeros((2, 2)), -1.0, -1.0, math.inf, 1.0, worst, worst, None, intrusion)

    # Every track is as deep now (-0.6 of the volume); the current one stays inside twice as long.
    current = inside("current", -0.6, -20.0)
    leaving = inside("escape", -0.6, -8.0)
    assert choose(current, [leaving], 0.1, 2.0) is leaving
    # A small gain in time inside is not worth a swing; a deeper escape never is.
    assert choose(current, [inside("escape", -0.6, -19.9)], 0.1, 2.0) is current
    assert choose(current, [inside("escape", -0.7, -1.0)], 0.1, 2.0) is current
    # Shallower at its worst by 2% of the volume: flown (deviations would have asked for 0.1).
    shallower = inside("escape", -0.58, -25.0)
    assert choose(current, [shallower], 0.1, 2.0) is shallower


def test_traffic_far_above_is_no_conflict_and_level_traffic_is_avoided():
    level = up.simulate(head_on(120.0), seed=1)
    above = up.simulate(head_on(600.0), seed=1)
    assert level.three_d and level.uav_trajectory.shape[1] == 4
    np.testing.assert_allclose(level.uav_trajectory[:, 3], 120.0)
    np.testing.assert_allclose(level.obstacle_trajectories[0][:, 3], 120.0)
    # Level traffic head-on: avoided, separation from its cylinder kept.
    assert any(r.adopted for r in level.replans) and level.safe and level.min_separation_km > 0
    # 480 m above: at most the re-plan made when its track is confirmed, its climb rate still
    # unknown; once its altitude is known it is no conflict, while level traffic keeps re-planning.
    assert len(above.replans) <= 1 < len(level.replans)
    assert above.min_separation_km == math.inf and above.safe


def test_traffic_without_altitude_is_the_2d_obstacle():
    # A flight altitude alone changes nothing: 2-D traffic flies exactly the 2-D flight.
    flat = up.simulate(head_on(None), seed=2)
    no_altitude = up.simulate(head_on(None).replace(origin=None, altitude_amsl_m=None), seed=2)
    assert not flat.three_d
    np.testing.assert_array_equal(flat.uav_trajectory, no_altitude.uav_trajectory)


def test_a_cylinder_loss_is_reported_only_inside_the_height():
    # No avoidance possible (the sensor sees nothing): a head-on 50 m above with half-height 76 m is
    # a loss, 100 m above is not, though the horizontal paths cross in both.
    def blind(alt: float) -> up.Scenario:
        sc = head_on(alt)
        return sc.replace(simulation=up.SimulationSettings(sensor_range_km=1e-6))

    inside = up.simulate(blind(170.0), seed=0)
    outside = up.simulate(blind(220.0), seed=0)
    assert [loss.kind for loss in inside.losses] == ["separation"]
    assert inside.losses[0].depth_km == pytest.approx(-0.6, abs=1e-6)
    assert outside.safe and outside.min_separation_km == math.inf


def test_altitude_profiles_by_hand():
    level = AltitudeProfile.level(10.0, 120.0)
    np.testing.assert_allclose(level.at([0.0, 10.0, 99.0]), 120.0)
    # From 120 m at t = 20, down to 40 m at 5 m/s: 16 s, then held; the past kept.
    down = level.then(20.0, 40.0, 5.0)
    np.testing.assert_allclose(down.at([10.0, 20.0, 28.0, 36.0, 50.0]), [120.0, 120.0, 80.0, 40.0, 40.0])
    # A climb ordered half-way through the descent starts from where the descent had got to.
    up_again = down.then(28.0, 100.0, 5.0)
    np.testing.assert_allclose(up_again.at([20.0, 28.0, 32.0, 40.0]), [120.0, 80.0, 100.0, 100.0])


def corridor(limits: tuple[float, float] | None) -> up.Scenario:
    """A 0.9 km corridor between two no-fly zones, traffic head-on in it at the UAV's altitude: no
    turn keeps the margin from both, a descent does."""
    obstacle = MovingObstacle([[12.0, 10.0, 120.0], [0.0, 10.0, 120.0]], 0.3, dt=240.0, half_height_m=40.0)
    walls = [
        up.PolygonThreat([(-5, 10.45), (25, 10.45), (25, 20), (-5, 20)]),
        up.PolygonThreat([(-5, 0), (25, 0), (25, 9.55), (-5, 9.55)]),
    ]
    settings = up.SimulationSettings(
        sensor_range_km=3.0,
        sensor_noise_km=0.01,
        sensor_altitude_noise_m=3.0,
        horizon_s=60,
        safety_margin_km=0.1,
        vertical_margin_m=10.0,
        escape_altitudes_m=limits,
        escape_vertical_rate_m_s=10.0,
    )
    return up.Scenario(
        (0.0, 10.0),
        (12.0, 10.0),
        walls,
        bounds=(-5, 25, 0, 20),
        uav_speed=0.05,
        moving=[obstacle],
        origin=ORIGIN,
        altitude_amsl_m=120.0,
        simulation=settings,
    )


def test_escapes_descend_where_no_turn_keeps_the_margin():
    level = up.simulate(corridor(None), seed=1)
    vertical = up.simulate(corridor((40.0, 400.0)), seed=1)
    # Level only, no pass keeps both margins: beside the 0.3 km obstacle in the 0.9 km corridor the
    # separation and the clearance from a wall add up to at most 0.45 - 0.3 = 0.15 km, under the two
    # 0.1 km margins. The UAV gives up some of one or both (never entering a wall).
    assert level.min_separation_km + level.min_static_clearance_km <= 0.15 + 1e-6
    assert min(level.min_separation_km, level.min_static_clearance_km) < 0.1
    assert level.min_static_clearance_km >= 0.0
    assert np.all(level.uav_trajectory[:, 3] == 120.0)
    # With vertical escapes it descends to the corridor's floor of 40 m and stays clear of the walls.
    assert any(r.flown == "escape" for r in vertical.replans)
    alt = vertical.uav_trajectory[:, 3]
    assert alt.min() == pytest.approx(40.0) and alt.max() == pytest.approx(120.0)
    # Descending at 10 m/s: no row-to-row change faster than that (the knots are rows).
    rate = np.abs(np.diff(alt)) / np.maximum(np.diff(vertical.uav_trajectory[:, 0]), 1e-12)
    assert rate.max() <= 10.0 + 1e-6
    assert vertical.safe and vertical.min_separation_km > level.min_separation_km
    assert vertical.min_static_clearance_km >= 0.1 - 1e-9
    with pytest.raises(InvalidScenarioError, match="escape_altitudes_m"):
        up.SimulationSettings(escape_altitudes_m=(200.0, 100.0))
