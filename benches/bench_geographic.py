"""The geographic targets, measured: GeoJSON zones in, the geodetic path checked in UTM; a GeoTIFF in,
the DEM sampled along the geodetic path with rasterio.

    .venv/bin/python benches/bench_geographic.py [--seeds 20]

Zones: scenarios/zurich_zones.geojson (4 zones, one with a hole, one a 3 km circle), start and goal
across them, 100 m margin; per seed the gap to the exact shortest path (reference planner) and the
least distance from the path to any zone in UTM zone 32 (pyproj + shapely, zones' holes filled).
Terrain: the real Jacksboro DEM written as a WGS-84 GeoTIFF and warped to UTM zone 16, cut at 800 m
AMSL; per seed the highest cell under the path (sampled every 10 m, in the file's own CRS).
"""

from __future__ import annotations

import argparse
import itertools
import json
import statistics
import tempfile
from pathlib import Path

import numpy as np
import pyproj
import rasterio
import shapely
from rasterio.warp import Resampling, calculate_default_transform, reproject
from rasterio.warp import transform as warp_transform

import uavpso_rs as up
from uavpso_rs import reference, terrain

ROOT = Path(__file__).resolve().parent.parent
START, GOAL = (47.33, 8.40), (47.52, 9.02)
DEM_START, DEM_GOAL = (36.5864, -84.405), (36.5859, -84.09)


def densify(path: np.ndarray, per_leg: int = 50) -> np.ndarray:
    steps = np.linspace(0, 1, per_leg)[:, None]
    return np.vstack([a + (b - a) * steps for a, b in itertools.pairwise(path)])


def zones_in_utm(doc: dict, to_utm: pyproj.Transformer) -> list:
    out = []
    for f in doc["features"]:
        g = f["geometry"]
        if g["type"] == "Point":
            e, n = to_utm.transform(*g["coordinates"])
            out.append(shapely.Point(e, n).buffer(f["properties"]["radius_m"], 256))
        else:
            polys = [g["coordinates"]] if g["type"] == "Polygon" else g["coordinates"]
            out += [shapely.Polygon([to_utm.transform(lon, lat) for lon, lat in p[0]]) for p in polys]
    return out


def geojson_rows(seeds: int) -> None:
    doc = json.loads((ROOT / "scenarios" / "zurich_zones.geojson").read_text())
    sc = up.Scenario.from_geojson(doc, start=START, goal=GOAL)
    exact, _ = reference.shortest_path(sc, safety_margin=0.1)
    to_utm = pyproj.Transformer.from_crs("EPSG:4326", "EPSG:32632", always_xy=True)
    zones = zones_in_utm(doc, to_utm)
    gaps, least, feasible = [], [], 0
    for seed in range(seeds):
        r = up.plan(sc, up.PlannerConfig(seed=seed, safety_margin=0.1))
        feasible += r.feasible
        gaps.append(r.length_km / exact - 1)
        g = sc.to_geodetic(densify(r.path))
        track = shapely.LineString(np.column_stack(to_utm.transform(g[:, 1], g[:, 0])))
        least.append(min(track.distance(z) for z in zones))
    print(
        f"GeoJSON zones: {feasible}/{seeds} feasible; gap to exact median {statistics.median(gaps):.2%}, "
        f"worst {max(gaps):.2%}; least distance to a zone in UTM {min(least):.1f} m (margin 100 m)"
    )


def write_tiffs(folder: Path) -> list[Path]:
    dem = terrain.jacksboro_dem()
    geo_tif = terrain.write_geotiff(dem, folder / "geo.tif")
    with rasterio.open(geo_tif) as ds:
        z, transform, profile = ds.read(1), ds.transform, ds.profile
    bounds = rasterio.transform.array_bounds(z.shape[0], z.shape[1], transform)
    t, w, h = calculate_default_transform("EPSG:4326", "EPSG:32616", z.shape[1], z.shape[0], *bounds)
    out = np.full((h, w), -32768.0, dtype=np.float32)
    reproject(
        z,
        out,
        src_transform=transform,
        src_crs="EPSG:4326",
        dst_transform=t,
        dst_crs="EPSG:32616",
        resampling=Resampling.nearest,
        src_nodata=-32768.0,
        dst_nodata=-32768.0,
    )
    with rasterio.open(
        folder / "utm.tif", "w", **(profile | {"crs": "EPSG:32616", "transform": t, "width": w, "height": h})
    ) as ds:
        ds.write(out, 1)
    return [folder / "geo.tif", folder / "utm.tif"]


def geotiff_rows(seeds: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for tif in write_tiffs(Path(tmp)):
            sc = terrain.scenario_from_dem(tif, 800.0, start=DEM_START, goal=DEM_GOAL)
            highest, feasible = [], 0
            with rasterio.open(tif) as ds:
                for seed in range(seeds):
                    r = up.plan(sc, up.PlannerConfig(seed=seed))
                    feasible += r.feasible
                    g = sc.to_geodetic(densify(r.path))
                    xs, ys = warp_transform("EPSG:4326", ds.crs, g[:, 1], g[:, 0])
                    cells = np.array([v[0] for v in ds.sample(list(zip(xs, ys, strict=True)))])
                    highest.append(float(cells.max()))
            print(
                f"GeoTIFF {tif.stem}: {len(sc.threats)} ellipses, {feasible}/{seeds} feasible; highest cell "
                f"under any path {max(highest):.0f} m (flight altitude 800 m AMSL)"
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, default=20)
    args = ap.parse_args()
    geojson_rows(args.seeds)
    geotiff_rows(args.seeds)


if __name__ == "__main__":
    main()
