"""Cancelling a running plan: ``plan(..., cancel=)`` with the package's flag or a threading.Event."""

from __future__ import annotations

import threading

import numpy as np
import pytest

import uavpso_rs as up
from uavpso_rs import maps


def test_an_unset_flag_changes_nothing():
    sc, cfg = up.Scenario.paper(), up.PlannerConfig(seed=4)
    plain = up.plan(sc, cfg)
    flagged = up.plan(sc, cfg, cancel=up.Cancel())
    np.testing.assert_array_equal(plain.path, flagged.path)
    assert plain.evaluations == flagged.evaluations and plain.reason == flagged.reason


def test_a_set_flag_stops_the_search_at_once_and_the_track_is_still_checked():
    sc, cfg = up.Scenario.paper(), up.PlannerConfig(seed=4)
    flag = up.Cancel()
    flag.set()
    assert flag.is_set() and "set=True" in repr(flag)
    r = up.plan(sc, cfg, cancel=flag)
    assert r.reason.startswith("cancelled")
    # Every block searched scores one particle before it reads the flag: one evaluation each. (A
    # block after a prefix fixed into a threat is not searched: the feasible guide comes back.)
    blocks = -(-cfg.control_points // cfg.block_size)
    searched = [s for s in r.block_status if s != "infeasible_prefix"]
    assert len(r.block_status) == blocks and set(searched) == {"cancelled"}
    assert r.evaluations == len(searched)
    assert len(searched) == blocks or r.source == "guide_fallback"
    # What comes back is checked like any plan: feasible only if it keeps the margin.
    assert r.feasible == (r.min_clearance_km >= cfg.safety_margin and r.bounds_margin_km >= 0)


def test_an_event_is_passed_on_by_a_watcher_thread():
    # The event is set before the plan starts: the watcher sets the core's flag within moments,
    # while the search over 10,000 threats runs for some 100 ms, so the plan stops early.
    sc, cfg = maps.scattered(10000, seed=3), up.PlannerConfig(seed=1)
    full = up.plan(sc, cfg)
    event = threading.Event()
    event.set()
    r = up.plan(sc, cfg, cancel=event)
    assert r.reason.startswith("cancelled") and r.evaluations < full.evaluations / 2
    # No watcher thread outlives its plan for long.
    threading.Event().wait(0.2)
    assert not any(t.name == "uavpso-cancel" for t in threading.enumerate())


def test_cancel_must_be_a_flag_or_an_event():
    with pytest.raises(TypeError, match="cancel"):
        up.plan(up.Scenario.paper(), up.PlannerConfig(seed=1), cancel="now")


def test_a_cancel_stops_the_guidance_too_and_a_cut_guidance_is_never_kept():
    sc, cfg = maps.scattered(1000, seed=3), up.PlannerConfig(seed=1)
    problem = sc.problem(cfg)
    flag = up.Cancel()
    flag.set()
    cut = problem.guidance(cfg.core, None, flag)
    whole = problem.guidance(cfg.core)
    assert not cut.has_field and cut.tangent_graphs == 0 and whole.has_field
    # A plan of a scenario whose guidance is not built yet, cancelled before it starts: the core
    # builds the guidance under the cancel and stops; a missing guide proves nothing about the map.
    fresh = maps.scattered(1000, seed=3)
    r = up.plan(fresh, cfg, cancel=flag)
    assert r.reason.startswith("cancelled") and r.status is not up.PlannerStatus.INFEASIBLE
    clearance = fresh.world.path_clearance(np.ascontiguousarray(r.path), 0.0, fresh.uav_speed)
    assert r.feasible == (clearance >= cfg.safety_margin and r.bounds_margin_km >= 0)
    # Nothing cut short was kept with the scenario: its next plan is a fresh scenario's.
    again, new = up.plan(fresh, cfg), up.plan(maps.scattered(1000, seed=3), cfg)
    np.testing.assert_array_equal(again.path, new.path)
    assert again.evaluations == new.evaluations and again.feasible
