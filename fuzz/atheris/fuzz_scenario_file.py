"""Fuzzes the scenario-file loader with atheris: any text either loads into a scenario or raises
the package's InvalidScenarioError (a ValueError); nothing else may escape.

    .venv/bin/python fuzz/atheris/fuzz_scenario_file.py fuzz/atheris/corpus/scenario_file -max_total_time=60
"""

from __future__ import annotations

import sys

import atheris
import numpy as np

# The editable install imports through maturin's loader; instrument what it loads directly.
with atheris.instrument_imports(enable_loader_override=False):
    from uavpso_rs import Scenario
    from uavpso_rs.errors import InvalidScenarioError


def one_input(data: bytes) -> None:
    """One fuzz case: the bytes as text, loaded as TOML and as GeoJSON (whose start and goal are
    the text's own role points, or refused)."""
    text = data.decode("utf-8", errors="replace")
    try:
        Scenario.from_geojson("{" + text if not text.lstrip().startswith("{") else text)
    except InvalidScenarioError:
        pass
    try:
        sc = Scenario.from_text(text, source="fuzz")
    except InvalidScenarioError:
        return
    # A loaded scenario is valid: its world builds and its start is clear of every static threat
    # (a moving obstacle may cover it at the start time; the planner then reports no safe path).
    here = np.array([sc.start, sc.start])
    assert sc.world.segment_clearances(here).min() >= 0.0


if __name__ == "__main__":
    atheris.Setup(sys.argv, one_input)
    atheris.Fuzz()
