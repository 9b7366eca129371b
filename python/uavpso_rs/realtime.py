"""The real-time re-planning loop: the UAV flies its reference track in steps of T, a range-limited
noisy sensor measures the moving obstacles, one Kalman predictor per obstacle tracks it, a predicted
conflict within the horizon triggers a re-plan from the current position to the goal with a deadline
(the real-time budget, a fraction of T), and the UAV flies the new track.

Obstacles are unknown until sensed: the initial track is planned against the static threats only
(the paper's off-line static plan). Re-plans see the obstacles as their predicted tracks, inflated by
two standard deviations of the position estimate.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from .avoidance import Encounter, closest_approach, detect
from .config import PlannerConfig, check_seed
from .kalman import KalmanPredictor
from .planner import PlanResult, plan
from .scenario import MovingObstacle, Scenario, arc_lengths, polyline_length

FloatArray = npt.NDArray[np.float64]

MIN_UPDATES = 10
MAX_VELOCITY_SIGMA = 0.01  # km/s


@dataclass(frozen=True)
class Replan:
    """One re-plan: when, how long it took against its budget, why the planner stopped, the encounters
    that triggered it, and whether its track was adopted (only a feasible track is)."""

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

    @property
    def overrun_ms(self) -> float:
        """Time beyond the budget (0 when in time)."""
        return max(0.0, self.latency_ms - self.budget_ms)


@dataclass
class SimulationResult:
    """A simulated flight, with everything needed to check separation independently.

    ``uav_trajectory`` (K, 3) rows ``(t, x, y)``; ``obstacle_trajectories`` one (K, 3) array per
    obstacle of its true ``(t, x, y)`` at the same times; ``min_separation_km``: the smallest true
    distance from the UAV to any obstacle's boundary, continuous in time (both move linearly between
    samples); ``tracking``: per obstacle, rows ``(t, true x, true y, measured x, measured y, predicted
    x, predicted y)`` where the prediction is the one-step-ahead estimate made a period earlier.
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

    @property
    def min_separation_km(self) -> float:
        """Smallest true distance to any obstacle boundary over the flight (inf without obstacles)."""
        return min(self.separation_per_obstacle_km, default=math.inf)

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
            **self.latency_summary(),
            "adopted_replans": sum(r.adopted for r in self.replans),
            "cases": sorted({e.case for r in self.replans for e in r.encounters}),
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


def separation(uav: FloatArray, obstacle: FloatArray, radius: float) -> float:
    """Smallest distance between the UAV and an obstacle's boundary, both ``(t, x, y)`` rows at common
    times, moving linearly between them."""
    _, d = closest_approach(uav[:, 0], uav[:, 1:], obstacle[:, 1:])
    return d - radius


