"""Safety as a rate: encounters sampled from an MIT Lincoln Laboratory encounter model, each flown with
and without the real-time loop's avoidance, and the NMAC and loss-of-well-clear risk ratios with their
95% intervals, on one machine or a Dask or Ray cluster.

Encounter ``i`` of a study with seed ``s`` is a pure function of ``(model, setup, config, s, i)``: its
random streams are ``numpy.random.default_rng([s, i, stream])``, so the results are the same bit for
bit whatever the backend, the worker count and the batching. How an encounter is built and what the
rates mean: docs/avoidance.md ("Encounter-model study").
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from .avoidance import segment_approaches
from .config import PlannerConfig
from .distributed import Backend, check_backend, completed, progress
from .encounter_model import (
    FT_M,
    Encounter,
    EncounterModel,
    build_encounter,
    load_model,
    model_path,
    sample_geometry,
)
from .errors import InvalidConfigError, InvalidScenarioError
from .flown import FlownTrack, cylinder_clearances
from .moving import MovingObstacle
from .realtime import RealtimePlanner, simulate
from .scenario import Scenario
from .settings import PREDICTORS, SimulationSettings
from .simulation import SimulationResult
from .threats import Threat
from .validation import band, number

if TYPE_CHECKING:
    from matplotlib.figure import Figure

FloatArray = npt.NDArray[np.float64]

#: Near mid-air collision: closer than 500 ft horizontally and 100 ft vertically at once.
NMAC_H_M, NMAC_V_M = 500 * FT_M, 100 * FT_M
#: Loss of well clear, the small-UAS definition: 2,000 ft horizontally and 250 ft vertically at once.
WELL_CLEAR_H_M, WELL_CLEAR_V_M = 2000 * FT_M, 250 * FT_M

#: One row per encounter.
RESULT_DTYPE = np.dtype(
    [
        ("index", np.int64),
        ("nmac", bool),
        ("lowc", bool),
        ("nmac_unequipped", bool),
        ("lowc_unequipped", bool),
        ("min_h_m", np.float64),
        ("min_v_m", np.float64),
        ("min_h_unequipped_m", np.float64),
        ("min_v_unequipped_m", np.float64),
        ("weight", np.float64),
        ("nmac_avoidable", bool),  # an NMAC with avoidance where an escape existed (escape_existed)
        ("static_entry_m", np.float64),  # the deepest the flight with avoidance went into a static threat
    ]
)

#: Encounters per task sent to a worker: each takes well over 100 ms (an encounter is some 0.1-1 s).
BATCH = 4

#: The random streams of one encounter.
_GEOMETRY, _INTRUDER, _FLIGHT = 0, 1, 2

_ORIGIN = (42.0, -71.5, 0.0)  # flat ground at sea level: altitudes AMSL are the model's AGL


@dataclass(frozen=True)
class EncounterSetup:
    """The ownship and the loop of a study.

    The UAV flies east at ``uav_speed_m_s`` and ``altitude_m`` (AGL over flat ground) on its planned
    track; the intruder's closest approach to that track is at ``t_cpa_s`` (the geometry sampled as
    :func:`~uavpso_rs.encounter_model.sample_geometry` does); the encounter lasts ``duration_s``. The
    loop keeps the intruder's well-clear cylinder (2,000 ft, 250 ft) plus ``safety_margin_km``, sensing
    within ``sensor_range_km`` with ``sensor_noise_km`` and ``sensor_altitude_noise_m`` every
    ``period_s``, every track and escape turning no tighter than ``turn_radius_km`` (30 m/s at 30
    degrees of bank: 0.16 km). ``predictor`` is the paper's constant-velocity Kalman filter by
    default: the IMM's turn models (even with ``imm_q`` at 1e-6 km^2/s^3, some 1 m/s^2 of
    manoeuvre) spread a light aircraft's predicted position over 1.4-2 km a minute ahead, wider than
    any turn of a 30 m/s UAV can clear, so that no re-plan is ever feasible; a turning intruder is
    caught by the next re-plan instead. Escapes may also climb or descend at ``vertical_rate_m_s``
    (5 m/s: a 30 m/s UAV climbing at 10 degrees) between ``escape_altitudes_m`` (None: level only).
    ``avoidance`` False flies the loop without its four-case restrictions. A new track's unknown
    vertical rate is spread by ``vertical_rate_sigma_m_s`` about level flight (None: the model's own
    spread, :meth:`~uavpso_rs.encounter_model.EncounterModel.vertical_rate_sigma_m_s`; a few noisy
    altitudes alone would read a level intruder as climbing at metres a second). ``threats`` are
    static threats (terrain, no-fly zones) in the ownship's frame: km, the UAV starting at (0, 0) and
    heading east along y = 0; the initial plan, every re-plan and every escape keep clear of them.
    """

    uav_speed_m_s: float = 30.0
    altitude_m: float = 120.0
    t_cpa_s: float = 60.0
    duration_s: float = 100.0
    sensor_range_km: float = 10.0
    sensor_noise_km: float = 0.02
    sensor_altitude_noise_m: float = 10.0
    period_s: float = 1.0
    horizon_s: float = 90.0
    safety_margin_km: float = 0.1
    turn_radius_km: float = 0.16
    predictor: str = "kalman"
    imm_q: float = 1e-6
    escape_altitudes_m: tuple[float, float] | None = (40.0, 200.0)
    vertical_rate_m_s: float = 5.0
    avoidance: bool = True
    vertical_rate_sigma_m_s: float | None = None
    threats: tuple[Threat, ...] = ()

    def __post_init__(self) -> None:
        for name in (
            "uav_speed_m_s",
            "altitude_m",
            "t_cpa_s",
            "duration_s",
            "sensor_range_km",
            "period_s",
            "horizon_s",
            "turn_radius_km",
            "imm_q",
            "vertical_rate_m_s",
        ):
            v = number(f"setup.{name}", getattr(self, name))
            if not (math.isfinite(v) and v > 0):
                raise InvalidConfigError(f"setup.{name} = {v!r}: must be finite and > 0")
            object.__setattr__(self, name, v)
        for name in ("sensor_noise_km", "sensor_altitude_noise_m", "safety_margin_km"):
            v = number(f"setup.{name}", getattr(self, name))
            if not (math.isfinite(v) and v >= 0):
                raise InvalidConfigError(f"setup.{name} = {v!r}: must be finite and >= 0")
            object.__setattr__(self, name, v)
        if self.vertical_rate_sigma_m_s is not None:
            v = number("setup.vertical_rate_sigma_m_s", self.vertical_rate_sigma_m_s)
            if not (math.isfinite(v) and v > 0):
                raise InvalidConfigError(f"setup.vertical_rate_sigma_m_s = {v!r}: must be finite and > 0")
            object.__setattr__(self, "vertical_rate_sigma_m_s", v)
        if self.predictor not in PREDICTORS:
            raise InvalidConfigError(
                f"setup.predictor = {self.predictor!r}: must be one of {', '.join(PREDICTORS)}"
            )
        if self.escape_altitudes_m is not None:
            try:
                limits = band("setup.escape_altitudes_m", self.escape_altitudes_m)
            except InvalidScenarioError as exc:
                raise InvalidConfigError(str(exc)) from None
            object.__setattr__(self, "escape_altitudes_m", limits)
        if self.t_cpa_s >= self.duration_s:
            raise InvalidConfigError(
                f"setup.t_cpa_s = {self.t_cpa_s!r}: must be before duration_s = {self.duration_s!r}"
            )
        object.__setattr__(self, "threats", tuple(self.threats))
        try:
            self.ownship_scenario()  # the threats, checked as the scenario checks them
        except InvalidScenarioError as exc:
            raise InvalidConfigError(f"setup.{exc}") from None

    def ownship_scenario(self, model: EncounterModel | None = None) -> Scenario:
        """The encounter's scenario without its intruder: a straight flight east that outlasts the
        encounter, over an empty map wide enough for any escape; the traffic's vertical-rate spread
        is ``model``'s where the setup leaves it to the model (without one: the loop's default)."""
        rate_sigma = self.vertical_rate_sigma_m_s
        if rate_sigma is None:
            rate_sigma = (
                SimulationSettings.vertical_rate_sigma_m_s
                if model is None
                else model.vertical_rate_sigma_m_s()
            )
        speed = self.uav_speed_m_s / 1000.0
        reach = speed * (self.duration_s + 60.0)
        half = max(5.0, self.sensor_range_km)
        return Scenario(
            (0.0, 0.0),
            (reach, 0.0),
            list(self.threats),
            bounds=(-half, reach + half, -half, half),
            uav_speed=speed,
            name="encounter",
            origin=_ORIGIN,
            altitude_amsl_m=self.altitude_m,
            start_heading_rad=0.0,
            min_turn_radius_km=self.turn_radius_km,
            simulation=SimulationSettings(
                period_s=self.period_s,
                sensor_range_km=self.sensor_range_km,
                sensor_noise_km=self.sensor_noise_km,
                sensor_altitude_noise_m=self.sensor_altitude_noise_m,
                horizon_s=self.horizon_s,
                safety_margin_km=self.safety_margin_km,
                escape_turn_radius_km=self.turn_radius_km,
                predictor=self.predictor,
                imm_q=self.imm_q,
                escape_altitudes_m=self.escape_altitudes_m,
                escape_vertical_rate_m_s=self.vertical_rate_m_s,
                vertical_rate_sigma_m_s=rate_sigma,
                avoidance=self.avoidance,
                max_time_s=self.duration_s,
            ),
        )


def _rng(seed: int, index: int, stream: int) -> np.random.Generator:
    return np.random.default_rng([seed, index, stream])


def encounter_seed(seed: int, index: int) -> int:
    """The loop's seed for encounter ``index`` of a study with ``seed``."""
    return int(_rng(seed, index, _FLIGHT).integers(0, 2**63))


