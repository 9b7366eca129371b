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
    # Every block scores one particle before it reads the flag: one evaluation per block.
    blocks = -(-cfg.control_points // cfg.block_size)
    assert r.evaluations == blocks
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
