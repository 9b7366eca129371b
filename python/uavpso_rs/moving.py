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

    Traffic in three dimensions: ``altitudes_m`` (K,) metres AMSL aligned with ``positions`` (or
    ``positions`` given as (K, 3) rows ``(x, y, altitude_m)``), moving by the same model, and
    ``half_height_m``, the half-height of the obstacle's cylinder: it conflicts with the UAV only where
    both the horizontal distance is under ``radius`` and the vertical one under ``half_height_m``
    (None with altitudes: unbounded in height, as in 2-D). Without altitudes the obstacle is the 2-D
    one, exactly as before.
    """

    positions: FloatArray
    radius: float
    t0: float = 0.0
    dt: float = 1.0
    detectable_from_s: float | None = None
    altitudes_m: FloatArray | None = None
    half_height_m: float | None = None

    def __post_init__(self) -> None:
        raw = np.asarray(self.positions, dtype=object)
        if raw.ndim == 2 and raw.shape[1] == 3:
            if self.altitudes_m is not None:
                raise InvalidScenarioError(
                    "moving.altitudes_m: give the altitudes either as a third column of positions or here"
                )
            rows = np.array(self.positions, dtype=np.float64)
            object.__setattr__(self, "positions", rows[:, :2])
            object.__setattr__(self, "altitudes_m", rows[:, 2])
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
        if self.altitudes_m is not None:
            alt = np.array(self.altitudes_m, dtype=np.float64).reshape(-1)
            if alt.shape != (len(pos),):
                raise InvalidScenarioError(
                    f"moving.altitudes_m: {alt.size} values for {len(pos)} positions: need one per position"
                )
            bad = np.flatnonzero(~np.isfinite(alt))
            if len(bad):
                raise InvalidScenarioError(f"moving.altitudes_m[{bad[0]}] = {alt[bad[0]]}: must be finite")
            alt.setflags(write=False)
            object.__setattr__(self, "altitudes_m", alt)
        if self.half_height_m is not None:
            if self.altitudes_m is None:
                raise InvalidScenarioError(
                    f"moving.half_height_m = {self.half_height_m!r}: a half-height needs altitudes_m"
                )
            v = number("moving.half_height_m", self.half_height_m)
            if not (math.isfinite(v) and v > 0):
                raise InvalidScenarioError(f"moving.half_height_m = {v!r}: must be finite and > 0 or None")
            object.__setattr__(self, "half_height_m", v)

    @property
    def has_altitude(self) -> bool:
        """Whether this is traffic in three dimensions (it has altitudes)."""
        return self.altitudes_m is not None

    def _key(self) -> tuple:
        return (
            self.positions.shape,
            self.positions.tobytes(),
            self.radius,
            self.t0,
            self.dt,
            self.detectable_from_s,
            None if self.altitudes_m is None else self.altitudes_m.tobytes(),
            self.half_height_m,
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

    def altitudes_at(self, times: npt.ArrayLike) -> FloatArray:
        """Altitudes (N,) m AMSL at ``times`` (N,), by the horizontal motion's model: linear between
        samples, the first before the first sample, the last vertical rate kept after the last."""
        if self.altitudes_m is None:
            raise InvalidScenarioError("moving.altitudes_m: this obstacle has no altitudes (2-D traffic)")
        t = np.asarray(times, dtype=np.float64).reshape(-1)
        alt = self.altitudes_m
        u = (t - self.t0) / self.dt
        if len(alt) == 1:
            return np.full(t.shape, alt[0])
        last = len(alt) - 1
        k = np.clip(np.floor(u), 0, last - 1).astype(np.intp)
        s = np.where(u <= 0, 0.0, u - k)  # beyond the last sample s > 1: the last rate goes on
        return alt[k] + s * (alt[k + 1] - alt[k])