def _ownship(
    model: EncounterModel, setup: EncounterSetup, config: PlannerConfig | None, flight_seed: int
) -> tuple[Scenario, FlownTrack]:
    base = setup.ownship_scenario(model)
    # The loop plans its initial track before it senses anything: the same plan the flight starts on.
    loop = RealtimePlanner(base, config, flight_seed)
    return base, loop.track


def build(
    model: EncounterModel, setup: EncounterSetup, config: PlannerConfig | None, seed: int, index: int
) -> tuple[Scenario, Encounter, FlownTrack]:
    """Encounter ``index`` of a study: its scenario (the ownship's with the intruder), the sampled
    encounter and the unequipped ownship's track (its planned track, flown as is)."""
    base, track = _ownship(model, setup, config, encounter_seed(seed, index))
    geometry = sample_geometry(_rng(seed, index, _GEOMETRY), 1, t_cpa_s=setup.t_cpa_s)[0]

    def ownship(t: float) -> tuple[float, float, float]:
        x, y = track.at(t)
        return float(x), float(y), setup.altitude_m

    encounter = build_encounter(_rng(seed, index, _INTRUDER), model, ownship, geometry, setup.duration_s)
    intruder = encounter.intruder
    dt = np.diff(intruder.times)
    obstacle = MovingObstacle(
        intruder.positions_km,
        WELL_CLEAR_H_M / 1000.0,
        float(intruder.times[0]),
        float(dt[0]) if dt.size else 1.0,
        altitudes_m=intruder.altitude_m,
        half_height_m=WELL_CLEAR_V_M,
    )
    return base.replace(moving=[obstacle], name=f"encounter-{seed}-{index}"), encounter, track


