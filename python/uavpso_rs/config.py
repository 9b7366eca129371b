"""Planner settings. Defaults come from the Rust core (``_core.default_config``), the one place they
are kept; the core also checks every value and names the field it rejects."""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
from dataclasses import dataclass
from typing import Any, Literal

from . import _core
from .errors import InvalidConfigError

_D = _core.default_config()
#: The settings in which the paper's mode differs from the defaults (the core's `PlannerConfig::paper`).
_PAPER = {k: v for k, v in _core.default_config(paper=True).items() if v != _D[k]}
#: The allowed names of each enumerated setting and the core's limits, from the core.
CHOICES = _core.config_choices()

# For type checkers; tests/test_config.py checks they list exactly the core's names.
Algorithm = Literal["standard", "linear", "improved", "immune"]
CostToGo = Literal["field", "straight"]
Encoding = Literal["guide", "straight"]
Boundary = Literal["clamp", "reflect", "random"]


#: The longest deadline a plan accepts (a day), the core's ``MAX_DEADLINE``.
MAX_DEADLINE_MS: float = CHOICES["max_deadline_ms"]


def check_seed(name: str, value: object) -> None:
    """A seed is ``None`` or an integer in [0, 2**64) (numpy's integers too), or an error naming
    ``name``."""
    if value is None:
        return
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not 0 <= int(value) < 2**64:
        raise InvalidConfigError(f"{name} = {value!r}: must be an integer in [0, 2**64) or None")


def _is_integer(value: object) -> bool:
    """An int, or numpy's (``numbers.Integral``); not a bool. The ABC check only past the common case."""
    return type(value) is int or (not isinstance(value, bool) and isinstance(value, numbers.Integral))


def _is_number(value: object) -> bool:
    """A float, or another real (``numbers.Real``: ints, numpy's floats); not a bool."""
    return type(value) is float or (not isinstance(value, bool) and isinstance(value, numbers.Real))


@functools.cache
def _field_kinds(cls: type) -> tuple[tuple[str, str, bool], ...]:
    """Each field of the dataclass ``cls`` (:class:`PlannerConfig` or a subclass) with the kind its
    value is checked as (``bool``, ``int``, ``float`` or ``other``) and whether it may be None: read
    once from the annotations, not at every config made (the real-time loop makes one an attempt)."""
    kinds = []
    for f in dataclasses.fields(cls):
        annotation = f.type if isinstance(f.type, str) else str(f.type)
        kind = next((k for k in ("bool", "int", "float") if k in annotation.split(" | ")), "other")
        kinds.append((f.name, kind, "None" in annotation))
    return tuple(kinds)


