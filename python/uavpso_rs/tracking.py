"""Tracking moving obstacles: an interacting multiple model (IMM) predictor for manoeuvring
obstacles, and a multi-target tracker that propagates every track every period, associates
measurements to tracks through a gate, and confirms and drops tracks.

The IMM runs a bank of linear Kalman filters in the state ``[x, vx, y, vy]`` (km, km/s), the layout
of :class:`~uavpso_rs.kalman.KalmanPredictor`: one constant-velocity model and coordinated-turn models
at fixed turn rates (both senses), mixed each period through a Markov chain of model switches (Blom
and Bar-Shalom's IMM). Its forecast keeps each model's hypothesis apart: model ``j`` propagated
``k`` periods ahead is ``F_j^k`` applied to its estimate, covariance ``F_j^k P_j F_j^k' + sum of the
propagated process noise``, weighted by the model probabilities carried ``k`` steps along the chain;
the forecast is the moment-matched mixture (mean and covariance, the spread of the models' means
included). Powers of ``F`` and the accumulated noise are computed once per horizon, so a forecast of
300 periods is a few array products.

Both predictors offer the same cycle: ``advance()`` (one period without a measurement: the prior,
covariance growing), ``correct(z)`` (the measurement update of that prior), ``predicted_measurement()``
(the prior's position and innovation covariance, for gating) and ``forecast(steps)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import numpy.typing as npt

from .errors import InvalidConfigError

FloatArray = npt.NDArray[np.float64]

#: Position rows of the state ``[x, vx, y, vy]``.
_POS = np.array([0, 2])


def _positive(name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v) or v <= 0:
        raise InvalidConfigError(f"{name} = {value!r}: must be finite and > 0")
    return v


def white_acceleration_noise(dt: float, q: float) -> FloatArray:
    """Process noise of a continuous white acceleration of spectral density ``q`` (km^2/s^3) over
    ``dt`` seconds, per axis ``q [[dt^3/3, dt^2/2], [dt^2/2, dt]]``, in ``[x, vx, y, vy]``."""
    axis = q * np.array([[dt**3 / 3.0, dt**2 / 2.0], [dt**2 / 2.0, dt]])
    return np.kron(np.eye(2), axis)


def constant_velocity(dt: float) -> FloatArray:
    """Transition of the constant-velocity model over ``dt``."""
    return np.kron(np.eye(2), np.array([[1.0, dt], [0.0, 1.0]]))


def coordinated_turn(dt: float, omega: float) -> FloatArray:
    """Transition of a coordinated turn at the rate ``omega`` (rad/s, counter-clockwise positive)
    over ``dt``: the velocity turns by ``omega dt`` and the position follows the arc exactly."""
    if omega == 0.0:
        return constant_velocity(dt)
    s, c = math.sin(omega * dt), math.cos(omega * dt)
    return np.array(
        [
            [1.0, s / omega, 0.0, -(1.0 - c) / omega],
            [0.0, c, 0.0, -s],
            [0.0, (1.0 - c) / omega, 1.0, s / omega],
            [0.0, s, 0.0, c],
        ]
    )


def _mixture(weights: FloatArray, means: FloatArray, covs: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Moment-matched mean and covariance of Gaussian mixtures: ``weights`` (M, ...), ``means``
    (M, ..., d), ``covs`` (M, ..., d, d); the sums run over the first axis."""
    mean = np.einsum("m...,m...i->...i", weights, means)
    d = means - mean[None]
    cov = np.einsum("m...,m...ij->...ij", weights, covs + d[..., :, None] * d[..., None, :])
    return mean, cov


def largest_sigma(covs: FloatArray) -> FloatArray:
    """Square root of the largest eigenvalue of each 2 x 2 covariance (..., 2, 2): the radius of the
    one-sigma circle that contains the one-sigma ellipse."""
    a, b, c = covs[..., 0, 0], covs[..., 0, 1], covs[..., 1, 1]
    half = 0.5 * (a + c)
    return np.sqrt(np.maximum(half + np.sqrt(np.maximum(0.25 * (a - c) ** 2 + b * b, 0.0)), 0.0))