@dataclass(frozen=True)
class Approach:
    """One flight's closest approach to the intruder over the encounter."""

    min_h_m: float  # smallest horizontal separation
    min_v_m: float  # vertical separation at that moment
    nmac: bool
    lowc: bool


def approach(uav: FloatArray, intruder: FloatArray) -> Approach:
    """The closest approach of rows ``(t, x_km, y_km, altitude_m)`` at common times (both linear
    between rows): NMAC and loss of well clear are exact (the cylinders entered at some instant)."""
    times, d = segment_approaches(uav[:, 0], uav[:, 1:3], intruder[:, 1:3])
    k = int(np.argmin(d))
    v = abs(float(np.interp(times[k], uav[:, 0], uav[:, 3] - intruder[:, 3])))
    nmac = bool(np.any(cylinder_clearances(uav, intruder, NMAC_H_M / 1000.0, NMAC_V_M) < 0))
    lowc = bool(np.any(cylinder_clearances(uav, intruder, WELL_CLEAR_H_M / 1000.0, WELL_CLEAR_V_M) < 0))
    return Approach(float(d[k]) * 1000.0, v, nmac, lowc)


def _within(rows: FloatArray, t_end: float) -> FloatArray:
    return rows[rows[:, 0] <= t_end + 1e-9]


