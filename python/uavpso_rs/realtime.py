"""The real-time re-planning loop: the UAV flies its reference track in steps of T, a range-limited
noisy sensor returns unlabelled measurements of the moving obstacles, a tracker propagates every
track every period and predicts each confirmed one (an interacting multiple model by default, the
paper's Kalman filter as an option), a predicted conflict within the horizon triggers a re-plan from
the current position, and an adoption policy flies the safest of the current track, the new plans
and a set of emergency escapes.

Obstacles are unknown until sensed: the initial track is planned against the static threats only
(the paper's off-line static plan). Re-plans see each confirmed track as a time-indexed obstacle,
its radius inflated by the confidence circle of the predicted position at the time of closest
approach. The static world is built once; a re-plan only adds its predicted obstacles to it.

Clocks: ``simulate`` (``clock="simulated"``) bounds each re-plan by an evaluation budget derived
from its time budget by a cost model (:class:`_Budget`), so the same seed gives the same flight bit for bit
whatever the machine's load; the wall-clock latency is still measured and reported. A live
``RealtimePlanner(..., clock="wall")`` bounds re-plans by real deadlines. See docs/avoidance.md.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt

from . import _core
from .avoidance import Encounter, detect, segment_approaches, separation_profile
from .config import PlannerConfig, check_seed
from .errors import InvalidConfigError, InvalidScenarioError
from .flyable import RADIUS_SLACK, fillet, min_turn_radius, rounded_route
from .kalman import KalmanPredictor
from .planner import PlanResult, plan_in_world
from .polyline import arc_lengths, polyline_length
from .scenario import Scenario, SimulationSettings
from .tracking import ImmPredictor, Measurement, Predictor, Tracker, confidence_scale, largest_sigma

FloatArray = npt.NDArray[np.float64]
Clock = Literal["simulated", "wall"]

#: The simulated clock's cost model of a ``plan()`` call: a fixed cost per call (guidance, smoothing,
#: the exact checks), then microseconds per evaluation plus this much per moving obstacle in the
#: re-plan's world. Fitted by least squares to 1,402 re-plan attempts of the stress benchmark on the
#: reference 2-core machine (1.05 ms per call, 0.30 us per evaluation, 0.46 us per evaluation and
#: moving obstacle) and rounded up by a third, so the simulated clock runs no faster than the wall
#: clock (docs/benchmarks.md).
ATTEMPT_US = 1500.0
EVALUATION_US = 0.4
MOVING_EVALUATION_US = 0.6


def evaluation_us(moving: int) -> float:
    """The simulated clock's price of one evaluation among ``moving`` moving obstacles, us."""
    return EVALUATION_US + MOVING_EVALUATION_US * moving


#: A re-plan stops trying once less than this share of its budget is left.
MIN_BUDGET_SHARE = 0.1

#: The share of a wall-clock budget kept for the adoption policy (assessing the plans, the current
#: track and the escapes against every prediction) after the planning attempts.
ADOPTION_SHARE = 0.2

#: The inflation grows with the predicted covariance up to this look-ahead and is held beyond it:
#: conflicts further ahead are refreshed by later re-plans, with fresher predictions.
INFLATION_HORIZON_S = 60.0

#: Emergency escapes: heading changes (deg, left positive), each held over the whole horizon.
ESCAPE_TURNS_DEG = tuple(float(d) for d in range(-165, 181, 15))

#: A track already flown below the margin is given up only for one safer by this much (km), so
#: successive re-plans do not swing between escapes of nearly equal merit.
SWITCH_GAIN_KM = 0.1

#: Tracks measured for fewer periods than this are not trusted for prediction.
MIN_TRACK_UPDATES = 3
#: Nor are tracks whose velocity's standard deviation is above this, km/s.
MAX_VELOCITY_SIGMA = 0.02


