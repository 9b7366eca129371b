"""Moving obstacles: sampled true motion, read the same way by Python and the Rust core."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from . import _core
from .errors import InvalidScenarioError
from .validation import number, points_array

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class MovingObstacle:
    """An obstacle at ``positions[k]`` at time ``t0 + k * dt`` (s), with a threat ``radius`` (km).

    Between samples it moves in a straight line; after the last one it keeps its last velocity; before
    the first it waits at the first position (the core's motion model, the one the planner uses:
    :meth:`positions_at` asks it). ``detectable_from_s``: a pop-up, which the real-time loop's
    sensor cannot see before that time (None: always visible in range). Refused here, naming the
    field and value (``moving.radius``): the core's rules, as for threats.
    """

    positions: FloatArray
    radius: float
    t0: float = 0.0
    dt: float = 1.0
    detectable_from_s: float | None = None

    def __post_init__(self) -> None:
        pos = points_array("moving.positions", self.positions, allow_empty=False, finite=False)
        pos.setflags(write=False)
        object.__setattr__(self, "positions", pos)
        for name in ("radius", "t0", "dt"):
            object.__setattr__(self, name, number(f"moving.{name}", getattr(self, name)))
        try:
            self.positions_at(np.empty(0))  # the core validates what it would read
        except InvalidScenarioError as exc:
            raise InvalidScenarioError(str(exc).replace("moving[0].", "moving.", 1)) from None
        if self.detectable_from_s is not None:
            v = number("moving.detectable_from_s", self.detectable_from_s)
            if not math.isfinite(v):
                raise InvalidScenarioError(f"moving.detectable_from_s = {v!r}: must be finite or None")
            object.__setattr__(self, "detectable_from_s", v)

    def _key(self) -> tuple:
        return (
            self.positions.shape,
            self.positions.tobytes(),
            self.radius,
            self.t0,
            self.dt,
            self.detectable_from_s,
        )

    def __eq__(self, other: object) -> bool:
        return isinstance(other, MovingObstacle) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def positions_at(self, times: npt.ArrayLike) -> FloatArray:
        """Centres (N, 2) at ``times`` (N,), by the core's motion model."""
        t = np.ascontiguousarray(np.asarray(times, dtype=np.float64).reshape(-1))
        return _core.moving_positions(self.positions, self.radius, self.t0, self.dt, t)

    def position_at(self, t: float) -> FloatArray:
        """Centre at time ``t``."""
        return self.positions_at([t])[0]