def equipped_approach(result: SimulationResult, duration_s: float) -> Approach:
    """The closest approach of a simulated encounter flight (the loop's avoidance on)."""
    if not result.three_d or len(result.obstacle_trajectories) != 1:
        raise ValueError("an encounter flight has one intruder with altitudes, flown at an altitude")
    return approach(
        _within(result.uav_trajectory, duration_s), _within(result.obstacle_trajectories[0], duration_s)
    )


def unequipped_approach(
    track: FlownTrack, obstacle: MovingObstacle, altitude_m: float, duration_s: float
) -> Approach:
    """The closest approach of the ownship flying ``track`` as planned, never reacting."""
    times = obstacle.t0 + obstacle.dt * np.arange(len(obstacle.positions))
    vertices = track.t0 + track.arc / track.speed
    t = np.unique(np.concatenate([[0.0, duration_s], times, vertices]))
    t = t[(t >= 0.0) & (t <= duration_s)]
    uav = np.column_stack([t, track.at(t), np.full(len(t), altitude_m)])
    intruder = np.column_stack([t, obstacle.positions_at(t), obstacle.altitudes_at(t)])
    return approach(uav, intruder)


def confirmed_at(result: SimulationResult) -> float | None:
    """When the loop first trusted a track of the intruder (``SimulationResult.confirmed_s``: its
    prediction counts from then on, and no conflict is known sooner), or None if it never did."""
    return result.confirmed_s.get(0)


def escape_existed(result: SimulationResult, setup: EncounterSetup, t_from: float | None = None) -> bool:
    """Whether some turn- or climb-limited escape flown from the UAV's state at ``t_from`` (default:
    when the intruder's track was first confirmed) avoids an NMAC with the intruder's *true* motion
    to the end of the encounter, the flight having had none before: every turn of
    :func:`~uavpso_rs.escapes.turns_deg` on ``turn_radius_km`` then held, each level, climbing or
    descending at ``vertical_rate_m_s`` to either of ``escape_altitudes_m``. An oracle for
    classifying NMACs: the loop itself never knows the true motion."""
    from .escapes import manoeuvre, turns_deg

    t0 = confirmed_at(result) if t_from is None else t_from
    if t0 is None:
        t0 = 0.0
    uav = _within(result.uav_trajectory, setup.duration_s)
    intruder = _within(result.obstacle_trajectories[0], setup.duration_s)
    before = uav[:, 0] <= t0 + 1e-9
    if before.sum() >= 2 and np.any(
        cylinder_clearances(uav[before], intruder[before], NMAC_H_M / 1000.0, NMAC_V_M) < 0
    ):
        return False  # already lost
    times = uav[:, 0]
    position = np.array([np.interp(t0, times, uav[:, 1]), np.interp(t0, times, uav[:, 2])])
    altitude = float(np.interp(t0, times, uav[:, 3]))
    back = np.array([np.interp(t0 - 0.5, times, uav[:, 1]), np.interp(t0 - 0.5, times, uav[:, 2])])
    heading = position - back
    norm = float(np.hypot(*heading))
    heading = heading / norm if norm > 0 else np.array([1.0, 0.0])
    speed = setup.uav_speed_m_s / 1000.0
    hold = speed * (setup.duration_s - t0) + 1.0
    obstacle = result.scenario.moving[0]
    samples = obstacle.t0 + obstacle.dt * np.arange(len(obstacle.positions))
    targets = [altitude]
    if setup.escape_altitudes_m is not None:
        targets += [a for a in setup.escape_altitudes_m if a != altitude]
    for turn in turns_deg():
        path = manoeuvre(position, heading, turn, setup.turn_radius_km, hold)
        track = FlownTrack(path, t0, speed)
        vertex_times = t0 + track.arc / speed
        for target in targets:
            climb_end = t0 + abs(target - altitude) / setup.vertical_rate_m_s
            t = np.unique(np.concatenate([[t0, climb_end, setup.duration_s], samples, vertex_times]))
            t = t[(t >= t0) & (t <= setup.duration_s)]
            alt = np.interp(t, [t0, max(climb_end, t0 + 1e-9)], [altitude, target])
            rows = np.column_stack([t, track.at(t), alt])
            them = np.column_stack([t, obstacle.positions_at(t), obstacle.altitudes_at(t)])
            if len(t) < 2 or not np.any(cylinder_clearances(rows, them, NMAC_H_M / 1000.0, NMAC_V_M) < 0):
                return True
    return False


