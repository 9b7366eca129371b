"""Real aircraft tracks for the benchmarks: six ADS-B flights bundled by the ``traffic`` package
(offline; an optional benchmark dependency: ``pip install traffic 'pandas<3'``).

Each flight is cleaned (stale repeats dropped, fixes whose implied speed exceeds 0.4 km/s from the
last kept fix rejected), resampled to 1 s by linear interpolation of time, and projected to km
east/north of its first fix (pymap3d's WGS-84 east-north-up). Turning stretches are where the track
changes by more than 1 deg/s over 10 s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

#: The flights: an airliner sightseeing flight, a tanker's racetracks, a parabolic flight, a navaid
#: calibration orbit, a circling aircraft, a rescue helicopter.
FLIGHTS = (
    "belevingsvlucht",
    "inflight_refuelling",
    "zero_gravity",
    "vienna",
    "aircraft_carrier",
    "rega_sg",
)

MAX_SPEED_KM_S = 0.4
FT_M = 0.3048


@dataclass(frozen=True)
class RealTrack:
    """One flight at 1 s: ``positions`` (K, 2) km east/north, ``altitudes_m`` (K,) its barometric
    altitude in metres (ADS-B reports feet), and its name."""

    name: str
    positions: FloatArray
    altitudes_m: FloatArray

    def speeds(self) -> FloatArray:
        """Speed over each second, km/s."""
        return np.hypot(*np.diff(self.positions, axis=0).T)

    def turn_rates_deg_s(self, window: int = 10) -> FloatArray:
        """Heading change per second over ``window`` s centred windows (K,), deg/s (0 at the ends)."""
        v = np.diff(self.positions, axis=0)
        heading = np.unwrap(np.arctan2(v[:, 1], v[:, 0]))
        rate = np.zeros(len(self.positions))
        h = window // 2
        rate[h : len(heading) - h] = np.degrees(np.abs(heading[window:] - heading[:-window])) / window
        return rate


@cache
def load(name: str) -> RealTrack:
    """The flight ``name`` (one of :data:`FLIGHTS`), cleaned, resampled and projected."""
    import pymap3d
    from traffic.data import samples

    data = getattr(samples, name).data
    t = (data["timestamp"] - data["timestamp"].iloc[0]).dt.total_seconds().to_numpy(dtype=np.float64)
    lat = data["latitude"].to_numpy(dtype=np.float64)
    lon = data["longitude"].to_numpy(dtype=np.float64)
    alt = data["altitude"].to_numpy(dtype=np.float64, na_value=np.nan) * FT_M
    ok = np.isfinite(lat) & np.isfinite(lon) & np.isfinite(t) & np.isfinite(alt)
    t, lat, lon, alt = t[ok], lat[ok], lon[ok], alt[ok]
    e, n, _ = pymap3d.geodetic2enu(lat, lon, 0.0, lat[0], lon[0], 0.0)
    xy = np.column_stack([e, n]) / 1e3
    keep = [0]
    for k in range(1, len(t)):
        last = keep[-1]
        dt = t[k] - t[last]
        if dt <= 0 or np.allclose(xy[k], xy[last]):
            continue  # stale repeat or out of order
        if math.dist(xy[k], xy[last]) / dt > MAX_SPEED_KM_S:
            continue  # mistimed jump
        keep.append(k)
    t, xy, alt = t[keep], xy[keep], alt[keep]
    grid = np.arange(math.ceil(t[0]), math.floor(t[-1]) + 1.0)
    resampled = np.column_stack([np.interp(grid, t, xy[:, 0]), np.interp(grid, t, xy[:, 1])])
    return RealTrack(name, resampled, np.interp(grid, t, alt))


def all_tracks() -> list[RealTrack]:
    """Every flight in :data:`FLIGHTS`."""
    return [load(n) for n in FLIGHTS]
