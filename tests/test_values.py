"""Values, not identities; validation where objects are made; strict JSON; a light import."""

from __future__ import annotations

import json
import math
import pickle
import subprocess
import sys

import numpy as np
import pytest

import uavpso_rs as up
from uavpso_rs.cli import main


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: up.CircleThreat(0, 0, -1), "threat.r"),
        (lambda: up.CircleThreat(math.nan, 0, 1), "threat.x"),
        (lambda: up.EllipseThreat(0, 0, 2, 1, 720), "threat.angle"),
        (lambda: up.EllipseThreat(0, 0, 0, 1, 0.3), "threat.a"),
    ],
)
def test_threats_refuse_bad_values_at_construction(make, field):
    with pytest.raises(up.InvalidScenarioError, match=field.replace(".", r"\.")):
        make()


def test_numpy_scalars_are_numbers():
    config = up.PlannerConfig(seed=np.int64(3), particles=np.int32(30), safety_margin=np.float32(0.5))
    assert config == up.PlannerConfig(seed=3, particles=30, safety_margin=0.5)
    assert type(config.seed) is int and type(config.particles) is int
    with pytest.raises(up.InvalidConfigError, match="seed"):
        up.PlannerConfig(seed=np.float64(3.0))


def test_wrong_argument_types_name_the_parameter():
    sc = up.Scenario.paper()
    with pytest.raises(TypeError, match="config"):
        up.plan(sc, {"seed": 1})
    with pytest.raises(TypeError, match="scenario"):
        up.plan(up.PlannerConfig(), sc)
    with pytest.raises(TypeError, match="scenario"):
        up.plan(None)
    with pytest.raises(TypeError, match="scenario"):
        up.simulate("paper-case1")


def test_scenarios_are_values(tmp_path):
    a, b = up.Scenario.paper(), up.Scenario.paper()
    assert a == b and hash(a) == hash(b) and a is not b
    assert a != a.replace(start=(0.0, 1.0))
    case = up.named_scenario("paper-case2")
    case.to_file(tmp_path / "c.toml")
    assert up.Scenario.from_file(tmp_path / "c.toml") == case
    assert pickle.loads(pickle.dumps(case)) == case
    assert {a: 1}[b] == 1
    m = case.moving[0]
    assert m == up.MovingObstacle(m.positions.copy(), m.radius, m.t0, m.dt)
    assert m != up.MovingObstacle(m.positions + 1e-9, m.radius, m.t0, m.dt)


def test_plan_results_have_a_short_repr():
    r = up.plan(up.Scenario.paper(), up.PlannerConfig(seed=1))
    text = repr(r)
    assert len(text) < 300 and f"{r.length_km:.3f}" in text and "feasible=True" in text


def test_cli_json_is_strict(capsys):
    # No moving obstacles: no re-plans, so the latency percentiles are undefined (NaN in Python).
    assert main(["simulate", "--scenario", "paper", "--json"]) == 0
    out = capsys.readouterr().out

    def refuse(constant):
        raise AssertionError(f"not JSON: {constant}")

    summary = json.loads(out, parse_constant=refuse)
    assert summary["p50_ms"] is None and summary["replans"] == 0


def test_import_does_not_load_scipy():
    code = "import sys, uavpso_rs; print('scipy' in sys.modules, 'matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]
