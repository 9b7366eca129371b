"""Geographic scenarios: GeoJSON zones and GeoTIFF terrain in, geodetic paths checked in frames the
planner never used (UTM through pyproj, the DEM sampled by rasterio)."""

from __future__ import annotations

import itertools
import json
import math
import pickle
from pathlib import Path

import numpy as np
import pyproj
import pytest
import rasterio
import shapely
from rasterio.transform import Affine
from rasterio.warp import Resampling, calculate_default_transform, reproject
from rasterio.warp import transform as warp_transform

import uavpso_rs as up
from uavpso_rs import reference, terrain

# No-fly zones around Zurich in longitude, latitude (scenarios/zurich_zones.geojson): an L-shaped
# airspace, a MultiPolygon of two restricted areas, a zone with a hole (an island the planner must
# treat as closed) and a 3 km circle.
ZONES = json.loads((Path(__file__).parent.parent / "scenarios" / "zurich_zones.geojson").read_text())
START, GOAL = (47.33, 8.40), (47.52, 9.02)  # (lat, lon)
UTM = pyproj.Transformer.from_crs("EPSG:4326", "EPSG:32632", always_xy=True)


def utm(latlon):
    e, n = UTM.transform(np.asarray(latlon)[:, 1], np.asarray(latlon)[:, 0])
    return np.column_stack([e, n])


def test_geojson_zones_to_a_geodetic_path_that_avoids_them_in_utm():
    sc = up.Scenario.from_geojson(ZONES, start=START, goal=GOAL)
    assert sum(isinstance(t, up.PolygonThreat) for t in sc.threats) == 4
    assert sum(isinstance(t, up.CircleThreat) for t in sc.threats) == 1
    r = up.plan(sc, up.PlannerConfig(seed=0, safety_margin=0.1))
    assert r.feasible
    # In the user's frame (UTM zone 32, metres): the densified geodetic path enters no zone and keeps
    # nearly the margin (the two frames differ by well under a metre over these zones).
    steps = np.linspace(0, 1, 20)[:, None]
    dense = np.vstack([a + (b - a) * steps for a, b in itertools.pairwise(r.path)])
    track = shapely.LineString(utm(sc.to_geodetic(dense)))
    for f in ZONES["features"]:
        g = f["geometry"]
        if g["type"] == "Point":
            zone = shapely.Point(utm([g["coordinates"][::-1]])[0]).buffer(f["properties"]["radius_m"], 256)
        else:
            polys = [g["coordinates"]] if g["type"] == "Polygon" else g["coordinates"]
            # Holes filled: the planner never enters one.
            zone = shapely.union_all([shapely.Polygon(utm(np.array(p[0])[:, ::-1])) for p in polys])
        assert not track.relate_pattern(zone, "T********")
        assert track.distance(zone) >= 0.099 * 1000
    # Within 5% of the exact shortest path (the reference planner, in the scenario's frame).
    exact, _ = reference.shortest_path(sc, safety_margin=0.1)
    assert r.length_km <= 1.05 * exact
    # Start and goal are where the user put them.
    ends = sc.to_geodetic(r.path[[0, -1]])
    assert np.allclose(ends, [START, GOAL], atol=1e-9)


def test_geojson_sources_origin_bounds_and_round_trip(tmp_path):
    (tmp_path / "zones.geojson").write_text(json.dumps(ZONES))
    a = up.Scenario.from_geojson(tmp_path / "zones.geojson", start=START, goal=GOAL)
    b = up.Scenario.from_geojson(json.dumps(ZONES), start=START, goal=GOAL)
    assert a == b
    # The origin is the centre of the latitude-longitude box of zones, points, start and goal.
    assert a.origin == pytest.approx((0.5 * (47.30 + 47.56), 0.5 * (START[1] + GOAL[1]), 0.0))
    xmin, xmax, ymin, ymax = a.bounds
    outline = np.vstack([t.outline() for t in a.threats] + [np.array([a.start, a.goal])])
    lo, hi = outline.min(axis=0), outline.max(axis=0)
    assert (xmin, ymin) == pytest.approx(lo - 2.0, abs=0.05) and (xmax, ymax) == pytest.approx(
        hi + 2.0, abs=0.05
    )
    back = up.Scenario.from_geojson(a.to_geojson())  # start, goal, origin and bounds recorded
    assert back.origin == a.origin and back.bounds == a.bounds
    assert np.allclose(back.start, a.start, atol=1e-9) and np.allclose(back.goal, a.goal, atol=1e-9)
    for t, u in zip(a.threats, back.threats, strict=True):
        assert type(t) is type(u) and np.allclose(t.outline(), u.outline(), atol=1e-9)
    assert pickle.loads(pickle.dumps(a)) == a
    a.to_file(tmp_path / "z.toml")
    assert up.Scenario.from_file(tmp_path / "z.toml") == a


