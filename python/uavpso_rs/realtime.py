"""The real-time re-planning loop: the UAV flies its reference track in steps of T, a range-limited
noisy sensor returns unlabelled measurements of the moving obstacles, a tracker propagates every
track every period (:mod:`~uavpso_rs.sensing`) and predicts each confirmed one
(:mod:`~uavpso_rs.prediction`), a predicted conflict within the horizon triggers a re-plan from the
current position under a budget (:mod:`~uavpso_rs.budget`), and the adoption policy
(:mod:`~uavpso_rs.adoption`) flies the safest of the current track, the new plans and the
turn-limited escapes (:mod:`~uavpso_rs.escapes`): never into a static threat where anything else
exists. Obstacles are unknown until sensed: the initial track is planned against the static threats
only (:mod:`~uavpso_rs.routes`: the paper's off-line plan, or the exact route around them where that
plan is not clear). The static world is built once; a re-plan only adds its predicted obstacles to
it. See docs/avoidance.md.
"""

from __future__ import annotations

import math
import time

import numpy as np
import numpy.typing as npt

from . import _core
from .adoption import Assessor, choose, reason
from .avoidance import Encounter, detect
from .budget import Budget, Clock
from .config import PlannerConfig, check_seed
from .errors import InvalidConfigError, InvalidScenarioError
from .escapes import escape_candidates
from .flown import AltitudeProfile, FlownTrack, separations_of, trajectories, union_rows
from .planner import PlanResult, plan_problem
from .prediction import Prediction, Stacked, planner_obstacle, predict
from .routes import initial_plan, static_problem
from .scenario import Scenario
from .sensing import Sensor
from .simulation import (
    Replan,
    ReplanDecision,
    ReplanSearch,
    ReplanTiming,
    SimulationResult,
    losses_of,
)

