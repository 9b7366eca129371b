"""The planner settings cross into the core once, by one key table: every default comes from the
core, the enumerations' names are the core's, and a key the core does not know is refused."""

from __future__ import annotations

import dataclasses
import typing

import numpy as np
import pytest

import uavpso_rs as up
from uavpso_rs import _core, config


def test_every_setting_the_core_reads_defaults_to_the_core_value():
    defaults = _core.default_config()
    fields = {f.name: f.default for f in dataclasses.fields(up.PlannerConfig)}
    sent = up.PlannerConfig().core_dict()
    assert set(sent) <= set(defaults)  # nothing is sent that the core would not know
    for key, value in sent.items():
        assert value == defaults[key], key
    fields["lambda"] = fields.pop("lambda_")
    for key in set(defaults) & set(fields):
        assert fields[key] == defaults[key], key


def test_the_literal_types_list_the_core_names():
    choices = _core.config_choices()
    for name, alias in (
        ("algorithm", config.Algorithm),
        ("cost_to_go", config.CostToGo),
        ("encoding", config.Encoding),
        ("boundary", config.Boundary),
    ):
        assert set(typing.get_args(alias)) == set(choices[name]), name
    assert config.MAX_DEADLINE_MS == choices["max_deadline_ms"] == 86_400_000.0


def test_the_core_refuses_unknown_keys_and_names_them():
    sc = up.Scenario.paper()
    with pytest.raises(up.InvalidConfigError, match="'particle': is not a planner setting"):
        _core.CoreConfig({"particle": 3})
    with pytest.raises(up.InvalidConfigError, match="algorithm = genetic: must be one of standard"):
        _core.CoreConfig({"algorithm": "genetic"})
    out = sc.problem().plan(up.PlannerConfig().core, 1, [])
    assert isinstance(out, _core.CoreOutcome) and out.evaluations > 0 and out.source in ("swarm", "guide")


def test_a_config_pickles_and_copies_with_its_core_settings():
    import copy
    import pickle

    config = up.PlannerConfig(seed=4, deadline_ms=20.0, particles=12)
    for other in (pickle.loads(pickle.dumps(config)), copy.deepcopy(config), config.replace()):
        assert other == config and other.core.deadline_ms == config.core.deadline_ms == 20.0
        a = up.Scenario.paper().problem(other).plan(other.core, 3, [])
        b = up.Scenario.paper().problem(config).plan(config.core, 3, [])
        assert np.array_equal(a.control_points, b.control_points)
    with pytest.raises(up.InvalidConfigError, match="deadline_ms"):
        config.core.with_deadline_ms(-1.0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"particles": 200_000}, "particles = 200000: must be <= 100000"),
        ({"mu": 5.0}, r"mu = 5: must be in \(0, 4\]"),
        ({"field_cells": 1}, "field_cells = 1: must be between 2 and 4096"),
        ({"w_min": 0.95}, "w_min = 0.95: must not exceed w_max"),
    ],
)
def test_planner_config_refuses_the_core_rules_where_it_is_made(kwargs, message):
    with pytest.raises(up.InvalidConfigError, match=message):
        up.PlannerConfig(**kwargs)


def test_replace_is_a_new_config_checked_as_one_is():
    base = up.PlannerConfig(safety_margin=0.5, particles=30)
    changes = {"seed": 7, "max_evaluations": 500, "deadline_ms": 12.5, "inertia": np.float32(0.5)}
    fast = base.replace(**changes)
    made = up.PlannerConfig(**{**dataclasses.asdict(base), **changes})
    assert fast == made and hash(fast) == hash(made) and base.max_evaluations is None
    assert type(fast.inertia) is float and fast.core_dict() == made.core_dict()
    # The core's settings are the new ones: the plan keeps the new evaluation budget.
    capped = base.replace(max_evaluations=300, seed=1)
    assert (
        up.plan(up.Scenario.paper(), capped).evaluations
        <= 300
        < up.plan(up.Scenario.paper(), base).evaluations
    )
    with pytest.raises(up.InvalidConfigError, match=r"particles = 0: must be >= 1"):
        base.replace(particles=0)
    with pytest.raises(up.InvalidConfigError, match=r"inertia = True: must be a number"):
        base.replace(inertia=True)
    with pytest.raises(TypeError, match="no field named bogus"):
        base.replace(bogus=1)
