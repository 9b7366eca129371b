"""How the real-time loop runs a scenario: sampling, sensing, prediction and budget settings."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import InvalidScenarioError
from .validation import band, items, number

#: The real-time loop's predictors: the interacting multiple model and the paper's Kalman filter.
PREDICTORS = ("imm", "kalman")


@dataclass(frozen=True)
class SimulationSettings:
    """How the real-time loop runs a scenario.

    ``period_s``: the sampling period T (s); ``budget_fraction``: the re-plan deadline as a fraction of
    T; ``sensor_range_km`` and ``sensor_noise_km`` (standard deviation of each measured coordinate);
    ``horizon_s``: how far ahead predicted conflicts count; ``safety_margin_km``: the clearance re-plans
    keep from predicted obstacles (which are also inflated by two standard deviations of the estimate);
    ``replan_interval_s``: the least time between two re-plans; ``avoidance``: use the four-case
    strategy to restrict the search; ``max_time_s``: give up after this long (default: three times the
    straight flight time); ``max_evaluations``: an evaluation budget for each re-plan (None: deadline
    only); ``kalman_q`` and ``kalman_p0``: the predictor's process-noise and initial covariance
    scales of the paper's filter (its Q = 0.01 I is in its own, unstated units: in km and s it would
    mean a random acceleration of some 0.1 km/s^2, so the loop defaults to 1e-6, about 1 m/s^2).

    Tracking and prediction (docs/avoidance.md): ``predictor`` is ``"imm"`` (the default: an
    interacting multiple model of constant velocity and coordinated turns at ``imm_turn_rates_deg_s``,
    white acceleration density ``imm_q`` km^2/s^3) or ``"kalman"`` (the paper's filter, eq. 6-13);
    ``confidence`` is the probability that the inflated region (radius plus the predicted position's
    confidence circle at the time of closest approach) holds the obstacle; ``track_timeout_s`` drops a
    track not measured for that long; ``escape_turn_radius_km`` is the turn radius of the emergency
    escape manoeuvres (100 m/s at 30 degrees of bank turns on 1.77 km).

    Traffic in three dimensions: the sensor measures altitude with ``sensor_altitude_noise_m``; a new
    track's vertical rate is unknown, of standard deviation ``vertical_rate_sigma_m_s`` about level
    flight (30 m/s by default: any light aircraft's climb; a study of known traffic takes its own
    spread, see :meth:`~uavpso_rs.encounter_model.EncounterModel.vertical_rate_sigma_m_s`);
    ``vertical_margin_m`` is kept above and below a cylinder; escapes may climb or descend within
    ``escape_altitudes_m`` (None: level only) at ``escape_vertical_rate_m_s``.
    """

    period_s: float = 1.0
    budget_fraction: float = 0.05
    sensor_range_km: float = 25.0
    sensor_noise_km: float = 0.05
    horizon_s: float = 300.0
    safety_margin_km: float = 0.5
    replan_interval_s: float = 5.0
    avoidance: bool = True
    max_time_s: float | None = None
    max_evaluations: int | None = None
    kalman_q: float = 1e-6
    kalman_p0: float = 0.1
    predictor: str = "imm"
    imm_q: float = 1e-5
    imm_turn_rates_deg_s: tuple[float, ...] = (1.5, 3.0, 6.0)
    confidence: float = 0.95
    track_timeout_s: float = 10.0
    escape_turn_radius_km: float = 1.8
    sensor_altitude_noise_m: float = 15.0
    vertical_margin_m: float = 30.0
    escape_altitudes_m: tuple[float, float] | None = None
    escape_vertical_rate_m_s: float = 5.0
    vertical_rate_sigma_m_s: float = 30.0

    def __post_init__(self) -> None:
        if self.predictor not in PREDICTORS:
            raise InvalidScenarioError(
                f"simulation.predictor = {self.predictor!r}: must be one of {', '.join(PREDICTORS)}"
            )
        rates = items("simulation.imm_turn_rates_deg_s", self.imm_turn_rates_deg_s)
        checked = tuple(number(f"simulation.imm_turn_rates_deg_s[{i}]", w) for i, w in enumerate(rates))
        for i, w in enumerate(checked):
            if not (math.isfinite(w) and 0 < w <= 90):
                raise InvalidScenarioError(
                    f"simulation.imm_turn_rates_deg_s[{i}] = {w!r}: must be in (0, 90]"
                )
        object.__setattr__(self, "imm_turn_rates_deg_s", checked)
        v = number("simulation.confidence", self.confidence)
        if not 0.5 <= v < 1:
            raise InvalidScenarioError(f"simulation.confidence = {v!r}: must be in [0.5, 1)")
        object.__setattr__(self, "confidence", v)
        for name in (
            "kalman_q",
            "kalman_p0",
            "imm_q",
            "track_timeout_s",
            "escape_turn_radius_km",
            "period_s",
            "budget_fraction",
            "sensor_range_km",
            "horizon_s",
            "replan_interval_s",
            "escape_vertical_rate_m_s",
            "vertical_rate_sigma_m_s",
        ):
            v = number(f"simulation.{name}", getattr(self, name))
            if not (math.isfinite(v) and v > 0):
                raise InvalidScenarioError(f"simulation.{name} = {v!r}: must be finite and > 0")
            object.__setattr__(self, name, v)
        for name in ("sensor_noise_km", "safety_margin_km", "sensor_altitude_noise_m", "vertical_margin_m"):
            v = number(f"simulation.{name}", getattr(self, name))
            if not (math.isfinite(v) and v >= 0):
                raise InvalidScenarioError(f"simulation.{name} = {v!r}: must be finite and >= 0")
            object.__setattr__(self, name, v)
        if self.budget_fraction > 1:
            raise InvalidScenarioError(f"simulation.budget_fraction = {self.budget_fraction!r}: must be <= 1")
        if self.max_time_s is not None:
            v = number("simulation.max_time_s", self.max_time_s)
            if not (math.isfinite(v) and v > 0):
                raise InvalidScenarioError(f"simulation.max_time_s = {v!r}: must be finite and > 0")
        if self.max_evaluations is not None and (
            isinstance(self.max_evaluations, bool)
            or not isinstance(self.max_evaluations, int)
            or self.max_evaluations < 1
        ):
            raise InvalidScenarioError(
                f"simulation.max_evaluations = {self.max_evaluations!r}: must be an integer >= 1"
            )
        if self.escape_altitudes_m is not None:
            limits = band("simulation.escape_altitudes_m", self.escape_altitudes_m)
            object.__setattr__(self, "escape_altitudes_m", limits)
        if not isinstance(self.avoidance, bool):
            raise InvalidScenarioError(f"simulation.avoidance = {self.avoidance!r}: must be true or false")
