"""The geographic workflow end to end: a GeoTIFF DEM and GeoJSON no-fly zones in, a checked plan and a
QGroundControl mission out.

    python examples/geographic.py [out/]

The GeoTIFF stands in for your own: it is matplotlib's real Jacksboro DEM (north-east Tennessee),
written as a north-up WGS-84 GeoTIFF. Needs the [geo] extra (rasterio, shapely).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import uavpso_rs as up
from uavpso_rs import export, terrain
from uavpso_rs.plots import plot_terrain, save

# Two no-fly zones (longitude, latitude): a restricted area north of the direct route and a town.
ZONES = {
    "type": "FeatureCollection",
    "features": [
        {
            "type": "Feature",
            "properties": {"name": "restricted area"},
            "geometry": {
                "type": "Polygon",
                "coordinates": [
                    [
                        [-84.33, 36.60],
                        [-84.27, 36.60],
                        [-84.27, 36.66],
                        [-84.30, 36.63],
                        [-84.33, 36.66],
                        [-84.33, 36.60],
                    ]
                ],
            },
        },
        {
            "type": "Feature",
            "properties": {"name": "town", "radius_m": 1500},
            "geometry": {"type": "Point", "coordinates": [-84.16, 36.575]},
        },
    ],
}
START, GOAL = (36.5864, -84.405), (36.5859, -84.09)  # (lat, lon)
ALTITUDE_M = 800.0  # above mean sea level: ground at or above it becomes threats


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    terrain.write_geotiff(terrain.jacksboro_dem(), out / "dem.tif")
    (out / "zones.geojson").write_text(json.dumps(ZONES))

    sc = terrain.scenario_from_dem(out / "dem.tif", ALTITUDE_M, start=START, goal=GOAL, name="geographic")
    sc = sc.replace(threats=[*sc.threats, *up.geojson.zones(out / "zones.geojson", sc.origin)])
    result = up.plan(sc, up.PlannerConfig(seed=0, safety_margin=0.1))
    print(
        f"{len(sc.threats)} threats, feasible {result.feasible}, {result.length_km:.1f} km, "
        f"clearance {result.min_clearance_km * 1000:.0f} m"
    )
    export.write(result.path, out / "mission.plan", sc)  # takeoff, speed, waypoints, land, fences
    export.write(result.path, out / "track.geojson", sc)
    print("geodetic start, goal:", sc.to_geodetic(result.path[[0, -1]]).round(5).tolist())
    fig = plot_terrain(terrain.load_dem(out / "dem.tif"), list(sc.threats), ALTITUDE_M, sc, result)
    save(fig, out / "geographic.png")
    print(f"wrote {out / 'mission.plan'}, {out / 'track.geojson'}, {out / 'geographic.png'}")


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "out/geographic"))
