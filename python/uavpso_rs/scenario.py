"""Scenarios: the map, its static threats and moving obstacles, the start, the goal and the UAV.

Value rules (finite, positive radii, start inside the map and outside every threat, ...) live in the
Rust core, which names the offending field; this module converts types and shapes and builds the
core's ``World`` once per scenario.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _core
from .errors import InvalidScenarioError

FloatArray = npt.NDArray[np.float64]


def _number(field_name: str, value: object) -> float:
    """``value`` as a float, or an error naming ``field_name``. Range checks are the core's."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InvalidScenarioError(f"{field_name} = {value!r}: must be a real number")
    return float(value)


def points_array(field_name: str, value: object, allow_empty: bool = True, finite: bool = True) -> FloatArray:
    """``value`` as a float array of shape (K, 2), finite unless ``finite`` is off (then the core
    checks the values, naming the field in full), or an error naming ``field_name``. Coordinate
    ranges are the core's."""
    try:
        pts = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidScenarioError(f"{field_name} = {value!r}: must be numbers of shape (K, 2)") from None
    if pts.ndim != 2 or pts.shape[1] != 2 or (pts.shape[0] == 0 and not allow_empty):
        least = "" if allow_empty else " with K >= 1"
        raise InvalidScenarioError(f"{field_name}: shape {pts.shape}: must be (K, 2){least}")
    bad = np.argwhere(~np.isfinite(pts)) if finite else ()
    if len(bad):
        k, d = bad[0]
        raise InvalidScenarioError(f"{field_name}[{k}][{d}] = {pts[k, d]}: must be finite")
    return pts


def arc_lengths(points: npt.ArrayLike) -> FloatArray:
    """Distance along the polyline ``points`` (K, 2) from its first vertex to each vertex, km."""
    steps = np.diff(np.asarray(points, dtype=np.float64), axis=0)
    return np.concatenate([[0.0], np.cumsum(np.hypot(steps[:, 0], steps[:, 1]))])


def polyline_length(points: npt.ArrayLike) -> float:
    """Length of the polyline ``points`` (K, 2), km."""
    return float(arc_lengths(points)[-1])


def _items(field_name: str, value: object) -> tuple[Any, ...]:
    """``value`` as a tuple of its items (a sequence is needed, not a single object or None)."""
    if isinstance(value, (str, bytes)):
        raise InvalidScenarioError(f"{field_name} = {value!r}: must be a sequence")
    try:
        return tuple(value)  # type: ignore[call-overload]
    except TypeError:
        raise InvalidScenarioError(f"{field_name} = {value!r}: must be a sequence") from None


def _point(field_name: str, value: object) -> tuple[float, float]:
    try:
        x, y = value  # type: ignore[misc]
    except (TypeError, ValueError):
        raise InvalidScenarioError(f"{field_name} = {value!r}: must be a pair (x, y)") from None
    return (_number(f"{field_name}[0]", x), _number(f"{field_name}[1]", y))


def _check_in_core(row: list[float]) -> None:
    """Validates one threat row by the core's rules (the one place they live), naming the field
    ``threat.<name>``: a world of just that threat is built and dropped."""
    try:
        _core.World((-4e5, 4e5, -4e5, 4e5), np.array([row], dtype=np.float64), [])
    except InvalidScenarioError as exc:
        raise InvalidScenarioError(str(exc).replace("threats[0].", "threat.", 1)) from None


@dataclass(frozen=True)
class CircleThreat:
    """A circular threat zone: centre ``(x, y)`` and radius ``r``, km. Refused here, naming the field
    and value: non-finite or out-of-range coordinates, a radius that is not positive."""

    x: float
    y: float
    r: float

    def __post_init__(self) -> None:
        for name in ("x", "y", "r"):
            object.__setattr__(self, name, _number(f"threat.{name}", getattr(self, name)))
        _check_in_core(self.row())

    def row(self) -> list[float]:
        """The core's row encoding ``[kind, x, y, p1, p2, p3]``."""
        return [0.0, self.x, self.y, self.r, 0.0, 0.0]


