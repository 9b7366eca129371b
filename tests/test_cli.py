"""The uavpso command as a user runs it."""

from __future__ import annotations

import json

import numpy as np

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


def test_scenario_counts_come_from_the_data(capsys):
    # The listing once said 54 elliptical threats where the scenario had 56.
    import re

    import uavpso_rs as up

    assert main(["scenarios"]) == 0
    lines = {line.split()[0]: line for line in capsys.readouterr().out.splitlines()}
    for name in ("jacksboro", "paper"):
        counts = [int(n) for n in re.findall(r"(\d+) (?:elliptical|circular) threats", lines[name])]
        assert counts == [len(up.named_scenario(name).threats)]


def test_every_demo_command_is_seeded_and_the_papers_mode_cannot_fail_it():
    # `make demo` failed about once in fifty fresh runs: an unseeded paper-mode plan was infeasible
    # and the CLI's exit status 3 stopped make.
    from pathlib import Path

    makefile = (Path(__file__).parent.parent / "Makefile").read_text()
    recipe = makefile.split("\ndemo:")[1].split("\n\n")[0]
    commands = [c for c in recipe.replace("\\\n", " ").splitlines() if "uavpso " in c]
    assert len(commands) == 3
    assert all("--seed" in c for c in commands)
    paper_mode = [c for c in commands if "--mode paper" in c]
    assert len(paper_mode) == 1 and "||" in paper_mode[0]
    assert main(["plan", "--scenario", "paper", "--mode", "paper", "--seed", "1", "--json"]) in (0, 3)


def test_simulate_reports_every_loss_and_exits_3(tmp_path, capsys):
    # A loss of separation is reported as a loss, not as a flight that reached its goal: in a 4 km
    # corridor a head-on obstacle seen late leaves no escape clear of the walls (tests/test_static_safety.py).
    import uavpso_rs as up

    north = up.PolygonThreat([[30.0, 52.0], [70.0, 52.0], [70.0, 60.0], [30.0, 60.0]])
    south = up.PolygonThreat([[30.0, 40.0], [70.0, 40.0], [70.0, 48.0], [30.0, 48.0]])
    obstacle = up.MovingObstacle(
        [[150.0, 50.0], [-650.0, 50.0]], 3.0, t0=0.0, dt=4000.0, detectable_from_s=450.0
    )
    sc = up.Scenario((0.0, 50.0), (100.0, 50.0), [north, south], (-20.0, 120.0, 0.0, 100.0), 0.1, [obstacle])
    path = tmp_path / "corridor.toml"
    sc.to_file(path)
    assert main(["simulate", "--scenario", str(path), "--seed", "0"]) == 3
    text = capsys.readouterr().out
    result = up.simulate(up.Scenario.from_file(path), seed=0)
    assert result.reached_goal and not result.safe and "goal reached" in text
    assert "safe         NO" in text and text.count("LOSS") == len(result.losses) >= 1
    assert "separation from obstacle 0" in text


def hill(**fields):
    """A 3-D scenario over a 300 m hill, 12 x 6 km of 0.1 km cells, band 30-120 m, climbs within 15
    degrees."""
    import uavpso_rs as up

    y, x = (np.mgrid[0:60, 0:120] + 0.5) * 0.1
    ground = 150.0 + 300.0 * np.exp(-((x - 6.0) ** 2 + (y - 3.0) ** 2) / 4.0)
    return up.Scenario(
        (0.5, 3.0),
        (11.5, 3.0),
        bounds=(0.0, 12.0, 0.0, 6.0),
        terrain=up.terrain.Dem(ground, 0.1),
        agl_limits_m=(30.0, 120.0),
        max_climb_deg=15.0,
        max_descent_deg=15.0,
        name="hill",
        **fields,
    )


def test_plan_in_3d_from_a_file_reports_the_profile_and_exports_altitudes(tmp_path, capsys):
    sc = hill(origin=(47.4, 8.5, 400.0))
    sc.to_file(tmp_path / "hill.toml")
    plan = tmp_path / "m.plan"
    args = ["plan", "--scenario", str(tmp_path / "hill.toml"), "--seed", "0", "--out", str(tmp_path)]
    assert main([*args, "--export", str(plan)]) == 0
    text = capsys.readouterr().out
    assert "(3-D lower bound) 11.000 km" in text and "band 30-120 m above the ground" in text
    table = np.loadtxt(tmp_path / "path.csv", delimiter=",", skiprows=1)
    assert (tmp_path / "path.csv").read_text().startswith("x_km,y_km,alt_m") and table.shape[1] == 3
    above = table[:, 2] - sc.ground_m(table[:, :2])
    assert above.min() >= 30.0 - 1e-3 and above.max() <= 120.0 + 1e-3  # the file holds mm
    assert table[:, 2].max() > 400.0  # over the hill, not through it
    items = json.loads(plan.read_text())["mission"]["items"]
    flown = [it for it in items if it["command"] in (16, 22)]
    assert all(it["frame"] == 0 for it in flown) and max(it["params"][6] for it in flown) > 400.0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["min_terrain_clearance_m"] >= 0.0 and summary["max_climb_deg"] <= 15.0 + 1e-9


def test_fly_flies_a_3d_plans_profile_and_fails_a_flight_into_the_ground(tmp_path, capsys):
    # The hill is climbed at up to 15 degrees; the c172x climbs at about 3.5: it meets the hill.
    sc = hill()
    sc.to_file(tmp_path / "hill.toml")
    out = tmp_path / "out"
    assert main(["fly", "--scenario", str(tmp_path / "hill.toml"), "--seed", "1", "--out", str(out)]) == 3
    text = capsys.readouterr().out
    assert "NOT above the ground throughout" in text and "vertical     max" in text
    summary = json.loads((out / "summary.json").read_text())["flight"]
    assert summary["above_ground"] is False and summary["min_terrain_clearance_m"] < 0
    header, first = (out / "flown.csv").read_text().splitlines()[:2]
    assert header == "t_s,x_km,y_km,altitude_m"
    # The flight starts at the plan's start altitude (the ground under the start plus the band's floor).
    assert abs(float(first.split(",")[3]) - sc.start_altitude) < 1.0
    assert (out / "flight.png").stat().st_size > 10_000


def test_plan_holds_a_preferred_height_given_on_the_command_line(tmp_path, capsys):
    # The hill map (band 30-120 m): at 90 m preferred the track's mean height is far above the
    # floor-riding plan's; out of the band, or on a 2-D scenario, it is refused naming the field.
    hill().to_file(tmp_path / "hill.toml")
    args = ["plan", "--scenario", str(tmp_path / "hill.toml"), "--seed", "1"]
    assert main([*args, "--preferred-agl-m", "90"]) == 0
    line = next(t for t in capsys.readouterr().out.splitlines() if t.startswith("height"))
    mean = float(line.split()[1])
    assert 80.0 <= mean <= 90.0 and "(preferred 90 m)" in line
    assert main(args) == 0
    assert "height " not in capsys.readouterr().out  # no preference: no line
    assert main([*args, "--preferred-agl-m", "200"]) == 2
    assert "preferred_agl_m" in capsys.readouterr().err
    assert main(["plan", "--scenario", "paper", "--preferred-agl-m", "90"]) == 2
    assert "preferred_agl_m" in capsys.readouterr().err


def test_fly_refuses_a_climb_limit_on_a_2d_scenario(capsys):
    assert main(["fly", "--scenario", "paper", "--max-climb-deg", "3"]) == 2
    assert "max_climb_deg" in capsys.readouterr().err
