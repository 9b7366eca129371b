"""Scenario files: TOML that users write and read.

```toml
name = "my-map"
start = [0.0, 0.0]            # km
goal = [100.0, 100.0]
bounds = [0.0, 100.0, 0.0, 100.0]
uav_speed = 0.1               # km/s
start_time = 0.0              # s
origin = [47.3977, 8.5456, 488.0]   # optional: WGS-84 lat, lon (deg), alt (m) of the local (0, 0)
altitude_amsl_m = 800.0       # optional (needs origin): flight altitude above mean sea level
min_turn_radius_km = 1.8      # optional: the vehicle's tightest turn (100 m/s at 30 deg of bank)
start_heading_rad = 0.785     # optional: the heading at the start (counter-clockwise from east)
agl_limits_m = [30.0, 120.0]  # 3-D (with [terrain]): the band above the ground, m (inf: no ceiling)
max_climb_deg = 15.0          # 3-D: climb and descent limits
max_descent_deg = 15.0
start_altitude_m = 760.0      # 3-D, optional: AMSL (default: the ground there + the band's floor)
goal_altitude_m = 430.0
preferred_agl_m = 90.0        # 3-D, optional: the height above the ground to fly at where it can

[terrain]                     # 3-D: a DEM (.npz or GeoTIFF), relative to this file
file = "my-map.terrain.npz"

[[threats]]
kind = "circle"               # x, y, r
x = 23.0
y = 70.0
r = 12.0

[[threats]]
kind = "ellipse"              # x, y, a, b, angle (rad, counter-clockwise from +x)
x = 60.0
y = 30.0
a = 8.0
b = 3.0
angle = 0.5

[[threats]]
kind = "polygon"              # a simple polygon, convex or not, either orientation (km)
vertices = [[40.0, 80.0], [55.0, 80.0], [55.0, 95.0], [48.0, 88.0], [40.0, 95.0]]
floor_m = 300.0               # optional on any threat: its floor and ceiling, m AMSL (3-D)
ceiling_m = 1500.0

[[moving]]                    # true motion: sampled positions ...
radius = 3.0
positions = [[10.0, 50.0], [12.0, 50.0]]
t0 = 0.0
dt = 10.0
altitudes_m = [300.0, 320.0]  # optional: 3-D traffic, m AMSL at each position
half_height_m = 76.0          # optional: the half-height of its cylinder (with altitudes)

[[moving]]                    # ... or a constant velocity, optionally turning
radius = 2.0
start = [80.0, 20.0]
velocity = [-0.05, 0.02]      # km/s
turn_rate = 0.0               # rad/s, counter-clockwise
duration = 3000.0             # s (then it keeps its last velocity)
detectable_from_s = 600.0     # optional: a pop-up, invisible to the sensor before this time

[simulation]                  # any SimulationSettings field
period_s = 1.0
budget_fraction = 0.05
sensor_range_km = 25.0
```
Every error names the field (``threats[1].r``) and the value.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .dem import Dem, load_dem, save_npz
from .errors import InvalidScenarioError
from .moving import MovingObstacle
from .settings import SimulationSettings
from .threats import CircleThreat, EllipseThreat, PolygonThreat, Threat

if TYPE_CHECKING:  # for annotations only: the scenario model reads files through this module
    from .scenario import Scenario

MAX_FILE_BYTES = 10_000_000
MAX_POSITIONS = 200_000
#: A scenario's 3-D fields besides its terrain (each needs one), in the order files write them.
VERTICAL_KEYS = (
    "agl_limits_m",
    "start_altitude_m",
    "goal_altitude_m",
    "max_climb_deg",
    "max_descent_deg",
    "preferred_agl_m",
)
_TOP = {
    "name",
    "start",
    "goal",
    "bounds",
    "uav_speed",
    "start_time",
    "threats",
    "moving",
    "simulation",
    "origin",
    "altitude_amsl_m",
    "min_turn_radius_km",
    "start_heading_rad",
    "terrain",
    *VERTICAL_KEYS,
}
#: Keys every threat table may add: its vertical limits (3-D).
_LIMITS = {"floor_m", "ceiling_m"}


def _check_keys(where: str, table: object, allowed: set[str], required: set[str]) -> dict[str, Any]:
    if not isinstance(table, dict):
        raise InvalidScenarioError(f"{where} = {table!r}: must be a table")
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise InvalidScenarioError(
            f"{where}.{unknown[0]}: unknown key (allowed: {', '.join(sorted(allowed))})"
        )
    missing = sorted(required - set(table))
    if missing:
        raise InvalidScenarioError(f"{where}.{missing[0]}: missing")
    return table


def _num(where: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidScenarioError(f"{where} = {value!r}: must be a number")
    return float(value)


def _pair(where: str, value: object) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise InvalidScenarioError(f"{where} = {value!r}: must be a pair [x, y]")
    return (_num(f"{where}[0]", value[0]), _num(f"{where}[1]", value[1]))


def _threat(i: int, t: object) -> Threat:
    where = f"threats[{i}]"
    try:
        return _make_threat(where, t)
    except InvalidScenarioError as exc:
        # The constructors name their own fields (threat.r); a file names the table (threats[2].r).
        raise InvalidScenarioError(str(exc).replace("threat.", f"{where}.", 1)) from None


def _make_threat(where: str, t: object) -> Threat:
    kind = t.get("kind", "circle") if isinstance(t, dict) else None
    if isinstance(t, dict):
        limits = {k: _num(f"{where}.{k}", t[k]) for k in _LIMITS if k in t}
    if kind == "circle":
        t = _check_keys(where, t, {"kind", "x", "y", "r", *_LIMITS}, {"x", "y", "r"})
        return CircleThreat(*(_num(f"{where}.{k}", t[k]) for k in ("x", "y", "r")), **limits)
    if kind == "ellipse":
        t = _check_keys(where, t, {"kind", "x", "y", "a", "b", "angle", *_LIMITS}, {"x", "y", "a", "b"})
        values = [_num(f"{where}.{k}", t[k]) for k in ("x", "y", "a", "b")]
        return EllipseThreat(*values, _num(f"{where}.angle", t.get("angle", 0.0)), **limits)
    if kind == "polygon":
        t = _check_keys(where, t, {"kind", "vertices", *_LIMITS}, {"vertices"})
        vertices = t["vertices"]
        if not isinstance(vertices, list) or len(vertices) > MAX_POSITIONS:
            raise InvalidScenarioError(f"{where}.vertices: must be a list of at most {MAX_POSITIONS} pairs")
        rows = [_pair(f"{where}.vertices[{k}]", v) for k, v in enumerate(vertices)]
        return PolygonThreat(tuple(rows), **limits)
    if not isinstance(t, dict):
        raise InvalidScenarioError(f"{where} = {t!r}: must be a table")
    raise InvalidScenarioError(f"{where}.kind = {kind!r}: must be 'circle', 'ellipse' or 'polygon'")


def _moving(i: int, m: object) -> MovingObstacle:
    try:
        return _make_moving(f"moving[{i}]", m)
    except InvalidScenarioError as exc:
        # The constructor names its own fields (moving.radius); a file names the table (moving[2].radius).
        raise InvalidScenarioError(str(exc).replace("moving.", f"moving[{i}].", 1)) from None


def _make_moving(where: str, m: object) -> MovingObstacle:
    detectable = m.get("detectable_from_s") if isinstance(m, dict) else None
    detectable = None if detectable is None else _num(f"{where}.detectable_from_s", detectable)
    sampled = {"radius", "positions", "t0", "dt", "detectable_from_s", "altitudes_m", "half_height_m"}
    kinematic = {"radius", "start", "velocity", "turn_rate", "duration", "t0", "detectable_from_s"}
    if isinstance(m, dict) and "positions" in m:
        m = _check_keys(where, m, sampled, {"radius", "positions"})
        pos = m["positions"]
        if not isinstance(pos, list) or not pos or len(pos) > MAX_POSITIONS:
            raise InvalidScenarioError(f"{where}.positions: must be a list of 1 to {MAX_POSITIONS} pairs")
        rows = [_pair(f"{where}.positions[{k}]", p) for k, p in enumerate(pos)]
        altitudes = m.get("altitudes_m")
        if altitudes is not None:
            if not isinstance(altitudes, list):
                raise InvalidScenarioError(f"{where}.altitudes_m = {altitudes!r}: must be a list of numbers")
            altitudes = [_num(f"{where}.altitudes_m[{k}]", a) for k, a in enumerate(altitudes)]
        half_height = m.get("half_height_m")
        return MovingObstacle(
            rows,
            _num(f"{where}.radius", m["radius"]),
            _num(f"{where}.t0", m.get("t0", 0.0)),
            _num(f"{where}.dt", m.get("dt", 1.0)),
            detectable,
            altitudes,
            None if half_height is None else _num(f"{where}.half_height_m", half_height),
        )
    m = _check_keys(where, m, kinematic, {"radius", "start", "velocity"})
    start = np.array(_pair(f"{where}.start", m["start"]))
    velocity = np.array(_pair(f"{where}.velocity", m["velocity"]))
    turn = _num(f"{where}.turn_rate", m.get("turn_rate", 0.0))
    duration = _num(f"{where}.duration", m.get("duration", 3600.0))
    if not (math.isfinite(duration) and 0 < duration <= MAX_POSITIONS):
        raise InvalidScenarioError(f"{where}.duration = {duration!r}: must be in (0, {MAX_POSITIONS}] s")
    if turn == 0.0:
        rows = np.array([start, start + velocity * duration])
        dt = duration
    else:
        # Sample the arc each second: the motion model is linear between samples.
        t = np.arange(0.0, duration + 1.0, 1.0)
        heading0 = math.atan2(velocity[1], velocity[0])
        speed = float(np.hypot(*velocity))
        radius_turn = speed / turn
        ang = heading0 + turn * t
        rows = np.column_stack(
            [
                start[0] + radius_turn * (np.sin(ang) - math.sin(heading0)),
                start[1] - radius_turn * (np.cos(ang) - math.cos(heading0)),
            ]
        )
        dt = 1.0
    return MovingObstacle(
        rows, _num(f"{where}.radius", m["radius"]), _num(f"{where}.t0", m.get("t0", 0.0)), dt, detectable
    )


def from_dict(data: dict[str, Any], default_name: str = "file", base: Path | None = None) -> dict[str, Any]:
    """The :class:`~uavpso_rs.scenario.Scenario` fields of parsed TOML data (each checked here,
    naming its key; the scenario's own rules when it is made from them); a terrain file is read
    relative to ``base`` (the file's folder; default: the working directory)."""
    data = _check_keys("scenario", data, _TOP, {"start", "goal"})
    threats = data.get("threats", [])
    moving = data.get("moving", [])
    if not isinstance(threats, list):
        raise InvalidScenarioError(f"threats = {threats!r}: must be an array of tables")
    if not isinstance(moving, list):
        raise InvalidScenarioError(f"moving = {moving!r}: must be an array of tables")
    sim = data.get("simulation", {})
    fields = {f.name for f in dataclasses.fields(SimulationSettings)}
    sim = _check_keys("simulation", sim, fields, set())
    bounds = data.get("bounds", [0.0, 100.0, 0.0, 100.0])
    if not isinstance(bounds, list) or len(bounds) != 4:
        raise InvalidScenarioError(f"bounds = {bounds!r}: must be [xmin, xmax, ymin, ymax]")
    name = data.get("name", default_name)
    if not isinstance(name, str):
        raise InvalidScenarioError(f"name = {name!r}: must be a string")
    return dict(
        start=_pair("start", data["start"]),
        goal=_pair("goal", data["goal"]),
        threats=[_threat(i, t) for i, t in enumerate(threats)],
        bounds=tuple(_num(f"bounds[{k}]", v) for k, v in enumerate(bounds)),
        uav_speed=_num("uav_speed", data.get("uav_speed", 0.1)),
        moving=[_moving(i, m) for i, m in enumerate(moving)],
        start_time=_num("start_time", data.get("start_time", 0.0)),
        name=name,
        simulation=SimulationSettings(**sim),
        origin=_origin(data["origin"]) if "origin" in data else None,
        altitude_amsl_m=_optional(data, "altitude_amsl_m"),
        min_turn_radius_km=_optional(data, "min_turn_radius_km"),
        start_heading_rad=_optional(data, "start_heading_rad"),
        terrain=_terrain(data["terrain"], base) if "terrain" in data else None,
        agl_limits_m=_pair("agl_limits_m", data["agl_limits_m"]) if "agl_limits_m" in data else None,
        start_altitude_m=_optional(data, "start_altitude_m"),
        goal_altitude_m=_optional(data, "goal_altitude_m"),
        max_climb_deg=_optional(data, "max_climb_deg"),
        max_descent_deg=_optional(data, "max_descent_deg"),
        preferred_agl_m=_optional(data, "preferred_agl_m"),
    )


def _terrain(table: object, base: Path | None) -> Dem:
    """The DEM a ``[terrain]`` table names (``file``, relative to ``base``)."""
    t = _check_keys("terrain", table, {"file"}, {"file"})
    name = t["file"]
    if not isinstance(name, str) or not name:
        raise InvalidScenarioError(f"terrain.file = {name!r}: must be a file name")
    path = (base or Path.cwd()) / name
    if not path.is_file():
        raise InvalidScenarioError(f"terrain.file = {name!r}: no such file ({path})")
    return load_dem(path)


def _optional(data: dict[str, Any], key: str) -> float | None:
    return _num(key, data[key]) if key in data else None


def _origin(value: object) -> tuple[float, float, float]:
    if not isinstance(value, list) or len(value) != 3:
        raise InvalidScenarioError(f"origin = {value!r}: must be [lat_deg, lon_deg, alt_m]")
    lat, lon, alt = (_num(f"origin[{k}]", v) for k, v in enumerate(value))
    return lat, lon, alt


def read(path: str | Path) -> dict[str, Any]:
    """The scenario fields of a file (see the module docstring for the format)."""
    p = Path(path)
    try:
        size = p.stat().st_size
    except OSError as exc:
        raise InvalidScenarioError(f"file = {str(p)!r}: {exc.strerror}") from None
    if size > MAX_FILE_BYTES:
        raise InvalidScenarioError(f"file = {str(p)!r}: {size} bytes, more than {MAX_FILE_BYTES}")
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise InvalidScenarioError(f"file = {str(p)!r}: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise InvalidScenarioError(f"file = {str(p)!r}: not UTF-8 text ({exc})") from None
    return parse(text, name=p.stem, source=str(p), base=p.parent)


def parse(text: str, name: str = "file", source: str = "<text>", base: Path | None = None) -> dict[str, Any]:
    """The scenario fields of TOML text; ``name`` is the default name, ``source`` names it in errors,
    ``base`` is where a terrain file is looked for."""
    if not isinstance(text, str):
        raise InvalidScenarioError(f"text = {type(text).__name__}: must be a str")
    if len(text) > MAX_FILE_BYTES:
        raise InvalidScenarioError(f"file = {source!r}: {len(text)} characters, more than {MAX_FILE_BYTES}")
    try:
        # Deeply nested arrays or tables exhaust tomllib's recursion: a malformed file, not a crash.
        data = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, RecursionError) as exc:
        raise InvalidScenarioError(f"file = {source!r}: not valid TOML ({exc})") from None
    return from_dict(data, default_name=name, base=base)


def _fmt(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)  # TOML basic strings take JSON's escapes
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return repr(float(v))


def text_of(scenario: Scenario, terrain_file: str | None = None) -> str:
    """``scenario`` as TOML text that :func:`parse` reads back to the same fields; a 3-D scenario's
    text names its DEM's file, ``terrain_file`` (which :func:`write` writes beside it)."""
    if scenario.terrain is not None and terrain_file is None:
        raise InvalidScenarioError("terrain: a 3-D scenario's text names its DEM's file: use to_file")
    lines = [
        f"name = {_fmt(scenario.name)}",
        f"start = {_fmt(scenario.start)}",
        f"goal = {_fmt(scenario.goal)}",
        f"bounds = {_fmt(scenario.bounds)}",
        f"uav_speed = {_fmt(scenario.uav_speed)}",
        f"start_time = {_fmt(scenario.start_time)}",
    ]
    if scenario.origin is not None:
        lines.append(f"origin = {_fmt(scenario.origin)}")
    for key in ("altitude_amsl_m", "min_turn_radius_km", "start_heading_rad", *VERTICAL_KEYS):
        if getattr(scenario, key) is not None:
            lines.append(f"{key} = {_fmt(getattr(scenario, key))}")
    if terrain_file is not None:
        lines += ["\n[terrain]", f"file = {_fmt(terrain_file)}"]
    for t in scenario.threats:
        lines.append("\n[[threats]]")
        if isinstance(t, CircleThreat):
            lines += ['kind = "circle"', f"x = {t.x!r}", f"y = {t.y!r}", f"r = {t.r!r}"]
        elif isinstance(t, PolygonThreat):
            lines += ['kind = "polygon"', f"vertices = {_fmt([list(v) for v in t.vertices])}"]
        else:
            lines += [
                'kind = "ellipse"',
                f"x = {t.x!r}",
                f"y = {t.y!r}",
                f"a = {t.a!r}",
                f"b = {t.b!r}",
                f"angle = {t.angle!r}",
            ]
        lines += [f"{k} = {_fmt(getattr(t, k))}" for k in sorted(_LIMITS) if getattr(t, k) is not None]
    for m in scenario.moving:
        lines += [
            "\n[[moving]]",
            f"radius = {m.radius!r}",
            f"t0 = {m.t0!r}",
            f"dt = {m.dt!r}",
            f"positions = {_fmt([list(map(float, p)) for p in m.positions])}",
        ]
        if m.detectable_from_s is not None:
            lines.append(f"detectable_from_s = {m.detectable_from_s!r}")
        if m.altitudes_m is not None:
            lines.append(f"altitudes_m = {_fmt([float(a) for a in m.altitudes_m])}")
        if m.half_height_m is not None:
            lines.append(f"half_height_m = {m.half_height_m!r}")
    lines.append("\n[simulation]")
    for f in dataclasses.fields(SimulationSettings):
        value = getattr(scenario.simulation, f.name)
        if value is not None:
            plain_int = isinstance(value, int) and not isinstance(value, bool)
            lines.append(f"{f.name} = {value if plain_int else _fmt(value)}")
    return "\n".join(lines) + "\n"


def write(scenario: Scenario, path: str | Path) -> Path:
    """Writes ``scenario`` as a file that :func:`read` reads back to the same fields."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    terrain_file = None
    if scenario.terrain is not None:
        terrain_file = f"{out.stem}.terrain.npz"
        save_npz(scenario.terrain, out.parent / terrain_file)
    out.write_text(text_of(scenario, terrain_file), encoding="utf-8")
    return out