def velocity_sigma(covariance: FloatArray) -> float:
    """The larger standard deviation of the velocity in a 4 x 4 ``[x, vx, y, vy]`` covariance."""
    return float(math.sqrt(max(covariance[1, 1], covariance[3, 3])))


def position_sigma(covariance: FloatArray) -> float:
    """The larger standard deviation of the position in a 4 x 4 ``[x, vx, y, vy]`` covariance."""
    return float(math.sqrt(max(covariance[0, 0], covariance[2, 2])))


def confidence_scale(probability: float) -> float:
    """The radius, in standard deviations, of the circle that holds ``probability`` of a circular 2-D
    Gaussian (the chi-square quantile with two degrees of freedom): 2.45 for 0.95."""
    if not 0.0 < probability < 1.0:
        raise InvalidConfigError(f"confidence = {probability!r}: must be in (0, 1)")
    return math.sqrt(-2.0 * math.log(1.0 - probability))


class Predictor(Protocol):
    """What the tracker needs of a motion predictor (both predictors here are one)."""

    @property
    def initialised(self) -> bool: ...
    @property
    def state(self) -> FloatArray: ...
    @property
    def covariance(self) -> FloatArray: ...
    def update(self, z: npt.ArrayLike) -> FloatArray: ...
    def advance(self) -> None: ...
    def correct(self, z: npt.ArrayLike) -> FloatArray: ...
    def predicted_measurement(self) -> tuple[FloatArray, FloatArray]: ...
    def forecast(self, steps: int) -> tuple[FloatArray, FloatArray]: ...
    def velocity_sigma(self) -> float: ...


class ForecastPowers:
    """``F^k`` (position rows only) and the accumulated process noise of each model for k = 1..K."""

    def __init__(self, transitions: FloatArray, noises: FloatArray) -> None:
        self.transitions, self.noises = transitions, noises
        self.steps = 0
        self.pos_powers = np.zeros((len(transitions), 0, 2, 4))
        self.noise_sums = np.zeros((len(transitions), 0, 2, 2))

    def upto(self, steps: int) -> tuple[FloatArray, FloatArray]:
        if steps > self.steps:
            m = len(self.transitions)
            powers = np.empty((m, steps, 4, 4))
            noise = np.empty((m, steps, 4, 4))
            power, acc = np.broadcast_to(np.eye(4), (m, 4, 4)).copy(), np.zeros((m, 4, 4))
            for k in range(steps):
                # Q_k = F Q_{k-1} F' + Q: the noise of k periods, propagated to the last.
                acc = np.einsum("mij,mjk,mlk->mil", self.transitions, acc, self.transitions) + self.noises
                power = np.einsum("mij,mjk->mik", self.transitions, power)
                powers[:, k], noise[:, k] = power, acc
            self.pos_powers = powers[:, :, _POS, :]
            self.noise_sums = noise[:, :, _POS][:, :, :, _POS]
            self.steps = steps
        return self.pos_powers[:, :steps], self.noise_sums[:, :steps]


