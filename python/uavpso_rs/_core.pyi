"""Type stubs for the Rust extension ``uavpso_rs._core`` (see ``rust/python/``)."""

from collections.abc import Callable
from typing import Literal, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "Cancel",
    "CoreConfig",
    "CoreGuidance",
    "CoreOutcome",
    "Observation",
    "Problem",
    "Terrain",
    "VerticalLimits",
    "World",
    "bspline_track",
    "check_polygon",
    "config_choices",
    "curvature_radii",
    "default_config",
    "fillet",
    "moving_positions",
    "paper_threats",
    "scattered_threats",
]

_F64 = npt.NDArray[np.float64]
_Weights = tuple[float, float, float, float, float]

@final
class World:
    def __new__(
        cls,
        bounds: tuple[float, float, float, float],
        threats: _F64,
        moving: list[tuple[_F64, float, float, float]],
        polygons: list[_F64] = ...,
    ) -> World: ...
    def with_moving(self, moving: list[tuple[_F64, float, float, float]]) -> World: ...
    def path_clearance(self, points: _F64, start_time: float, speed: float) -> float: ...
    def segment_clearances(self, points: _F64) -> _F64: ...
    def bounds_margin(self, points: _F64) -> float: ...
    def has_moving(self) -> bool: ...
    def disc_count(self) -> int: ...
    def check_track(
        self, points: _F64, start_time: float, speed: float, margin: float, budget_ms: float | None
    ) -> tuple[float, npt.NDArray[np.uintp]] | None: ...
    def moving_segment_clearances(self, points: _F64, times: _F64) -> _F64: ...
    def shortest_distance(
        self, start: tuple[float, float], goal: tuple[float, float], inflation: float
    ) -> float: ...
    def shortest_route(
        self, start: tuple[float, float], goal: tuple[float, float], inflation: float, max_step: float
    ) -> _F64 | None: ...
    def distance_field(
        self, goal: tuple[float, float], margin: float, cells: int, points: _F64, start: tuple[float, float]
    ) -> tuple[_F64, _F64 | None]: ...

def default_config(paper: bool = False) -> dict[str, float | int | bool | str | None]: ...
def config_choices() -> dict[str, list[str] | float | int]: ...

@final
class CoreConfig:
    """The core's planner settings, validated once where they are made (``PlannerConfig.core``)."""

    def __new__(cls, config: dict[str, float | int | bool | str | None]) -> CoreConfig: ...
    def with_deadline_ms(self, deadline_ms: float | None) -> CoreConfig: ...
    @property
    def deadline_ms(self) -> float | None: ...

def moving_positions(positions: _F64, radius: float, t0: float, dt: float, times: _F64) -> _F64: ...
def paper_threats() -> _F64: ...
def check_polygon(vertices: _F64, field: str) -> _F64: ...
def scattered_threats(count: int, coverage: float, seed: int) -> _F64: ...
def fillet(polyline: _F64, radius: float, start_heading: float | None = None) -> _F64 | None: ...
def curvature_radii(path: _F64) -> _F64: ...
def bspline_track(control: _F64, spacing_km: float, multiplicity: list[int] | None = None) -> _F64: ...

FILLET_ARC_STEP_RAD: float
STRAIGHT_RAD: float
MAX_CURVE_TURN_RAD: float
FILLET_SPACING_KM: float

@final
class Problem:
    """One planning query, validated once and frozen (see rust/python/problem.rs)."""

    def __new__(
        cls,
        world: World,
        start: tuple[float, float],
        goal: tuple[float, float],
        start_time: float,
        speed: float,
        safety_margin: float = 0.0,
        weights: _Weights | None = None,
        vertical: VerticalLimits | None = None,
    ) -> Problem: ...
    @property
    def world(self) -> World: ...
    @property
    def start(self) -> tuple[float, float]: ...
    @property
    def goal(self) -> tuple[float, float]: ...
    @property
    def start_time(self) -> float: ...
    @property
    def speed(self) -> float: ...
    @property
    def safety_margin(self) -> float: ...
    @property
    def weights(self) -> _Weights: ...
    @property
    def vertical(self) -> VerticalLimits | None: ...
    def with_moving(self, moving: list[tuple[_F64, float, float, float]]) -> Problem: ...
    def from_here(self, position: tuple[float, float], t: float) -> Problem: ...
    def guidance(
        self,
        config: CoreConfig,
        deadline_ms: float | None = None,
        cancel: Cancel | None = None,
        reuse: CoreGuidance | None = None,
    ) -> CoreGuidance: ...
    def plan(
        self,
        config: CoreConfig,
        seed: int | None = None,
        restrictions: list[tuple[int, str, float]] = ...,
        guidance: CoreGuidance | None = None,
        cancel: Cancel | None = None,
        observer: Callable[[Observation], bool | None] | None = None,
        observe: int | str | None = None,
    ) -> CoreOutcome: ...
    def cost(self, points: _F64) -> tuple[float, float, float, float, float]: ...
    def check_track(
        self, track: _F64, budget_ms: float | None = None, margin: float | None = None
    ) -> tuple[float, npt.NDArray[np.uintp]] | None: ...