def run_encounter(
    model: EncounterModel, setup: EncounterSetup, config: PlannerConfig | None, seed: int, index: int
) -> np.void:
    """Encounter ``index`` flown with and without avoidance: its row of :data:`RESULT_DTYPE`."""
    scenario, encounter, track = build(model, setup, config, seed, index)
    flight = simulate(scenario, config, seed=encounter_seed(seed, index))
    with_avoidance = equipped_approach(flight, setup.duration_s)
    without = unequipped_approach(track, scenario.moving[0], setup.altitude_m, setup.duration_s)
    row = np.zeros((), dtype=RESULT_DTYPE)
    row["index"] = index
    row["nmac"], row["lowc"] = with_avoidance.nmac, with_avoidance.lowc
    row["nmac_unequipped"], row["lowc_unequipped"] = without.nmac, without.lowc
    row["min_h_m"], row["min_v_m"] = with_avoidance.min_h_m, with_avoidance.min_v_m
    row["min_h_unequipped_m"], row["min_v_unequipped_m"] = without.min_h_m, without.min_v_m
    row["weight"] = encounter.weight
    row["nmac_avoidable"] = with_avoidance.nmac and escape_existed(flight, setup)
    row["static_entry_m"] = flight.deepest_static_entry_km * 1000.0
    return row[()]


def run_batch(
    model_path: str, setup: EncounterSetup, config: PlannerConfig | None, seed: int, indices: Sequence[int]
) -> np.ndarray:
    """The rows of encounters ``indices`` (what one worker's task computes)."""
    model = load_model(model_path)
    out = np.zeros(len(indices), dtype=RESULT_DTYPE)
    for k, i in enumerate(indices):
        out[k] = run_encounter(model, setup, config, seed, int(i))
    return out


# ------------------------------------------------------------------------------------------ intervals
def clopper_pearson(successes: float, n: float, confidence: float = 0.95) -> tuple[float, float]:
    """The Clopper-Pearson ("exact") interval of a binomial proportion, through the beta quantiles, so
    that ``successes`` and ``n`` may be effective, non-integer counts; ``(0, 1)`` for ``n`` = 0."""
    from scipy.stats import beta  # scipy is slow to import: only when needed

    if n <= 0:
        return 0.0, 1.0
    x = min(max(successes, 0.0), n)
    alpha = 1.0 - confidence
    lower = 0.0 if x <= 0 else float(beta.ppf(alpha / 2, x, n - x + 1))
    upper = 1.0 if x >= n else float(beta.ppf(1 - alpha / 2, x + 1, n - x))
    return lower, upper


def ratio_interval(
    p1: float, ci1: tuple[float, float], p2: float, ci2: tuple[float, float]
) -> tuple[float, float]:
    """MOVER-R (Donner and Zou 2012) interval of ``p1 / p2`` from each proportion's own interval (here
    Clopper-Pearson's). It treats the two as independent; with the same encounters flown both ways they are
    positively correlated, which makes this interval conservative (wider). Upper limit inf when
    ``p2``'s lower limit is 0."""
    (l1, u1), (l2, u2) = ci1, ci2
    if p2 <= 0:
        return 0.0, math.inf
    prod = p1 * p2
    lower_den = u2 * (2 * p2 - u2)
    disc = prod * prod - l1 * u2 * (2 * p1 - l1) * (2 * p2 - u2)
    lower = (prod - math.sqrt(max(disc, 0.0))) / lower_den if lower_den > 0 else 0.0
    upper_den = l2 * (2 * p2 - l2)
    disc = prod * prod - u1 * l2 * (2 * p1 - u1) * (2 * p2 - l2)
    upper = (prod + math.sqrt(max(disc, 0.0))) / upper_den if upper_den > 0 else math.inf
    return max(0.0, lower), upper


@dataclass(frozen=True)
class Rate:
    """A weighted proportion of encounters, its effective sample size and its 95% interval."""

    events: int
    probability: float
    effective_n: float
    interval: tuple[float, float]


