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
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _core, geojson, scenario_file
from .config import PlannerConfig
from .dem import Dem
from .errors import InvalidScenarioError
from .geodesy import Origin, check_origin, latlon_pair
from .geodesy import to_geodetic as _to_geodetic
from .geodesy import to_local as _to_local
from .moving import MovingObstacle
from .polyline import arc_lengths, polyline_length
from .settings import PREDICTORS, SimulationSettings
from .threats import THREAT_TYPES, CircleThreat, EllipseThreat, PolygonThreat, Threat, from_geo_interface
from .validation import items, number, point, points_array

__all__ = [
    "PREDICTORS",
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

#: The steepest climb or descent limit a scenario accepts, degrees (the core's).
MAX_GRADIENT_DEG = 89.0

#: Core objects a scenario derives and caches (never pickled: rebuilt on demand).
_DERIVED = ("world", "planning_world", "core_terrain", "_vertical_cache", "_derived")


def _world_of(
    bounds: tuple[float, float, float, float], threats: Sequence[Threat], moving: Sequence[MovingObstacle]
) -> _core.World:
    """A core world of ``threats`` (their footprints) and ``moving`` obstacles in ``bounds``."""
    rows, polygons = [], []
    for t in threats:
        if isinstance(t, PolygonThreat):
            rows.append(t.row(len(polygons)))
            polygons.append(np.ascontiguousarray(t.array))
        else:
            rows.append(t.row())
    table = np.array(rows, dtype=np.float64).reshape(-1, 6)
    return _core.World(bounds, table, [(m.positions, m.radius, m.t0, m.dt) for m in moving], polygons)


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

    Three dimensions: with ``terrain`` (a :class:`uavpso_rs.dem.Dem`, also ``uavpso_rs.terrain.Dem``:
    a local one has its south-west corner at the local (0, 0), a georeferenced one is placed by
    ``origin``; the map must lie on it) the scenario is 3-D: altitude is planned too, the UAV stays
    within ``agl_limits_m`` = (low, high) metres above the ground (default (0, inf): never below it),
    climbs and descends at most ``max_climb_deg`` and ``max_descent_deg`` (default 89), starts and
    ends at ``start_altitude_m`` and ``goal_altitude_m`` (m AMSL; default the ground there plus the
    band's floor), and passes zones with a floor or a ceiling (``CircleThreat(..., floor_m=,
    ceiling_m=)``) over or under them. With ``preferred_agl_m`` (within the band) it flies at that
    height above the ground where the band leaves room, straying from it at a cost
    (``PlannerConfig.weight_height``); without one it rides the band's floor, where the shortest
    routes are. A 2-D scenario (no terrain) treats every zone as unbounded.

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
    simulation: SimulationSettings = SimulationSettings()  # noqa: RUF009 (frozen: a value, safe to share)
    origin: Origin | None = None
    altitude_amsl_m: float | None = None
    min_turn_radius_km: float | None = None
    start_heading_rad: float | None = None
    terrain: Dem | None = None
    agl_limits_m: tuple[float, float] | None = None
    start_altitude_m: float | None = None
    goal_altitude_m: float | None = None
    max_climb_deg: float | None = None
    max_descent_deg: float | None = None
    preferred_agl_m: float | None = None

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
        self._check_vertical_fields()
        # The ends, the flight and in 3-D the band at the ends and the map on the grid, checked by
        # the core as every plan's problem is (the margin and weights are the plan's).
        _core.Problem(
            self.planning_world,
            self.start,
            self.goal,
            self.start_time,
            self.uav_speed,
            0.0,
            None,
            self.vertical_limits(0.0, 0.0) if self.is_3d else None,
        )

    def _check_vertical_fields(self) -> None:
        """The 3-D fields: types and ranges here, the band at the ends and the map on the grid in the
        core (``_core.Problem``)."""
        if self.terrain is None:
            for name in scenario_file.VERTICAL_KEYS:
                if getattr(self, name) is not None:
                    raise InvalidScenarioError(
                        f"{name} = {getattr(self, name)!r}: needs terrain (a 3-D scenario)"
                    )
            return
        if not isinstance(self.terrain, Dem):
            raise InvalidScenarioError(f"terrain = {self.terrain!r}: must be a Dem (uavpso_rs.terrain.Dem)")
        if self.altitude_amsl_m is not None:
            raise InvalidScenarioError(
                f"altitude_amsl_m = {self.altitude_amsl_m!r}: a 3-D scenario plans its altitude (give None)"
            )
        if self.terrain.georeference is not None and self.origin is None:
            raise InvalidScenarioError(
                "terrain: a georeferenced DEM needs the scenario's origin to be placed"
            )
        if self.agl_limits_m is not None:
            try:
                low, high = self.agl_limits_m
            except (TypeError, ValueError):
                raise InvalidScenarioError(
                    f"agl_limits_m = {self.agl_limits_m!r}: must be (low, high) m"
                ) from None
            low, high = number("agl_limits_m[0]", low), number("agl_limits_m[1]", high)
            if not (math.isfinite(low) and low >= 0.0 and high > low):
                raise InvalidScenarioError(
                    f"agl_limits_m = {(low, high)!r}: must be finite low >= 0 below high (high may be inf)"
                )
            object.__setattr__(self, "agl_limits_m", (low, high))
        for name in ("start_altitude_m", "goal_altitude_m"):
            if getattr(self, name) is not None:
                v = number(name, getattr(self, name))
                if not math.isfinite(v):
                    raise InvalidScenarioError(
                        f"{name} = {v!r}: must be finite, or None (ground + band floor)"
                    )
                object.__setattr__(self, name, v)
        for name in ("max_climb_deg", "max_descent_deg"):
            if getattr(self, name) is not None:
                v = number(name, getattr(self, name))
                if not 0.0 < v <= MAX_GRADIENT_DEG:
                    raise InvalidScenarioError(
                        f"{name} = {v!r}: must be in (0, {MAX_GRADIENT_DEG:g}] degrees"
                    )
                object.__setattr__(self, name, v)
        if self.preferred_agl_m is not None:
            v = number("preferred_agl_m", self.preferred_agl_m)
            low, high = self.band_m
            if not (math.isfinite(v) and low <= v <= high):
                raise InvalidScenarioError(
                    f"preferred_agl_m = {v!r}: must lie within agl_limits_m = ({low:g}, {high:g}) m"
                )
            object.__setattr__(self, "preferred_agl_m", v)

    @property
    def is_3d(self) -> bool:
        """Whether altitude is planned too (the scenario has terrain)."""
        return self.terrain is not None

    @property
    def band_m(self) -> tuple[float, float]:
        """The band above the ground (low, high) m a 3-D flight stays in."""
        return self.agl_limits_m if self.agl_limits_m is not None else (0.0, math.inf)

    @cached_property
    def core_terrain(self) -> _core.Terrain:
        """The ground grid the core plans over (3-D only; built once)."""
        if self.terrain is None:
            raise InvalidScenarioError("terrain = None: a 2-D scenario has no ground grid")
        (x0, y0), (dx, dy), top, bottom = self.terrain.core_grid(self.origin)
        return _core.Terrain((x0, y0), (dx, dy), np.ascontiguousarray(top), np.ascontiguousarray(bottom))

    def ground_m(self, points: npt.ArrayLike) -> FloatArray:
        """The (highest) ground under each point (N, 2) km, m AMSL (3-D only; NaN off the grid)."""
        pts = np.ascontiguousarray(points_array("points", points))
        return np.asarray(self.core_terrain.ground_at(pts))

    @property
    def start_altitude(self) -> float:
        """The altitude (m AMSL) a 3-D flight starts at: ``start_altitude_m``, else the ground plus
        the band's floor (the highest ground of the cells the start touches, and a millimetre
        above the floor on a cell's edge, where the exact check reads the next cell's band a
        rounding allowance early)."""
        if self.start_altitude_m is not None:
            return self.start_altitude_m
        return self._end_floor(self.start)

    @property
    def goal_altitude(self) -> float:
        """The altitude (m AMSL) a 3-D flight ends at (as :attr:`start_altitude`)."""
        if self.goal_altitude_m is not None:
            return self.goal_altitude_m
        return self._end_floor(self.goal)

    def _end_floor(self, p: tuple[float, float]) -> float:
        pts = np.array([p], dtype=np.float64)
        return float(self.core_terrain.end_floor(pts, self.band_m[0])[0])

    def derived(self, key: tuple, build: Callable[[], Any]) -> Any:
        """A value the layers above derive from this scenario alone (a plan's guidance, say), built
        once per ``key`` and kept with it (never pickled): the scenario is a value, so it never goes
        stale."""
        cache = self.__dict__.setdefault("_derived", {})
        if key not in cache:
            cache[key] = build()
        return cache[key]

    def has_derived(self, key: tuple) -> bool:
        """Whether :meth:`derived` already holds ``key``."""
        return key in self.__dict__.get("_derived", {})

    def problem(self, config: PlannerConfig | None = None) -> _core.Problem:
        """The planning query of this scenario under ``config`` (defaults if ``None``): its planning
        world, ends, start time, speed, ``config``'s margin and weights and, in 3-D, the vertical
        part; validated once and built once per margin, weights and vertical settings. Every plan,
        cost and track check of this scenario goes through it (:func:`uavpso_rs.plan`)."""
        config = config or PlannerConfig()
        key = (
            "problem",
            config.safety_margin,
            config.weights(),
            config.vertical_margin_m,
            config.weight_climb,
            config.weight_height,
        )
        return self.derived(
            key,
            lambda: _core.Problem(
                self.planning_world,
                self.start,
                self.goal,
                self.start_time,
                self.uav_speed,
                config.safety_margin,
                config.weights(),
                self.vertical_limits(config.vertical_margin_m, config.weight_climb, config.weight_height)
                if self.is_3d
                else None,
            ),
        )

    def vertical_limits(
        self, vertical_margin_m: float, weight_climb: float, weight_height: float = 1.0
    ) -> _core.VerticalLimits:
        """The core's vertical part of this 3-D scenario for a plan's vertical margin, climb weight
        and preferred height's weight (built once per setting)."""
        key = (vertical_margin_m, weight_climb, weight_height)
        cache = self.__dict__.setdefault("_vertical_cache", {})
        if key not in cache:
            bounded = [t for t in self.threats if t.bounded]
            floors = np.array(
                [-math.inf if t.floor_m is None else t.floor_m for t in bounded], dtype=np.float64
            )
            ceilings = np.array(
                [math.inf if t.ceiling_m is None else t.ceiling_m for t in bounded], dtype=np.float64
            )
            cache[key] = _core.VerticalLimits(
                self.core_terrain,
                self.band_m,
                self.max_climb_deg if self.max_climb_deg is not None else MAX_GRADIENT_DEG,
                self.max_descent_deg if self.max_descent_deg is not None else MAX_GRADIENT_DEG,
                self.start_altitude,
                self.goal_altitude,
                float(vertical_margin_m),
                float(weight_climb),
                _world_of(self.bounds, bounded, []),
                floors,
                ceilings,
                self.preferred_agl_m,
                float(weight_height),
            )
        return cache[key]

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
            self.terrain,
            self.agl_limits_m,
            self.start_altitude_m,
            self.goal_altitude_m,
            self.max_climb_deg,
            self.max_descent_deg,
            self.preferred_agl_m,
        )

    def __eq__(self, other: object) -> bool:
        """Scenarios are values: equal when every field is (the core world is derived)."""
        return isinstance(other, Scenario) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def __getstate__(self) -> dict[str, Any]:
        # The core objects are rebuilt on demand: they do not pickle (process pools send scenarios).
        return {k: v for k, v in self.__dict__.items() if k not in _DERIVED}

    def __setstate__(self, state: dict[str, Any]) -> None:
        for k, v in state.items():
            object.__setattr__(self, k, v)

    @cached_property
    def world(self) -> _core.World:
        """The validated core world (built once): every threat, unbounded (the 2-D planner's)."""
        return _world_of(self.bounds, self.threats, self.moving)

    @cached_property
    def planning_world(self) -> _core.World:
        """The world the planner's horizontal search sees: in 3-D the zones without a floor or a
        ceiling (the others are volumes, passed over or under: :meth:`vertical_limits`); in 2-D
        :attr:`world`."""
        if not self.is_3d:
            return self.world
        return _world_of(self.bounds, [t for t in self.threats if not t.bounded], self.moving)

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
            "terrain": self.terrain,
            "agl_limits_m": self.agl_limits_m,
            "start_altitude_m": self.start_altitude_m,
            "goal_altitude_m": self.goal_altitude_m,
            "max_climb_deg": self.max_climb_deg,
            "max_descent_deg": self.max_descent_deg,
            "preferred_agl_m": self.preferred_agl_m,
        }
        values.update(changes)
        return Scenario(**values)

    def _geodetic_origin(self, what: str) -> Origin:
        if self.origin is None:
            raise InvalidScenarioError(f"origin = None: {what} needs the scenario's geodetic origin")
        return self.origin

    def to_geodetic(self, points_km: npt.ArrayLike, altitudes_m: npt.ArrayLike | None = None) -> FloatArray:
        """(N, 2) local km -> (N, 2) WGS-84 latitude and longitude, degrees (needs ``origin``); with
        ``altitudes_m`` (N,), a 3-D track's (``PlanResult.altitude_m``) -> (N, 3) with the altitude,
        m AMSL."""
        return _to_geodetic(points_km, self._geodetic_origin("to_geodetic"), altitudes_m)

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
        dem = fields.get("terrain")
        ground = (lambda box: dem.ground_range(box, origin)) if isinstance(dem, Dem) else None
        threats, roles = geojson.threats_and_points(doc, origin, ground)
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

    def to_geojson(self, origin: Origin | None = None) -> dict[str, Any]:
        """The scenario as a GeoJSON FeatureCollection (longitude, latitude; in the frame of ``origin``
        when given, else of the scenario's own): every threat, the start and the goal, and the local
        frame in a ``uavpso_rs`` member, so that :meth:`from_geojson` reads it back. Moving obstacles
        and simulation settings are not written."""
        origin = check_origin(origin) if origin is not None else self._geodetic_origin("to_geojson")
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
        threats = [CircleThreat(x, y, r) for x, y, r in _core.paper_threats()]  # the core's copy
        return cls(start=(0.0, 0.0), goal=(100.0, 100.0), threats=threats, name="paper")

    @classmethod
    def from_file(cls, path: str | Path) -> Scenario:
        """Reads a TOML scenario file (format: :mod:`uavpso_rs.scenario_file`)."""
        return cls(**scenario_file.read(path))

    @classmethod
    def from_text(cls, text: str, name: str = "file", source: str = "<text>") -> Scenario:
        """A scenario from TOML text; ``name`` is its default name, ``source`` names it in errors."""
        return cls(**scenario_file.parse(text, name, source))

    def to_file(self, path: str | Path) -> Path:
        """Writes this scenario as a TOML file that :meth:`from_file` reads back to an equal one."""
        return scenario_file.write(self, path)

    def to_text(self) -> str:
        """This scenario as TOML text (:meth:`from_text` reads it back)."""
        return scenario_file.text_of(self)
