"""What a simulated flight returns: every re-plan, built from a few typed parts, the flown
trajectory exactly, and every loss (of separation, of static clearance, of the map) found in it."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from . import _core
from .adoption import Candidate
from .avoidance import Encounter, segment_approaches
from .flown import cylinder_clearances
from .flyable import min_turn_radius
from .planner import PlanResult
from .polyline import polyline_length
from .scenario import Scenario

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class ReplanTiming:
    """How long a re-plan took against its budget, and the planning work it did."""

    latency_ms: float
    budget_ms: float
    evaluations: int
    attempts: int  # plans made (a re-plan keeps trying until one is feasible or the budget is spent)

    @property
    def overrun_ms(self) -> float:
        """Time beyond the budget (0 when in time)."""
        return max(0.0, self.latency_ms - self.budget_ms)


@dataclass(frozen=True)
class ReplanSearch:
    """The best new plan of a re-plan: why its search stopped (``PlanResult.reason``, or ``no_plan``),
    whether it was feasible, the search ``strategy`` (``restricted``: the avoidance manoeuvre's
    restriction held; ``unrestricted``) and its track."""

    status: str
    feasible: bool
    strategy: str
    path: FloatArray

    @classmethod
    def of(cls, strategy: str, result: PlanResult | None, flown: FloatArray) -> ReplanSearch:
        """The search whose best plan was ``result`` (None: no plan, the track ``flown`` stands in)."""
        if result is None:
            return cls("no_plan", False, strategy, flown)
        return cls(result.reason, result.feasible, strategy, result.path)


@dataclass(frozen=True)
class ReplanDecision:
    """What the adoption policy flew: ``flown`` is ``"plan"``, ``"current"`` (the track already flown
    was kept) or ``"escape"``; ``reason`` says why; the choice's smallest predicted separation from
    the inflated obstacles and its exact static clearance (negative: it enters a static threat, which
    the policy takes only when every candidate does); ``path`` is the track flown from here."""

    flown: str
    reason: str
    predicted_separation_km: float
    static_clearance_km: float
    path: FloatArray

    @classmethod
    def of(cls, chosen: Candidate, reason: str) -> ReplanDecision:
        """The policy's decision to fly ``chosen``, for ``reason``."""
        return cls(chosen.kind, reason, chosen.predicted_separation, chosen.static_clearance, chosen.path)


@dataclass(frozen=True)
class Replan:
    """One re-plan: when and where, the encounters that triggered it (and the ids of their tracks, see
    ``SimulationResult.track_sources``), its timing, its search and the policy's decision."""

    time_s: float
    position: tuple[float, float]
    encounters: tuple[Encounter, ...]
    tracks: tuple[int, ...]
    timing: ReplanTiming
    search: ReplanSearch
    decision: ReplanDecision

    # The parts' fields, read through (the flat names predate the parts).
    latency_ms = property(lambda self: self.timing.latency_ms)
    budget_ms = property(lambda self: self.timing.budget_ms)
    evaluations = property(lambda self: self.timing.evaluations)
    attempts = property(lambda self: self.timing.attempts)
    overrun_ms = property(lambda self: self.timing.overrun_ms)
    status = property(lambda self: self.search.status)
    feasible = property(lambda self: self.search.feasible)
    strategy = property(lambda self: self.search.strategy)
    path = property(lambda self: self.search.path)
    flown = property(lambda self: self.decision.flown)
    reason = property(lambda self: self.decision.reason)
    predicted_separation_km = property(lambda self: self.decision.predicted_separation_km)
    flown_path = property(lambda self: self.decision.path)

    @property
    def adopted(self) -> bool:
        """Whether a new plan was flown."""
        return self.decision.flown == "plan"


@dataclass(frozen=True)
class Loss:
    """One loss found in a flown trajectory, exactly: ``kind`` is ``"separation"`` (inside a moving
    obstacle; ``obstacle`` its index), ``"static"`` (inside a static threat) or ``"bounds"`` (off the
    map); from ``start_s`` to ``end_s`` (the flown segments concerned), ``depth_km`` at its deepest."""

    kind: str
    start_s: float
    end_s: float
    depth_km: float
    obstacle: int | None = None