def rate(events: npt.ArrayLike, weights: npt.ArrayLike) -> Rate:
    """The weighted proportion ``p = sum(w x) / sum(w)`` of ``events`` (bool) and its Clopper-Pearson
    interval on the effective sample size of Korn and Graubard (1998), ``n* = p (1 - p) / var(p)``
    with the linearised variance ``var(p) = sum(w^2 (x - p)^2) / sum(w)^2``, at most the number of
    encounters (the plain count and interval when all weights are equal); Kish's
    ``sum(w)^2 / sum(w^2)`` where ``p`` is 0 or 1."""
    e = np.asarray(events, dtype=bool)
    w = np.asarray(weights, dtype=np.float64)
    total = float(w.sum())
    if e.size == 0 or total <= 0:
        return Rate(int(e.sum()), math.nan, 0.0, (0.0, 1.0))
    p = float(w[e].sum()) / total
    var = float((w * w * (e - p) ** 2).sum()) / (total * total)
    kish = total * total / float((w * w).sum())
    # Korn and Graubard cap the effective size at the sample's: rare events of small weight would
    # otherwise claim more information than the encounters flown.
    n_eff = min(p * (1 - p) / var, float(e.size)) if 0 < p < 1 and var > 0 else kish
    return Rate(int(e.sum()), p, n_eff, clopper_pearson(p * n_eff, n_eff))


def risk_ratio(equipped: Rate, unequipped: Rate) -> tuple[float, tuple[float, float]]:
    """The risk ratio (equipped over unequipped probability) and its interval."""
    if not unequipped.probability > 0:
        return math.nan, (0.0, math.inf)
    ratio = equipped.probability / unequipped.probability
    return ratio, ratio_interval(
        equipped.probability, equipped.interval, unequipped.probability, unequipped.interval
    )


