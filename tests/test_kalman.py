"""The Kalman predictor against an independent per-axis implementation and a manoeuvring target."""

from __future__ import annotations

import numpy as np
import pytest

import uavpso_rs as up


def scalar_axis_filter(zs, t, q, r, p0):
    """An independent implementation: one axis, 2 states, every matrix product written out by hand."""
    x, v = zs[0], 0.0
    p11, p12, p22 = p0, 0.0, p0
    out = [(x, v)]
    for z in zs[1:]:
        # Predict: x' = x + t v, v' = v; P' = A P A^T + q I.
        x, v = x + t * v, v
        p11, p12, p22 = p11 + 2 * t * p12 + t * t * p22 + q, p12 + t * p22, p22 + q
        # Correct with H = [1, 0].
        s = p11 + r
        k1, k2 = p11 / s, p12 / s
        innovation = z - x
        x, v = x + k1 * innovation, v + k2 * innovation
        p11, p12, p22 = (1 - k1) * p11, (1 - k1) * p12, p22 - k2 * p12
        out.append((x, v))
    return np.array(out)


def test_agrees_with_an_independent_implementation_over_a_long_track():
    rng = np.random.default_rng(7)
    steps = 2000
    t = np.arange(steps) * 1.0
    truth = np.column_stack([10 + 0.05 * t + 3 * np.sin(t / 150), 20 - 0.03 * t + 2 * np.cos(t / 90)])
    z = truth + rng.normal(0, 0.1, size=truth.shape)
    kf = up.KalmanPredictor(dt=1.0, r=0.01, q=0.01, p0=0.1)
    states = np.array([kf.update(zk) for zk in z])
    for axis, cols in ((0, [0, 1]), (1, [2, 3])):
        reference = scalar_axis_filter(z[:, axis], 1.0, 0.01, 0.01, 0.1)
        assert np.max(np.abs(states[:, cols] - reference)) < 1e-9


def test_paper_defaults_and_shapes():
    kf = up.KalmanPredictor()
    assert kf.dt == 1.0
    assert np.allclose(kf.Q, 0.01 * np.eye(4)) and np.allclose(kf.P0, 0.1 * np.eye(4))
    assert np.allclose(kf.A[:2, :2], [[1, 1], [0, 1]]) and np.allclose(kf.B[:2, 0], [0.5, 1])
    kf.update((3.0, 4.0))
    assert np.allclose(kf.state, [3, 0, 4, 0]) and kf.covariance.shape == (4, 4)
    assert kf.predict(5).shape == (5, 2)


def test_prediction_error_on_a_manoeuvring_target():
    """Constant velocity, then a turn, then an acceleration: one-step and 10-step prediction errors
    against the true positions stay small, and the filter recovers after each manoeuvre."""
    rng = np.random.default_rng(1)
    dt, noise = 1.0, 0.02
    pos, vel = np.array([0.0, 0.0]), np.array([0.1, 0.0])
    truth = []
    for k in range(600):
        if 200 <= k < 300:  # a 90 degree turn over 100 s
            a = np.pi / 2 / 100
            vel = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]) @ vel
        if 400 <= k < 450:  # speeding up
            vel = vel * 1.01
        pos = pos + vel * dt
        truth.append(pos.copy())
    truth = np.array(truth)
    kf = up.KalmanPredictor(dt=dt, r=noise**2, q=1e-6)
    one, ten = [], []
    for k, p in enumerate(truth[:-10]):
        kf.update(p + rng.normal(0, noise, 2))
        if k > 20:
            prediction = kf.predict(10)
            one.append(np.linalg.norm(prediction[0] - truth[k + 1]))
            ten.append(np.linalg.norm(prediction[9] - truth[k + 10]))
    one, ten = np.array(one), np.array(ten)
    assert np.median(one) < noise  # better than a raw measurement
    assert np.percentile(ten, 95) < 0.5  # km, 10 s ahead, through the manoeuvres
    steady = ten[100:150]  # constant velocity before the turn
    assert np.max(steady) < 0.1


@pytest.mark.parametrize("kwargs", [{"dt": 0}, {"r": -1}, {"q": float("nan")}, {"p0": 0}])
def test_bad_parameters(kwargs):
    with pytest.raises(up.InvalidConfigError, match=next(iter(kwargs))):
        up.KalmanPredictor(**kwargs)


def test_bad_measurements_and_premature_use():
    kf = up.KalmanPredictor()
    with pytest.raises(up.InvalidConfigError, match="predict"):
        kf.predict(3)
    with pytest.raises(up.InvalidConfigError, match="z ="):
        kf.update((1.0, float("inf")))
