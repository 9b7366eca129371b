"""Shared scenarios for the tests."""

from __future__ import annotations

import pytest

import uavpso_rs as up


@pytest.fixture(scope="session")
def paper() -> up.Scenario:
    return up.Scenario.paper()


@pytest.fixture(scope="session")
def paper_optimum(paper: up.Scenario) -> float:
    length, _ = up.reference.shortest_path(paper)
    return length


def cup_scenario() -> up.Scenario:
    """A cup of discs open toward the start with the goal right behind it: the straight-line
    cost-to-go lures a chain block into the cup, from which no forward route leaves."""
    wall = [up.CircleThreat(60.0, y, 5.0) for y in range(30, 71, 8)]
    sides = [up.CircleThreat(x, y, 5.0) for x in (44.0, 52.0) for y in (30.0, 70.0)]
    return up.Scenario(start=(0.0, 50.0), goal=(100.0, 50.0), threats=wall + sides, name="cup")