@dataclass(frozen=True)
class PlannerConfig:
    """How to plan.

    ``algorithm``: ``"improved"`` (the paper's: eq. 3 inertia, eq. 4 learning factors, eq. 5 chaos),
    ``"linear"`` (inertia 0.9 -> 0.4), ``"standard"`` (inertia 1, c1 = c2 = 2) or ``"immune"`` (linear
    inertia plus immune memory, vaccination and concentration-based selection; see ``rust/immune.rs``).
    ``control_points`` (n) are searched in chain blocks of ``block_size`` (N); ``iterations`` and
    ``stall_iterations`` bound each block; ``deadline_ms`` and ``max_evaluations`` bound the whole plan
    (shared among blocks), after which the best path so far is returned. ``deadline_ms`` covers the
    whole ``plan()`` call, smoothing and its exact check included (the smoothing gives way to the
    checked control polygon when time runs out). ``cost_to_go`` is how a block
    values the rest of the route: ``"field"`` (obstacle-aware distance to the goal, the default) or
    ``"straight"`` (the paper's straight line). ``encoding`` is the axis of the control points: the
    field's ``"guide"`` route (a curvilinear frame, offsets within ``corridor`` km; the default) or the
    paper's ``"straight"`` start-goal axis. ``safety_margin`` (km) is the clearance a feasible path
    keeps from every threat. Ablations: ``adaptive_inertia``, ``adaptive_learning``, ``chaos``, ``chain``.
    """

    algorithm: Algorithm = _D["algorithm"]
    particles: int = _D["particles"]
    iterations: int = _D["iterations"]
    control_points: int = _D["control_points"]
    block_size: int = _D["block_size"]
    seed: int | None = None
    deadline_ms: float | None = None
    safety_margin: float = 0.0
    stall_iterations: int | None = _D["stall_iterations"]
    stall_tolerance: float = _D["stall_tolerance"]
    target_cost: float | None = None
    max_evaluations: int | None = None
    chain: bool = _D["chain"]
    adaptive_inertia: bool = _D["adaptive_inertia"]
    adaptive_learning: bool = _D["adaptive_learning"]
    chaos: bool = _D["chaos"]
    cost_to_go: CostToGo = _D["cost_to_go"]
    field_cells: int = _D["field_cells"]
    encoding: Encoding = _D["encoding"]
    corridor: float = _D["corridor"]
    seed_guess: bool = _D["seed_guess"]
    boundary: Boundary = _D["boundary"]
    inertia: float = _D["inertia"]
    w_max: float = _D["w_max"]
    w_min: float = _D["w_min"]
    lambda_: float = _D["lambda"]
    c1_max: float = _D["c1_max"]
    c1_min: float = _D["c1_min"]
    c2_max: float = _D["c2_max"]
    c2_min: float = _D["c2_min"]
    c_standard: float = _D["c_standard"]
    velocity_fraction: float = _D["velocity_fraction"]
    chaos_candidates: int = _D["chaos_candidates"]
    chaos_radius: float = _D["chaos_radius"]
    mu: float = _D["mu"]
    weight_length: float = _D["weight_length"]
    weight_threat: float = _D["weight_threat"]
    weight_turn: float = _D["weight_turn"]
    danger_band: float = _D["danger_band"]
    penalty_slope: float = _D["penalty_slope"]
    #: In 3-D: metres a path keeps above a zone's ceiling or below its floor, the weight of the
    #: altitude gained (km of climb against km of length: the climb's energy), and, where the
    #: scenario has a ``preferred_agl_m``, the weight of straying from it (per km flown per km of
    #: height away: at 1, a kilometre flown 100 m off costs as 100 m of length).
    vertical_margin_m: float = 10.0
    weight_climb: float = 1.0
    weight_height: float = 1.0

    def __post_init__(self) -> None:
        for name, kind, optional in _field_kinds(type(self)):
            value = getattr(self, name)
            if value is None:
                if not optional:
                    raise InvalidConfigError(f"{name} = None: a value is required")
                continue
            if kind == "bool":
                if not isinstance(value, bool):
                    raise InvalidConfigError(f"{name} = {value!r}: must be True or False")
            elif kind == "int":
                if not _is_integer(value):
                    raise InvalidConfigError(f"{name} = {value!r}: must be an integer")
                if name == "seed":
                    check_seed("seed", value)
                elif value < 0 or (value == 0 and name != "chaos_candidates"):
                    raise InvalidConfigError(f"{name} = {value!r}: must be >= 1")
                object.__setattr__(self, name, int(value))
            elif kind == "float":
                if not _is_number(value):
                    raise InvalidConfigError(f"{name} = {value!r}: must be a number")
                object.__setattr__(self, name, float(value))
        for name in ("algorithm", "cost_to_go", "encoding", "boundary"):
            allowed = CHOICES[name]
            if getattr(self, name) not in allowed:
                raise InvalidConfigError(
                    f"{name} = {getattr(self, name)!r}: must be one of {', '.join(allowed)}"
                )
        for name in ("vertical_margin_m", "weight_climb", "weight_height"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise InvalidConfigError(f"{name} = {v!r}: must be finite and >= 0")
        if self.deadline_ms is not None and not 0.0 <= self.deadline_ms <= MAX_DEADLINE_MS:
            # Checked here, not only in the core: plan() hands the core a share of it.
            raise InvalidConfigError(
                f"deadline_ms = {self.deadline_ms!r}: must be >= 0 and <= {MAX_DEADLINE_MS:.0f} ms"
            )
        if self.block_size > self.control_points and self.chain:
            raise InvalidConfigError(
                f"block_size = {self.block_size}: must not exceed control_points = {self.control_points}"
            )
        # Every range rule is the core's: checked here, where the config is made, by the core itself,
        # which keeps the settings it read (``core``) for every plan of this config.
        object.__setattr__(self, "_core_config", _core.CoreConfig(self.core_dict()))

    @property
    def core(self) -> _core.CoreConfig:
        """The core's settings of this config, validated once where it was made."""
        core: _core.CoreConfig = self.__dict__["_core_config"]
        return core

    def __getstate__(self) -> dict[str, Any]:
        # The core's settings are not pickled: they are made again from the fields.
        return {k: v for k, v in self.__dict__.items() if k != "_core_config"}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        object.__setattr__(self, "_core_config", _core.CoreConfig(self.core_dict()))

    @classmethod
    def paper(cls, **changes: Any) -> PlannerConfig:
        """The paper's algorithm as written: control points on the straight start-goal axis, blocks
        scored by their polyline plus the straight-line distance to the goal, swarms initialised at
        random (no guide), iterations run out unless a swarm finds nothing at all (its
        ``stall_tolerance``)."""
        return cls(**{**_PAPER, **changes})

    def replace(self, **changes: Any) -> PlannerConfig:
        """A copy with some fields changed, checked as a new config is."""
        unknown = changes.keys() - self.__dataclass_fields__.keys()
        if unknown:
            raise TypeError(f"PlannerConfig.replace: no field named {', '.join(sorted(unknown))}")
        # The fields copied and changed, then checked: what dataclasses.replace does, without a call
        # to the frozen __init__ of 40-odd fields (the real-time loop makes one per attempt).
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)
        new.__dict__.update(changes)
        new.__post_init__()
        return new

    def weights(self) -> tuple[float, float, float, float, float]:
        """Cost weights in the core's order."""
        return (
            self.weight_length,
            self.weight_threat,
            self.weight_turn,
            self.danger_band,
            self.penalty_slope,
        )

    def core_dict(self) -> dict[str, Any]:
        """The settings the core's planner reads."""
        skip = {
            "seed",
            "safety_margin",
            "weight_length",
            "weight_threat",
            "weight_turn",
            "danger_band",
            "penalty_slope",
            "vertical_margin_m",  # the 3-D problem's (the core's VerticalLimits)
            "weight_climb",
            "weight_height",
        }
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name not in skip}
        d["lambda"] = d.pop("lambda_")
        return d
