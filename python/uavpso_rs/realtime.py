"""The real-time re-planning loop: the UAV flies its reference track in steps of T, a range-limited
noisy sensor returns unlabelled measurements of the moving obstacles, a tracker propagates every
track every period and predicts each confirmed one (:mod:`~uavpso_rs.prediction`), a predicted
conflict within the horizon triggers a re-plan from the current position under a budget
(:mod:`~uavpso_rs.budget`), and the adoption policy (:mod:`~uavpso_rs.adoption`) flies the safest of
the current track, the new plans and the turn-limited escapes (:mod:`~uavpso_rs.escapes`): never
into a static threat where anything else exists.

Obstacles are unknown until sensed: the initial track is planned against the static threats only
(the paper's off-line static plan; if that plan is not clear of them, the exact route around them is
flown instead). The static world is built once; a re-plan only adds its predicted obstacles to it.
See docs/avoidance.md.
"""

from __future__ import annotations

import math
import time

import numpy as np
import numpy.typing as npt

from . import _core
from .adoption import Assessor, Candidate, choose, reason
from .avoidance import Encounter, detect
from .budget import Budget, Clock
from .config import PlannerConfig, check_seed
from .errors import InvalidConfigError, InvalidScenarioError
from .escapes import search, static_route, vertical
from .flown import AltitudeProfile, FlownTrack, cylinder_clearances, separation, union_rows
from .flyable import RADIUS_SLACK, check, fillet, rounded_route
from .planner import PlanResult, guidance_in_world, plan_in_world
from .prediction import Prediction, Stacked, make_tracker, planner_obstacle, predict
from .scenario import Scenario
from .simulation import Replan, ReplanDecision, ReplanSearch, ReplanTiming, SimulationResult, losses_of
from .tracking import Measurement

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
        self.scenario = scenario
        self.clock: Clock = clock
        self.settings = scenario.simulation
        self.rng = np.random.default_rng(seed)
        self.config = (config or PlannerConfig()).replace(safety_margin=self.settings.safety_margin_km)
        # The static world, built once: every re-plan adds its predicted obstacles to it.
        self.static_world = scenario.world.with_moving([])
        self.static_disc_count = self.static_world.disc_count()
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
        self.track = FlownTrack(self._initial_track(), scenario.start_time, scenario.uav_speed)
        self.t = scenario.start_time
        self.position = np.array(scenario.start, dtype=np.float64)
        straight = math.dist(scenario.start, scenario.goal) / scenario.uav_speed
        self.t_end = scenario.start_time + (self.settings.max_time_s or 3.0 * straight)
        self.tracker = make_tracker(self.settings)
        self.flown: list[FloatArray] = [np.array([[self.t, *self.position]])]
        self.tracking: list[list[tuple[float, ...]]] = [[] for _ in scenario.moving]
        self.confirmed_s: dict[int, float] = {}  # obstacle -> when a track of it was first trusted
        self.replans: list[Replan] = []
        self.last_replan = -math.inf
        self.reached = False
        self.sides: dict[int, str] = {}
        # A 2-D flight at an altitude meets 3-D traffic in three dimensions (and may climb or
        # descend to escape it); otherwise all is 2-D.
        cruise = None if scenario.is_3d else scenario.altitude_amsl_m
        self.altitude = None if cruise is None else AltitudeProfile.level(self.t, cruise)

    def _initial_track(self) -> FloatArray:
        """The initial plan when it is clear of the static threats; otherwise the exact route around
        them (rounded to the turn radius), checked; the plan, for the record of its losses, when
        there is none."""
        if self.initial.feasible:
            return self.initial.path
        sc, margin = self.scenario, self.config.safety_margin
        radius = sc.min_turn_radius_km
        if radius is None:
            route = static_route(self.static_world, np.array(sc.start), np.array(sc.goal), margin)
        else:
            route = rounded_route(sc, radius, margin)
        if route is None:
            return self.initial.path
        ok = check(self.static_world, route, sc.start_time, sc.uav_speed, margin, radius or 0.0)
        return self.initial.path if ok is None else np.asarray(route)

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
            altitude = None
            if self.altitude is not None and obstacle.altitudes_m is not None:
                true_altitude = float(obstacle.altitudes_at([self.t])[0])
                altitude = true_altitude + float(self.rng.normal(0.0, s.sensor_altitude_noise_m))
            returns.append(
                Measurement((float(z[0]), float(z[1])), obstacle.radius, i, altitude, obstacle.half_height_m)
            )
        # The sensor reports in no particular order: the tracker must associate, not read labels.
        order = self.rng.permutation(len(returns))
        for m, track, prior in self.tracker.step(self.t, [returns[k] for k in order]):
            if track.updates > 1:
                true = self.scenario.moving[m.source].position_at(self.t)
                self.tracking[m.source].append((self.t, *true, *m.position, *prior))
        for track in self.tracker.confirmed():
            if track.last_update_s == self.t:
                self.confirmed_s.setdefault(track.sources[-1], self.t)

    def predictions(self) -> list[Prediction]:
        """The confirmed tracks' predictions over the horizon, at every period from now."""
        return predict(
            self.tracker, self.t, self.settings, None if self.altitude is None else self.altitude.at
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
        if (
            math.dist(self.position, self.scenario.goal)
            < 2.0 * self.scenario.uav_speed * self.settings.period_s
        ):
            return
        self._replan(predictions, encounters)

    def replan_problem(
        self, predictions: list[Prediction], encounters: list[Encounter]
    ) -> tuple[_core.World, list[tuple[int, str, float]]]:
        """The world a re-plan searches (the static world plus each confirmed track as a moving
        obstacle, :func:`~uavpso_rs.prediction.planner_obstacle`) and its avoidance restrictions
        ``(obstacle index, side, extra km)``. The side chosen for an obstacle sticks until that
        encounter is over, so successive re-plans do not swing the UAV from one side to the other."""
        moving = [planner_obstacle(p, self.track.at, self.settings.period_s) for p in predictions]
        for e in encounters:
            self.sides.setdefault(predictions[e.obstacle].track, e.side)
        restricted = [(e.obstacle, self.sides[predictions[e.obstacle].track], 0.0) for e in encounters]
        return self.static_world.with_moving(moving), restricted

    def _attempts(
        self, predictions: list[Prediction], encounters: list[Encounter], budget: Budget
    ) -> list[tuple[str, PlanResult]]:
        """The re-plan's planning attempts: restricted first, then unrestricted with fresh seeds, until
        one is feasible or the budget is spent (an infeasible attempt never ends a re-plan early)."""
        s = self.settings
        world, restricted = self.replan_problem(predictions, encounters)
        start = (float(self.position[0]), float(self.position[1]))
        heading = self.track.heading(self.t)
        strategies = ["restricted"] if s.avoidance and restricted else []
        results: list[tuple[str, PlanResult]] = []
        speed = self.scenario.uav_speed
        try:
            # Moving obstacles never enter the guidance: the attempts share one.
            guidance = guidance_in_world(
                self.static_world,
                start,
                self.scenario.goal,
                self.t,
                speed,
                self.config,
                budget.guidance_deadline_ms(),
            )
        except InvalidScenarioError:
            return results  # no plan from here (the UAV is inside a threat): the escapes remain
        budget.spend_guidance(self.static_disc_count, len(self.scenario.threats), guidance.tangent_graphs)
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

    def _escapes(self, assessor: Assessor) -> list[Candidate]:
        heading = self.track.heading(self.t)
        limit = self.scenario.min_turn_radius_km
        escape_radius = self.settings.escape_turn_radius_km
        radius = escape_radius if limit is None else max(limit, escape_radius)
        h0 = math.atan2(heading[1], heading[0])

        def finish(path: FloatArray) -> FloatArray | None:
            # The turn back toward the goal after the hold is a corner: round it to the vehicle's radius.
            return path if limit is None else fillet(path, limit * (1 + RADIUS_SLACK), h0)

        horizon_km = self.scenario.uav_speed * self.settings.horizon_s
        turns = search(
            assessor,
            self.position,
            heading,
            self.track.remainder(self.t),
            self.scenario.goal,
            radius,
            horizon_km,
            finish,
        )
        limits = self.settings.escape_altitudes_m
        if limits is None or self.altitude is None:
            return turns
        rate = self.settings.escape_vertical_rate_m_s
        return turns + vertical(assessor, self.track.remainder(self.t), limits, rate)

    def _replan(self, predictions: list[Prediction], encounters: list[Encounter]) -> None:
        s = self.settings
        budget_ms = s.budget_fraction * s.period_s * 1e3
        budget = Budget(self.clock, budget_ms, s.max_evaluations, len(predictions))
        results = self._attempts(predictions, encounters, budget)
        margin = s.safety_margin_km
        assessor = Assessor(
            self.static_world,
            self.scenario.bounds,
            Stacked.of(predictions),
            self.t,
            self.scenario.uav_speed,
            margin,
            self.altitude,
        )
        current = assessor.assess("current", self.track.remainder(self.t))
        plans = [assessor.assess("plan", r.path) for _, r in results]
        candidates = [current, *plans]
        if not any(c.keeps(margin) for c in candidates):
            # Neither the current track nor a plan keeps the margin: consider escaping.
            candidates += self._escapes(assessor)
        chosen = choose(current, candidates[1:], margin, assessor.stacked.scale)
        self.track = FlownTrack(chosen.path, self.t, self.scenario.uav_speed)
        if chosen.altitude is not None:
            self.altitude = chosen.altitude  # a vertical escape
        self.last_replan = self.t
        best = max(range(len(results)), key=lambda k: assessor.rank(plans[k]), default=None)
        strategy, result = results[best] if best is not None else ("unrestricted", None)
        self.replans.append(
            Replan(
                time_s=self.t,
                position=(float(self.position[0]), float(self.position[1])),
                encounters=tuple(encounters),
                tracks=tuple(sorted({predictions[e.obstacle].track for e in encounters})),
                timing=ReplanTiming(
                    (time.perf_counter() - budget.began) * 1e3,
                    budget_ms,
                    sum(r.evaluations for _, r in results),
                    len(results),
                ),
                search=ReplanSearch(
                    result.reason if result else "no_plan",
                    bool(result and result.feasible),
                    strategy,
                    result.path if result else chosen.path,
                ),
                decision=ReplanDecision(
                    chosen.kind,
                    reason(chosen, candidates, margin),
                    chosen.predicted_separation,
                    chosen.static_clearance,
                    chosen.path,
                ),
            )
        )

    def result(self) -> SimulationResult:
        """The flight so far."""
        knots = () if self.altitude is None else self.altitude.times
        uav = union_rows(np.vstack(self.flown), self.scenario, knots)
        moving = self.scenario.moving
        obstacles = [np.column_stack([uav[:, 0], o.positions_at(uav[:, 0])]) for o in moving]
        radii = [o.radius for o in moving]
        static = (
            float(self.static_world.path_clearance(np.ascontiguousarray(uav[:, 1:]), 0.0, 1.0))
            if len(uav) > 1
            else math.inf
        )
        half_heights = None
        if self.altitude is not None and any(o.has_altitude for o in moving):
            # Among 3-D traffic: rows carry altitudes and separations are from the cylinders.
            t = uav[:, 0]
            uav = np.column_stack([uav, self.altitude.at(t)])
            obstacles = [
                np.column_stack([rows, o.altitudes_at(t) if o.has_altitude else np.full(len(t), np.nan)])
                for rows, o in zip(obstacles, moving, strict=True)
            ]
            half_heights = [o.half_height_m for o in moving]
            separations = [
                float(cylinder_clearances(uav, rows, r, h).min(initial=math.inf))
                for rows, r, h in zip(obstacles, radii, half_heights, strict=True)
            ]
        else:
            separations = [separation(uav, o, r) for o, r in zip(obstacles, radii, strict=True)]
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
            separation_per_obstacle_km=separations,
            clock=self.clock,
            track_sources={tr.id: max(set(tr.sources), key=tr.sources.count) for tr in self.tracker.history},
            confirmed_s=dict(self.confirmed_s),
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