def test_geojson_refusals_name_the_feature():
    bad = json.loads(json.dumps(ZONES))
    bad["features"][3]["properties"] = {}
    with pytest.raises(up.InvalidScenarioError, match=r"features\[3\].properties.radius_m"):
        up.Scenario.from_geojson(bad, start=START, goal=GOAL)
    bad["features"][3] = {
        "type": "Feature",
        "properties": {},
        "geometry": {"type": "LineString", "coordinates": []},
    }
    with pytest.raises(up.InvalidScenarioError, match=r"features\[3\].geometry.type = 'LineString'"):
        up.Scenario.from_geojson(bad, start=START, goal=GOAL)
    # Members of the wrong JSON type (found by the scenario-file fuzzer: an AttributeError escaped).
    for key, value in (("properties", "Feature"), ("geometry", [1, 2])):
        odd = json.loads(json.dumps(ZONES))
        odd["features"][1][key] = value
        refused = rf"features\[1\].{key} = .*must be an object or null"
        with pytest.raises(up.InvalidScenarioError, match=refused):
            up.Scenario.from_geojson(odd, start=START, goal=GOAL)
        with pytest.raises(up.InvalidScenarioError, match=rf"features\[1\].{key}"):
            up.Scenario.from_geojson(odd)  # the origin's search reads every feature too
    nulls = json.loads(json.dumps(ZONES))
    nulls["features"].append({"type": "Feature", "properties": None, "geometry": None})
    assert (
        up.Scenario.from_geojson(nulls, start=START, goal=GOAL).threats
        == up.Scenario.from_geojson(ZONES, start=START, goal=GOAL).threats
    )
    bowtie = {
        "type": "Polygon",
        "coordinates": [[[8.6, 47.3], [8.7, 47.4], [8.7, 47.3], [8.6, 47.35], [8.6, 47.3]]],
    }
    with pytest.raises(up.InvalidScenarioError, match=r"geojson.geometry.vertices.*cross"):
        up.Scenario.from_geojson(bowtie, start=START, goal=GOAL)
    with pytest.raises(up.InvalidScenarioError, match=r"start.*latitude"):
        up.Scenario.from_geojson(ZONES, start=(91.0, 8.4), goal=GOAL)
    with pytest.raises(up.InvalidScenarioError, match="goal: missing"):
        up.Scenario.from_geojson(ZONES, start=START)
    with pytest.raises(up.InvalidScenarioError, match="not valid JSON"):
        up.Scenario.from_geojson("{not json", start=START, goal=GOAL)


def test_shapely_and_geo_interface():
    square = shapely.Polygon([(0, 0), (4, 0), (4, 4), (0, 4)])
    sc = up.Scenario(start=shapely.Point(-5, 2), goal=(9, 2), threats=[square], bounds=(-10, 10, -10, 10))
    assert sc.threats == (up.PolygonThreat([(0, 0), (4, 0), (4, 4), (0, 4)]),)
    circle = up.CircleThreat(1.0, 2.0, 3.0)
    outline = circle.to_shapely()
    assert outline.buffer(1e-9).contains(shapely.Point(1, 2).buffer(3.0, 64))  # circumscribed: never smaller
    assert outline.area == pytest.approx(math.pi * 9, rel=2e-3)
    assert shapely.geometry.shape(circle.__geo_interface__).equals(outline)
    e = up.EllipseThreat(0, 0, 5, 2, 0.4)
    assert e.to_shapely().area == pytest.approx(math.pi * 10, rel=2e-3)
    p = up.PolygonThreat([(0, 0), (3, 0), (0, 3)])
    assert up.threats.from_shapely(p.to_shapely()) == [p]
    multi = shapely.MultiPolygon([square, shapely.Polygon([(6, 6), (8, 6), (7, 8)])])
    assert len(up.threats.from_shapely(multi)) == 2
    assert up.threats.from_shapely(shapely.Point(1, 1), radius_km=2.0) == [up.CircleThreat(1, 1, 2)]
    with pytest.raises(up.InvalidScenarioError, match="radius"):
        up.threats.from_shapely(shapely.Point(1, 1))
    with pytest.raises(up.InvalidScenarioError, match="LineString"):
        up.threats.from_shapely(shapely.LineString([(0, 0), (1, 1)]))


@pytest.fixture(scope="module")
def tiffs(tmp_path_factory):
    """The real jacksboro DEM as GeoTIFFs: geographic (north-up, with a nodata patch) and projected
    (UTM zone 16 by rasterio's warp)."""
    dem = terrain.jacksboro_dem()
    geo = dem.georeference
    z = dem.elevation[::-1].astype(np.float32).copy()  # north-up
    z[10:14, 390:400] = -32768.0  # a void near the north-east edge
    folder = tmp_path_factory.mktemp("dem")
    north = geo.y0 + geo.dy * z.shape[0]
    transform = Affine(geo.dx, 0.0, geo.x0, 0.0, -geo.dy, north)  # (from_origin warns on affine 3)
    profile = {
        "driver": "GTiff",
        "dtype": "float32",
        "count": 1,
        "height": z.shape[0],
        "width": z.shape[1],
        "crs": "EPSG:4326",
        "transform": transform,
        "nodata": -32768.0,
    }
    with rasterio.open(folder / "geo.tif", "w", **profile) as ds:
        ds.write(z, 1)
    dst_crs = "EPSG:32616"
    t, w, h = calculate_default_transform(
        "EPSG:4326",
        dst_crs,
        z.shape[1],
        z.shape[0],
        *rasterio.transform.array_bounds(z.shape[0], z.shape[1], transform),
    )
    out = np.full((h, w), -32768.0, dtype=np.float32)
    reproject(
        z,
        out,
        src_transform=transform,
        src_crs="EPSG:4326",
        dst_transform=t,
        dst_crs=dst_crs,
        resampling=Resampling.nearest,
        src_nodata=-32768.0,
        dst_nodata=-32768.0,
    )
    with rasterio.open(
        folder / "utm.tif", "w", **(profile | {"crs": dst_crs, "transform": t, "width": w, "height": h})
    ) as ds:
        ds.write(out, 1)
    return folder / "geo.tif", folder / "utm.tif"