def make_predictor(settings: SimulationSettings) -> Predictor:
    """A fresh predictor as the loop configures it from ``settings``."""
    noise = max(settings.sensor_noise_km, 1e-6) ** 2
    if settings.predictor == "kalman":
        return KalmanPredictor(dt=settings.period_s, r=noise, q=settings.kalman_q, p0=settings.kalman_p0)
    return ImmPredictor(
        dt=settings.period_s, r=noise, q=settings.imm_q, turn_rates_deg_s=settings.imm_turn_rates_deg_s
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
    region that holds the obstacle with the loop's confidence at each time."""

    track: int
    times: FloatArray
    centres: FloatArray
    radii: FloatArray


@dataclass(frozen=True)
class Replan:
    """One re-plan: when, how long it took against its budget, why the planner stopped, the encounters
    that triggered it, and what was flown afterwards.

    ``status``: why the best plan's search stopped (its ``PlanResult.reason``), or ``no_plan``.
    ``flown``: ``"plan"`` (a new plan), ``"current"`` (the track already flown was kept) or
    ``"escape"`` (an emergency escape manoeuvre); ``reason`` says why; ``predicted_separation_km``
    is the flown choice's smallest predicted separation from the inflated obstacles. ``path`` is the
    best new plan's track, ``flown_path`` the track flown from here.
    """

    time_s: float
    position: tuple[float, float]
    latency_ms: float
    budget_ms: float
    status: str
    feasible: bool
    adopted: bool
    evaluations: int
    path: FloatArray
    encounters: tuple[Encounter, ...]
    strategy: str = "unrestricted"  # "restricted": the avoidance manoeuvre's search restriction held
    flown: str = "plan"
    reason: str = ""
    predicted_separation_km: float = math.inf
    flown_path: FloatArray | None = None
    tracks: tuple[int, ...] = ()  # the ids of the tracks in conflict (``SimulationResult.track_sources``)
    attempts: int = 1  # plans made (a re-plan keeps trying until one is feasible or the budget is spent)

    @property
    def overrun_ms(self) -> float:
        """Time beyond the budget (0 when in time)."""
        return max(0.0, self.latency_ms - self.budget_ms)


@dataclass
class SimulationResult:
    """A simulated flight, with everything needed to check separation independently.

    ``uav_trajectory`` (K, 3) rows ``(t, x, y)``: the flown track exactly, every period and every
    vertex of the flown tracks (and every obstacle sample time), so that linear interpolation between
    rows is the true motion; ``obstacle_trajectories`` one (K, 3) array per obstacle of its true
    ``(t, x, y)`` at the same times; ``min_separation_km``: the smallest true distance from the UAV to
    any obstacle's boundary, exact (both move linearly between rows); ``min_static_clearance_km``: the
    exact clearance of the flown polyline from the static threats; ``tracking``: per obstacle, rows
    ``(t, true x, true y, measured x, measured y, predicted x, predicted y)`` where the prediction is
    the one-step-ahead estimate of the track that took the measurement, made a period earlier;
    ``track_sources``: for each track id, the obstacle most of its measurements came from (ground
    truth the loop never reads, for evaluating it).
    """

    scenario: Scenario
    uav_trajectory: FloatArray
    obstacle_trajectories: list[FloatArray]
    obstacle_radii: list[float]
    replans: list[Replan]
    reached_goal: bool
    initial_plan: PlanResult
    tracking: list[FloatArray]
    min_static_clearance_km: float
    separation_per_obstacle_km: list[float] = field(default_factory=list)
    clock: str = "simulated"
    track_sources: dict[int, int] = field(default_factory=dict)

    @property
    def min_separation_km(self) -> float:
        """Smallest true distance to any obstacle boundary over the flight (inf without obstacles)."""
        return min(self.separation_per_obstacle_km, default=math.inf)

    @property
    def min_turn_radius_km(self) -> float:
        """The flown trajectory's smallest radius of curvature (:func:`uavpso_rs.flyable.min_turn_radius`,
        re-plan junctions included; ``inf`` when it flew straight)."""
        return min_turn_radius(self.uav_trajectory[:, 1:])

    @property
    def flown_length_km(self) -> float:
        """Length of the flown trajectory."""
        return polyline_length(self.uav_trajectory[:, 1:])

    def latency_summary(self) -> dict[str, float]:
        """p50, p99 and max re-plan latency (ms), the budget, and how many re-plans overran it."""
        lat = np.array([r.latency_ms for r in self.replans]) if self.replans else np.array([np.nan])
        budget = self.replans[0].budget_ms if self.replans else math.nan
        return {
            "replans": len(self.replans),
            "p50_ms": float(np.nanpercentile(lat, 50)) if self.replans else math.nan,
            "p99_ms": float(np.nanpercentile(lat, 99)) if self.replans else math.nan,
            "max_ms": float(np.nanmax(lat)) if self.replans else math.nan,
            "budget_ms": budget,
            "overruns": sum(r.latency_ms > r.budget_ms for r in self.replans),
        }

    def summary(self) -> dict[str, object]:
        """Scalars only, for printing or JSON."""
        return {
            "scenario": self.scenario.name,
            "reached_goal": self.reached_goal,
            "flown_length_km": self.flown_length_km,
            "min_separation_km": self.min_separation_km,
            "separation_per_obstacle_km": self.separation_per_obstacle_km,
            "min_static_clearance_km": self.min_static_clearance_km,
            "min_turn_radius_km": self.min_turn_radius_km,
            "turn_radius_limit_km": self.scenario.min_turn_radius_km,
            **self.latency_summary(),
            "adopted_replans": sum(r.adopted for r in self.replans),
            "escapes": sum(r.flown == "escape" for r in self.replans),
            "cases": sorted({e.case for r in self.replans for e in r.encounters}),
            "clock": self.clock,
        }


class _Track:
    """A polyline flown at constant speed from a start time."""

    def __init__(self, path: FloatArray, t0: float, speed: float) -> None:
        self.path = np.asarray(path, dtype=np.float64)
        self.arc = arc_lengths(self.path)
        self.t0, self.speed = t0, speed

    @property
    def end_time(self) -> float:
        return self.t0 + self.arc[-1] / self.speed

    def at(self, t: npt.ArrayLike) -> FloatArray:
        s = np.clip((np.asarray(t, dtype=np.float64) - self.t0) * self.speed, 0.0, self.arc[-1])
        x = np.interp(s, self.arc, self.path[:, 0])
        y = np.interp(s, self.arc, self.path[:, 1])
        return np.stack([x, y], axis=-1)

    def vertices_between(self, t_from: float, t_to: float) -> FloatArray:
        """Rows ``(t, x, y)`` of the vertices reached strictly between the two times."""
        times = self.t0 + self.arc / self.speed
        inside = (times > t_from) & (times < t_to)
        return np.column_stack([times[inside], self.path[inside]])

    def remainder(self, t: float) -> FloatArray:
        """The polyline still to fly from time ``t``."""
        s = (t - self.t0) * self.speed
        ahead = self.arc > s
        return np.vstack([self.at(t)[None], self.path[ahead]]) if ahead.any() else self.at(t)[None]

    def heading(self, t: float) -> FloatArray:
        """Unit direction of flight at ``t`` (the last leg's direction once the track is flown)."""
        s = min(max((t - self.t0) * self.speed, 0.0), self.arc[-1])
        k = int(np.clip(np.searchsorted(self.arc, s, side="right") - 1, 0, len(self.path) - 2))
        if len(self.path) < 2:
            return np.array([1.0, 0.0])
        d = self.path[k + 1] - self.path[k]
        n = float(np.hypot(*d))
        return d / n if n > 0 else np.array([1.0, 0.0])


def separation(uav: FloatArray, obstacle: FloatArray, radius: float) -> float:
    """Smallest distance between the UAV and an obstacle's boundary, both ``(t, x, y)`` rows at common
    times, moving linearly between them."""
    _, d = segment_approaches(uav[:, 0], uav[:, 1:], obstacle[:, 1:])
    return float(d.min()) - radius


def escape_path(
    position: FloatArray,
    heading: FloatArray,
    turn_deg: float,
    turn_radius: float,
    hold_km: float,
    goal: tuple[float, float],
) -> FloatArray:
    """An escape: a turn of ``turn_deg`` (left positive) on a circle of ``turn_radius`` from
    ``position`` tangent to ``heading``, the new heading held for ``hold_km``, then straight to the
    goal. Arc vertices every 5 degrees at most."""
    h0 = math.atan2(heading[1], heading[0])
    sweep = math.radians(turn_deg)
    steps = max(1, math.ceil(abs(turn_deg) / 5.0))
    points = [np.asarray(position, dtype=np.float64)]
    if turn_deg != 0.0:
        sign = 1.0 if turn_deg > 0 else -1.0
        centre = position + sign * turn_radius * np.array([-math.sin(h0), math.cos(h0)])
        start_angle = h0 - sign * math.pi / 2.0
        for k in range(1, steps + 1):
            a = start_angle + sweep * k / steps
            points.append(centre + turn_radius * np.array([math.cos(a), math.sin(a)]))
    h1 = h0 + sweep
    end = points[-1] + hold_km * np.array([math.cos(h1), math.sin(h1)])
    points += [end, np.asarray(goal, dtype=np.float64)]
    return np.array(points)


class _Budget:
    """One re-plan's budget, the one place the loop's budget rule lives. The planning attempts get
    all but :data:`ADOPTION_SHARE` of ``budget_ms``, which the adoption policy keeps, and go on until
    less than :data:`MIN_BUDGET_SHARE` of it is left. ``clock="wall"``: real deadlines (each
    ``plan()`` splits its own between search and smoothing, ``planner.SEARCH_SHARE``).
    ``clock="simulated"``: the same time spent on a simulated clock that charges every attempt
    :data:`ATTEMPT_US` and every evaluation :func:`evaluation_us`, so the attempts and their
    evaluation budgets depend on nothing but the problem. ``max_evaluations`` (the settings') caps
    the evaluations of the whole re-plan either way."""

    def __init__(self, clock: Clock, budget_ms: float, max_evaluations: int | None, moving: int) -> None:
        self.clock, self.budget_ms = clock, budget_ms
        self.began = time.perf_counter()
        self.planning_us = (1.0 - ADOPTION_SHARE) * budget_ms * 1e3
        self.spent_us = 0.0  # on the simulated clock
        self.eval_us = evaluation_us(moving)
        self.evaluations_left = max_evaluations

    def _elapsed_us(self) -> float:
        if self.clock == "wall":
            return (time.perf_counter() - self.began) * 1e6
        return self.spent_us

    def limits(self) -> dict[str, float | int | None]:
        """The deadline and evaluation budget for the next attempt."""
        left_us = self.planning_us - self._elapsed_us()
        if self.clock == "wall":
            return {"deadline_ms": max(0.0, left_us / 1e3), "max_evaluations": self.evaluations_left}
        affordable = max(1, int((left_us - ATTEMPT_US) / self.eval_us))
        if self.evaluations_left is not None:
            affordable = min(affordable, self.evaluations_left)
        return {"deadline_ms": None, "max_evaluations": affordable}

    def spend(self, evaluations: int) -> None:
        self.spent_us += ATTEMPT_US + evaluations * self.eval_us
        if self.evaluations_left is not None:
            self.evaluations_left = max(0, self.evaluations_left - evaluations)

    def exhausted(self) -> bool:
        if self.evaluations_left is not None and self.evaluations_left < 1:
            return True
        floor = MIN_BUDGET_SHARE * self.planning_us
        if self.clock == "simulated":
            floor = max(floor, ATTEMPT_US + self.eval_us)
        return self.planning_us - self._elapsed_us() < floor


@dataclass(frozen=True)
class _Candidate:
    kind: str  # "current", "plan" or "escape"
    path: FloatArray
    near_separation: float  # smallest predicted separation within INFLATION_HORIZON_S
    predicted_separation: float  # ... within the whole horizon
    static_clearance: float
    length: float

    def safety(self, margin: float) -> tuple[float, float]:
        """Predicted separation soon, then over the horizon, each counted up to the margin (more is
        no safer); a track that enters a static threat or leaves the map counts by how deep it goes."""
        static = self.static_clearance if self.static_clearance < 0.0 else math.inf
        return (
            min(self.near_separation, margin, static),
            min(self.predicted_separation, margin, static),
        )

    def keeps(self, margin: float) -> bool:
        """Whether it keeps the margin from every predicted obstacle and clear of the static threats."""
        return min(self.safety(margin)) >= margin


class RealtimePlanner:
    """The loop, one period at a time: ``step()`` until ``done``; ``result()`` at the end.

    ``clock``: ``"simulated"`` (re-plans bounded by the evaluations their budget buys: reproducible)
    or ``"wall"`` (real deadlines, for a live loop).
    """

    def __init__(
        self,
        scenario: Scenario,
        config: PlannerConfig | None = None,
        seed: int | None = None,
        clock: Clock = "simulated",
    ) -> None:
        check_seed("seed", seed)
        if clock not in ("simulated", "wall"):
            raise InvalidConfigError(f"clock = {clock!r}: must be 'simulated' or 'wall'")
        if config is not None and not isinstance(config, PlannerConfig):
            raise TypeError(f"config: expected PlannerConfig or None, got {type(config).__name__}")
        self.scenario = scenario
        self.clock: Clock = clock
        self.settings = scenario.simulation
        self.rng = np.random.default_rng(seed)
        self.config = (config or PlannerConfig()).replace(safety_margin=self.settings.safety_margin_km)
        # The static world, built once: every re-plan adds its predicted obstacles to it.
        self.static_world = scenario.world.with_moving([])
        radius = scenario.min_turn_radius_km
        margin = self.config.safety_margin
        self.initial = plan_in_world(
            self.static_world,
            scenario.start,
            scenario.goal,
            scenario.start_time,
            scenario.uav_speed,
            self.config.replace(seed=self._plan_seed()),
            turn_radius_km=radius,
            start_heading_rad=scenario.start_heading_rad,
            route_around=None if radius is None else (lambda: rounded_route(scenario, radius, margin)),
        )
        self.track = _Track(self.initial.path, scenario.start_time, scenario.uav_speed)
        self.t = scenario.start_time
        self.position = np.array(scenario.start, dtype=np.float64)
        straight = math.dist(scenario.start, scenario.goal) / scenario.uav_speed
        self.t_end = scenario.start_time + (self.settings.max_time_s or 3.0 * straight)
        self.tracker = Tracker(
            lambda: make_predictor(self.settings),
            timeout_s=self.settings.track_timeout_s,
            min_updates=MIN_TRACK_UPDATES,
            max_velocity_sigma=MAX_VELOCITY_SIGMA,
        )
        self.flown: list[FloatArray] = [np.array([[self.t, *self.position]])]
        self.tracking: list[list[tuple[float, ...]]] = [[] for _ in scenario.moving]
        self.replans: list[Replan] = []
        self.last_replan = -math.inf
        self.reached = False
        self.sides: dict[int, str] = {}

    @property
    def done(self) -> bool:
        """Whether the flight is over (goal reached or time out)."""
        return self.reached or self.t >= self.t_end

    def _plan_seed(self) -> int:
        return int(self.rng.integers(0, 2**63))

    def step(self) -> None:
        """Fly one period, sense, track, predict, re-plan if a conflict is predicted."""
        period = self.settings.period_s
        t_from, self.t = self.t, self.t + period
        self.position = self.track.at(self.t)
        self.flown.append(self.track.vertices_between(t_from, self.t))
        self.flown.append(np.array([[self.t, *self.position]]))
        if self.t >= self.track.end_time and np.allclose(self.position, self.scenario.goal, atol=1e-9):
            self.reached = True
            return
        self._sense()
        self._check_and_replan()

    def _sense(self) -> None:
        s = self.settings
        returns = []
        for i, obstacle in enumerate(self.scenario.moving):
            if obstacle.detectable_from_s is not None and self.t < obstacle.detectable_from_s:
                continue
            true = obstacle.position_at(self.t)
            if np.linalg.norm(true - self.position) > s.sensor_range_km:
                continue
            z = true + self.rng.normal(0.0, s.sensor_noise_km, size=2)
            returns.append(Measurement((float(z[0]), float(z[1])), obstacle.radius, i))
        # The sensor reports in no particular order: the tracker must associate, not read labels.
        order = self.rng.permutation(len(returns))
        for m, track, prior in self.tracker.step(self.t, [returns[k] for k in order]):
            if track.updates > 1:
                true = self.scenario.moving[m.source].position_at(self.t)
                self.tracking[m.source].append((self.t, *true, *m.position, *prior))

    def predictions(self) -> list[Prediction]:
        """The confirmed tracks' predictions over the horizon, at every period from now."""
        period = self.settings.period_s
        steps = max(1, round(self.settings.horizon_s / period))
        times = self.t + period * np.arange(0, steps + 1)
        hold = max(1, min(steps, round(INFLATION_HORIZON_S / period)))
        out = []
        for track in self.tracker.confirmed():
            centres, reach = forecast_region(track.predictor, steps, self.settings)
            reach[hold + 1 :] = reach[hold]
            out.append(Prediction(track.id, times, centres, track.radius + reach))
        return out

    def _check_and_replan(self) -> None:
        predictions = self.predictions()
        if not predictions:
            return
        times = predictions[0].times
        # Hysteresis: re-plans keep the full margin, a conflict needs less than half of it, so a fresh
        # track that just meets the margin does not trigger the next re-plan.
        encounters = detect(
            times,
            self.track.at(times),
            [(k, p.centres, p.radii) for k, p in enumerate(predictions)],
            0.5 * self.settings.safety_margin_km,
        )
        ids = {predictions[e.obstacle].track for e in encounters}
        for track_id in set(self.sides) - ids:
            del self.sides[track_id]  # that encounter is over
        if not encounters or self.t - self.last_replan < self.settings.replan_interval_s:
            return
        if (
            math.dist(self.position, self.scenario.goal)
            < 2.0 * self.scenario.uav_speed * self.settings.period_s
        ):
            return
        self._replan(predictions, encounters)

    def _assess(
        self, kind: str, path: FloatArray, stacked: tuple[FloatArray, FloatArray, FloatArray]
    ) -> _Candidate:
        """A candidate track against every prediction at once (``stacked``: times (K,), centres
        (P, K, 2), radii (P, K)) and the static threats, exactly."""
        times, centres, radii = stacked
        at = _Track(path, self.t, self.scenario.uav_speed).at(times)
        _, d = segment_approaches(times, at, centres)
        sep = d - np.maximum(radii[:, :-1], radii[:, 1:])  # each interval at its larger radius
        soon = times[1:] <= self.t + INFLATION_HORIZON_S
        near, full = float(sep[:, soon].min(initial=math.inf)), float(sep.min(initial=math.inf))
        pts = np.ascontiguousarray(path)
        static = float(self.static_world.path_clearance(pts, self.t, self.scenario.uav_speed))
        if float(self.static_world.bounds_margin(pts)) < 0.0:
            static = min(static, -1.0)  # leaving the map is as bad as entering a threat
        return _Candidate(kind, path, near, full, static, polyline_length(path))

    def _escapes(self, stacked: tuple[FloatArray, FloatArray, FloatArray]) -> list[_Candidate]:
        heading = self.track.heading(self.t)
        hold = self.scenario.uav_speed * self.settings.horizon_s
        limit = self.scenario.min_turn_radius_km
        radius = (
            self.settings.escape_turn_radius_km
            if limit is None
            else max(limit, self.settings.escape_turn_radius_km)
        )
        out = []
        for turn in ESCAPE_TURNS_DEG:
            path = escape_path(self.position, heading, turn, radius, hold, self.scenario.goal)
            if limit is not None:
                # The turn back to the goal after the hold is a corner: round it to the vehicle's radius.
                path = fillet(
                    path[[0, -2, -1]], limit * (1 + RADIUS_SLACK), math.atan2(heading[1], heading[0])
                )
                if path is None:
                    continue
            out.append(self._assess("escape", path, stacked))
        return out

    def replan_problem(
        self, predictions: list[Prediction], encounters: list[Encounter]
    ) -> tuple[_core.World, list[tuple[int, str, float]]]:
        """The world a re-plan searches (the static world plus each confirmed track as a moving
        obstacle) and its avoidance restrictions ``(obstacle index, side, extra km)``.

        The planner sees each track as a disc inflated by its confidence circle at the time of its
        closest approach to the current track (the region grows along the prediction), sampled as
        coarsely as the prediction allows (:func:`_decimation`). The side chosen for an obstacle
        sticks until that encounter is over, so successive re-plans do not swing the UAV from one
        side to the other."""
        period = self.settings.period_s
        moving = []
        for p in predictions:
            t_cpa = separation_profile(p.times, self.track.at(p.times), p.centres, p.radii)[0]
            j = min(int(np.searchsorted(p.times, t_cpa)), len(p.times) - 1)
            every, deviation = _decimation(p.centres)
            radius = float(p.radii[j]) + deviation
            moving.append(
                (np.ascontiguousarray(p.centres[::every]), radius, float(p.times[0]), every * period)
            )
        for e in encounters:
            self.sides.setdefault(predictions[e.obstacle].track, e.side)
        restricted = [(e.obstacle, self.sides[predictions[e.obstacle].track], 0.0) for e in encounters]
        return self.static_world.with_moving(moving), restricted

    def _replan(self, predictions: list[Prediction], encounters: list[Encounter]) -> None:
        s = self.settings
        budget_ms = s.budget_fraction * s.period_s * 1e3
        budget = _Budget(self.clock, budget_ms, s.max_evaluations, len(predictions))
        began = budget.began
        world, restricted = self.replan_problem(predictions, encounters)
        start = (float(self.position[0]), float(self.position[1]))
        results: list[tuple[str, PlanResult]] = []
        strategies = ["restricted"] if s.avoidance and restricted else []
        heading = self.track.heading(self.t)
        while not budget.exhausted():
            strategy = strategies.pop(0) if strategies else "unrestricted"
            config = self.config.replace(seed=self._plan_seed(), **budget.limits())
            try:
                result = plan_in_world(
                    world,
                    start,
                    self.scenario.goal,
                    self.t,
                    self.scenario.uav_speed,
                    config,
                    restricted if strategy == "restricted" else [],
                    turn_radius_km=self.scenario.min_turn_radius_km,
                    start_heading_rad=math.atan2(heading[1], heading[0]),
                )
            except (InvalidScenarioError, InvalidConfigError):
                break  # no plan from here (the UAV is inside a margin): the escapes remain
            budget.spend(result.evaluations)
            results.append((strategy, result))
            if result.feasible:
                break
            if strategy == "restricted":
                # The manoeuvre's side is blocked (by a static threat, say): free it for next time.
                for e in encounters:
                    self.sides.pop(predictions[e.obstacle].track, None)
        stacked = (
            predictions[0].times,
            np.stack([p.centres for p in predictions]),
            np.stack([p.radii for p in predictions]),
        )
        current = self._assess("current", self.track.remainder(self.t), stacked)
        plans = [self._assess("plan", r.path, stacked) for _, r in results]
        margin = s.safety_margin_km
        best_plan = max(range(len(results)), key=lambda k: _rank(plans[k], margin), default=None)
        candidates = [current, *plans]
        if not any(c.keeps(margin) for c in candidates):
            # Neither the current track nor a plan keeps the margin: consider escaping.
            candidates += self._escapes(stacked)
        chosen = max(candidates, key=lambda c: _rank(c, margin))
        if not current.keeps(margin) and chosen is not current:
            gain = np.subtract(chosen.safety(margin), current.safety(margin))
            if np.all(gain < SWITCH_GAIN_KM):
                chosen = current
        reason = _reason(chosen, [current, *plans], margin)
        self.track = _Track(chosen.path, self.t, self.scenario.uav_speed)
        self.last_replan = self.t
        strategy, result = results[best_plan] if best_plan is not None else ("unrestricted", None)
        self.replans.append(
            Replan(
                self.t,
                start,
                (time.perf_counter() - began) * 1e3,
                budget_ms,
                result.reason if result else "no_plan",
                bool(result and result.feasible),
                chosen.kind == "plan",
                sum(r.evaluations for _, r in results),
                result.path if result else chosen.path,
                tuple(encounters),
                strategy,
                chosen.kind,
                reason,
                chosen.predicted_separation,
                chosen.path,
                tuple(sorted({predictions[e.obstacle].track for e in encounters})),
                len(results),
            )
        )

    def result(self) -> SimulationResult:
        """The flight so far."""
        uav = _union_rows(np.vstack(self.flown), self.scenario)
        obstacles = [np.column_stack([uav[:, 0], o.positions_at(uav[:, 0])]) for o in self.scenario.moving]
        radii = [o.radius for o in self.scenario.moving]
        static = (
            float(self.static_world.path_clearance(np.ascontiguousarray(uav[:, 1:]), 0.0, 1.0))
            if len(uav) > 1
            else math.inf
        )
        return SimulationResult(
            scenario=self.scenario,
            uav_trajectory=uav,
            obstacle_trajectories=obstacles,
            obstacle_radii=radii,
            replans=self.replans,
            reached_goal=self.reached,
            initial_plan=self.initial,
            tracking=[np.array(rows).reshape(-1, 7) for rows in self.tracking],
            min_static_clearance_km=static,
            separation_per_obstacle_km=[separation(uav, o, r) for o, r in zip(obstacles, radii, strict=True)],
            clock=self.clock,
            track_sources={tr.id: max(set(tr.sources), key=tr.sources.count) for tr in self.tracker.history},
        )


#: The planner's copy of a prediction may depart from it by this much (km), added to its radius.
DECIMATION_TOLERANCE_KM = 0.02


def _decimation(centres: FloatArray) -> tuple[int, float]:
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


def _rank(candidate: _Candidate, margin: float) -> tuple[float, float, float]:
    """Safest first (predicted separation soon, then over the horizon, up to the margin), then
    shortest."""
    near, full = candidate.safety(margin)
    return (round(near, 6), round(full, 6), -candidate.length)


def _reason(chosen: _Candidate, candidates: list[_Candidate], margin: float) -> str:
    plan_safe = any(c.kind == "plan" and c.keeps(margin) for c in candidates)
    if chosen.kind == "plan":
        return "the new plan keeps the margin" if plan_safe else "the new plan is the safest choice"
    if chosen.kind == "current":
        if chosen.keeps(margin):
            return "the current track keeps the margin and is shorter"
        return "nothing is clearly safer than the current track"
    return "no plan keeps the margin: escaping maximises the predicted separation"


def _union_rows(rows: FloatArray, scenario: Scenario) -> FloatArray:
    """The flown rows with the obstacles' sample times inserted (positions interpolated on the
    flown polyline), so that both motions are linear between consecutive rows."""
    t = rows[:, 0]
    extra = [t]
    for o in scenario.moving:
        k = np.arange(len(o.positions))
        ts = o.t0 + k * o.dt
        extra.append(ts[(ts > t[0]) & (ts < t[-1])])
    times = np.unique(np.concatenate(extra))
    # np.interp on repeated times (a vertex at a sample time) keeps the rows' order: fine.
    keep = np.concatenate([[True], np.diff(t) > 0])
    x = np.interp(times, t[keep], rows[keep, 1])
    y = np.interp(times, t[keep], rows[keep, 2])
    return np.column_stack([times, x, y])


def simulate(
    scenario: Scenario,
    config: PlannerConfig | None = None,
    seed: int | None = None,
    clock: Clock = "simulated",
) -> SimulationResult:
    """Flies ``scenario`` with the real-time loop (settings in ``scenario.simulation``). With the
    default simulated clock the same seed gives the same flight, whatever the machine's load."""
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario: expected Scenario, got {type(scenario).__name__}")
    loop = RealtimePlanner(scenario, config, seed, clock)
    while not loop.done:
        loop.step()
    return loop.result()