@dataclass(frozen=True)
class EllipseThreat:
    """An elliptical threat zone: centre, semi-axes ``a`` and ``b`` (km), ``angle`` (rad, CCW from +x,
    within +-2 pi). Refused here, naming the field and value, like :class:`CircleThreat`."""

    x: float
    y: float
    a: float
    b: float
    angle: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x", "y", "a", "b", "angle"):
            object.__setattr__(self, name, _number(f"threat.{name}", getattr(self, name)))
        _check_in_core(self.row())

    def row(self) -> list[float]:
        """The core's row encoding ``[kind, x, y, p1, p2, p3]``."""
        return [1.0, self.x, self.y, self.a, self.b, self.angle]


@dataclass(frozen=True)
class PolygonThreat:
    """A polygonal threat zone (a no-fly zone, an airspace, a built-up area): a simple polygon,
    convex or not, ``vertices`` (K, 2) km in either orientation. Kept counter-clockwise from its
    lowest vertex (smallest x, then y) without repeated vertices (a closing vertex equal to the first
    is dropped), so equal polygons compare equal. Refused here, naming the field
    and value: fewer than 3 distinct vertices, values that are not finite numbers, crossing or
    touching edges, zero area. A path that crosses an edge or enters the interior collides; one that
    only touches the boundary does not."""

    vertices: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        pts = points_array("threat.vertices", self.vertices, allow_empty=False)
        checked = _core.check_polygon(np.ascontiguousarray(pts), "threat.vertices")
        # Counter-clockwise from the lowest vertex: the same polygon is the same value.
        first = min(range(len(checked)), key=lambda k: (checked[k][0], checked[k][1]))
        ring = np.roll(checked, -first, axis=0)
        object.__setattr__(self, "vertices", tuple((float(x), float(y)) for x, y in ring))

    @property
    def array(self) -> FloatArray:
        """The vertices as a (K, 2) array (a copy)."""
        return np.array(self.vertices, dtype=np.float64)

    @property
    def area(self) -> float:
        """Area, km^2 (the shoelace formula)."""
        v = self.array
        return 0.5 * float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))

    def row(self, ordinal: int) -> list[float]:
        """The core's row encoding: kind 2 and this polygon's position in the world's polygon list."""
        return [2.0, float(ordinal), 0.0, 0.0, 0.0, 0.0]


Threat = CircleThreat | EllipseThreat | PolygonThreat
THREAT_TYPES = (CircleThreat, EllipseThreat, PolygonThreat)