# ------------------------------------------------------------------------------------------ the study
@dataclass
class EncounterStudy:
    """The outcome of :func:`run`: one row per encounter (:data:`RESULT_DTYPE`) and the rates.

    ``scenario(i)`` and ``seed(i)`` replay encounter ``i``: ``simulate(study.scenario(i),
    study.config, seed=study.seed(i))`` is its flight with avoidance.
    """

    results: np.ndarray
    model_path: str
    setup: EncounterSetup
    config: PlannerConfig | None
    seed_value: int
    backend: str = "local"
    workers: int = 1
    elapsed_s: float = math.nan
    _model: EncounterModel | None = field(default=None, repr=False)

    def _rate(self, name: str) -> Rate:
        return rate(self.results[name], self.results["weight"])

    @property
    def nmac(self) -> Rate:
        """P(NMAC) with avoidance."""
        return self._rate("nmac")

    @property
    def nmac_unequipped(self) -> Rate:
        """P(NMAC) without avoidance."""
        return self._rate("nmac_unequipped")

    @property
    def lowc(self) -> Rate:
        """P(loss of well clear) with avoidance."""
        return self._rate("lowc")

    @property
    def lowc_unequipped(self) -> Rate:
        """P(loss of well clear) without avoidance."""
        return self._rate("lowc_unequipped")

    @property
    def nmac_risk_ratio(self) -> float:
        """P(NMAC | avoidance) / P(NMAC | none)."""
        return risk_ratio(self.nmac, self.nmac_unequipped)[0]

    @property
    def nmac_risk_ratio_ci(self) -> tuple[float, float]:
        """The NMAC risk ratio's 95% interval."""
        return risk_ratio(self.nmac, self.nmac_unequipped)[1]

    @property
    def lowc_risk_ratio(self) -> float:
        """P(loss of well clear | avoidance) / P(loss of well clear | none)."""
        return risk_ratio(self.lowc, self.lowc_unequipped)[0]

    @property
    def lowc_risk_ratio_ci(self) -> tuple[float, float]:
        """The loss-of-well-clear risk ratio's 95% interval."""
        return risk_ratio(self.lowc, self.lowc_unequipped)[1]

    def seed(self, i: int) -> int:
        """The loop's seed of encounter ``i``."""
        return encounter_seed(self.seed_value, i)

    def scenario(self, i: int) -> Scenario:
        """Encounter ``i``'s scenario (the ownship and its intruder)."""
        if self._model is None:
            self._model = load_model(self.model_path)
        return build(self._model, self.setup, self.config, self.seed_value, i)[0]

    def worst(self, count: int = 5) -> np.ndarray:
        """The indices of the ``count`` encounters flown closest with avoidance (NMACs first)."""
        r = self.results
        order = np.lexsort((r["min_h_m"], ~r["nmac"]))
        return r["index"][order[:count]]

    def write_worst(self, folder: str | Path, count: int = 5) -> list[Path]:
        """The worst encounters as scenario files ``uavpso simulate`` replays (with ``--seed``)."""
        from .scenario_file import write

        out = []
        for i in self.worst(count):
            path = write(
                self.scenario(int(i)), Path(folder) / f"encounter-{int(i)}-seed-{self.seed(int(i))}.toml"
            )
            out.append(path)
        return out

    def summary(self) -> dict[str, Any]:
        """Scalars only, for printing or JSON."""

        def pack(r: Rate) -> dict[str, Any]:
            return {
                "events": r.events,
                "probability": r.probability,
                "effective_n": r.effective_n,
                "ci95": list(r.interval),
            }

        return {
            "model": Path(self.model_path).name,
            "encounters": len(self.results),
            "seed": self.seed_value,
            "backend": self.backend,
            "workers": self.workers,
            "elapsed_s": self.elapsed_s,
            "encounters_per_s_per_core": len(self.results) / (self.elapsed_s * self.workers)
            if self.elapsed_s > 0
            else math.nan,
            "nmac": pack(self.nmac),
            "nmac_unequipped": pack(self.nmac_unequipped),
            "lowc": pack(self.lowc),
            "lowc_unequipped": pack(self.lowc_unequipped),
            "nmac_risk_ratio": self.nmac_risk_ratio,
            "nmac_risk_ratio_ci95": list(self.nmac_risk_ratio_ci),
            "lowc_risk_ratio": self.lowc_risk_ratio,
            "lowc_risk_ratio_ci95": list(self.lowc_risk_ratio_ci),
            "nmac_where_an_escape_existed": int(self.results["nmac_avoidable"].sum()),
            "static_entries": int(np.count_nonzero(self.results["static_entry_m"] > 0)),
            "deepest_static_entry_m": float(self.results["static_entry_m"].max(initial=0.0)),
        }

    def plot(self) -> Figure:
        """The risk ratios against the number of encounters (with their 95% intervals) and the
        miss-distance histograms with and without avoidance."""
        from .plots import _pyplot

        plt = _pyplot()
        fig, (ax_rr, ax_h) = plt.subplots(1, 2, figsize=(12, 4.5))
        r = self.results
        n = len(r)
        marks = np.unique(np.geomspace(min(20, n), n, 25).astype(int))
        for name, colour in (("lowc", "tab:blue"), ("nmac", "tab:red")):
            values, lows, highs = [], [], []
            for m in marks:
                part = r[:m]
                ratio, ci = risk_ratio(
                    rate(part[name], part["weight"]), rate(part[f"{name}_unequipped"], part["weight"])
                )
                values.append(ratio)
                lows.append(ci[0])
                highs.append(min(ci[1], 10.0))
            label = "NMAC" if name == "nmac" else "loss of well clear"
            ax_rr.plot(marks, values, color=colour, label=f"{label} risk ratio")
            ax_rr.fill_between(marks, lows, highs, color=colour, alpha=0.2)
        ax_rr.set_xscale("log")
        ax_rr.set_yscale("symlog", linthresh=1e-3)
        ax_rr.set_ylim(0.0, 10.0)  # upper limits past 10 are drawn at 10
        ax_rr.set_xlabel("encounters")
        ax_rr.set_ylabel("risk ratio (95% interval)")
        ax_rr.legend()
        bins = np.linspace(0, max(float(np.nanmax(r["min_h_m"])), WELL_CLEAR_H_M * 1.5), 40)
        ax_h.hist(r["min_h_unequipped_m"], bins, alpha=0.6, label="without avoidance", color="0.5")
        ax_h.hist(r["min_h_m"], bins, alpha=0.6, label="with avoidance", color="tab:blue")
        for x, label in ((NMAC_H_M, "NMAC 500 ft"), (WELL_CLEAR_H_M, "well clear 2,000 ft")):
            ax_h.axvline(x, color="k", ls="--", lw=0.8)
            ax_h.text(x, ax_h.get_ylim()[1] * 0.95, f" {label}", fontsize=8, va="top")
        ax_h.set_xlabel("smallest horizontal separation (m)")
        ax_h.set_ylabel("encounters (unweighted)")
        ax_h.legend()
        fig.suptitle(f"{Path(self.model_path).name}: {n} encounters, seed {self.seed_value}")
        fig.tight_layout()
        return fig

    def table(self) -> str:
        """The summary as a fixed-width table."""
        lines = [f"{'':<22}{'events':>8}{'effective n':>13}{'P':>12}   95% interval"]
        for label, r in (
            ("NMAC, avoidance", self.nmac),
            ("NMAC, none", self.nmac_unequipped),
            ("LoWC, avoidance", self.lowc),
            ("LoWC, none", self.lowc_unequipped),
        ):
            lines.append(
                f"{label:<22}{r.events:>8}{r.effective_n:>13.1f}{r.probability:>12.4g}"
                f"   [{r.interval[0]:.4g}, {r.interval[1]:.4g}]"
            )
        for label, value, ci in (
            ("NMAC risk ratio", self.nmac_risk_ratio, self.nmac_risk_ratio_ci),
            ("LoWC risk ratio", self.lowc_risk_ratio, self.lowc_risk_ratio_ci),
        ):
            lines.append(f"{label:<22}{'':>21}{value:>12.4g}   [{ci[0]:.4g}, {ci[1]:.4g}]")
        avoidable = int(self.results["nmac_avoidable"].sum())
        lines.append(f"NMACs with avoidance where an escape existed at confirmation: {avoidable}")
        entries = self.results["static_entry_m"]
        lines.append(
            f"flights with avoidance that entered a static threat or left the map: "
            f"{int(np.count_nonzero(entries > 0))} (deepest {float(entries.max(initial=0.0)):.0f} m)"
        )
        return "\n".join(lines)


