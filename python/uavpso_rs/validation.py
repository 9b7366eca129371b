"""Conversions of user values to the package's types, naming the field on failure. Value ranges
(coordinates, radii, ...) are the Rust core's rules; these only check types and shapes."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from .errors import InvalidScenarioError

FloatArray = npt.NDArray[np.float64]


def number(field_name: str, value: object) -> float:
    """``value`` as a float, or an error naming ``field_name``. Range checks are the core's."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InvalidScenarioError(f"{field_name} = {value!r}: must be a real number")
    return float(value)


def points_array(field_name: str, value: object, allow_empty: bool = True, finite: bool = True) -> FloatArray:
    """``value`` as a float array of shape (K, 2), finite unless ``finite`` is off (then the core
    checks the values, naming the field in full), or an error naming ``field_name``. Coordinate
    ranges are the core's."""
    try:
        pts = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidScenarioError(f"{field_name} = {value!r}: must be numbers of shape (K, 2)") from None
    if pts.ndim != 2 or pts.shape[1] != 2 or (pts.shape[0] == 0 and not allow_empty):
        least = "" if allow_empty else " with K >= 1"
        raise InvalidScenarioError(f"{field_name}: shape {pts.shape}: must be (K, 2){least}")
    bad = np.argwhere(~np.isfinite(pts)) if finite else ()
    if len(bad):
        k, d = bad[0]
        raise InvalidScenarioError(f"{field_name}[{k}][{d}] = {pts[k, d]}: must be finite")
    return pts


def items(field_name: str, value: object) -> tuple[Any, ...]:
    """``value`` as a tuple of its items (a sequence is needed, not a single object or None)."""
    if isinstance(value, (str, bytes)):
        raise InvalidScenarioError(f"{field_name} = {value!r}: must be a sequence")
    try:
        return tuple(value)  # type: ignore[call-overload]
    except TypeError:
        raise InvalidScenarioError(f"{field_name} = {value!r}: must be a sequence") from None


def point(field_name: str, value: object) -> tuple[float, float]:
    """``value`` as a pair of floats: a sequence ``(x, y)`` or a ``Point`` geometry (shapely, a
    GeoJSON-like dict or anything with a ``__geo_interface__``)."""
    g = getattr(value, "__geo_interface__", value)
    if isinstance(g, dict):
        if g.get("type") != "Point":
            raise InvalidScenarioError(f"{field_name} = {value!r}: a geometry here must be a Point")
        value = tuple(g.get("coordinates") or ())[:2]
    try:
        x, y = value  # type: ignore[misc]
    except (TypeError, ValueError):
        raise InvalidScenarioError(f"{field_name} = {value!r}: must be a pair (x, y)") from None
    return (number(f"{field_name}[0]", x), number(f"{field_name}[1]", y))


def band(field_name: str, value: object) -> tuple[float, float]:
    """``value`` as a pair of finite floats ``(lowest, highest)``, the lowest first, or an error
    naming ``field_name``."""
    limits = items(field_name, value)
    if len(limits) != 2:
        raise InvalidScenarioError(f"{field_name} = {value!r}: must be (lowest, highest)")
    lo, hi = (number(f"{field_name}[{i}]", v) for i, v in enumerate(limits))
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise InvalidScenarioError(f"{field_name} = {value!r}: must be finite, the lowest first")
    return lo, hi
