"""The planner settings cross into the core once, by one key table: every default comes from the
core, the enumerations' names are the core's, and a key the core does not know is refused."""

from __future__ import annotations

import dataclasses
import typing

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
    args = (sc.world, sc.start, sc.goal, 0.0, sc.uav_speed, 0.0, up.PlannerConfig().weights())
    with pytest.raises(up.InvalidConfigError, match="'particle': is not a planner setting"):
        _core.plan(*args, {"particle": 3}, 1, [])
    with pytest.raises(up.InvalidConfigError, match="algorithm = genetic: must be one of standard"):
        _core.plan(*args, {"algorithm": "genetic"}, 1, [])
    out = _core.plan(*args, up.PlannerConfig().core_dict(), 1, [])
    assert isinstance(out, _core.CoreOutcome) and out.evaluations > 0 and out.source in ("swarm", "guide")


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