@dataclass(frozen=True, eq=False)
class MovingObstacle:
    """An obstacle at ``positions[k]`` at time ``t0 + k * dt`` (s), with a threat ``radius`` (km).

    Between samples it moves in a straight line; after the last one it keeps its last velocity; before
    the first it waits at the first position. ``detectable_from_s``: a pop-up, which the real-time
    loop's sensor cannot see before that time (None: always visible in range).
    """

    positions: FloatArray
    radius: float
    t0: float = 0.0
    dt: float = 1.0
    detectable_from_s: float | None = None

    def __post_init__(self) -> None:
        pos = points_array("moving.positions", self.positions, allow_empty=False, finite=False)
        pos.setflags(write=False)
        object.__setattr__(self, "positions", pos)
        for name in ("radius", "t0", "dt"):
            object.__setattr__(self, name, _number(f"moving.{name}", getattr(self, name)))
        if self.detectable_from_s is not None:
            v = _number("moving.detectable_from_s", self.detectable_from_s)
            if not math.isfinite(v):
                raise InvalidScenarioError(f"moving.detectable_from_s = {v!r}: must be finite or None")
            object.__setattr__(self, "detectable_from_s", v)

    def _key(self) -> tuple:
        return (
            self.positions.shape,
            self.positions.tobytes(),
            self.radius,
            self.t0,
            self.dt,
            self.detectable_from_s,
        )

    def __eq__(self, other: object) -> bool:
        return isinstance(other, MovingObstacle) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def position_at(self, t: float) -> FloatArray:
        """Centre at time ``t`` (the same motion model as the core)."""
        s = (t - self.t0) / self.dt
        k = len(self.positions)
        if s <= 0 or k == 1:
            return self.positions[0].copy()
        if s >= k - 1:
            v = (self.positions[-1] - self.positions[-2]) / self.dt
            return self.positions[-1] + v * (s - (k - 1)) * self.dt
        i = math.floor(s)
        f = s - i
        return self.positions[i] * (1 - f) + self.positions[i + 1] * f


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

    def __post_init__(self) -> None:
        if self.predictor not in PREDICTORS:
            raise InvalidScenarioError(
                f"simulation.predictor = {self.predictor!r}: must be one of {', '.join(PREDICTORS)}"
            )
        rates = _items("simulation.imm_turn_rates_deg_s", self.imm_turn_rates_deg_s)
        checked = tuple(_number(f"simulation.imm_turn_rates_deg_s[{i}]", w) for i, w in enumerate(rates))
        for i, w in enumerate(checked):
            if not (math.isfinite(w) and 0 < w <= 90):
                raise InvalidScenarioError(
                    f"simulation.imm_turn_rates_deg_s[{i}] = {w!r}: must be in (0, 90]"
                )
        object.__setattr__(self, "imm_turn_rates_deg_s", checked)
        v = _number("simulation.confidence", self.confidence)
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
        ):
            v = _number(f"simulation.{name}", getattr(self, name))
            if not (math.isfinite(v) and v > 0):
                raise InvalidScenarioError(f"simulation.{name} = {v!r}: must be finite and > 0")
            object.__setattr__(self, name, v)
        for name in ("sensor_noise_km", "safety_margin_km"):
            v = _number(f"simulation.{name}", getattr(self, name))
            if not (math.isfinite(v) and v >= 0):
                raise InvalidScenarioError(f"simulation.{name} = {v!r}: must be finite and >= 0")
            object.__setattr__(self, name, v)
        if self.budget_fraction > 1:
            raise InvalidScenarioError(f"simulation.budget_fraction = {self.budget_fraction!r}: must be <= 1")
        if self.max_time_s is not None:
            v = _number("simulation.max_time_s", self.max_time_s)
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
        if not isinstance(self.avoidance, bool):
            raise InvalidScenarioError(f"simulation.avoidance = {self.avoidance!r}: must be true or false")


