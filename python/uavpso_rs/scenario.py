"""Scenarios: the map, its static threats and moving obstacles, the start, the goal and the UAV.

Value rules (finite, positive radii, start inside the map and outside every threat, ...) live in the
Rust core, which names the offending field; this module converts types and shapes and builds the
core's ``World`` once per scenario.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _core, geojson
from .errors import InvalidScenarioError
from .geodesy import Origin, check_origin, latlon_pair
from .geodesy import to_geodetic as _to_geodetic
from .geodesy import to_local as _to_local
from .threats import THREAT_TYPES, CircleThreat, EllipseThreat, PolygonThreat, Threat, from_geo_interface
from .validation import items, number, point, points_array

__all__ = [
    "THREAT_TYPES",
    "CircleThreat",
    "EllipseThreat",
    "MovingObstacle",
    "PolygonThreat",
    "Scenario",
    "SimulationSettings",
    "Threat",
    "arc_lengths",
    "points_array",
    "polyline_length",
]

FloatArray = npt.NDArray[np.float64]


def arc_lengths(points: npt.ArrayLike) -> FloatArray:
    """Distance along the polyline ``points`` (K, 2) from its first vertex to each vertex, km."""
    steps = np.diff(np.asarray(points, dtype=np.float64), axis=0)
    return np.concatenate([[0.0], np.cumsum(np.hypot(steps[:, 0], steps[:, 1]))])


def polyline_length(points: npt.ArrayLike) -> float:
    """Length of the polyline ``points`` (K, 2), km."""
    return float(arc_lengths(points)[-1])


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
            object.__setattr__(self, name, number(f"moving.{name}", getattr(self, name)))
        if self.detectable_from_s is not None:
            v = number("moving.detectable_from_s", self.detectable_from_s)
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
        ):
            v = number(f"simulation.{name}", getattr(self, name))
            if not (math.isfinite(v) and v > 0):
                raise InvalidScenarioError(f"simulation.{name} = {v!r}: must be finite and > 0")
            object.__setattr__(self, name, v)
        for name in ("sensor_noise_km", "safety_margin_km"):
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
        if not isinstance(self.avoidance, bool):
            raise InvalidScenarioError(f"simulation.avoidance = {self.avoidance!r}: must be true or false")


@dataclass(frozen=True, eq=False)
class Scenario:
    """A planning problem: map ``bounds`` (xmin, xmax, ymin, ymax) in km, threats, moving obstacles,
    ``start`` and ``goal`` (km), the UAV's ``uav_speed`` (km/s) and the time it is at the start.

    Geography: ``origin = (lat_deg, lon_deg, alt_m)`` is the WGS-84 point of the local (0, 0), km east
    and north of it (None: a purely local map); ``altitude_amsl_m`` is the flight altitude above mean
    sea level where the threats come from cutting terrain at that altitude (None: a local map, whose
    missions fly relative to home).

    The vehicle: ``min_turn_radius_km`` is the tightest radius it can turn on (None: no limit;
    :func:`uavpso_rs.flyable.turn_radius_km` gives it from speed and bank angle): every track
    planned and flown then turns no tighter (:mod:`uavpso_rs.flyable`). ``start_heading_rad`` (rad,
    counter-clockwise from +x, i.e. east) is the heading the vehicle has at the start, which the track
    then leaves along (None: any).

    Start and goal may be shapely ``Point``s, and threats shapely
    polygons (anything with a ``__geo_interface__``, in km: see
    :func:`uavpso_rs.threats.from_geo_interface`)."""

    start: tuple[float, float]
    goal: tuple[float, float]
    threats: Sequence[Threat] = ()
    bounds: tuple[float, float, float, float] = (0.0, 100.0, 0.0, 100.0)
    uav_speed: float = 0.1
    moving: Sequence[MovingObstacle] = ()
    start_time: float = 0.0
    name: str = "custom"
    simulation: SimulationSettings = SimulationSettings()
    origin: Origin | None = None
    altitude_amsl_m: float | None = None
    min_turn_radius_km: float | None = None
    start_heading_rad: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.simulation, SimulationSettings):
            raise InvalidScenarioError(f"simulation = {self.simulation!r}: must be SimulationSettings")
        object.__setattr__(self, "start", point("start", self.start))
        object.__setattr__(self, "goal", point("goal", self.goal))
        try:
            bounds = tuple(self.bounds)
        except TypeError:
            raise InvalidScenarioError(
                f"bounds = {self.bounds!r}: must be (xmin, xmax, ymin, ymax)"
            ) from None
        if len(bounds) != 4:
            raise InvalidScenarioError(f"bounds = {self.bounds!r}: must be (xmin, xmax, ymin, ymax)")
        names = ("xmin", "xmax", "ymin", "ymax")
        checked = tuple(number(f"bounds.{n}", v) for n, v in zip(names, bounds, strict=True))
        object.__setattr__(self, "bounds", checked)
        threats: list[Threat] = []
        for i, t in enumerate(items("threats", self.threats)):
            if isinstance(t, THREAT_TYPES):
                threats.append(t)
            elif hasattr(t, "__geo_interface__"):
                threats += from_geo_interface(t, field_name=f"threats[{i}]")
            else:
                raise InvalidScenarioError(
                    f"threats[{i}] = {t!r}: must be a CircleThreat, EllipseThreat, PolygonThreat "
                    "or a polygon geometry"
                )
        moving = items("moving", self.moving)
        for i, m in enumerate(moving):
            if not isinstance(m, MovingObstacle):
                raise InvalidScenarioError(f"moving[{i}] = {m!r}: must be a MovingObstacle")
        object.__setattr__(self, "threats", tuple(threats))
        object.__setattr__(self, "moving", moving)
        if self.origin is not None:
            object.__setattr__(self, "origin", check_origin(self.origin))
        if self.altitude_amsl_m is not None:
            alt = number("altitude_amsl_m", self.altitude_amsl_m)
            if not math.isfinite(alt):
                raise InvalidScenarioError(f"altitude_amsl_m = {alt!r}: must be finite or None")
            if self.origin is None:
                raise InvalidScenarioError(
                    f"altitude_amsl_m = {alt!r}: a flight altitude needs the map's geodetic origin"
                )
            object.__setattr__(self, "altitude_amsl_m", alt)
        if self.min_turn_radius_km is not None:
            r = number("min_turn_radius_km", self.min_turn_radius_km)
            if not (math.isfinite(r) and r > 0):
                raise InvalidScenarioError(f"min_turn_radius_km = {r!r}: must be finite and > 0, or None")
            object.__setattr__(self, "min_turn_radius_km", r)
        if self.start_heading_rad is not None:
            h = number("start_heading_rad", self.start_heading_rad)
            if not (math.isfinite(h) and abs(h) <= 2 * math.pi):
                raise InvalidScenarioError(f"start_heading_rad = {h!r}: must be within +-2 pi, or None")
            object.__setattr__(self, "start_heading_rad", h)
        object.__setattr__(self, "uav_speed", number("uav_speed", self.uav_speed))
        object.__setattr__(self, "start_time", number("start_time", self.start_time))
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
            self.origin,
            self.altitude_amsl_m,
            self.min_turn_radius_km,
            self.start_heading_rad,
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
            "origin": self.origin,
            "altitude_amsl_m": self.altitude_amsl_m,
            "min_turn_radius_km": self.min_turn_radius_km,
            "start_heading_rad": self.start_heading_rad,
        }
        values.update(changes)
        return Scenario(**values)

    def _geodetic_origin(self, what: str) -> Origin:
        if self.origin is None:
            raise InvalidScenarioError(f"origin = None: {what} needs the scenario's geodetic origin")
        return self.origin

    def to_geodetic(self, points_km: npt.ArrayLike) -> FloatArray:
        """(N, 2) local km -> (N, 2) WGS-84 latitude and longitude, degrees (needs ``origin``)."""
        return _to_geodetic(points_km, self._geodetic_origin("to_geodetic"))

    def to_local(self, latlon: npt.ArrayLike) -> FloatArray:
        """(N, 2) latitude and longitude, degrees -> (N, 2) local km (needs ``origin``)."""
        return _to_local(latlon, self._geodetic_origin("to_local"))

    @classmethod
    def from_geojson(
        cls,
        source: object,
        start: tuple[float, float] | None = None,
        goal: tuple[float, float] | None = None,
        origin: Origin | None = None,
        bounds: tuple[float, float, float, float] | None = None,
        margin_km: float = 2.0,
        **fields: Any,
    ) -> Scenario:
        """A scenario from GeoJSON zones (a dict, a path or JSON text; format: :mod:`uavpso_rs.geojson`).

        ``start`` and ``goal`` are (lat, lon) degrees (default: the ``role = "start"/"goal"`` points of
        the data); ``origin`` (lat, lon, alt_m) defaults to the one :meth:`to_geojson` recorded, else
        the centre of the data's latitude-longitude box at altitude 0; ``bounds`` (km) default to the
        recorded ones, else the extent of the zones, start and goal plus ``margin_km`` on every side.
        Other keyword arguments are :class:`Scenario` fields (``uav_speed``, ``name``, ...)."""
        doc = geojson.read(source)
        recorded = doc.get(geojson.SCENARIO_MEMBER) if doc.get("type") == "FeatureCollection" else None
        recorded = recorded if isinstance(recorded, dict) else {}
        ends = [latlon_pair(k, v) for k, v in (("start", start), ("goal", goal)) if v is not None]
        if origin is None and recorded.get("origin") is not None:
            origin = check_origin(recorded["origin"], "geojson.uavpso_rs.origin")
        if origin is None:
            lat, lon = geojson.centre(doc, ends)
            origin = (lat, lon, 0.0)
        origin = check_origin(origin)
        threats, roles = geojson.threats_and_points(doc, origin)
        points = {}
        for key, given in (("start", start), ("goal", goal)):
            if given is not None:
                p = _to_local([latlon_pair(key, given)], origin)[0]
                points[key] = (float(p[0]), float(p[1]))
            elif key in roles:
                points[key] = roles[key]
            else:
                raise InvalidScenarioError(f"{key}: missing (give (lat, lon) or a Point with role {key!r})")
        if bounds is None and recorded.get("bounds_km") is not None:
            bounds = tuple(recorded["bounds_km"])  # type: ignore[assignment]
        if bounds is None:
            margin = number("margin_km", margin_km)
            if not (math.isfinite(margin) and margin >= 0):
                raise InvalidScenarioError(f"margin_km = {margin!r}: must be finite and >= 0")
            pts = np.vstack([t.outline(16) for t in threats] + [np.array([points["start"], points["goal"]])])
            lo, hi = pts.min(axis=0) - margin, pts.max(axis=0) + margin
            bounds = (float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1]))
        # A start or goal on the map's edge comes back from latitude and longitude a few nm off it.
        xmin, xmax, ymin, ymax = (number(f"bounds[{k}]", v) for k, v in enumerate(bounds))
        for key, (x, y) in points.items():
            if abs(x - min(max(x, xmin), xmax)) < 1e-6 and abs(y - min(max(y, ymin), ymax)) < 1e-6:
                points[key] = (min(max(x, xmin), xmax), min(max(y, ymin), ymax))
        for key in ("uav_speed", "name", "altitude_amsl_m"):
            if key in recorded and key not in fields and recorded[key] is not None:
                fields[key] = recorded[key]
        return cls(
            start=points["start"],
            goal=points["goal"],
            threats=threats,
            bounds=bounds,
            origin=origin,
            **fields,
        )

    def to_geojson(self) -> dict[str, Any]:
        """The scenario as a GeoJSON FeatureCollection (longitude, latitude; needs ``origin``): every
        threat, the start and the goal, and the local frame in a ``uavpso_rs`` member, so that
        :meth:`from_geojson` reads it back. Moving obstacles and simulation settings are not written."""
        origin = self._geodetic_origin("to_geojson")
        feats = [geojson.threat_feature(t, origin, i) for i, t in enumerate(self.threats)]
        feats += [
            geojson.point_feature(self.start, origin, "start"),
            geojson.point_feature(self.goal, origin, "goal"),
        ]
        return {
            "type": "FeatureCollection",
            "features": feats,
            geojson.SCENARIO_MEMBER: {
                "name": self.name,
                "origin": list(origin),
                "bounds_km": list(self.bounds),
                "uav_speed": self.uav_speed,
                "altitude_amsl_m": self.altitude_amsl_m,
            },
        }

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
