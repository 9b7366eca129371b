"""The IMM predictor and the multi-target tracker, against independent references: filterpy's
IMMEstimator, closed-form circular motion, chi-square quantiles, and ground truth."""

from __future__ import annotations

import math

import numpy as np
import pytest
from filterpy.kalman import IMMEstimator, KalmanFilter

import uavpso_rs as up
from uavpso_rs.tracking import (
    ImmPredictor,
    Measurement,
    Tracker,
    confidence_scale,
    coordinated_turn,
    largest_sigma,
)


def turning_truth(steps=120, turn_from=40, rate_deg=3.0, speed=0.2):
    """A straight leg, then a coordinated turn: positions at 1 s."""
    pos, v = np.zeros(2), np.array([speed, 0.0])
    out = []
    w = math.radians(rate_deg)
    for k in range(steps):
        if k >= turn_from:
            c, s = math.cos(w), math.sin(w)
            v = np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])
        pos = pos + v
        out.append(pos)
    return np.array(out)


def test_imm_matches_filterpy_on_a_manoeuvring_track():
    rng = np.random.default_rng(0)
    zs = turning_truth() + rng.normal(0.0, 0.05, (120, 2))
    imm = ImmPredictor(dt=1.0, r=0.0025, q=1e-5, turn_rates_deg_s=(2.0, 5.0), stay_probability=0.9)
    imm.update(zs[0])
    filters = []
    for j in range(imm.models):
        f = KalmanFilter(dim_x=4, dim_z=2)
        f.F, f.Q, f.H, f.R = imm.F[j].copy(), imm.Q[j].copy(), imm.H.copy(), imm.R.copy()
        f.x, f.P = imm.state.copy(), imm.covariance.copy()  # all models start alike
        filters.append(f)
    ref = IMMEstimator(filters, imm.probabilities, imm.transition.copy())
    for z in zs[1:]:
        imm.update(z)
        ref.predict()
        ref.update(z)
        np.testing.assert_allclose(imm.state, ref.x.ravel(), atol=1e-9)
        np.testing.assert_allclose(imm.covariance, ref.P, atol=1e-9)
        np.testing.assert_allclose(imm.probabilities, ref.mu, atol=1e-9)
    # The truth turns left at 3 deg/s: the left-turn models carry it, the right-turn ones fade.
    mu, rates = imm.probabilities, imm.turn_rates
    assert mu[rates > 0].sum() > 2.0 * mu[rates < 0].sum()


def test_coordinated_turn_follows_the_circle_exactly():
    speed, rate = 0.15, math.radians(4.0)
    f = coordinated_turn(1.0, rate)
    x = np.array([0.0, speed, 0.0, 0.0])  # at the origin heading +x: the circle's centre is (0, r)
    r = speed / rate
    for k in range(1, 100):
        x = f @ x
        angle = rate * k
        assert x[0] == pytest.approx(r * math.sin(angle), abs=1e-12)
        assert x[2] == pytest.approx(r - r * math.cos(angle), abs=1e-12)
        assert math.hypot(x[1], x[3]) == pytest.approx(speed, rel=1e-12)


@pytest.mark.parametrize(
    "make", [lambda: up.KalmanPredictor(q=1e-4), lambda: ImmPredictor(turn_rates_deg_s=())]
)
def test_forecast_equals_propagation_without_measurements(make):
    # With a single model the forecast is the filter's own prediction step repeated.
    p = make()
    rng = np.random.default_rng(1)
    for z in np.cumsum(rng.normal(0.1, 0.02, (30, 2)), axis=0):
        p.update(z)
    means, covs = p.forecast(15)
    for k in range(15):
        p.advance()
        mean, s = p.predicted_measurement()
        np.testing.assert_allclose(means[k], mean, atol=1e-12)
        np.testing.assert_allclose(covs[k] + p.R, s, atol=1e-12)


def test_imm_beats_constant_velocity_in_a_turn():
    rng = np.random.default_rng(2)
    truth = turning_truth(steps=200, turn_from=50)
    cv, imm = up.KalmanPredictor(q=1e-6, r=0.0025), ImmPredictor(r=0.0025)
    err_cv, err_imm = [], []
    for k in range(190):
        z = truth[k] + rng.normal(0.0, 0.05, 2)
        cv.update(z)
        imm.update(z)
        if k >= 80 and k + 10 < len(truth):
            err_cv.append(np.hypot(*(cv.forecast(10)[0][-1] - truth[k + 10])))
            err_imm.append(np.hypot(*(imm.forecast(10)[0][-1] - truth[k + 10])))
    assert np.median(err_imm) < 0.5 * np.median(err_cv)