class ImmPredictor:
    """Interacting multiple model predictor of one manoeuvring obstacle.

    ``dt``: the period T (s); ``r``: measurement variance of each coordinate (km^2); ``q``: the white
    acceleration density of every model (km^2/s^3); ``turn_rates_deg_s``: the coordinated-turn rates
    (each is used in both senses; 0, the constant-velocity model, is always included);
    ``stay_probability``: the chance a model holds over one period (the rest is spread evenly over the
    others); ``p0_position`` and ``p0_velocity``: initial variances (km^2, (km/s)^2). The first
    measurement initialises every model at rest with equal probabilities.
    """

    def __init__(
        self,
        dt: float = 1.0,
        r: float = 0.0025,
        q: float = 1e-6,
        turn_rates_deg_s: Sequence[float] = (1.5, 3.0, 6.0),
        stay_probability: float = 0.95,
        p0_position: float | None = None,
        p0_velocity: float = 0.04,
    ) -> None:
        self.dt = _positive("dt", dt)
        self.r = _positive("r", r)
        q = _positive("q", q)
        rates = [0.0]
        for i, w in enumerate(turn_rates_deg_s):
            w = _positive(f"turn_rates_deg_s[{i}]", w)
            rates += [math.radians(w), -math.radians(w)]
        self.turn_rates = np.array(rates)
        m = len(rates)
        p = float(stay_probability)
        if not 0.0 < p <= 1.0:
            raise InvalidConfigError(f"stay_probability = {stay_probability!r}: must be in (0, 1]")
        self.transition = np.full((m, m), (1.0 - p) / max(m - 1, 1)) if m > 1 else np.ones((1, 1))
        np.fill_diagonal(self.transition, p if m > 1 else 1.0)
        self.F = np.stack([coordinated_turn(self.dt, w) for w in rates])
        self.Q = np.stack([white_acceleration_noise(self.dt, q)] * m)
        self.H = np.zeros((2, 4))
        self.H[0, 0] = self.H[1, 2] = 1.0
        self.R = self.r * np.eye(2)
        self.p0_position = self.r if p0_position is None else _positive("p0_position", p0_position)
        self.p0_velocity = _positive("p0_velocity", p0_velocity)
        self._x: FloatArray | None = None  # (M, 4)
        self._p: FloatArray | None = None  # (M, 4, 4)
        self.mu = np.full(m, 1.0 / m)
        self._powers = ForecastPowers(self.F, self.Q)

    @property
    def models(self) -> int:
        """Number of models in the bank."""
        return len(self.turn_rates)

    @property
    def initialised(self) -> bool:
        """Whether a measurement has been seen."""
        return self._x is not None

    def _require(self, what: str) -> tuple[FloatArray, FloatArray]:
        if self._x is None or self._p is None:
            raise InvalidConfigError(f"{what}: the predictor has no measurement yet")
        return self._x, self._p

    @property
    def state(self) -> FloatArray:
        """The combined estimate ``[x, vx, y, vy]``."""
        x, p = self._require("state")
        return _mixture(self.mu, x, p)[0]

    @property
    def covariance(self) -> FloatArray:
        """The combined 4 x 4 covariance (the spread of the models' estimates included)."""
        x, p = self._require("covariance")
        return _mixture(self.mu, x, p)[1]

    @property
    def probabilities(self) -> FloatArray:
        """The models' probabilities, in the order of ``turn_rates`` (a copy)."""
        return self.mu.copy()

    def _initialise(self, z: FloatArray) -> None:
        m = self.models
        self._x = np.tile(np.array([z[0], 0.0, z[1], 0.0]), (m, 1))
        p0 = np.diag([self.p0_position, self.p0_velocity, self.p0_position, self.p0_velocity])
        self._p = np.tile(p0, (m, 1, 1))
        self.mu = np.full(m, 1.0 / m)

    def advance(self) -> None:
        """One period without a measurement: mix, then predict every model; the model probabilities
        move one step along the chain."""
        x, p = self._require("advance")
        c = self.mu @ self.transition  # c_j = sum_i pi_ij mu_i
        w = self.transition * self.mu[:, None] / np.where(c > 0, c, 1.0)[None, :]  # w_ij = mu_{i|j}
        x0 = w.T @ x
        d = x[:, None, :] - x0[None, :, :]  # (i, j, 4)
        p0 = np.einsum("ij,ikl->jkl", w, p) + np.einsum("ij,ijk,ijl->jkl", w, d, d)
        self._x = np.einsum("mij,mj->mi", self.F, x0)
        self._p = np.einsum("mij,mjk,mlk->mil", self.F, p0, self.F) + self.Q
        self.mu = c

    def correct(self, z: npt.ArrayLike) -> FloatArray:
        """The measurement update of the current prior with ``z = (x, y)``; returns the estimate."""
        zv = as_measurement(z)
        x, p = self._require("correct")
        innovation = zv[None, :] - x[:, _POS]
        s = p[:, _POS][:, :, _POS] + self.R
        s_inv = np.linalg.inv(s)
        gain = np.einsum("mik,mkj->mij", p[:, :, _POS], s_inv)
        self._x = x + np.einsum("mij,mj->mi", gain, innovation)
        i_kh = np.eye(4)[None] - np.einsum("mij,jk->mik", gain, self.H)
        # Joseph form: stays symmetric and positive through thousands of cycles.
        self._p = np.einsum("mij,mjk,mlk->mil", i_kh, p, i_kh) + np.einsum(
            "mij,jk,mlk->mil", gain, self.R, gain
        )
        mahalanobis = np.einsum("mi,mij,mj->m", innovation, s_inv, innovation)
        log_like = -0.5 * mahalanobis - 0.5 * np.log(np.linalg.det(s)) - math.log(2.0 * math.pi)
        log_post = np.log(np.maximum(self.mu, 1e-300)) + log_like
        post = np.exp(log_post - log_post.max())
        self.mu = post / post.sum()
        return self.state

    def update(self, z: npt.ArrayLike) -> FloatArray:
        """One cycle with the measurement ``z``: ``advance()`` then ``correct(z)`` (the first call
        initialises)."""
        if self._x is None:
            self._initialise(as_measurement(z))
            return self.state
        self.advance()
        return self.correct(z)

    def predicted_measurement(self) -> tuple[FloatArray, FloatArray]:
        """The current prior's position and innovation covariance (2 x 2, measurement noise included)."""
        x, p = self._require("predicted_measurement")
        mean, cov = _mixture(self.mu, x[:, _POS], p[:, _POS][:, :, _POS])
        return mean, cov + self.R

    def forecast(self, steps: int) -> tuple[FloatArray, FloatArray]:
        """Positions and their covariances at the next ``steps`` periods: (steps, 2) and (steps, 2, 2)."""
        x, p = self._require("forecast")
        steps = as_steps(steps)
        powers, noise = self._powers.upto(steps)
        means = np.einsum("mkij,mj->mki", powers, x)
        covs = np.einsum("mkij,mjl,mknl->mkin", powers, p, powers) + noise
        # The models' probabilities are held: carried along the chain they would drift toward the
        # chain's stationary mix and pull a turning track's mean halfway to straight (on the real
        # tracks that doubled the median error at 30-60 s while adding nothing to containment).
        weights = np.repeat(self.mu[:, None], steps, axis=1)
        return _mixture(weights, means, covs)

    def velocity_sigma(self) -> float:
        """The larger standard deviation of the combined velocity estimate, km/s."""
        return velocity_sigma(self.covariance)

    def position_sigma(self) -> float:
        """The larger standard deviation of the combined position estimate, km."""
        return position_sigma(self.covariance)


