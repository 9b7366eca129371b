"""The default planner over 100 random maps of the issue's family, against the exact optimum."""

from __future__ import annotations

import numpy as np
import pytest

import uavpso_rs as up
from uavpso_rs.maps import FAMILIES, random_map


def test_maps_are_reproducible_and_of_the_family():
    a, b = random_map(17), random_map(17)
    assert a.threats == b.threats and a.start == b.start and a.goal == b.goal
    assert random_map(18).threats != a.threats
    for seed in range(20):
        m = random_map(seed)
        assert 6 <= len(m.threats) <= 20
        assert all(4.0 <= t.r <= 14.0 for t in m.threats)
        assert m.start[0] < 10 and m.goal[0] > 90
        # The straight line is blocked.
        assert m.world.path_clearance(np.array([m.start, m.goal]), 0.0, 1.0) < 0


@pytest.mark.parametrize("family", FAMILIES)
def test_every_family_has_a_route(family):
    for seed in range(3):
        length, _ = up.reference.shortest_path(random_map(seed, family))
        assert np.isfinite(length)


def test_default_planner_over_100_random_maps():
    gaps = []
    for seed in range(100):
        sc = random_map(seed)
        optimum, _ = up.reference.shortest_path(sc)
        r = up.plan(sc, up.PlannerConfig(seed=seed))
        # Collision-free, checked independently of the core's own flag.
        assert r.feasible, seed
        assert sc.world.path_clearance(r.path, 0.0, sc.uav_speed) >= 0.0, seed
        assert sc.world.bounds_margin(r.path) >= 0.0, seed
        gaps.append(r.gap(optimum))
    gaps = np.array(gaps)
    assert np.median(gaps) <= 0.02, np.median(gaps)
    assert gaps.max() <= 0.05, (gaps.max(), int(gaps.argmax()))


def test_paper_mode_fails_on_a_share_of_the_same_maps():
    # The paper's algorithm as written: measured, not assumed (the brief reports about a quarter).
    feasible = [up.plan(random_map(seed), up.PlannerConfig.paper(seed=seed)).feasible for seed in range(40)]
    assert np.mean(feasible) < 0.9
