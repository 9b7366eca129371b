"""A track flown at constant speed: where the UAV is at a time, what it still has to fly, and the
flown record's rows made exact for separation (both motions linear between consecutive rows)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from .avoidance import segment_approaches
from .moving import MovingObstacle
from .polyline import arc_lengths
from .scenario import Scenario

FloatArray = npt.NDArray[np.float64]


class AltitudeProfile:
    """A 2-D flight's altitude (m AMSL) over time: linear between knots ``(times, altitudes)``, held
    before the first and after the last. A vertical manoeuvre is a new profile that keeps the past
    (:meth:`then`), so the final profile is the whole flight's."""

    def __init__(self, times: npt.ArrayLike, altitudes: npt.ArrayLike) -> None:
        self.times = np.asarray(times, dtype=np.float64)
        self.altitudes = np.asarray(altitudes, dtype=np.float64)

    @classmethod
    def level(cls, t: float, altitude_m: float) -> AltitudeProfile:
        """Level flight at ``altitude_m`` from ``t``."""
        return cls([t], [altitude_m])

    def at(self, t: npt.ArrayLike) -> FloatArray:
        """Altitudes at the times ``t``."""
        return np.interp(np.asarray(t, dtype=np.float64), self.times, self.altitudes)

    def then(self, t: float, target_m: float, rate_m_s: float) -> AltitudeProfile:
        """This profile up to ``t``, then a climb or descent at ``rate_m_s`` to ``target_m``, held."""
        now = float(self.at(t))
        keep = self.times < t
        end = t + abs(target_m - now) / rate_m_s
        times = [*self.times[keep], t, *([end] if end > t else [])]
        altitudes = [*self.altitudes[keep], now, *([target_m] if end > t else [])]
        return AltitudeProfile(times, altitudes)


class FlownTrack:
    """A polyline flown at constant ``speed`` from time ``t0``."""

    def __init__(self, path: FloatArray, t0: float, speed: float) -> None:
        self.path = np.asarray(path, dtype=np.float64)
        self.arc = arc_lengths(self.path)
        self.t0, self.speed = t0, speed

    @property
    def end_time(self) -> float:
        """When the last vertex is reached."""
        return self.t0 + self.arc[-1] / self.speed

    def at(self, t: npt.ArrayLike) -> FloatArray:
        """Positions at the times ``t`` (held at the ends outside the flight)."""
        s = np.clip((np.asarray(t, dtype=np.float64) - self.t0) * self.speed, 0.0, self.arc[-1])
        x = np.interp(s, self.arc, self.path[:, 0])
        y = np.interp(s, self.arc, self.path[:, 1])
        return np.stack([x, y], axis=-1)

    def vertices_between(self, t_from: float, t_to: float) -> FloatArray:
        """Rows ``(t, x, y)`` of the vertices reached strictly between the two times."""
        times = self.t0 + self.arc / self.speed
        inside = (times > t_from) & (times < t_to)
        return np.column_stack([times[inside], self.path[inside]])

    def remainder(self, t: float) -> FloatArray:
        """The polyline still to fly from time ``t``."""
        s = (t - self.t0) * self.speed
        ahead = self.arc > s
        return np.vstack([self.at(t)[None], self.path[ahead]]) if ahead.any() else self.at(t)[None]

    def heading(self, t: float) -> FloatArray:
        """Unit direction of flight at ``t`` (the last leg's direction once the track is flown)."""
        s = min(max((t - self.t0) * self.speed, 0.0), self.arc[-1])
        k = int(np.clip(np.searchsorted(self.arc, s, side="right") - 1, 0, len(self.path) - 2))
        if len(self.path) < 2:
            return np.array([1.0, 0.0])
        d = self.path[k + 1] - self.path[k]
        n = float(np.hypot(*d))
        return d / n if n > 0 else np.array([1.0, 0.0])


