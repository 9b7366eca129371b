"""Mission export: coordinates, QGroundControl .plan, QGC WPL 110 and GeoJSON."""

from __future__ import annotations

import json

import numpy as np
import pytest

import uavpso_rs as up
from uavpso_rs import export

ORIGIN = (47.397742, 8.545594, 488.0)  # PX4's default SITL home, Zurich


def test_coordinates_round_trip_to_a_millimetre():
    rng = np.random.default_rng(0)
    pts = rng.uniform(-100, 100, size=(200, 2))
    back = export.to_local(export.to_geodetic(pts, ORIGIN), ORIGIN)
    assert np.max(np.abs(back - pts)) < 1e-6  # km: a millimetre


def test_one_km_north_and_east_in_degrees():
    g = export.to_geodetic([[0.0, 1.0], [1.0, 0.0]], ORIGIN)
    # WGS-84 at 47.4 deg: a degree of latitude is 111.18 km, of longitude 75.43 km.
    assert g[0, 0] - ORIGIN[0] == pytest.approx(1 / 111.18, rel=2e-3)
    assert g[1, 1] - ORIGIN[1] == pytest.approx(1 / 75.43, rel=2e-3)


@pytest.fixture(scope="module")
def planned():
    sc = up.Scenario.paper()
    return sc, up.plan(sc, up.PlannerConfig(seed=1))


def test_qgc_plan_fields_and_items(planned):
    sc, r = planned
    plan = export.to_qgc_plan(r.path, ORIGIN, altitude_m=120.0, scenario=sc)
    for key in ("fileType", "version", "groundStation", "mission", "geoFence", "rallyPoints"):
        assert key in plan
    assert plan["fileType"] == "Plan"
    mission = plan["mission"]
    items = mission["items"]
    assert [it["doJumpId"] for it in items] == list(range(1, len(items) + 1))
    assert all(it["command"] == 16 and it["frame"] == 3 and it["type"] == "SimpleItem" for it in items)
    assert all(it["params"][6] == 120.0 for it in items)
    assert mission["plannedHomePosition"][:2] == pytest.approx(items[0]["params"][4:6])
    assert mission["plannedHomePosition"][2] == ORIGIN[2]
    # The thinned waypoints, flown as straight legs, keep the track's clearance.
    latlon = np.array([it["params"][4:6] for it in items])
    legs = export.to_local(latlon, ORIGIN)
    assert len(items) < len(r.path) / 5
    assert sc.world.path_clearance(legs, 0.0, 1.0) >= -1e-6
    assert np.allclose(legs[0], sc.start, atol=1e-6) and np.allclose(legs[-1], sc.goal, atol=1e-6)
    json.dumps(plan)  # serialisable


def test_wpl_110(planned):
    sc, r = planned
    text = export.to_wpl(r.path, ORIGIN, altitude_m=80.0, scenario=sc)
    lines = text.strip().split("\n")
    assert lines[0] == "QGC WPL 110"
    rows = [line.split("\t") for line in lines[1:]]
    assert all(len(row) == 12 for row in rows)
    assert [int(row[0]) for row in rows] == list(range(len(rows)))
    assert rows[0][1] == "1" and rows[0][2] == "0"  # home: current, absolute frame
    assert all(row[2] == "3" and row[3] == "16" and row[1] == "0" for row in rows[1:])
    assert float(rows[1][10]) == 80.0


def test_geojson(planned):
    sc, r = planned
    gj = export.to_geojson(r.path, ORIGIN, sc)
    track, *threats = gj["features"]
    assert track["geometry"]["type"] == "LineString" and len(track["geometry"]["coordinates"]) == len(r.path)
    assert len(threats) == len(sc.threats)
    ring = threats[0]["geometry"]["coordinates"][0]
    assert ring[0] == pytest.approx(ring[-1])  # closed
    lon, lat = track["geometry"]["coordinates"][0]
    assert (lat, lon) == pytest.approx(ORIGIN[:2])


def test_cli_export_by_extension(tmp_path, capsys):
    from uavpso_rs.cli import main

    for name in ("m.plan", "m.waypoints", "m.geojson", "m.csv"):
        assert (
            main(["plan", "--seed", "1", "--export", str(tmp_path / name), "--origin", "47.4,8.5,400"]) == 0
        )
        assert (tmp_path / name).stat().st_size > 100
    capsys.readouterr()
    assert main(["plan", "--seed", "1", "--export", str(tmp_path / "m.kml"), "--origin", "47.4,8.5,400"]) == 2
    assert "extension" in capsys.readouterr().err
    assert main(["plan", "--seed", "1", "--export", str(tmp_path / "m.plan")]) == 2


def test_bad_origin():
    with pytest.raises(up.InvalidConfigError, match="origin"):
        export.to_geodetic([[0, 0]], (95.0, 0.0, 0.0))
