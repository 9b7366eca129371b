"""The numpy reference of the paper's mode: its cost equals the core's to rounding (a second
implementation of length, turning, closed-form exposure, the penalty floor and slope), and its search
reaches the same quality band as the core's on the paper's map."""

from __future__ import annotations

import numpy as np
import pytest

import uavpso_rs as up
from uavpso_rs import numpy_reference as ref
from uavpso_rs.maps import random_map


@pytest.mark.parametrize("margin", [0.0, 1.0])
def test_cost_matches_the_core_on_random_polylines(margin):
    rng = np.random.default_rng(4)
    for seed in range(6):
        sc = random_map(seed, "dense")
        config = up.PlannerConfig.paper(safety_margin=margin)
        for _ in range(10):
            k = int(rng.integers(2, 9))
            pts = np.vstack([sc.start, rng.uniform(-5, 105, size=(k, 2)), sc.goal])
            core = up.path_cost(sc, pts, config)
            mine = ref.ReferenceCost(sc, config, len(pts) - 1, 0.0)
            terms = mine.terms(pts[None])
            for name in ("length", "exposure", "turn", "violation"):
                assert terms[name][0] == pytest.approx(core[name], rel=1e-9, abs=1e-9), name
            assert mine.total(terms, 0.0)[0] == pytest.approx(core["cost"], rel=1e-12)


def test_exposure_of_a_radial_segment_is_band_over_three():
    # From the boundary straight outwards: integral_0^band (1 - e/band)^2 de = band / 3.
    e = ref.circle_exposure(np.array([3.0, 0.0]), np.array([10.0, 0.0]), np.array([0.0, 0.0]), 3.0, 2.0)
    assert float(e) == pytest.approx(2.0 / 3.0, abs=1e-12)


def test_search_lands_in_the_cores_quality_band_on_the_paper_map():
    sc = up.Scenario.paper()
    optimum, _ = up.reference.shortest_path(sc)
    mine = [ref.plan(sc, seed=s) for s in range(8)]
    core = [up.plan(sc, up.PlannerConfig.paper(seed=s)) for s in range(8)]
    mine_gap = np.median([up.path_cost(sc, r.points)["length"] / optimum - 1 for r in mine])
    core_gap = np.median([r.gap(optimum) for r in core])
    # Same algorithm, different random streams and update order: medians within a few percent.
    assert mine_gap < 0.10 and abs(mine_gap - core_gap) < 0.05, (mine_gap, core_gap)
    # At most 4 blocks x (20 initial + 50 iterations x (20 particles + 2 chaos candidates)).
    assert all(4 * 20 < r.evaluations <= 4 * (20 + 50 * 22) for r in mine)


def test_refuses_what_it_does_not_implement():
    with pytest.raises(ValueError, match=r"config\.encoding"):
        ref.plan(up.Scenario.paper(), up.PlannerConfig())
    with pytest.raises(ValueError, match="static circular"):
        ref.ReferenceCost(up.named_scenario("jacksboro"), up.PlannerConfig.paper(), 3, 0.0)