def sampled_along(path_km, sc, tif):
    """The DEM under the path (every 10 m), read by rasterio in the file's own CRS."""
    steps = np.linspace(0, 1, 50)[:, None]
    dense = np.vstack([a + (b - a) * steps for a, b in itertools.pairwise(path_km)])
    dense = dense[np.r_[True, np.any(np.diff(dense, axis=0) != 0, axis=1)]]
    latlon = sc.to_geodetic(dense)
    with rasterio.open(tif) as ds:
        xs, ys = warp_transform("EPSG:4326", ds.crs, latlon[:, 1], latlon[:, 0])
        return np.array([v[0] for v in ds.sample(list(zip(xs, ys, strict=True)), masked=False)]), ds.nodata


@pytest.mark.parametrize("which", [0, 1], ids=["geographic", "utm"])
def test_geotiff_terrain_path_never_over_high_ground(tiffs, which):
    tif = tiffs[which]
    dem = terrain.load_dem(tif)
    assert dem.elevation.shape[0] > 300 and np.isnan(dem.elevation).any()
    start, goal = (36.5864, -84.405), (36.5859, -84.09)  # those of the jacksboro scenario
    sc = terrain.scenario_from_dem(tif, 800.0, start=start, goal=goal)
    assert sc.altitude_amsl_m == 800.0 and sc.origin[:2] == start
    assert sc.origin[2] == pytest.approx(dem.elevation_at([start])[0])
    r = up.plan(sc, up.PlannerConfig(seed=0))
    assert r.feasible
    height, nodata = sampled_along(r.path, sc, tif)
    assert np.all(height != nodata) and np.all(height < 800.0)
    plan = up.export.to_qgc_plan(r.path, sc)
    flying = [it for it in plan["mission"]["items"] if it["command"] in (16, 22)]
    assert all(it["frame"] == 0 and it["params"][6] == 800.0 for it in flying)  # AMSL
    wp = up.export.mission(r.path, sc).waypoints_km
    legs, _ = sampled_along(wp, sc, tif)
    assert np.all(legs < 800.0)  # the straight legs an autopilot flies, too


def test_geotiff_errors(tmp_path):
    z = np.zeros((4, 4), dtype=np.float32)
    with rasterio.open(
        tmp_path / "nocrs.tif",
        "w",
        driver="GTiff",
        dtype="float32",
        count=1,
        height=4,
        width=4,
        transform=Affine(1.0, 0.0, 0.0, 0.0, -1.0, 4.0),
    ) as ds:
        ds.write(z, 1)
    with pytest.raises(up.InvalidScenarioError, match="no CRS"):
        terrain.load_dem(tmp_path / "nocrs.tif")
    (tmp_path / "junk.tif").write_bytes(b"not a tiff")
    with pytest.raises(up.InvalidScenarioError, match="cannot be read"):
        terrain.load_dem(tmp_path / "junk.tif")
    local = terrain.Dem(np.zeros((3, 3)), (0.1, 0.1))
    with pytest.raises(up.InvalidScenarioError, match="georeferenced"):
        terrain.scenario_from_dem(local, 800.0, start=(0, 0), goal=(0.01, 0.01))


def test_write_geotiff_round_trips_a_georeferenced_dem(tmp_path):
    dem = terrain.jacksboro_dem()
    holed = terrain.Dem(
        np.where(np.arange(dem.elevation.size).reshape(dem.elevation.shape) % 97 == 0, np.nan, dem.elevation),
        dem.cell_size_km,
        dem.origin_latlon,
        dem.georeference,
    )
    back = terrain.load_dem(terrain.write_geotiff(holed, tmp_path / "j.tif"))
    assert np.array_equal(np.isnan(back.elevation), np.isnan(holed.elevation))
    assert np.allclose(np.nan_to_num(back.elevation), np.nan_to_num(holed.elevation))
    g, h = back.georeference, dem.georeference
    assert (g.x0, g.y0, g.dx, g.dy) == pytest.approx((h.x0, h.y0, h.dx, h.dy), abs=1e-12)
    with pytest.raises(up.InvalidScenarioError, match="georeferenced"):
        terrain.write_geotiff(terrain.Dem(np.zeros((2, 2)), (0.1, 0.1)), tmp_path / "x.tif")
