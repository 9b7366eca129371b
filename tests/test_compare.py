"""Comparisons: the statistics against hand-computed values, and the Monte Carlo driver."""

from __future__ import annotations

import json

import numpy as np
import pytest

import uavpso_rs as up
from uavpso_rs.compare import a12, compare, holm


def test_a12_hand_computed():
    # x = [1, 2], y = [2, 3]: pairs (1<2, 1<3, 2=2, 2<3) -> (3 + 0.5) / 4.
    assert a12([1, 2], [2, 3]) == pytest.approx(3.5 / 4)
    assert a12([5, 6], [1, 2]) == 0.0 and a12([1], [1]) == 0.5


def test_holm_hand_computed():
    # Sorted 0.01, 0.02, 0.04 times 3, 2, 1 -> 0.03, 0.04, 0.04 (monotone), back in input order.
    assert holm([0.04, 0.01, 0.02]) == pytest.approx([0.04, 0.03, 0.04])
    assert holm([0.5, 0.9]) == pytest.approx([1.0, 1.0])


def test_compare_static_paper_mode():
    result = compare(up.Scenario.paper(), ["standard", "improved"], runs=12, base=up.PlannerConfig.paper())
    algs = result["algorithms"]
    for name in ("standard", "improved"):
        for key in ("median_length_km", "median_gap", "success_rate", "median_ms"):
            assert key in algs[name]
    [test] = result["tests"]
    assert test["a"] == "improved" and test["b"] == "standard"
    assert 0 <= test["p_value"] <= 1 and 0 <= test["a12"] <= 1
    # The paper's claim against standard PSO holds on its own map, in its own mode.
    assert algs["improved"]["median_gap"] < algs["standard"]["median_gap"]
    assert test["a12"] > 0.5
    json.dumps({k: v for k, v in result.items() if k != "rows"})


def test_processes_give_the_same_runs_as_sequential():
    sc = up.Scenario.paper()
    one = compare(sc, ["immune", "improved"], runs=4, jobs=1)
    two = compare(sc, ["immune", "improved"], runs=4, jobs=2)
    key = lambda r: (r["algorithm"], r["seed"])  # noqa: E731
    for a, b in zip(sorted(one["rows"], key=key), sorted(two["rows"], key=key), strict=True):
        assert a["length_km"] == b["length_km"] and a["evaluations"] == b["evaluations"]


def test_immune_algorithm_plans_feasible_paths():
    r = up.plan(up.Scenario.paper(), up.PlannerConfig(algorithm="immune", seed=3))
    assert r.feasible and r.evaluations > 0


def test_compare_cli_json(capsys):
    from uavpso_rs.cli import main

    assert main(["compare", "--runs", "3", "--algorithms", "standard,improved", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["algorithms"]) == {"standard", "improved"} and out["tests"][0]["b"] == "standard"


def test_dynamic_scenario_reports_separation():
    result = compare(up.named_scenario("paper-case3"), ["improved"], runs=2)
    s = result["algorithms"]["improved"]
    assert s["success_rate"] == 1.0 and s["median_min_separation_km"] > 0
    assert np.isfinite(s["median_replan_p50_ms"])


def test_dask_local_cluster_gives_the_same_runs_as_sequential():
    from dask.distributed import LocalCluster  # the dev tools install it (make dev)

    sc = up.Scenario.paper()
    one = compare(sc, ["standard", "improved"], runs=3, jobs=1)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True) as cluster:
        two = compare(
            sc, ["standard", "improved"], runs=3, backend="dask", scheduler=cluster.scheduler_address
        )
    # Rows come back in task order, so they line up one to one.
    for a, b in zip(one["rows"], two["rows"], strict=True):
        assert (a["algorithm"], a["seed"]) == (b["algorithm"], b["seed"])
        assert a["length_km"] == b["length_km"] and a["evaluations"] == b["evaluations"]
    assert one["tests"][0]["p_value"] == two["tests"][0]["p_value"]


def test_bad_backend_settings_name_the_field():
    with pytest.raises(up.InvalidConfigError, match="backend = 'spark'"):
        compare(up.Scenario.paper(), ["improved"], runs=1, backend="spark")
    with pytest.raises(up.InvalidConfigError, match="scheduler"):
        compare(up.Scenario.paper(), ["improved"], runs=1, scheduler="tcp://127.0.0.1:8786")
    with pytest.raises(up.InvalidConfigError, match="jobs = 0"):
        compare(up.Scenario.paper(), ["improved"], runs=1, jobs=0)