@dataclass(frozen=True, eq=False)
class Scenario:
    """A planning problem: map ``bounds`` (xmin, xmax, ymin, ymax) in km, threats, moving obstacles,
    ``start`` and ``goal`` (km), the UAV's ``uav_speed`` (km/s) and the time it is at the start."""

    start: tuple[float, float]
    goal: tuple[float, float]
    threats: Sequence[Threat] = ()
    bounds: tuple[float, float, float, float] = (0.0, 100.0, 0.0, 100.0)
    uav_speed: float = 0.1
    moving: Sequence[MovingObstacle] = ()
    start_time: float = 0.0
    name: str = "custom"
    simulation: SimulationSettings = SimulationSettings()

    def __post_init__(self) -> None:
        if not isinstance(self.simulation, SimulationSettings):
            raise InvalidScenarioError(f"simulation = {self.simulation!r}: must be SimulationSettings")
        object.__setattr__(self, "start", _point("start", self.start))
        object.__setattr__(self, "goal", _point("goal", self.goal))
        try:
            bounds = tuple(self.bounds)
        except TypeError:
            raise InvalidScenarioError(
                f"bounds = {self.bounds!r}: must be (xmin, xmax, ymin, ymax)"
            ) from None
        if len(bounds) != 4:
            raise InvalidScenarioError(f"bounds = {self.bounds!r}: must be (xmin, xmax, ymin, ymax)")
        names = ("xmin", "xmax", "ymin", "ymax")
        checked = tuple(_number(f"bounds.{n}", v) for n, v in zip(names, bounds, strict=True))
        object.__setattr__(self, "bounds", checked)
        threats, moving = _items("threats", self.threats), _items("moving", self.moving)
        for i, t in enumerate(threats):
            if not isinstance(t, THREAT_TYPES):
                raise InvalidScenarioError(
                    f"threats[{i}] = {t!r}: must be a CircleThreat, EllipseThreat or PolygonThreat"
                )
        for i, m in enumerate(moving):
            if not isinstance(m, MovingObstacle):
                raise InvalidScenarioError(f"moving[{i}] = {m!r}: must be a MovingObstacle")
        object.__setattr__(self, "threats", threats)
        object.__setattr__(self, "moving", moving)
        object.__setattr__(self, "uav_speed", _number("uav_speed", self.uav_speed))
        object.__setattr__(self, "start_time", _number("start_time", self.start_time))
        _core.check_problem(self.world, self.start, self.goal, self.start_time, self.uav_speed)

    def _key(self) -> tuple:
        return (
            self.start,
            self.goal,
            self.threats,
            self.bounds,
            self.uav_speed,
            self.moving,
            self.start_time,
            self.name,
            self.simulation,
        )

    def __eq__(self, other: object) -> bool:
        """Scenarios are values: equal when every field is (the core world is derived)."""
        return isinstance(other, Scenario) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def __getstate__(self) -> dict[str, Any]:
        # The core world is rebuilt on demand: it does not pickle (process pools send scenarios).
        return {k: v for k, v in self.__dict__.items() if k != "world"}

    def __setstate__(self, state: dict[str, Any]) -> None:
        for k, v in state.items():
            object.__setattr__(self, k, v)

    @cached_property
    def world(self) -> _core.World:
        """The validated core world (built once)."""
        rows, polygons = [], []
        for t in self.threats:
            if isinstance(t, PolygonThreat):
                rows.append(t.row(len(polygons)))
                polygons.append(np.ascontiguousarray(t.array))
            else:
                rows.append(t.row())
        table = np.array(rows, dtype=np.float64).reshape(-1, 6)
        moving = [(m.positions, m.radius, m.t0, m.dt) for m in self.moving]
        return _core.World(self.bounds, table, moving, polygons)

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (validated again)."""
        values = {
            "start": self.start,
            "goal": self.goal,
            "threats": self.threats,
            "bounds": self.bounds,
            "uav_speed": self.uav_speed,
            "moving": self.moving,
            "start_time": self.start_time,
            "name": self.name,
            "simulation": self.simulation,
        }
        values.update(changes)
        return Scenario(**values)

    @classmethod
    def paper(cls) -> Scenario:
        """The paper's simulation: 100 x 100 km, eight circular threats, (0, 0) to (100, 100)."""
        centres = [(23, 70), (25, 20), (45, 55), (75, 70), (75, 25), (47, 25), (55, 80), (85, 45)]
        radii = [12, 12, 11, 11, 9, 7, 8, 7]
        threats = [CircleThreat(x, y, r) for (x, y), r in zip(centres, radii, strict=True)]
        return cls(start=(0.0, 0.0), goal=(100.0, 100.0), threats=threats, name="paper")

    @classmethod
    def from_file(cls, path: str) -> Scenario:
        """Reads a TOML scenario file (format: :mod:`uavpso_rs.scenario_file`)."""
        from .scenario_file import load

        return load(path)

    def to_file(self, path: str) -> None:
        """Writes this scenario as a TOML file that :meth:`from_file` reads back."""
        from .scenario_file import dump

        dump(self, path)

    @classmethod
    def named(cls, name: str) -> Scenario:
        """A shipped scenario by name (see :func:`scenario_names`)."""
        try:
            factory = _NAMED[name]
        except KeyError:
            raise InvalidScenarioError(
                f"scenario = {name!r}: unknown; choose one of {', '.join(sorted(_NAMED))}"
            ) from None
        return factory()