def _batches(count: int, size: int) -> list[list[int]]:
    return [list(range(k, min(k + size, count))) for k in range(0, count, size)]


@dataclass(frozen=True)
class _Task:
    """A picklable batch runner (the same for every backend)."""

    model_path: str
    setup: EncounterSetup
    config: PlannerConfig | None
    seed: int

    def __call__(self, indices: list[int]) -> np.ndarray:
        return run_batch(self.model_path, self.setup, self.config, self.seed, indices)


def _model_path(model: str | Path) -> str:
    """The model's file, checked here (an unknown name or a missing file is refused before any
    worker starts)."""
    try:
        path = model_path(model)
        load_model(path)
    except ValueError as exc:
        raise InvalidConfigError(f"model_path = {str(model)!r}: {exc}") from None
    return str(path)


def run(
    model_path: str | Path,
    count: int,
    seed: int = 0,
    backend: Backend = "local",
    workers: int | None = None,
    *,
    setup: EncounterSetup | None = None,
    config: PlannerConfig | None = None,
    address: str | None = None,
    show_progress: bool = False,
    batch: int = BATCH,
) -> EncounterStudy:
    """Samples ``count`` encounters from the model at ``model_path`` (a file, or a vendored model's
    name: ``"fwse"``, ``"1200code"``), flies each with and without avoidance, and returns the study.

    ``backend``: ``"local"`` (this process with ``workers`` None or 1, else a process pool),
    ``"dask"`` (a local cluster of ``workers`` processes, or the scheduler at ``address``) or ``"ray"``
    (a local Ray of ``workers`` CPUs, or the cluster at ``address``). Work goes out in batches of
    ``batch`` encounters. The results are identical for the same seed whatever the backend.
    """
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise InvalidConfigError(f"count = {count!r}: must be an integer >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InvalidConfigError(f"seed = {seed!r}: must be an integer >= 0")
    if isinstance(batch, bool) or not isinstance(batch, int) or batch < 1:
        raise InvalidConfigError(f"batch = {batch!r}: must be an integer >= 1")
    check_backend(backend, workers, address)
    path = _model_path(model_path)
    setup = setup or EncounterSetup()
    n_workers = workers or (1 if backend == "local" else 2)
    tasks = _batches(count, batch)
    results = np.zeros(count, dtype=RESULT_DTYPE)
    began = time.perf_counter()
    done = 0
    for k, rows in completed(_Task(path, setup, config, seed), tasks, backend, n_workers, address):
        results[tasks[k][0] : tasks[k][0] + len(rows)] = rows
        done += len(rows)
        progress(show_progress, done, count, " encounters")
    return EncounterStudy(results, path, setup, config, seed, backend, n_workers, time.perf_counter() - began)
