"""The uavpso command as a user runs it."""

from __future__ import annotations

import json

from uavpso_rs.cli import main


def test_plan_json_reports_the_gap(capsys):
    assert main(["plan", "--scenario", "paper", "--seed", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["feasible"] is True
    assert abs(out["reference_length_km"] - 146.2488) < 1e-3
    assert 0 <= out["gap"] < 0.05
    assert (
        out["length_km"] == (1 + out["gap"]) * out["reference_length_km"]
        or abs(out["length_km"] - (1 + out["gap"]) * out["reference_length_km"]) < 1e-9
    )


def test_plan_writes_csv_png_and_summary(tmp_path, capsys):
    assert main(["plan", "--seed", "2", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "gap" in text and "feasible     yes" in text
    lines = (tmp_path / "path.csv").read_text().splitlines()
    # The smoothed track, sampled about every 0.2 km over some 147 km.
    assert lines[0] == "x_km,y_km" and 600 < len(lines) < 900
    first, last = (tuple(map(float, lines[k].split(","))) for k in (1, -1))
    assert first == (0.0, 0.0) and last == (100.0, 100.0)
    png = (tmp_path / "plan.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    assert json.loads((tmp_path / "summary.json").read_text())["seed"] == 2


def test_scenarios_lists_paper(capsys):
    assert main(["scenarios"]) == 0
    assert "paper" in capsys.readouterr().out


def test_bad_input_exits_2_with_the_field(capsys):
    assert main(["plan", "--particles", "0"]) == 2
    assert "particles = 0" in capsys.readouterr().err


def test_plan_on_ellipses_reports_the_gap_to_the_exact_route_graph(capsys):
    # Elliptic threats: the reference planner's 96-gons are too slow for a DEM's dozens, and the
    # core's graph takes ellipses exactly (tests/test_polygons.py bounds it by polygons).
    import uavpso_rs as up

    assert main(["plan", "--scenario", "jacksboro", "--seed", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    sc = up.named_scenario("jacksboro")
    assert out["reference_source"] == "route graph"
    assert out["reference_length_km"] == sc.world.shortest_distance(sc.start, sc.goal, 0.0)
    assert out["feasible"] is True and 0 <= out["gap"] < 0.05
