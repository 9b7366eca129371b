"""uavpso_rs: real-time UAV path planning with the improved PSO of Cheng et al., Rust inside.

>>> import uavpso_rs as up
>>> result = up.plan(up.Scenario.paper(), up.PlannerConfig(seed=1))
>>> result.feasible
True
"""

from . import (
    avoidance,
    encounters,
    export,
    geodesy,
    geojson,
    maps,
    reference,
    spline,
    terrain,
    threats,
    tracking,
)
from ._core import Cancel, Observation, Problem
from .catalogue import named_scenario, paper_case, scenario_names
from .config import PlannerConfig
from .errors import InternalError, InvalidConfigError, InvalidScenarioError, UavPsoError
from .kalman import KalmanPredictor
from .planner import PlannerStatus, PlanResult, path_cost, plan
from .realtime import RealtimePlanner, simulate
from .scenario import (
    CircleThreat,
    EllipseThreat,
    MovingObstacle,
    PolygonThreat,
    Scenario,
    SimulationSettings,
)
from .simulation import Loss, Replan, SimulationResult
from .tracking import ImmPredictor

__all__ = [
    "Cancel",
    "CircleThreat",
    "EllipseThreat",
    "ImmPredictor",
    "InternalError",
    "InvalidConfigError",
    "InvalidScenarioError",
    "KalmanPredictor",
    "Loss",
    "MovingObstacle",
    "Observation",
    "PlanResult",
    "PlannerConfig",
    "PlannerStatus",
    "PolygonThreat",
    "Problem",
    "RealtimePlanner",
    "Replan",
    "Scenario",
    "SimulationResult",
    "SimulationSettings",
    "UavPsoError",
    "avoidance",
    "encounters",
    "export",
    "geodesy",
    "geojson",
    "maps",
    "named_scenario",
    "paper_case",
    "path_cost",
    "plan",
    "reference",
    "scenario_names",
    "simulate",
    "spline",
    "terrain",
    "threats",
    "tracking",
]
__version__ = "0.1.0"