@final
class Terrain:
    """A validated ground grid (each cell's highest and lowest ground, m AMSL)."""

    def __new__(
        cls, origin: tuple[float, float], cell_size: tuple[float, float], top: _F64, bottom: _F64
    ) -> Terrain: ...
    def extent(self) -> tuple[float, float, float, float]: ...
    def end_floor(self, points: _F64, low: float) -> _F64: ...
    def ground_at(self, points: _F64) -> _F64: ...

@final
class VerticalLimits:
    """The vertical part of a 3-D problem: band, climb limits, ends' altitudes, volumes."""

    def __new__(
        cls,
        terrain: Terrain,
        agl_limits: tuple[float, float],
        max_climb_deg: float,
        max_descent_deg: float,
        start_altitude: float,
        goal_altitude: float,
        vertical_margin: float,
        climb_weight: float,
        volumes: World,
        floors: _F64,
        ceilings: _F64,
        preferred_agl: float | None,
        height_weight: float,
    ) -> VerticalLimits: ...
    def check(
        self, points: _F64, altitudes: _F64, margin: float
    ) -> tuple[float, float, float, float, int | None]: ...
    def profile(
        self,
        points: _F64,
        start_altitude: float,
        end_altitude: float | None,
        targets: _F64,
        margin: float,
    ) -> tuple[_F64, _F64, float, float, float]: ...

@final
class Cancel:
    """A cancel flag: ``set()`` from any thread stops every plan given it within one evaluation."""

    def __init__(self) -> None: ...
    def set(self) -> None: ...
    def is_set(self) -> bool: ...

@final
class Observation:
    """What an observer of a plan's search is told (see ``uavpso_rs.plan``'s ``observer``)."""

    @property
    def kind(self) -> Literal["init", "iteration", "final"]: ...
    @property
    def block(self) -> int: ...
    @property
    def iteration(self) -> int | None: ...
    @property
    def best_cost(self) -> float: ...
    @property
    def evaluations(self) -> int: ...
    @property
    def dimensions(self) -> int | None: ...
    @property
    def status(self) -> str | None: ...

@final
class CoreGuidance:
    """A plan's guidance (distance field and guide route), reusable by plans of the same problem."""

    @property
    def has_field(self) -> bool: ...
    @property
    def tangent_graphs(self) -> int: ...
    @property
    def reused_field(self) -> bool: ...

@final
class CoreOutcome:
    """What the core's planner returns (see rust/python/problem.rs)."""

    @property
    def control_points(self) -> _F64: ...
    @property
    def offsets(self) -> _F64: ...
    @property
    def cost(self) -> float: ...
    @property
    def length(self) -> float: ...
    @property
    def exposure(self) -> float: ...
    @property
    def turn(self) -> float: ...
    @property
    def violation(self) -> float: ...
    @property
    def min_clearance(self) -> float: ...
    @property
    def bounds_margin(self) -> float: ...
    @property
    def feasible(self) -> bool: ...
    @property
    def evaluations(self) -> int: ...
    @property
    def iterations(self) -> int: ...
    @property
    def elapsed_ms(self) -> float: ...
    @property
    def convergence(self) -> _F64: ...
    @property
    def status(
        self,
    ) -> Literal[
        "max_iterations", "stalled", "target_cost", "evaluation_budget", "deadline", "cancelled"
    ]: ...
    @property
    def block_status(self) -> list[str]: ...
    @property
    def seed(self) -> int: ...
    @property
    def source(self) -> Literal["swarm", "guide", "guide_fallback"]: ...
    @property
    def guide(self) -> _F64 | None: ...
    @property
    def profile_points(self) -> _F64 | None: ...
    @property
    def profile_altitudes(self) -> _F64 | None: ...
    @property
    def control_altitudes(self) -> _F64 | None: ...
    @property
    def control_targets(self) -> _F64 | None: ...

def _panic_probe() -> None:
    """Only in test builds (feature ``panic-probe``): panics inside the boundary guard."""