def test_confidence_scale_is_the_chi_square_quantile():
    assert confidence_scale(0.95) == pytest.approx(2.4477468, rel=1e-7)
    rng = np.random.default_rng(3)
    r = np.hypot(*rng.normal(size=(2, 200_000)))
    for p in (0.5, 0.9, 0.95, 0.99):
        assert np.mean(r <= confidence_scale(p)) == pytest.approx(p, abs=0.003)
    with pytest.raises(up.InvalidConfigError, match="confidence"):
        confidence_scale(1.0)


def test_largest_sigma_is_the_major_semi_axis():
    rng = np.random.default_rng(4)
    for _ in range(50):
        a = rng.normal(size=(2, 2))
        cov = a @ a.T
        assert largest_sigma(cov) == pytest.approx(math.sqrt(np.linalg.eigvalsh(cov)[-1]), rel=1e-10)


def test_tracker_keeps_identities_through_a_crossing_with_shuffled_returns():
    rng = np.random.default_rng(5)
    tracker = Tracker(lambda: ImmPredictor(r=0.0025))
    a = np.array([0.0, 0.0]) + np.outer(np.arange(200), [0.1, 0.1])
    b = np.array([0.0, 20.0]) + np.outer(np.arange(200), [0.1, -0.1])  # meets a at t = 100
    for t in range(200):
        returns = [
            Measurement(tuple(a[t] + rng.normal(0, 0.05, 2)), 1.0, 0),
            Measurement(tuple(b[t] + rng.normal(0, 0.05, 2)), 1.0, 1),
        ]
        tracker.step(float(t), [returns[k] for k in rng.permutation(2)])
    assert len(tracker.history) == 2
    for track in tracker.history:
        # Where the two coincide (within the noise) a return may go either way; the tracks do not
        # swap: each keeps its obstacle before and after the crossing.
        first, after = track.sources[:95], track.sources[105:]
        assert len(set(first)) == 1 and set(after) == set(first), track.sources
        assert sum(s != first[0] for s in track.sources) <= 2


def test_tracks_grow_uncertain_out_of_sight_and_are_dropped_after_the_timeout():
    tracker = Tracker(lambda: ImmPredictor(r=0.0025), timeout_s=10.0)
    for t in range(20):
        tracker.step(float(t), [Measurement((0.1 * t, 0.0), 1.0, 0)])
    [track] = tracker.tracks
    sigmas = []
    for t in range(20, 29):
        tracker.step(float(t), [])  # out of sight: propagated, not measured
        sigmas.append(math.sqrt(track.predictor.predicted_measurement()[1][0, 0]))
    assert np.all(np.diff(sigmas) > 0)
    # 10 s after its last measurement the propagated track still takes the returning obstacle.
    tracker.step(29.0, [Measurement((2.9, 0.0), 1.0, 0)])
    assert tracker.tracks == [track] and track.updates == 21
    for t in range(30, 41):
        tracker.step(float(t), [])
    assert tracker.tracks == []  # 11 s unmeasured: dropped
    tracker.step(41.0, [Measurement((4.1, 0.0), 1.0, 0)])
    assert len(tracker.tracks) == 1 and tracker.tracks[0] is not track  # re-initialised


def test_a_far_measurement_starts_a_new_track():
    tracker = Tracker(lambda: ImmPredictor(r=0.0025))
    for t in range(10):
        tracker.step(float(t), [Measurement((0.1 * t, 0.0), 1.0, 0)])
    tracker.step(10.0, [Measurement((1.0, 0.0), 1.0, 0), Measurement((30.0, 30.0), 2.0, 1)])
    assert len(tracker.tracks) == 2 and tracker.tracks[1].radius == 2.0


@pytest.mark.parametrize(
    "kwargs",
    [{"dt": 0}, {"r": -1}, {"q": math.nan}, {"turn_rates_deg_s": (0.0,)}, {"stay_probability": 1.5}],
)
def test_bad_imm_parameters_are_refused(kwargs):
    with pytest.raises(up.InvalidConfigError, match=next(iter(kwargs))):
        ImmPredictor(**kwargs)
