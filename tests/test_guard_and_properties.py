"""No panic crosses the boundary; property-based checks over random scenarios and configs."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from independent_cost import path_clearance

import uavpso_rs as up
from uavpso_rs import _core


def test_a_rust_panic_becomes_the_package_exception():
    # The probe panics inside the same guard every entry point goes through.
    try:
        _core._panic_probe()
    except Exception as exc:
        assert isinstance(exc, up.InternalError) and isinstance(exc, up.UavPsoError)
        assert "deliberate panic" in str(exc)
    else:
        raise AssertionError("the probe did not raise")


coordinate = st.floats(min_value=0.0, max_value=100.0, allow_nan=False)
circles = st.lists(
    st.tuples(coordinate, coordinate, st.floats(min_value=0.5, max_value=20.0)), min_size=0, max_size=6
)


@st.composite
def scenarios(draw):
    threats = [up.CircleThreat(x, y, r) for x, y, r in draw(circles)]
    start = (draw(coordinate), draw(coordinate))
    goal = (draw(coordinate), draw(coordinate))
    try:
        return up.Scenario(start=start, goal=goal, threats=threats)
    except up.InvalidScenarioError:
        return None  # a documented rejection (start inside a threat, start equal to goal, ...)


@st.composite
def configs(draw):
    n = draw(st.integers(1, 12))
    return up.PlannerConfig(
        algorithm=draw(st.sampled_from(["standard", "linear", "improved", "immune"])),
        particles=draw(st.integers(1, 15)),
        iterations=draw(st.integers(1, 15)),
        control_points=n,
        block_size=draw(st.integers(1, n)),
        seed=draw(st.integers(0, 2**32)),
        safety_margin=draw(st.floats(0.0, 2.0)),
        encoding=draw(st.sampled_from(["guide", "straight"])),
        cost_to_go=draw(st.sampled_from(["field", "straight"])),
        max_evaluations=draw(st.one_of(st.none(), st.integers(1, 300))),
    )


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(), configs())
def test_plans_are_checked_and_reproducible(scenario, config):
    if scenario is None:
        return
    r = up.plan(scenario, config)
    # Reported feasible only if an independent check (numpy distances, no call into the core) agrees,
    # and the other way round (up to rounding at the margin itself).
    clearance = path_clearance(scenario.threats, np.asarray(r.path))
    inside = bool(np.all((r.path >= 0.0) & (r.path <= 100.0)))
    if abs(clearance - config.safety_margin) > 1e-9:
        assert r.feasible == (clearance >= config.safety_margin and inside), (clearance, r.summary())
    assert np.allclose(r.path[0], scenario.start) and np.allclose(r.path[-1], scenario.goal)
    assert np.array_equal(up.plan(scenario, config).path, r.path)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=3, max_size=3))
def test_only_documented_exceptions_escape_from_bad_threats(values):
    x, y, r = values
    try:
        up.Scenario(start=(0.0, 0.0), goal=(100.0, 100.0), threats=[up.CircleThreat(x, y, r)])
    except up.InvalidScenarioError as exc:
        # The constructor names its own field (threat.r); the scenario names start or goal.
        assert "threat." in str(exc) or "start" in str(exc) or "goal" in str(exc)


odd = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(2**70), 2**70),
    st.none(),
    st.text(max_size=3),
    st.booleans(),
)


@settings(max_examples=150, deadline=None)
@given(st.dictionaries(st.sampled_from(sorted(up.PlannerConfig.__dataclass_fields__)), odd, max_size=4))
def test_only_documented_exceptions_escape_from_odd_configs(changes):
    # Any field set to any odd value: it builds and plans (tiny budget), or raises a documented error.
    changes = {**changes, "max_evaluations": 200}
    try:
        up.plan(up.Scenario.paper(), up.PlannerConfig(**changes))
    except up.UavPsoError as exc:
        assert isinstance(exc, (ValueError, TypeError)) and not isinstance(exc, up.InternalError), exc


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios())
def test_scenario_files_round_trip(tmp_path_factory, scenario):
    if scenario is None:
        return
    path = tmp_path_factory.mktemp("round") / "s.toml"
    scenario.to_file(path)
    back = up.Scenario.from_file(path)
    assert (back.start, back.goal, back.threats, back.bounds) == (
        scenario.start,
        scenario.goal,
        scenario.threats,
        scenario.bounds,
    )


@settings(max_examples=60, deadline=None)
@given(st.text(max_size=200))
def test_any_text_loads_or_raises_the_documented_error(text):
    try:
        up.Scenario.from_text(text)
    except up.InvalidScenarioError:
        pass
