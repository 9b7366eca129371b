"""Mission export: CSV, GeoJSON, QGroundControl ``.plan`` and ``QGC WPL 110``.

Local coordinates are km east (x) and north (y) of a geodetic ``origin = (lat, lon, alt_m)``; they are
mapped to latitude and longitude on the WGS-84 ellipsoid with ``pymap3d`` (east-north-up to geodetic),
a well-kept library that gets the ellipsoid right where a flat-earth formula drifts.

Waypoints: a flight controller flies straight lines between them, so the dense smoothed track is
thinned (Douglas-Peucker) only as far as the thinned polyline keeps the track's clearance, checked
exactly against the scenario; without a scenario the track is exported as it is.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pymap3d

from .errors import InvalidConfigError
from .scenario import CircleThreat, PolygonThreat, Scenario, Threat, points_array

FloatArray = npt.NDArray[np.float64]

MAV_CMD_NAV_WAYPOINT = 16
MAV_FRAME_GLOBAL = 0
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3


def _origin(origin: tuple[float, float, float]) -> tuple[float, float, float]:
    try:
        lat, lon, alt = (float(v) for v in origin)
    except (TypeError, ValueError):
        raise InvalidConfigError(f"origin = {origin!r}: must be (lat, lon, alt_m)") from None
    if not (-90 <= lat <= 90 and -180 <= lon <= 180 and math.isfinite(alt)):
        raise InvalidConfigError(f"origin = {origin!r}: latitude in [-90, 90], longitude in [-180, 180]")
    return lat, lon, alt


def to_geodetic(points_km: npt.ArrayLike, origin: tuple[float, float, float]) -> FloatArray:
    """(N, 2) local km east and north -> (N, 2) latitude and longitude in degrees.

    Local x, y are the east and north coordinates (in the origin's ENU frame) of points at the
    origin's ellipsoidal height, not on the tangent plane, which at 100 km is some 800 m above it;
    so :func:`to_local` inverts this exactly."""
    lat0, lon0, alt0 = _origin(origin)
    p = points_array("points_km", points_km) * 1000.0
    up = np.zeros(len(p))
    for _ in range(4):  # the height error shrinks by (distance / earth radius)^2 per step
        lat, lon, h = pymap3d.enu2geodetic(p[:, 0], p[:, 1], up, lat0, lon0, alt0)
        up -= h - alt0
    return np.column_stack([lat, lon])


def to_local(latlon: npt.ArrayLike, origin: tuple[float, float, float]) -> FloatArray:
    """(N, 2) latitude and longitude in degrees -> (N, 2) local km east and north (the inverse)."""
    lat0, lon0, alt0 = _origin(origin)
    g = points_array("latlon", latlon)
    e, n, _ = pymap3d.geodetic2enu(g[:, 0], g[:, 1], np.full(len(g), alt0), lat0, lon0, alt0)
    return np.column_stack([e, n]) / 1000.0


def _douglas_peucker(p: FloatArray, tolerance: float) -> list[int]:
    keep = {0, len(p) - 1}
    stack = [(0, len(p) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = p[i], p[j]
        ab = b - a
        den = float(ab @ ab)
        rel = p[i + 1 : j] - a
        t = np.clip(rel @ ab / den, 0, 1) if den > 0 else np.zeros(len(rel))
        d = np.linalg.norm(rel - np.outer(t, ab), axis=1)
        k = int(np.argmax(d))
        if d[k] > tolerance:
            keep.add(i + 1 + k)
            stack += [(i, i + 1 + k), (i + 1 + k, j)]
    return sorted(keep)


def waypoints(
    path: npt.ArrayLike, scenario: Scenario | None = None, margin: float = 0.0, tolerance_km: float = 0.05
) -> FloatArray:
    """The fewest vertices of ``path`` (Douglas-Peucker, from ``tolerance_km`` down) whose straight
    legs keep ``margin`` from every threat of ``scenario`` (checked exactly); ``path`` itself when no
    thinning keeps it, or when no scenario is given."""
    p = np.ascontiguousarray(points_array("path", path))
    if scenario is None or len(p) <= 2:
        return p.copy()
    world = scenario.replace(moving=()).world
    tol = tolerance_km
    while tol > 1e-4:
        thin = p[_douglas_peucker(p, tol)]
        if world.path_clearance(thin, 0.0, 1.0) >= margin and world.bounds_margin(thin) >= 0:
            return thin
        tol /= 2
    return p.copy()


def to_csv(path: npt.ArrayLike, file: str | Path, origin: tuple[float, float, float] | None = None) -> Path:
    """Writes ``x_km,y_km`` (and ``lat,lon`` with an origin) per track point."""
    p = points_array("path", path)
    out = Path(file)
    if origin is None:
        np.savetxt(out, p, delimiter=",", header="x_km,y_km", comments="", fmt="%.9f")
    else:
        g = to_geodetic(p, origin)
        np.savetxt(
            out,
            np.column_stack([p, g]),
            delimiter=",",
            header="x_km,y_km,lat_deg,lon_deg",
            comments="",
            fmt=["%.9f", "%.9f", "%.9f", "%.9f"],
        )
    return out


def _threat_polygon(t: Threat, sides: int = 72) -> FloatArray:
    """The threat's outline as a closed ring (a polygon threat is itself)."""
    if isinstance(t, PolygonThreat):
        return np.vstack([t.array, t.array[:1]])
    th = np.linspace(0, 2 * math.pi, sides + 1)
    if isinstance(t, CircleThreat):
        return np.column_stack([t.x + t.r * np.cos(th), t.y + t.r * np.sin(th)])
    c, s = math.cos(t.angle), math.sin(t.angle)
    lx, ly = t.a * np.cos(th), t.b * np.sin(th)
    return np.column_stack([t.x + c * lx - s * ly, t.y + s * lx + c * ly])


def to_geojson(
    path: npt.ArrayLike, origin: tuple[float, float, float], scenario: Scenario | None = None
) -> dict:
    """A FeatureCollection: the track as a LineString, each threat as a Polygon (lon, lat order)."""

    def ring(points: FloatArray) -> list[list[float]]:
        g = to_geodetic(points, origin)
        return [[float(lon), float(lat)] for lat, lon in g]

    features: list[dict[str, Any]] = [
        {
            "type": "Feature",
            "properties": {"kind": "track"},
            "geometry": {"type": "LineString", "coordinates": ring(points_array("path", path))},
        }
    ]
    for i, t in enumerate(scenario.threats if scenario else ()):
        features.append(
            {
                "type": "Feature",
                "properties": {"kind": "threat", "index": i},
                "geometry": {"type": "Polygon", "coordinates": [ring(_threat_polygon(t))]},
            }
        )
    return {"type": "FeatureCollection", "features": features}


def to_qgc_plan(
    path: npt.ArrayLike,
    origin: tuple[float, float, float],
    altitude_m: float = 100.0,
    cruise_speed_ms: float = 25.0,
    scenario: Scenario | None = None,
) -> dict:
    """A QGroundControl ``.plan`` (JSON): one ``SimpleItem`` ``MAV_CMD_NAV_WAYPOINT`` (16) per waypoint,
    in ``MAV_FRAME_GLOBAL_RELATIVE_ALT`` (3) at ``altitude_m`` above home, home at the path's start."""
    if not (math.isfinite(altitude_m) and altitude_m > 0):
        raise InvalidConfigError(f"altitude_m = {altitude_m!r}: must be finite and > 0")
    wp = waypoints(path, scenario)
    g = to_geodetic(wp, origin)
    home_alt = _origin(origin)[2]
    items = []
    for k, (lat, lon) in enumerate(g):
        items.append(
            {
                "AMSLAltAboveTerrain": None,
                "Altitude": altitude_m,
                "AltitudeMode": 1,
                "autoContinue": True,
                "command": MAV_CMD_NAV_WAYPOINT,
                "doJumpId": k + 1,
                "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT,
                "params": [0, 0, 0, None, float(lat), float(lon), altitude_m],
                "type": "SimpleItem",
            }
        )
    return {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "QGroundControl",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "rallyPoints": {"points": [], "version": 2},
        "mission": {
            "cruiseSpeed": cruise_speed_ms,
            "hoverSpeed": 5,
            "firmwareType": 12,
            "vehicleType": 1,
            "globalPlanAltitudeMode": 1,
            "version": 2,
            "items": items,
            "plannedHomePosition": [float(g[0, 0]), float(g[0, 1]), home_alt],
        },
    }


def to_wpl(
    path: npt.ArrayLike,
    origin: tuple[float, float, float],
    altitude_m: float = 100.0,
    scenario: Scenario | None = None,
) -> str:
    """``QGC WPL 110`` text: item 0 is home (absolute altitude), then one waypoint per line,
    ``INDEX CURRENT FRAME COMMAND P1 P2 P3 P4 LAT LON ALT AUTOCONTINUE``, tab-separated."""
    wp = waypoints(path, scenario)
    g = to_geodetic(wp, origin)
    home_alt = _origin(origin)[2]
    lines = ["QGC WPL 110"]
    lines.append(
        "\t".join(
            map(
                str,
                [
                    0,
                    1,
                    MAV_FRAME_GLOBAL,
                    MAV_CMD_NAV_WAYPOINT,
                    0,
                    0,
                    0,
                    0,
                    f"{g[0, 0]:.8f}",
                    f"{g[0, 1]:.8f}",
                    f"{home_alt:.3f}",
                    1,
                ],
            )
        )
    )
    for k, (lat, lon) in enumerate(g, start=1):
        lines.append(
            "\t".join(
                map(
                    str,
                    [
                        k,
                        0,
                        MAV_FRAME_GLOBAL_RELATIVE_ALT,
                        MAV_CMD_NAV_WAYPOINT,
                        0,
                        0,
                        0,
                        0,
                        f"{lat:.8f}",
                        f"{lon:.8f}",
                        f"{altitude_m:.3f}",
                        1,
                    ],
                )
            )
        )
    return "\n".join(lines) + "\n"


def write(
    path: npt.ArrayLike,
    file: str | Path,
    origin: tuple[float, float, float],
    altitude_m: float = 100.0,
    scenario: Scenario | None = None,
) -> Path:
    """Writes ``path`` in the format given by ``file``'s extension: ``.csv``, ``.geojson``, ``.plan``,
    ``.waypoints`` or ``.txt`` (QGC WPL 110)."""
    out = Path(file)
    suffix = out.suffix.lower()
    out.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".csv":
        return to_csv(path, out, origin)
    if suffix == ".geojson":
        out.write_text(json.dumps(to_geojson(path, origin, scenario), indent=1))
    elif suffix == ".plan":
        out.write_text(json.dumps(to_qgc_plan(path, origin, altitude_m, scenario=scenario), indent=2))
    elif suffix in (".waypoints", ".txt"):
        out.write_text(to_wpl(path, origin, altitude_m, scenario))
    else:
        raise InvalidConfigError(
            f"export = {str(out)!r}: extension must be .csv, .geojson, .plan, .waypoints or .txt"
        )
    return out