def as_measurement(z: npt.ArrayLike) -> FloatArray:
    zv = np.asarray(z, dtype=np.float64).reshape(-1)
    if zv.shape != (2,) or not np.all(np.isfinite(zv)):
        raise InvalidConfigError(f"z = {z!r}: must be two finite numbers")
    return zv


def as_steps(steps: int) -> int:
    if isinstance(steps, bool) or int(steps) != steps or steps < 1:
        raise InvalidConfigError(f"steps = {steps!r}: must be an integer >= 1")
    return int(steps)


#: White vertical acceleration density (m^2/s^3) of the altitude filter: a vertical rate that drifts
#: by some 2.5 m/s a minute, the predicted altitude 85 m uncertain (1 sigma) a minute ahead.
VERTICAL_Q = 0.1

#: A new track's vertical rate, unknown: its standard deviation (m/s) about level flight (any light
#: aircraft's climb).
VERTICAL_RATE_SIGMA_M_S = 30.0


class VerticalFilter:
    """A constant-vertical-rate Kalman filter of one track's altitude (m) and vertical rate (m/s),
    driven by white vertical acceleration of density ``q`` (m^2/s^3), measured with noise of standard
    deviation ``noise_m``. It keeps its own time, so a track missed for a period is propagated over
    the whole gap at its next measurement."""

    def __init__(
        self,
        t: float,
        altitude_m: float,
        noise_m: float,
        q: float = VERTICAL_Q,
        rate_sigma_m_s: float = VERTICAL_RATE_SIGMA_M_S,
    ) -> None:
        self.r = max(float(noise_m), 1e-3) ** 2  # a perfect sensor still gets a little noise
        self.q = _positive("q", q)
        self.t = t
        self.x = np.array([altitude_m, 0.0])
        # The rate is unknown at first: level on average, spread by ``rate_sigma_m_s``.
        self.p = np.diag([self.r, _positive("rate_sigma_m_s", rate_sigma_m_s) ** 2])

    def _propagate(self, dt: float) -> tuple[FloatArray, FloatArray]:
        # One axis of constant_velocity and white_acceleration_noise (their 4x4 forms' first block).
        f = np.array([[1.0, dt], [0.0, 1.0]])
        noise = self.q * np.array([[dt**3 / 3.0, dt**2 / 2.0], [dt**2 / 2.0, dt]])
        return f @ self.x, f @ self.p @ f.T + noise

    def update(self, t: float, altitude_m: float) -> None:
        """Takes the altitude measured at ``t``."""
        x, p = self._propagate(max(t - self.t, 0.0))
        s = p[0, 0] + self.r
        k = p[:, 0] / s
        self.x = x + k * (altitude_m - x[0])
        self.p = p - np.outer(k, p[0, :])
        self.t = t

    def forecast(self, times: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The predicted altitude and its standard deviation at each of ``times`` (>= the last
        update's)."""
        dt = np.maximum(np.asarray(times, dtype=np.float64) - self.t, 0.0)
        alt = self.x[0] + self.x[1] * dt
        var = self.p[0, 0] + 2 * dt * self.p[0, 1] + dt * dt * self.p[1, 1] + self.q * dt**3 / 3.0
        return alt, np.sqrt(var)


@dataclass
class Track:
    """One tracked obstacle: its predictor, how many measurements it took, when it was last
    measured, and the radius reported for it; for traffic measured with its altitude, the
    ``vertical`` filter and the reported half-height of its cylinder (None: unbounded)."""

    id: int
    predictor: Predictor
    radius: float
    born_s: float
    last_update_s: float
    updates: int = 1
    sources: list[int] = field(default_factory=list)
    vertical: VerticalFilter | None = None
    half_height_m: float | None = None


@dataclass(frozen=True)
class Measurement:
    """A sensor return: position (km) and the reported size of the obstacle (km); for 3-D traffic its
    measured altitude (m AMSL) and the half-height of its cylinder (m). ``source`` is the
    simulator's ground truth (which obstacle it came from), for the record only: the tracker never
    reads it."""

    position: tuple[float, float]
    radius: float
    source: int = -1
    altitude_m: float | None = None
    half_height_m: float | None = None


class Tracker:
    """Tracks any number of obstacles from unlabelled measurements.

    Every period every track is propagated (``advance``), measured or not, so its covariance grows
    while it is out of sight. Measurements are assigned to tracks by global nearest neighbour
    (Hungarian assignment on the Mahalanobis distance plus the log-determinant of the innovation
    covariance) inside a chi-square gate of ``gate_probability``; a measurement no track takes starts a
    new track. A track not measured for ``timeout_s`` is dropped (its next measurement starts afresh).
    A track is *confirmed*, and its prediction trusted, once it has ``min_updates`` measurements and its
    velocity's standard deviation is below ``max_velocity_sigma`` (km/s). Measured altitudes are
    filtered per track (:class:`VerticalFilter`, with ``altitude_noise_m`` and a new track's vertical
    rate spread by ``vertical_rate_sigma_m_s``).
    """

    def __init__(
        self,
        make_predictor: Callable[[], Predictor],
        gate_probability: float = 0.9999,
        timeout_s: float = 10.0,
        min_updates: int = 3,
        max_velocity_sigma: float = 0.02,
        altitude_noise_m: float = 15.0,
        vertical_rate_sigma_m_s: float = VERTICAL_RATE_SIGMA_M_S,
    ) -> None:
        self.make_predictor = make_predictor
        self.altitude_noise_m = float(altitude_noise_m)
        self.vertical_rate_sigma_m_s = _positive("vertical_rate_sigma_m_s", vertical_rate_sigma_m_s)
        self.gate = confidence_scale(gate_probability) ** 2
        self.timeout_s = _positive("timeout_s", timeout_s)
        self.min_updates = int(min_updates)
        self.max_velocity_sigma = _positive("max_velocity_sigma", max_velocity_sigma)
        self.tracks: list[Track] = []
        self.history: list[Track] = []  # every track ever started, dropped ones included
        self._next_id = 0

    def step(
        self, t: float, measurements: Sequence[Measurement]
    ) -> list[tuple[Measurement, Track, FloatArray]]:
        """Advances every track to ``t`` and takes this period's ``measurements``; returns, for each
        measurement, the track that took it and that track's prior position (its one-step-ahead
        prediction made a period earlier; the measurement itself for a new track)."""
        for track in self.tracks:
            track.predictor.advance()
        self.tracks = [tr for tr in self.tracks if t - tr.last_update_s <= self.timeout_s]
        assigned = self._associate(measurements)
        out = []
        for k, m in enumerate(measurements):
            track = assigned.get(k)
            if track is None:
                track = Track(self._next_id, self.make_predictor(), m.radius, t, t, 1, [m.source])
                if m.altitude_m is not None:
                    track.vertical = self._vertical(t, m.altitude_m)
                    track.half_height_m = m.half_height_m
                self._next_id += 1
                track.predictor.update(m.position)
                self.tracks.append(track)
                self.history.append(track)
                out.append((m, track, np.array(m.position, dtype=np.float64)))
                continue
            prior = track.predictor.predicted_measurement()[0]
            track.predictor.correct(m.position)
            track.updates += 1
            track.last_update_s = t
            track.radius = max(track.radius, m.radius)
            track.sources.append(m.source)
            if m.altitude_m is not None:
                if track.vertical is None:
                    track.vertical = self._vertical(t, m.altitude_m)
                else:
                    track.vertical.update(t, m.altitude_m)
                if m.half_height_m is not None:
                    track.half_height_m = max(track.half_height_m or 0.0, m.half_height_m)
            out.append((m, track, prior))
        return out

    def _vertical(self, t: float, altitude_m: float) -> VerticalFilter:
        return VerticalFilter(
            t, altitude_m, self.altitude_noise_m, rate_sigma_m_s=self.vertical_rate_sigma_m_s
        )

    def _associate(self, measurements: Sequence[Measurement]) -> dict[int, Track]:
        if not self.tracks or not measurements:
            return {}
        big = 1e12
        cost = np.full((len(measurements), len(self.tracks)), big)
        for j, track in enumerate(self.tracks):
            mean, s = track.predictor.predicted_measurement()
            s_inv = np.linalg.inv(s)
            log_det = math.log(max(float(np.linalg.det(s)), 1e-300))
            for i, m in enumerate(measurements):
                nu = np.asarray(m.position) - mean
                d2 = float(nu @ s_inv @ nu)
                if d2 <= self.gate:
                    cost[i, j] = d2 + log_det
        from scipy.optimize import linear_sum_assignment  # scipy is slow to import: only when needed

        rows, cols = linear_sum_assignment(cost)
        return {int(i): self.tracks[j] for i, j in zip(rows, cols, strict=True) if cost[i, j] < big}

    def confirmed(self) -> list[Track]:
        """The tracks whose prediction is trusted."""
        return [
            tr
            for tr in self.tracks
            if tr.updates >= self.min_updates and tr.predictor.velocity_sigma() <= self.max_velocity_sigma
        ]
