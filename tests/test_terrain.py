"""Terrain pre-treatment: every danger cell, corners included, lies inside a fitted ellipse."""

from __future__ import annotations

import math

import numpy as np
import pytest

import uavpso_rs as up
from uavpso_rs.terrain import jacksboro_dem, min_volume_ellipse, terrain_report, threats_from_dem


def corners_covered(elevation, cell, level, origin, threats) -> bool:
    """An independent check over every corner of every cell above ``level``."""
    dx, dy = cell
    rows, cols = np.nonzero(~(np.asarray(elevation) < level))  # at or above, or no data
    pts = np.concatenate(
        [
            np.column_stack([origin[0] + (cols + i) * dx, origin[1] + (rows + j) * dy])
            for i in (0, 1)
            for j in (0, 1)
        ]
    )
    inside = np.zeros(len(pts), dtype=bool)
    for t in threats:
        c, s = math.cos(t.angle), math.sin(t.angle)
        rx, ry = pts[:, 0] - t.x, pts[:, 1] - t.y
        u, v = c * rx + s * ry, -s * rx + c * ry
        inside |= (u / t.a) ** 2 + (v / t.b) ** 2 <= 1.0 + 1e-12
    return bool(inside.all())


def synthetic_peaks(shape=(120, 150)):
    y, x = np.mgrid[0 : shape[0], 0 : shape[1]]
    z = 900 * np.exp(-((x - 40) ** 2 + (y - 60) ** 2) / 300.0) + 700 * np.exp(
        -((x - 110) ** 2 / 900.0 + (y - 30) ** 2 / 80.0)
    )
    return z


def test_synthetic_terrain_with_rectangular_cells_and_an_offset_origin():
    z = synthetic_peaks()
    cell, origin = (0.2, 0.35), (10.0, -5.0)
    threats, report = terrain_report(z, cell, altitude=400.0, origin=origin)
    assert report.regions == 2 and report.ellipses >= 2
    assert corners_covered(z, cell, 400.0, origin, threats)
    assert 1.0 < report.overhead < 2.0


def test_clearance_lowers_the_danger_level():
    z = synthetic_peaks()
    low = threats_from_dem(z, 0.1, altitude=600.0, clearance=200.0)
    assert corners_covered(z, (0.1, 0.1), 400.0, (0.0, 0.0), low)


def test_real_dem_every_danger_cell_is_covered():
    dem = jacksboro_dem()
    assert dem.elevation.shape == (344, 403)
    assert dem.cell_size_km == pytest.approx((0.0745, 0.0925), abs=5e-4)
    threats, report = terrain_report(dem.elevation, dem.cell_size_km, altitude=800.0)
    assert corners_covered(dem.elevation, dem.cell_size_km, 800.0, (0.0, 0.0), threats)
    assert report.danger_cells == int((dem.elevation >= 800).sum())
    assert report.overhead < 3.0


def test_cells_without_data_are_danger():
    z = synthetic_peaks()
    z[5:9, 100:104] = np.nan  # a void far from the peaks
    threats = threats_from_dem(z, 0.2, altitude=400.0)
    assert corners_covered(z, (0.2, 0.2), 400.0, (0.0, 0.0), threats)
    assert len(threats) > len(threats_from_dem(synthetic_peaks(), 0.2, altitude=400.0))


def test_min_volume_ellipse_recovers_a_known_ellipse():
    th = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    a, b, angle = 7.0, 2.0, 0.6
    c, s = math.cos(angle), math.sin(angle)
    pts = np.column_stack(
        [3 + c * a * np.cos(th) - s * b * np.sin(th), -1 + s * a * np.cos(th) + c * b * np.sin(th)]
    )
    centre, matrix = min_volume_ellipse(pts, tolerance=1e-6)
    values = np.linalg.eigvalsh(matrix)
    assert np.allclose(centre, (3, -1), atol=1e-3)
    assert 1 / math.sqrt(values[0]) == pytest.approx(a, rel=1e-3)
    assert 1 / math.sqrt(values[1]) == pytest.approx(b, rel=1e-3)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"elevation": np.zeros(5)}, "elevation"),
        ({"cell_size_km": -1.0}, "cell_size_km.dx"),
        ({"cell_size_km": (0.1, 0.0)}, "cell_size_km.dy"),
        ({"altitude": float("inf")}, "altitude"),
    ],
)
def test_bad_input(kwargs, field):
    args = {"elevation": np.zeros((4, 4)), "cell_size_km": 0.1, "altitude": 1.0, **kwargs}
    with pytest.raises(up.InvalidScenarioError, match=field):
        threats_from_dem(**args)


def test_jacksboro_scenario_plans_a_feasible_path():
    sc = up.named_scenario("jacksboro")
    assert len(sc.threats) > 20 and all(isinstance(t, up.EllipseThreat) for t in sc.threats)
    r = up.plan(sc, up.PlannerConfig(seed=0))
    assert r.feasible and sc.world.path_clearance(r.path, 0.0, sc.uav_speed) >= 0.0


def test_terrain_command_writes_threats_and_figure(tmp_path, capsys):
    from uavpso_rs.cli import main

    np.savez(tmp_path / "peaks.npz", elevation=synthetic_peaks(), cell_size_km=0.2)
    assert (
        main(
            [
                "terrain",
                "--dem",
                str(tmp_path / "peaks.npz"),
                "--altitude",
                "400",
                "--out",
                str(tmp_path / "t"),
            ]
        )
        == 0
    )
    assert "ellipses" in capsys.readouterr().out
    sc = up.Scenario.from_file(tmp_path / "t" / "threats.toml")
    assert len(sc.threats) >= 2 and (tmp_path / "t" / "terrain.png").stat().st_size > 10_000