def losses_of(
    uav: FloatArray,
    obstacles: list[FloatArray],
    radii: list[float],
    static_world: _core.World,
    bounds: tuple[float, float, float, float],
    half_heights_m: list[float | None] | None = None,
) -> list[Loss]:
    """Every loss in the flown rows ``uav`` (t, x, y), exact: both motions are linear between rows
    (:func:`uavpso_rs.flown.union_rows`), static clearances are the core's exact segment clearances.
    Consecutive losing segments are one loss. In a flight among 3-D traffic (rows ``(t, x, y,
    altitude_m)``, ``half_heights_m`` given) a separation loss is an entry into the obstacle's
    cylinder (:func:`uavpso_rs.flown.cylinder_clearances`)."""
    out: list[Loss] = []
    if len(uav) < 2:
        return out
    t = uav[:, 0]
    for j, (o, r) in enumerate(zip(obstacles, radii, strict=True)):
        if half_heights_m is None:
            _, d = segment_approaches(t, uav[:, 1:3], o[:, 1:3])
            out += _runs("separation", t, d - r, j)
        else:
            out += _runs("separation", t, cylinder_clearances(uav, o, r, half_heights_m[j]), j)
    pts = np.ascontiguousarray(uav[:, 1:3])
    out += _runs("static", t, np.asarray(static_world.segment_clearances(pts)), None)
    xmin, xmax, ymin, ymax = bounds
    inside = np.minimum.reduce([pts[:, 0] - xmin, xmax - pts[:, 0], pts[:, 1] - ymin, ymax - pts[:, 1]])
    out += _runs("bounds", t, np.minimum(inside[:-1], inside[1:]), None)  # the map is convex
    return sorted(out, key=lambda loss: (loss.start_s, loss.kind))


def _runs(kind: str, t: FloatArray, clearance: FloatArray, obstacle: int | None) -> list[Loss]:
    """The runs of consecutive segments (between rows ``t``) with negative ``clearance``."""
    bad = clearance < 0.0
    out = []
    k = 0
    while k < len(bad):
        if not bad[k]:
            k += 1
            continue
        end = k
        while end + 1 < len(bad) and bad[end + 1]:
            end += 1
        out.append(Loss(kind, float(t[k]), float(t[end + 1]), float(clearance[k : end + 1].min()), obstacle))
        k = end + 1
    return out


@dataclass
class SimulationResult:
    """A simulated flight, with everything needed to check it independently.

    ``uav_trajectory`` (K, 3) rows ``(t, x, y)``: the flown track exactly, every period and every
    vertex of the flown tracks (and every obstacle sample time), so that linear interpolation between
    rows is the true motion; ``obstacle_trajectories`` one (K, 3) array per obstacle of its true
    ``(t, x, y)`` at the same times; ``min_separation_km``: the smallest true distance from the UAV to
    any obstacle's boundary, exact (both move linearly between rows). A flight at an altitude among
    3-D traffic (``three_d``) has rows ``(t, x, y, altitude_m)`` (NaN for an obstacle without
    altitudes), and its separations are from the obstacles' cylinders: the horizontal clearance at
    the instants within an obstacle's half-height (inf if never), negative exactly where the UAV was
    inside (:func:`uavpso_rs.flown.cylinder_clearances`); ``min_static_clearance_km``: the
    exact clearance of the flown polyline from the static threats; ``losses``: every loss of
    separation, of static clearance and of the map, with its time and depth (:class:`Loss`): a flight
    is ``safe`` only without any (``reached_goal`` alone says nothing of safety); ``tracking``: per
    obstacle, rows ``(t, true x, true y, measured x, measured y, predicted x, predicted y)`` where the
    prediction is the one-step-ahead estimate of the track that took the measurement, made a period
    earlier; ``track_sources``: for each track id, the obstacle most of its measurements came from
    (ground truth the loop never reads, for evaluating it); ``confirmed_s``: for each obstacle, when
    the loop first trusted a track measured from it (its prediction then counts), the same ground
    truth.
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
    losses: list[Loss] = field(default_factory=list)
    confirmed_s: dict[int, float] = field(default_factory=dict)

    @property
    def three_d(self) -> bool:
        """Whether the flight met traffic in three dimensions (rows carry altitudes)."""
        return self.uav_trajectory.shape[1] == 4

    @property
    def safe(self) -> bool:
        """Whether the flight lost nothing: separation, static clearance and the map all kept."""
        return not self.losses

    @property
    def deepest_static_entry_km(self) -> float:
        """How deep the flight went into a static threat or off the map (0 when it never did)."""
        return max((-loss.depth_km for loss in self.losses if loss.kind != "separation"), default=0.0)

    @property
    def min_separation_km(self) -> float:
        """Smallest true distance to any obstacle boundary over the flight (inf without obstacles)."""
        return min(self.separation_per_obstacle_km, default=math.inf)

    @property
    def min_turn_radius_km(self) -> float:
        """The flown trajectory's smallest turn radius (:func:`uavpso_rs.flyable.min_turn_radius`,
        re-plan junctions included; ``inf`` when it flew straight)."""
        return min_turn_radius(self.uav_trajectory[:, 1:3])

    @property
    def flown_length_km(self) -> float:
        """Length of the flown trajectory."""
        return polyline_length(self.uav_trajectory[:, 1:3])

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
            "safe": self.safe,
            "reached_goal": self.reached_goal,
            "losses": [loss.__dict__ for loss in self.losses],
            "deepest_static_entry_km": self.deepest_static_entry_km,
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
