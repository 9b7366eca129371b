"""Observers of a plan's search (``plan(..., observer=, observe=)``): told what the convergence
curve records, no more and no less, without changing the plan; able to stop it; their errors raised."""

from __future__ import annotations

import numpy as np
import pytest

import uavpso_rs as up


def _plan(observe: int | str = 1, config: up.PlannerConfig | None = None):
    seen = []
    sc = up.Scenario.paper()
    cfg = config or up.PlannerConfig(seed=5)
    r = up.plan(sc, cfg, observer=seen.append, observe=observe)
    return r, seen, up.plan(sc, cfg)


def test_every_iteration_is_the_convergence_curve_and_the_plan_is_unchanged():
    r, seen, plain = _plan()
    np.testing.assert_array_equal(r.path, plain.path)
    assert r.evaluations == plain.evaluations
    assert all(isinstance(o, up.Observation) for o in seen)
    iterations = [o for o in seen if o.kind == "iteration"]
    assert [o.best_cost for o in iterations] == list(plain.convergence)
    inits = [o for o in seen if o.kind == "init"]
    finals = [o for o in seen if o.kind == "final"]
    assert [o.block for o in inits] == [o.block for o in finals] == list(range(len(plain.block_status)))
    assert tuple(o.status for o in finals) == plain.block_status
    # Each block's iterations count from 1 and its evaluations only grow; the last final has them all.
    for block in range(len(inits)):
        its = [o.iteration for o in iterations if o.block == block]
        assert its == list(range(1, len(its) + 1))
    counts = [o.evaluations for o in seen]
    assert counts == sorted(counts) and finals[-1].evaluations == plain.evaluations
    assert all(o.dimensions == 5 for o in inits)


def test_every_nth_and_new_best_select_from_the_same_iterations():
    _, every, _ = _plan(1)
    _, third, _ = _plan(3)
    _, best, _ = _plan("new_best")

    def iterations(seen):
        return [(o.block, o.iteration, o.best_cost) for o in seen if o.kind == "iteration"]

    everything = iterations(every)
    assert iterations(third) == [x for x in everything if x[1] % 3 == 0]
    # A new best: lower than every earlier iteration of its block (computed here from the curve).
    expected, low, block = [], np.inf, -1
    for b, k, c in everything:
        if b != block:
            block, low = b, np.inf
        if c < low:
            expected.append((b, k, c))
            low = c
    assert iterations(best) == expected and len(expected) < len(everything)


def test_an_observer_returning_false_stops_the_search_and_the_track_is_still_checked():
    seen = []
    sc, cfg = up.Scenario.paper(), up.PlannerConfig(seed=5)

    def stop_at_third(o):
        seen.append(o)
        return not (o.kind == "iteration" and o.iteration == 3)

    r = up.plan(sc, cfg, observer=stop_at_third)
    assert r.reason.startswith("cancelled") and r.block_status[0] == "cancelled"
    assert r.evaluations < up.plan(sc, cfg).evaluations
    clearance = sc.world.path_clearance(np.ascontiguousarray(r.path), 0.0, sc.uav_speed)
    assert r.feasible == (clearance >= cfg.safety_margin and r.bounds_margin_km >= 0)


def test_an_observers_exception_is_raised_from_plan():
    class ObserverError(Exception):
        pass

    def boom(o):
        if o.kind == "iteration":
            raise ObserverError("from the observer")

    with pytest.raises(ObserverError, match="from the observer"):
        up.plan(up.Scenario.paper(), up.PlannerConfig(seed=5), observer=boom)


@pytest.mark.parametrize("observe", [0, -2, "sometimes", 1.5, True])
def test_a_bad_observe_is_refused_naming_it(observe):
    with pytest.raises(up.InvalidConfigError, match="observe"):
        up.plan(up.Scenario.paper(), up.PlannerConfig(seed=5), observer=print, observe=observe)


def test_an_observer_must_be_callable():
    with pytest.raises(up.InvalidConfigError, match="observer"):
        up.plan(up.Scenario.paper(), up.PlannerConfig(seed=5), observer=42)


def test_an_observation_reads_as_python():
    _, seen, _ = _plan()
    assert (
        repr(seen[0])
        == "Observation(kind='init', block=0, iteration=None, best_cost=inf, evaluations=0, status=None)"
    )
    final = next(o for o in seen if o.kind == "final")
    assert f"status='{final.status}'" in repr(final) and "iteration=None" in repr(final)