def _paper_axis() -> Scenario:
    return Scenario.paper().replace(name="paper-axis", start=(0.0, 50.0), goal=(100.0, 50.0))


CASE_ANGLES_DEG = {1: 45.0, 2: 135.0, 3: 225.0, 4: 315.0}


def paper_case(case: int, obstacle_speed: float = 0.05, radius: float = 3.0) -> Scenario:
    """The paper's map with one moving obstacle meeting the UAV in encounter ``case`` (1-4): it moves
    at ``CASE_ANGLES_DEG[case]`` from the UAV's heading and reaches the UAV's nominal route at the time
    the UAV does. The meeting point is on a straight leg of the exact shortest route (its heading
    turns less than 2 degrees over 15 km either side), between 20% and 80% of its length, as far as
    possible from every static threat; timing uses the UAV's speed along that route."""
    from .reference import shortest_path  # the reference imports this module

    if case not in CASE_ANGLES_DEG:
        raise InvalidScenarioError(f"case = {case!r}: must be 1, 2, 3 or 4")
    base = Scenario.paper()
    _, route = shortest_path(base)
    arc = arc_lengths(route)
    candidates = np.linspace(0.2, 0.8, 121) * arc[-1]

    def at(s: float) -> np.ndarray:
        return np.array([np.interp(s, arc, route[:, 0]), np.interp(s, arc, route[:, 1])])

    def turn(s: float) -> float:
        a, b = at(s) - at(s - 15.0), at(s + 15.0) - at(s)
        return abs(math.atan2(a[0] * b[1] - a[1] * b[0], a @ b))

    candidates = np.array([c for c in candidates if turn(c) < math.radians(2.0)])

    def clearance(p: np.ndarray) -> float:
        return min(
            math.hypot(p[0] - t.x, p[1] - t.y) - t.r for t in base.threats if isinstance(t, CircleThreat)
        )

    s_meet = float(max(candidates, key=lambda s: clearance(at(s))))
    meet = at(s_meet)
    heading = at(s_meet + 1.0) - at(s_meet - 1.0)
    heading /= np.linalg.norm(heading)
    a = math.radians(CASE_ANGLES_DEG[case])
    velocity = obstacle_speed * np.array(
        [
            heading[0] * math.cos(a) - heading[1] * math.sin(a),
            heading[0] * math.sin(a) + heading[1] * math.cos(a),
        ]
    )
    t_meet = s_meet / base.uav_speed
    first = meet - velocity * t_meet
    obstacle = MovingObstacle([first, first + velocity * 10.0], radius=radius, t0=0.0, dt=10.0)
    # The paper's cases keep the paper's predictor (eq. 6-13); the default is the IMM.
    settings = SimulationSettings(predictor="kalman")
    return base.replace(name=f"paper-case{case}", moving=[obstacle], simulation=settings)


def _jacksboro() -> Scenario:
    from .terrain import jacksboro_scenario

    return jacksboro_scenario()[0]


_NAMED: dict[str, Callable[[], Scenario]] = {
    "jacksboro": _jacksboro,
    "paper": Scenario.paper,
    "paper-axis": _paper_axis,
    **{f"paper-case{c}": (lambda c=c: paper_case(c)) for c in CASE_ANGLES_DEG},
}

SCENARIO_DESCRIPTIONS: dict[str, str] = {
    "jacksboro": "a real DEM (north-east Tennessee, 30 x 32 km) flown at 800 m: 54 elliptical threats",
    "paper": "the paper's 100 x 100 km map with 8 circular threats, (0, 0) -> (100, 100)",
    "paper-axis": "the paper's map crossed left to right, (0, 50) -> (100, 50)",
    **{
        f"paper-case{c}": f"the paper's map, a moving obstacle in encounter case {c} ({a:.0f} deg to heading)"
        for c, a in CASE_ANGLES_DEG.items()
    },
}


def scenario_names() -> list[str]:
    """Names accepted by :meth:`Scenario.named`."""
    return sorted(_NAMED)