class RealtimePlanner:
    """The loop, one period at a time: ``step()`` until ``done``; ``result()`` at the end."""

    def __init__(
        self, scenario: Scenario, config: PlannerConfig | None = None, seed: int | None = None
    ) -> None:
        check_seed("seed", seed)
        self.scenario = scenario
        self.settings = scenario.simulation
        self.rng = np.random.default_rng(seed)
        self.config = (config or PlannerConfig()).replace(safety_margin=self.settings.safety_margin_km)
        static = scenario.replace(moving=())
        self.initial = plan(static, self.config.replace(seed=self._plan_seed()))
        self.track = _Track(self.initial.path, scenario.start_time, scenario.uav_speed)
        self.t = scenario.start_time
        self.position = np.array(scenario.start, dtype=np.float64)
        straight = math.dist(scenario.start, scenario.goal) / scenario.uav_speed
        self.t_end = scenario.start_time + (self.settings.max_time_s or 3.0 * straight)
        period = self.settings.period_s
        noise = max(self.settings.sensor_noise_km, 1e-6) ** 2
        self.filters = [
            KalmanPredictor(dt=period, r=noise, q=self.settings.kalman_q, p0=self.settings.kalman_p0)
            for _ in scenario.moving
        ]
        self.updates = [0] * len(scenario.moving)
        self.one_step = [None] * len(scenario.moving)  # last one-step-ahead prediction per obstacle
        self.uav_rows: list[tuple[float, float, float]] = [(self.t, *self.position)]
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
        """Fly one period, sense, predict, re-plan if a conflict is predicted."""
        period = self.settings.period_s
        self.t += period
        self.position = self.track.at(self.t)
        self.uav_rows.append((self.t, *self.position))
        if self.t >= self.track.end_time and np.allclose(self.position, self.scenario.goal, atol=1e-9):
            self.reached = True
            return
        self._sense()
        self._check_and_replan()

    def _sense(self) -> None:
        s = self.settings
        for i, obstacle in enumerate(self.scenario.moving):
            true = obstacle.position_at(self.t)
            if np.linalg.norm(true - self.position) > s.sensor_range_km:
                continue
            z = true + self.rng.normal(0.0, s.sensor_noise_km, size=2)
            predicted = self.one_step[i]
            self.filters[i].update(z)
            self.updates[i] += 1
            if predicted is not None:
                self.tracking[i].append((self.t, *true, *z, *predicted))
            self.one_step[i] = self.filters[i].predict(1)[0]

    def _predictions(self) -> tuple[FloatArray, list[tuple[int, FloatArray, float]]]:
        period = self.settings.period_s
        steps = max(1, round(self.settings.horizon_s / period))
        times = self.t + period * np.arange(0, steps + 1)
        out = []
        for i, kf in enumerate(self.filters):
            # A direction needs a settled velocity estimate: early on it is mostly noise.
            if self.updates[i] < MIN_UPDATES or kf.velocity_sigma() > MAX_VELOCITY_SIGMA:
                continue
            state = kf.state
            future = np.vstack([[state[0], state[2]], kf.predict(steps)])
            out.append((i, future, self._inflated_radius(i, 0.0)))
        return times, out

    def _inflated_radius(self, i: int, ahead_s: float) -> float:
        """The obstacle's radius plus two standard deviations of its predicted position ``ahead_s``
        seconds ahead (position and velocity errors combined)."""
        kf = self.filters[i]
        sigma = math.hypot(kf.position_sigma(), kf.velocity_sigma() * ahead_s)
        return self.scenario.moving[i].radius + 2.0 * sigma

    def _check_and_replan(self) -> None:
        times, predictions = self._predictions()
        if not predictions:
            return
        # Hysteresis: re-plans keep the full margin, a conflict needs less than half of it, so a fresh
        # track that just meets the margin does not trigger the next re-plan.
        encounters = detect(times, self.track.at(times), predictions, 0.5 * self.settings.safety_margin_km)
        for obstacle in set(self.sides) - {e.obstacle for e in encounters}:
            del self.sides[obstacle]  # that encounter is over
        if not encounters or self.t - self.last_replan < self.settings.replan_interval_s:
            return
        if (
            math.dist(self.position, self.scenario.goal)
            < 2.0 * self.scenario.uav_speed * self.settings.period_s
        ):
            return
        self._replan(times, predictions, encounters)

    def _replan(self, times: FloatArray, predictions: list, encounters: list[Encounter]) -> None:
        s = self.settings
        budget_ms = s.budget_fraction * s.period_s * 1e3
        began = time.perf_counter()
        moving = [
            MovingObstacle(future, radius, t0=float(times[0]), dt=s.period_s)
            for _, future, radius in predictions
        ]
        index = {obstacle: k for k, (obstacle, _, _) in enumerate(predictions)}
        local = self.scenario.replace(
            start=(float(self.position[0]), float(self.position[1])), start_time=self.t, moving=moving
        )
        # The side chosen for an obstacle sticks until that encounter is over, so successive re-plans
        # do not swing the UAV from one side to the other.
        for e in encounters:
            self.sides.setdefault(e.obstacle, e.side)
        restricted = [
            (index[e.obstacle], self.sides[e.obstacle], 0.0) for e in encounters if e.obstacle in index
        ]
        attempts = (
            [("restricted", restricted), ("unrestricted", [])]
            if s.avoidance and restricted
            else [("unrestricted", [])]
        )
        result, strategy = None, "unrestricted"
        for strategy, restrictions in attempts:
            left_ms = budget_ms - (time.perf_counter() - began) * 1e3
            if result is not None and left_ms < 0.5 * budget_ms:
                break
            # The core gets most of what is left; the rest covers building the world and smoothing.
            config = self.config.replace(
                seed=self._plan_seed(), deadline_ms=max(0.0, 0.8 * left_ms), max_evaluations=s.max_evaluations
            )
            result = plan(local, config, restrictions=restrictions)
            if result.feasible:
                break
            if strategy == "restricted":
                # The manoeuvre's side is blocked (by a static threat, say): free it for next time.
                for e in encounters:
                    self.sides.pop(e.obstacle, None)
        assert result is not None
        latency_ms = (time.perf_counter() - began) * 1e3
        adopted = result.feasible
        if adopted:
            self.track = _Track(result.path, self.t, self.scenario.uav_speed)
        self.last_replan = self.t
        self.replans.append(
            Replan(
                self.t,
                (float(self.position[0]), float(self.position[1])),
                latency_ms,
                budget_ms,
                result.status,
                result.feasible,
                adopted,
                result.evaluations,
                result.path,
                tuple(encounters),
                strategy,
            )
        )

    def result(self) -> SimulationResult:
        """The flight so far."""
        uav = np.array(self.uav_rows)
        obstacles = [
            np.column_stack([uav[:, 0], np.array([o.position_at(t) for t in uav[:, 0]])])
            for o in self.scenario.moving
        ]
        radii = [o.radius for o in self.scenario.moving]
        world = self.scenario.replace(moving=()).world
        static = (
            float(world.path_clearance(np.ascontiguousarray(uav[:, 1:]), 0.0, 1.0))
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
        )


def simulate(
    scenario: Scenario, config: PlannerConfig | None = None, seed: int | None = None
) -> SimulationResult:
    """Flies ``scenario`` with the real-time loop (settings in ``scenario.simulation``)."""
    loop = RealtimePlanner(scenario, config, seed)
    while not loop.done:
        loop.step()
    return loop.result()