def cylinder_clearances(
    uav: FloatArray, obstacle: FloatArray, radius: float, half_height_m: float | None
) -> FloatArray:
    """Per segment between consecutive rows (K - 1,), the horizontal clearance from an obstacle's
    cylinder at the instants the UAV is within its vertical reach, exact: rows ``(t, x, y,
    altitude_m)`` (km, m) at common times, both moving linearly between rows. The smallest
    ``distance - radius`` over the part of the segment where ``|altitude difference| < half_height_m``
    (``inf`` where there is none; the whole segment for ``half_height_m`` None or a NaN altitude,
    2-D traffic): negative exactly where the UAV is inside the cylinder."""
    a, b = uav[:, 1:3], obstacle[:, 1:3]
    x, y = a[:, 0] - b[:, 0], a[:, 1] - b[:, 1]
    x0, y0, dx, dy = x[:-1], y[:-1], np.diff(x), np.diff(y)
    lo, hi = np.zeros(len(x0)), np.ones(len(x0))
    if half_height_m is not None and uav.shape[1] > 3 and obstacle.shape[1] > 3:
        z = uav[:, 3] - obstacle[:, 3]
        z0, dz = z[:-1], np.diff(z)
        known = np.isfinite(z0) & np.isfinite(dz)
        flat = known & (dz == 0)
        moving = known & ~flat
        with np.errstate(divide="ignore", invalid="ignore"):
            s1 = (-half_height_m - z0) / dz
            s2 = (half_height_m - z0) / dz
        lo = np.where(moving, np.maximum(0.0, np.minimum(s1, s2)), lo)
        hi = np.where(moving, np.minimum(1.0, np.maximum(s1, s2)), hi)
        outside = flat & (np.abs(z0) >= half_height_m)
        lo, hi = np.where(outside, 1.0, lo), np.where(outside, 0.0, hi)
    den = dx * dx + dy * dy
    s = np.where(den > 0, -(x0 * dx + y0 * dy) / np.where(den > 0, den, 1.0), 0.0)
    s = np.clip(s, lo, np.maximum(lo, hi))  # distance is convex in s: its least on [lo, hi]
    d = np.hypot(x0 + s * dx, y0 + s * dy) - radius
    return np.where(lo <= hi, d, np.inf)


def separation(uav: FloatArray, obstacle: FloatArray, radius: float) -> float:
    """Smallest distance between the UAV and an obstacle's boundary, both ``(t, x, y)`` rows at common
    times, moving linearly between them."""
    _, d = segment_approaches(uav[:, 0], uav[:, 1:], obstacle[:, 1:])
    return float(d.min()) - radius


def union_rows(rows: FloatArray, scenario: Scenario, times: npt.ArrayLike = ()) -> FloatArray:
    """The flown rows with the obstacles' sample times (and ``times``: an altitude profile's knots)
    inserted (positions interpolated on the flown polyline), so that both motions are linear
    between consecutive rows."""
    t = rows[:, 0]
    knots = np.asarray(times, dtype=np.float64)
    extra = [t, knots[(knots > t[0]) & (knots < t[-1])]]
    for o in scenario.moving:
        k = np.arange(len(o.positions))
        ts = o.t0 + k * o.dt
        extra.append(ts[(ts > t[0]) & (ts < t[-1])])
    times = np.unique(np.concatenate(extra))
    # np.interp on repeated times (a vertex at a sample time) keeps the rows' order: fine.
    keep = np.concatenate([[True], np.diff(t) > 0])
    x = np.interp(times, t[keep], rows[keep, 1])
    y = np.interp(times, t[keep], rows[keep, 2])
    return np.column_stack([times, x, y])


def trajectories(
    uav: FloatArray, moving: tuple[MovingObstacle, ...], altitude: AltitudeProfile | None
) -> tuple[FloatArray, list[FloatArray], list[float | None] | None]:
    """A flight's rows: the UAV's ``(t, x, y)`` (``uav``), each obstacle's true position at the same
    times and, in a flight at an ``altitude`` among 3-D traffic, the altitudes as a fourth column
    (NaN for traffic without) with the obstacles' half-heights (None otherwise)."""
    t = uav[:, 0]
    obstacles = [np.column_stack([t, o.positions_at(t)]) for o in moving]
    if altitude is None or not any(o.has_altitude for o in moving):
        return uav, obstacles, None
    # Among 3-D traffic: rows carry altitudes and separations are from the cylinders.
    uav = np.column_stack([uav, altitude.at(t)])
    obstacles = [
        np.column_stack([rows, o.altitudes_at(t) if o.has_altitude else np.full(len(t), np.nan)])
        for rows, o in zip(obstacles, moving, strict=True)
    ]
    return uav, obstacles, [o.half_height_m for o in moving]


def separations_of(
    uav: FloatArray, obstacles: list[FloatArray], radii: list[float], half_heights: list[float | None] | None
) -> list[float]:
    """Each obstacle's smallest true separation from the flight (exact; from its cylinder among 3-D
    traffic, see :func:`trajectories`)."""
    if half_heights is None:
        return [separation(uav, o, r) for o, r in zip(obstacles, radii, strict=True)]
    return [
        float(cylinder_clearances(uav, rows, r, h).min(initial=math.inf))
        for rows, r, h in zip(obstacles, radii, half_heights, strict=True)
    ]