FloatArray = npt.NDArray[np.float64]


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
        if scenario.terrain is not None:  # a 3-D scenario
            # The loop plans and flies the horizontal problem: over terrain it would check neither
            # the ground, nor the band, nor a zone's floor and ceiling, and call the flight safe.
            raise InvalidScenarioError(
                f"scenario.terrain = a DEM of {scenario.terrain.elevation.shape} cells: the real-time "
                "loop plans and flies in 2-D (at the scenario's altitude, among 3-D traffic); it does "
                "not check a flight over terrain, so a 3-D scenario is refused: plan it with plan()"
            )
        self.scenario = scenario
        self.clock: Clock = clock
        self.settings = scenario.simulation
        self.rng = np.random.default_rng(seed)
        self.config = (config or PlannerConfig()).replace(safety_margin=self.settings.safety_margin_km)
        # The static problem, built once: every re-plan is it from where the UAV is, among the
        # obstacles predicted then.
        self.static = static_problem(scenario, self.config)
        self.static_world = self.static.world
        self.static_disc_count = self.static_world.disc_count()
        # The static plan, made off-line: moving obstacles are unknown until sensed. Its distance field
        # (the goal's, the same from any start) serves the re-plans; under a deadline, the first's.
        plan_config = self.config.replace(seed=self._plan_seed())
        self.guidance = self.static.guidance(plan_config.core) if plan_config.deadline_ms is None else None
        self.initial, first = initial_plan(scenario, self.static, plan_config, self.guidance)
        self.track = FlownTrack(first, scenario.start_time, scenario.uav_speed)
        self.t = scenario.start_time
        self.position = np.array(scenario.start, dtype=np.float64)
        straight = math.dist(scenario.start, scenario.goal) / scenario.uav_speed
        self.t_end = scenario.start_time + (self.settings.max_time_s or 3.0 * straight)
        self.sensor = Sensor(scenario, self.rng)
        self.flown: list[FloatArray] = [np.array([[self.t, *self.position]])]
        self.replans: list[Replan] = []
        self.last_replan = -math.inf
        self.reached = False
        self.sides: dict[int, str] = {}
        # A 2-D flight at an altitude meets 3-D traffic in three dimensions (and may climb or
        # descend to escape it); otherwise all is 2-D.
        cruise = None if scenario.is_3d else scenario.altitude_amsl_m
        self.altitude = None if cruise is None else AltitudeProfile.level(self.t, cruise)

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
        self.sensor.sense(self.t, self.position, self.altitude is not None)
        self._check_and_replan()

    def predictions(self) -> list[Prediction]:
        """The confirmed tracks' predictions over the horizon, at every period from now."""
        return predict(
            self.sensor.tracker, self.t, self.settings, None if self.altitude is None else self.altitude.at
        )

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
        near_goal = 2.0 * self.scenario.uav_speed * self.settings.period_s
        if math.dist(self.position, self.scenario.goal) >= near_goal:
            self._replan(predictions, encounters)

    def replan_problem(
        self, here: _core.Problem, predictions: list[Prediction], encounters: list[Encounter]
    ) -> tuple[_core.Problem, list[tuple[int, str, float]]]:
        """The problem a re-plan searches (``here``, the static problem from where the UAV is, among
        each confirmed track as a moving obstacle, :func:`~uavpso_rs.prediction.planner_obstacle`)
        and its avoidance restrictions (:meth:`restrictions`)."""
        moving = [planner_obstacle(p, self.track.at, self.settings.period_s) for p in predictions]
        return here.with_moving(moving), self.restrictions(predictions, encounters)

    def restrictions(
        self, predictions: list[Prediction], encounters: list[Encounter]
    ) -> list[tuple[int, str, float]]:
        """A re-plan's avoidance restrictions ``(obstacle index, side, extra km)``. The side chosen
        for an obstacle sticks until that encounter is over, so successive re-plans do not swing the
        UAV from one side to the other."""
        for e in encounters:
            self.sides.setdefault(predictions[e.obstacle].track, e.side)
        return [(e.obstacle, self.sides[predictions[e.obstacle].track], 0.0) for e in encounters]

    def _attempts(
        self, predictions: list[Prediction], encounters: list[Encounter], budget: Budget
    ) -> list[tuple[str, PlanResult]]:
        """The re-plan's planning attempts: restricted first, then unrestricted with fresh seeds, until
        one is feasible or the budget is spent (an infeasible attempt never ends a re-plan early)."""
        s = self.settings
        restricted = self.restrictions(predictions, encounters)
        heading = self.track.heading(self.t)
        results: list[tuple[str, PlanResult]] = []
        try:
            here = self.static.from_here((float(self.position[0]), float(self.position[1])), self.t)
            # Moving obstacles never enter the guidance: the attempts share one. Its distance field
            # is the loop's (the goal's, whatever the start); only the graphs and guide are new.
            guidance = here.guidance(self.config.core, budget.guidance_deadline_ms(), reuse=self.guidance)
        except InvalidScenarioError:
            return results  # no plan from here (the UAV is inside a threat): the escapes remain
        problem, _ = self.replan_problem(here, predictions, encounters)
        strategies = ["restricted"] if s.avoidance and restricted else []
        self.guidance = guidance if guidance.has_field else self.guidance
        # Charged as if its field were built: the simulated clock stays an upper bound of the wall's.
        budget.spend_guidance(self.static_disc_count, len(self.scenario.threats), guidance.tangent_graphs)
        while not budget.exhausted():
            strategy = strategies.pop(0) if strategies else "unrestricted"
            config = self.config.replace(seed=self._plan_seed(), **budget.limits())
            try:
                result = plan_problem(
                    problem,
                    config,
                    restricted if strategy == "restricted" else [],
                    turn_radius_km=self.scenario.min_turn_radius_km,
                    start_heading_rad=math.atan2(heading[1], heading[0]),
                    guidance=guidance,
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
        return results

    def _replan(self, predictions: list[Prediction], encounters: list[Encounter]) -> None:
        s = self.settings
        budget_ms = s.budget_fraction * s.period_s * 1e3
        budget = Budget(self.clock, budget_ms, s.max_evaluations, len(predictions))
        results = self._attempts(predictions, encounters, budget)
        margin = s.safety_margin_km
        sc = self.scenario
        stacked = Stacked.of(predictions)
        assessor = Assessor(
            self.static_world, sc.bounds, stacked, self.t, sc.uav_speed, margin, self.altitude
        )
        current = assessor.assess("current", self.track.remainder(self.t))
        plans = [assessor.assess("plan", r.path) for _, r in results]
        candidates = [current, *plans]
        if not any(c.keeps(margin) for c in candidates):
            # Neither the current track nor a plan keeps the margin: consider escaping.
            candidates += escape_candidates(assessor, self.scenario, self.track, self.position)
        chosen = choose(current, candidates[1:], margin, assessor.stacked.scale)
        self.track = FlownTrack(chosen.path, self.t, self.scenario.uav_speed)
        if chosen.altitude is not None:
            self.altitude = chosen.altitude  # a vertical escape
        self.last_replan = self.t
        best = max(range(len(results)), key=lambda k: assessor.rank(plans[k]), default=None)
        strategy, result = results[best] if best is not None else ("unrestricted", None)
        evaluations = sum(r.evaluations for _, r in results)
        elapsed_ms = (time.perf_counter() - budget.began) * 1e3
        timing = ReplanTiming(elapsed_ms, budget_ms, evaluations, len(results))
        self.replans.append(
            Replan(
                time_s=self.t,
                position=(float(self.position[0]), float(self.position[1])),
                encounters=tuple(encounters),
                tracks=tuple(sorted({predictions[e.obstacle].track for e in encounters})),
                timing=timing,
                search=ReplanSearch.of(strategy, result, chosen.path),
                decision=ReplanDecision.of(chosen, reason(chosen, candidates, margin)),
            )
        )

    def result(self) -> SimulationResult:
        """The flight so far."""
        knots = () if self.altitude is None else self.altitude.times
        uav = union_rows(np.vstack(self.flown), self.scenario, knots)
        uav, obstacles, half_heights = trajectories(uav, self.scenario.moving, self.altitude)
        radii = [o.radius for o in self.scenario.moving]
        static = (
            float(self.static_world.path_clearance(np.ascontiguousarray(uav[:, 1:3]), 0.0, 1.0))
            if len(uav) > 1
            else math.inf
        )
        separations = separations_of(uav, obstacles, radii, half_heights)
        return SimulationResult(
            scenario=self.scenario,
            uav_trajectory=uav,
            obstacle_trajectories=obstacles,
            obstacle_radii=radii,
            replans=self.replans,
            reached_goal=self.reached,
            initial_plan=self.initial,
            tracking=self.sensor.tracking_rows(),
            min_static_clearance_km=static,
            separation_per_obstacle_km=separations,
            clock=self.clock,
            track_sources=self.sensor.track_sources(),
            confirmed_s=dict(self.sensor.confirmed_s),
            losses=losses_of(uav, obstacles, radii, self.static_world, self.scenario.bounds, half_heights),
        )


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
