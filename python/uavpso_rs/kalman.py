"""Kalman prediction of a moving obstacle (paper eq. 6-12, eq. 13 as defaults).

State ``[x, vx, y, vy]`` (km, km/s); per axis ``A = [[1, T], [0, 1]]`` and ``B = [T^2/2, T]`` with an
optional acceleration input ``u = (ax, ay)``; ``H`` selects the positions. The paper's eq. 13 gives the
per-axis matrices (T = 1 s, P0 = 0.1 I, Q = 0.01 I); here they are applied to both axes.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .errors import InvalidConfigError
from .tracking import ForecastPowers, as_measurement, as_steps, position_sigma, velocity_sigma

FloatArray = npt.NDArray[np.float64]


def _positive(name: str, value: float) -> float:
    v = float(value)
    if not np.isfinite(v) or v <= 0:
        raise InvalidConfigError(f"{name} = {value!r}: must be finite and > 0")
    return v


class KalmanPredictor:
    """Tracks one moving obstacle from noisy position measurements and predicts its future positions.

    ``dt`` is the sampling period T (s); ``r`` the measurement noise variance (km^2) of each
    coordinate; ``q`` and ``p0`` scale the identity process-noise and initial covariances. The filter
    is initialised by the first measurement, with zero velocity.
    """

    def __init__(self, dt: float = 1.0, r: float = 0.01, q: float = 0.01, p0: float = 0.1) -> None:
        self.dt = _positive("dt", dt)
        t = self.dt
        axis_a = np.array([[1.0, t], [0.0, 1.0]])
        axis_b = np.array([[t * t / 2.0], [t]])
        self.A = np.kron(np.eye(2), axis_a)
        self.B = np.kron(np.eye(2), axis_b)
        self.H = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]])
        self.Q = _positive("q", q) * np.eye(4)
        self.R = _positive("r", r) * np.eye(2)
        self.P0 = _positive("p0", p0) * np.eye(4)
        self._x: FloatArray | None = None
        self._p: FloatArray | None = None
        self._powers = ForecastPowers(self.A[None], self.Q[None])

    @property
    def initialised(self) -> bool:
        """Whether a measurement has been seen."""
        return self._x is not None

    @property
    def state(self) -> FloatArray:
        """The current estimate ``[x, vx, y, vy]`` (a copy)."""
        if self._x is None:
            raise InvalidConfigError("state: the predictor has no measurement yet")
        return self._x.copy()

    @property
    def covariance(self) -> FloatArray:
        """The current 4 x 4 error covariance (a copy)."""
        if self._p is None:
            raise InvalidConfigError("covariance: the predictor has no measurement yet")
        return self._p.copy()

    def update(self, z: npt.ArrayLike, u: npt.ArrayLike | None = None) -> FloatArray:
        """One filter cycle with measurement ``z = (x, y)``: predict with the input ``u`` over T (eq.
        6-8), then correct (eq. 10-12). Returns the new state estimate."""
        zv = as_measurement(z)
        if self._x is None:
            self._x = np.array([zv[0], 0.0, zv[1], 0.0])
            self._p = self.P0.copy()
            return self._x.copy()
        self.advance(u)
        return self.correct(zv)

    def advance(self, u: npt.ArrayLike | None = None) -> None:
        """One period without a measurement (eq. 6-8): the prior, its covariance grown by Q."""
        if self._x is None or self._p is None:
            raise InvalidConfigError("advance: the predictor has no measurement yet")
        uv = np.zeros(2) if u is None else np.asarray(u, dtype=np.float64).reshape(2)
        self._x = self.A @ self._x + self.B @ uv  # eq. 6-7
        self._p = self.A @ self._p @ self.A.T + self.Q  # eq. 8

    def correct(self, z: npt.ArrayLike) -> FloatArray:
        """The measurement update of the current prior with ``z`` (eq. 10-12)."""
        zv = as_measurement(z)
        if self._x is None or self._p is None:
            raise InvalidConfigError("correct: the predictor has no measurement yet")
        x_pred, p_pred = self._x, self._p
        s = self.H @ p_pred @ self.H.T + self.R
        gain = np.linalg.solve(s.T, (p_pred @ self.H.T).T).T  # eq. 11
        self._x = x_pred + gain @ (zv - self.H @ x_pred)  # eq. 10
        self._p = (np.eye(4) - gain @ self.H) @ p_pred  # eq. 12
        return self._x.copy()

    def predicted_measurement(self) -> tuple[FloatArray, FloatArray]:
        """The current prior's position and innovation covariance ``H P H' + R``."""
        if self._x is None or self._p is None:
            raise InvalidConfigError("predicted_measurement: the predictor has no measurement yet")
        return self.H @ self._x, self.H @ self._p @ self.H.T + self.R

    def forecast(self, steps: int) -> tuple[FloatArray, FloatArray]:
        """Positions and their covariances at the next ``steps`` periods, (steps, 2) and (steps, 2, 2):
        eq. 6-8 iterated without measurements."""
        if self._x is None or self._p is None:
            raise InvalidConfigError("forecast: the predictor has no measurement yet")
        powers, noise = self._powers.upto(as_steps(steps))
        means = np.einsum("kij,j->ki", powers[0], self._x)
        covs = np.einsum("kij,jl,knl->kin", powers[0], self._p, powers[0]) + noise[0]
        return means, covs

    def predict(self, steps: int) -> FloatArray:
        """Predicted positions at the next ``steps`` sampling times, shape (steps, 2)."""
        if self._x is None:
            raise InvalidConfigError("predict: the predictor has no measurement yet")
        if int(steps) != steps or steps < 1:
            raise InvalidConfigError(f"steps = {steps!r}: must be an integer >= 1")
        out = np.empty((int(steps), 2))
        x = self._x
        for k in range(int(steps)):
            x = self.A @ x
            out[k] = (x[0], x[2])
        return out

    def velocity_sigma(self) -> float:
        """The larger standard deviation of the velocity estimate, km/s."""
        return velocity_sigma(self.covariance)

    def position_sigma(self) -> float:
        """The larger standard deviation of the position estimate, km."""
        return position_sigma(self.covariance)
