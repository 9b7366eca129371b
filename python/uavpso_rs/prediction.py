"""What the real-time loop predicts of each confirmed track, and how a re-plan's planner sees it.

The predictor factory sits beside the tracker it feeds (:func:`make_predictor`); a confirmed track's
forecast becomes a :class:`Prediction`: centres every period over the horizon and the radius of the
region that holds the obstacle with the loop's confidence (its reported size plus the confidence
circle of the forecast covariance and the sensor's noise), the growth held beyond
:data:`INFLATION_HORIZON_S`. A re-plan's planner sees each prediction as one disc moving along
decimated centres (:func:`planner_obstacle`). See docs/avoidance.md.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .avoidance import separation_profile
from .kalman import KalmanPredictor
from .scenario import SimulationSettings
from .tracking import ImmPredictor, Predictor, Tracker, confidence_scale, largest_sigma

FloatArray = npt.NDArray[np.float64]

#: The inflation grows with the predicted covariance up to this look-ahead and is held beyond it:
#: conflicts further ahead are refreshed by later re-plans, with fresher predictions.
INFLATION_HORIZON_S = 60.0

#: Tracks measured for fewer periods than this are not trusted for prediction.
MIN_TRACK_UPDATES = 3
#: Nor are tracks whose velocity's standard deviation is above this, km/s.
MAX_VELOCITY_SIGMA = 0.02

#: The planner's copy of a prediction may depart from it by this much (km), added to its radius.
DECIMATION_TOLERANCE_KM = 0.02


def make_predictor(settings: SimulationSettings) -> Predictor:
    """A fresh predictor as the loop configures it from ``settings``."""
    noise = max(settings.sensor_noise_km, 1e-6) ** 2
    if settings.predictor == "kalman":
        return KalmanPredictor(dt=settings.period_s, r=noise, q=settings.kalman_q, p0=settings.kalman_p0)
    return ImmPredictor(
        dt=settings.period_s, r=noise, q=settings.imm_q, turn_rates_deg_s=settings.imm_turn_rates_deg_s
    )


def make_tracker(settings: SimulationSettings) -> Tracker:
    """The loop's multi-target tracker, its tracks trusted as :data:`MIN_TRACK_UPDATES` and
    :data:`MAX_VELOCITY_SIGMA` say."""
    return Tracker(
        lambda: make_predictor(settings),
        timeout_s=settings.track_timeout_s,
        min_updates=MIN_TRACK_UPDATES,
        max_velocity_sigma=MAX_VELOCITY_SIGMA,
        altitude_noise_m=settings.sensor_altitude_noise_m,
        vertical_rate_sigma_m_s=settings.vertical_rate_sigma_m_s,
    )


def inflation_scale(settings: SimulationSettings) -> float:
    """Standard deviations of predicted position error the inflation adds (the confidence circle)."""
    return confidence_scale(settings.confidence)


def forecast_region(
    predictor: Predictor, steps: int, settings: SimulationSettings
) -> tuple[FloatArray, FloatArray]:
    """Centres (steps + 1, 2), now first, and the radius of the confidence circle around each (the
    obstacle's own size not included). The circle is of the forecast covariance plus the sensor's
    noise: the position the obstacle will be *measured* at, which also covers the unmodelled jitter
    of real tracks (without it 1 s ahead held 88-90% of real positions at 95% confidence)."""
    means, covs = predictor.forecast(steps)
    state, cov = predictor.state, predictor.covariance
    now = np.array([state[0], state[2]])
    covs = np.concatenate([cov[np.ix_([0, 2], [0, 2])][None], covs])
    noise = max(settings.sensor_noise_km, 1e-6) ** 2 * np.eye(2)
    return np.vstack([now[None], means]), inflation_scale(settings) * largest_sigma(covs + noise)


@dataclass(frozen=True)
class Prediction:
    """A confirmed track's predicted motion: centres at ``times`` (now first) and the radius of the
    region that holds the obstacle with the loop's confidence at each time: the obstacle's reported
    ``size`` plus ``scale`` standard deviations ``sigmas`` of its predicted position."""

    track: int
    times: FloatArray
    centres: FloatArray
    radii: FloatArray
    size: float
    sigmas: FloatArray
    scale: float
    #: 3-D traffic in a flight at an altitude: the predicted altitudes (m) at ``times``, their
    #: standard deviations (growth held as the horizontal one's), and the reach ``clearance_m`` (its
    #: half-height plus the vertical margin) within which the UAV conflicts with it; None in 2-D.
    altitudes: FloatArray | None = None
    altitude_sigmas: FloatArray | None = None
    clearance_m: float | None = None

    def vertical_gaps(self, flight_altitudes: FloatArray) -> FloatArray:
        """How far (m) the UAV at ``flight_altitudes`` (..., K) stays outside this traffic's vertical
        reach at each time with the loop's confidence (negative: within it); inf for 2-D traffic."""
        if self.altitudes is None or self.altitude_sigmas is None or self.clearance_m is None:
            return np.full(np.shape(flight_altitudes), math.inf)
        spread = np.abs(flight_altitudes - self.altitudes) - self.scale * self.altitude_sigmas
        return spread - self.clearance_m


def predict(
    tracker: Tracker,
    t: float,
    settings: SimulationSettings,
    flight_altitude: Callable[[FloatArray], FloatArray] | None = None,
) -> list[Prediction]:
    """Every confirmed track's prediction over the horizon, at every period from ``t``. With the
    flight's altitude profile (``flight_altitude(times)``, m), 3-D traffic carries its vertical
    forecast, and traffic that stays outside the UAV's vertical reach at every time of the horizon
    (:meth:`Prediction.vertical_gaps` all positive) is left out: it is no conflict."""
    period = settings.period_s
    steps = max(1, round(settings.horizon_s / period))
    times = t + period * np.arange(0, steps + 1)
    hold = max(1, min(steps, round(INFLATION_HORIZON_S / period)))
    out = []
    scale = inflation_scale(settings)
    for track in tracker.confirmed():
        vertical: dict[str, object] = {}
        if flight_altitude is not None and track.vertical is not None and track.half_height_m is not None:
            altitudes, altitude_sigmas = track.vertical.forecast(times)
            altitude_sigmas[hold + 1 :] = altitude_sigmas[hold]
            vertical = {
                "altitudes": altitudes,
                "altitude_sigmas": altitude_sigmas,
                "clearance_m": track.half_height_m + settings.vertical_margin_m,
            }
        centres, reach = forecast_region(track.predictor, steps, settings)
        reach[hold + 1 :] = reach[hold]
        prediction = Prediction(
            track.id, times, centres, track.radius + reach, track.radius, reach / scale, scale, **vertical
        )
        if (
            flight_altitude is not None
            and vertical
            and np.all(prediction.vertical_gaps(flight_altitude(times)) > 0)
        ):
            continue
        out.append(prediction)
    return out


@dataclass(frozen=True)
class Stacked:
    """Every prediction at once, for vectorised assessment: ``times`` (K,), ``centres`` (P, K, 2),
    ``radii`` (P, K), and the parts of the radii: ``sizes`` (P,) and ``sigmas`` (P, K), radii being
    sizes plus ``scale`` sigmas."""

    times: FloatArray
    centres: FloatArray
    radii: FloatArray
    sizes: FloatArray
    sigmas: FloatArray
    scale: float
    #: 3-D traffic (None when there is none): predicted altitudes and their deviations (P, K) and
    #: each prediction's vertical reach (P,); 2-D traffic among them has NaN altitudes.
    altitudes: FloatArray | None = None
    altitude_sigmas: FloatArray | None = None
    clearances_m: FloatArray | None = None

    @classmethod
    def of(cls, predictions: list[Prediction]) -> Stacked:
        """The predictions (all sampled at the same times) stacked."""
        vertical: dict[str, FloatArray] = {}
        if any(p.altitudes is not None for p in predictions):
            nan = np.full(len(predictions[0].times), math.nan)
            vertical = {
                "altitudes": np.stack([nan if p.altitudes is None else p.altitudes for p in predictions]),
                "altitude_sigmas": np.stack(
                    [nan if p.altitude_sigmas is None else p.altitude_sigmas for p in predictions]
                ),
                "clearances_m": np.array(
                    [math.nan if p.clearance_m is None else p.clearance_m for p in predictions]
                ),
            }
        return cls(
            predictions[0].times,
            np.stack([p.centres for p in predictions]),
            np.stack([p.radii for p in predictions]),
            np.array([p.size for p in predictions]),
            np.stack([p.sigmas for p in predictions]),
            predictions[0].scale,
            **vertical,
        )

    def at_samples(self, k: npt.NDArray[np.intp]) -> Stacked:
        """The same predictions read at the samples ``k`` only."""

        def pick(a: FloatArray | None) -> FloatArray | None:
            return None if a is None else a[:, k]

        return Stacked(
            self.times[k],
            self.centres[:, k],
            self.radii[:, k],
            self.sizes,
            self.sigmas[:, k],
            self.scale,
            pick(self.altitudes),
            pick(self.altitude_sigmas),
            self.clearances_m,
        )

    def vertical_sigmas(self, flight_altitudes: FloatArray) -> FloatArray:
        """For tracks at ``flight_altitudes`` (E, K) at these times: per track, prediction and
        interval (E, P, K - 1), the fewest standard deviations of predicted altitude by which the UAV
        stays outside the traffic's vertical reach over the interval (both motions linear: the
        nearer end, or minus the reach where the interval crosses the traffic's altitude; the
        deviations taken at the larger end). -inf for 2-D traffic and without 3-D traffic."""
        shape = (flight_altitudes.shape[0], len(self.centres), len(self.times) - 1)
        if self.altitudes is None or self.altitude_sigmas is None or self.clearances_m is None:
            return np.full(shape, -math.inf)
        rel = flight_altitudes[:, None, :] - self.altitudes[None]  # (E, P, K); NaN for 2-D traffic
        sigma = np.maximum(np.maximum(self.altitude_sigmas[:, :-1], self.altitude_sigmas[:, 1:]), 1e-9)[None]
        reach = self.clearances_m[None, :, None]
        a, b = rel[..., :-1], rel[..., 1:]
        with np.errstate(invalid="ignore"):
            gap = np.where(a * b > 0, np.minimum(np.abs(a), np.abs(b)), 0.0) - reach
        return np.where(np.isnan(gap), -math.inf, depth_or_sigmas(gap, sigma, reach))


def depth_or_sigmas(gap: FloatArray, sigma: FloatArray, extent: FloatArray | float) -> FloatArray:
    """How far a track keeps out of a volume whose ``gap`` (the distance from its predicted boundary,
    the margin included; negative inside) is uncertain by ``sigma``: outside, in standard deviations;
    inside, as the depth, a share of the volume's ``extent`` (its size with the margin: -1 at the
    centre). A depth counts what no deviation can: a track already inside the volume (a slow intruder
    first seen within well clear) is as deep now whatever it does, and deviations, growing with the
    horizon, would make a deeper intrusion later look shallower than the one now; the depth tells an
    escape that leaves from a track that goes deeper. Both are 0 on the boundary."""
    return np.where(gap >= 0.0, gap / sigma, gap / np.maximum(extent, 1e-12))


def planner_obstacle(
    prediction: Prediction, track_at: Callable[[FloatArray], FloatArray], period: float
) -> tuple[FloatArray, float, float, float]:
    """The moving obstacle a re-plan's planner sees for ``prediction`` (the core's moving obstacles
    have one radius): a disc inflated by its confidence circle at the time of its closest approach
    to the current track (``track_at(times)`` its positions), its centres sampled as coarsely as the
    prediction allows (:func:`decimation`, the departure added to the radius). Returns the core's
    ``(positions, radius, t0, dt)``."""
    p = prediction
    t_cpa = separation_profile(p.times, track_at(p.times), p.centres, p.radii)[0]
    j = min(int(np.searchsorted(p.times, t_cpa)), len(p.times) - 1)
    every, deviation = decimation(p.centres)
    radius = float(p.radii[j]) + deviation
    return np.ascontiguousarray(p.centres[::every]), radius, float(p.times[0]), every * period


def decimation(centres: FloatArray) -> tuple[int, float]:
    """The longest sampling interval (in periods) at which the prediction ``centres``, read as the
    core reads a moving obstacle (linear between samples, the last velocity after them), departs from
    every predicted centre by at most :data:`DECIMATION_TOLERANCE_KM`, and that departure. Each
    sample inside a segment costs the planner an exact sub-interval per evaluated segment: a
    straight prediction needs two."""
    n = len(centres)
    index = np.arange(n, dtype=np.float64)
    for every in (300, 150, 100, 60, 30, 20, 10, 5, 2):
        kept = np.arange(0, n, every)
        if len(kept) < 2:
            continue
        coarse = centres[kept]
        # The core's motion model over the kept samples: interpolation, then the last velocity.
        x = np.interp(index, kept, coarse[:, 0])
        y = np.interp(index, kept, coarse[:, 1])
        tail = index > kept[-1]
        velocity = (coarse[-1] - coarse[-2]) / every
        x[tail] = coarse[-1, 0] + velocity[0] * (index[tail] - kept[-1])
        y[tail] = coarse[-1, 1] + velocity[1] * (index[tail] - kept[-1])
        deviation = float(np.max(np.hypot(x - centres[:, 0], y - centres[:, 1])))
        if deviation <= DECIMATION_TOLERANCE_KM:
            return every, deviation
    return 1, 0.0
