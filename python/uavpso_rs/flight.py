"""Closed-loop flight check: a planned track flown by a flight-dynamics model (JSBSim).

``fly(track_km, scenario)`` flies the track with JSBSim's bundled ``c172x`` (its own autopilot: the
roll channel of ``systems/Autopilot.xml`` holding the bank this module commands, the altitude hold of
``c172ap.xml``; throttle by a PI loop on airspeed) and an L1 path follower (Park, Deyst and How,
2004: lateral acceleration 2 V^2 sin(eta) / L1 toward the point L1 ahead on the track, flown as the
bank angle atan(a / g)). It returns the flown trajectory, the cross-track error and the flown
clearance to every threat.

Scale, honestly: no bundled JSBSim model is a 100 m/s UAV. The aircraft flies at its own cruise speed
``V_f`` (100 KTAS by default) and the track is scaled by ``k = (V_f / V_planned)^2``, so that every
turn needs the bank angle it needs at the planned speed (r = v^2 / (g tan(bank)): radii scale with
v^2). Cross-track errors are reported in the flown frame (metres the aircraft was off its scaled
track) and divided by ``k`` in the planned frame; the clearance is of the flown trajectory scaled back
to the planned frame. Needs the ``flight`` extra: ``pip install 'uavpso_rs[flight]'`` (JSBSim from
the Python package index, with its aircraft).
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .errors import InvalidConfigError
from .geodesy import to_geodetic, to_local
from .scenario import Scenario
from .validation import points_array

FloatArray = npt.NDArray[np.float64]

KNOT_MS = 0.514444
FOOT_M = 0.3048
GRAVITY_MS2 = 9.80665
#: Where the flight takes place when the scenario has no geodetic origin (only its frame matters).
DEFAULT_ORIGIN = (47.0, 8.0, 0.0)
GUIDANCE_HZ = 20.0


@dataclass(frozen=True)
class FlightCheck:
    """A flown track. ``flown_km`` (K, 3) rows ``(t_s, x_km, y_km)`` in the scenario's frame (the
    flown positions divided by ``scale``); ``cross_track_m`` (K,) the distance from each flown
    position to the scaled track, in the flown frame; ``clearance_km`` per threat, the flown
    trajectory's (planned frame); ``bank_deg`` (K,) the aircraft's bank; ``reached_goal`` whether it
    flew the whole track."""

    aircraft: str
    speed_ms: float
    scale: float
    planned_km: FloatArray
    flown_km: FloatArray
    cross_track_m: FloatArray
    bank_deg: FloatArray
    clearance_km: tuple[float, ...]
    reached_goal: bool

    @property
    def max_cross_track_m(self) -> float:
        """Largest cross-track error in the flown frame (m)."""
        return float(self.cross_track_m.max())

    @property
    def rms_cross_track_m(self) -> float:
        """Root-mean-square cross-track error in the flown frame (m)."""
        return float(np.sqrt(np.mean(self.cross_track_m**2)))

    @property
    def min_clearance_km(self) -> float:
        """The flown trajectory's smallest clearance from any threat (planned frame; inf without)."""
        return min(self.clearance_km, default=math.inf)

    def summary(self) -> dict[str, object]:
        """Scalars only, for printing or JSON."""
        return {
            "aircraft": self.aircraft,
            "flown_speed_ms": self.speed_ms,
            "scale": self.scale,
            "max_cross_track_m": self.max_cross_track_m,
            "rms_cross_track_m": self.rms_cross_track_m,
            "max_cross_track_planned_m": self.max_cross_track_m / self.scale,
            "max_bank_deg": float(np.abs(self.bank_deg).max()),
            "min_flown_clearance_km": self.min_clearance_km,
            "reached_goal": self.reached_goal,
            "note": (
                f"flown by {self.aircraft} at {self.speed_ms:.1f} m/s on the track scaled by "
                f"{self.scale:.4f} (the planned speed's bank angles); cross-track errors in the flown frame"
            ),
        }


def _distances_to_polyline(points: FloatArray, line: FloatArray) -> FloatArray:
    """Distance from each of ``points`` (M, 2) to the polyline ``line`` (N, 2), in chunks."""
    a, ab = line[:-1], np.diff(line, axis=0)
    den = np.maximum(np.sum(ab * ab, axis=1), 1e-300)
    out = np.empty(len(points))
    for k in range(0, len(points), 512):
        p = points[k : k + 512, None, :]
        t = np.clip(np.sum((p - a) * ab, axis=2) / den, 0.0, 1.0)
        d = np.linalg.norm(p - (a + t[..., None] * ab), axis=2)
        out[k : k + 512] = d.min(axis=1)
    return out


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Native writes to standard output silenced (file descriptor 1), Python's flushed first."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


class _L1:
    """An L1 follower along a polyline (metres): the reference point is where the circle of radius L1
    round the aircraft leaves the track ahead of the closest point reached so far."""

    def __init__(self, line: FloatArray, l1_m: float) -> None:
        self.line, self.l1 = line, l1_m
        self.arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(line, axis=0), axis=1))])
        self.s = 0.0  # arc length of the closest point, never decreasing

    def _at(self, s: float) -> FloatArray:
        s = min(max(s, 0.0), self.arc[-1])
        return np.array([np.interp(s, self.arc, self.line[:, 0]), np.interp(s, self.arc, self.line[:, 1])])

    def lateral_acceleration(self, p: FloatArray, v: FloatArray) -> float:
        """Signed (counter-clockwise positive) lateral acceleration command, m/s^2."""
        lo = np.searchsorted(self.arc, self.s) - 1
        hi = np.searchsorted(self.arc, self.s + 4 * self.l1) + 1
        lo, hi = max(lo, 0), min(hi, len(self.line) - 1)
        seg = self.line[lo : hi + 1]  # the closest point is refreshed within this window
        a, ab = seg[:-1], np.diff(seg, axis=0)
        t = np.clip(np.sum((p - a) * ab, axis=1) / np.maximum(np.sum(ab * ab, axis=1), 1e-300), 0, 1)
        j = int(np.argmin(np.linalg.norm(p - (a + t[:, None] * ab), axis=1)))
        self.s = max(self.s, float(self.arc[lo + j] + t[j] * np.linalg.norm(ab[j])))
        # The reference point: the first point ahead at distance L1 (or the track's end).
        s_ref, step = self.s, max(1.0, 0.05 * self.l1)
        while s_ref < self.arc[-1] and float(np.linalg.norm(self._at(s_ref) - p)) < self.l1:
            s_ref += step
        ref = self._at(s_ref) - p
        speed = float(np.linalg.norm(v))
        dist = max(float(np.linalg.norm(ref)), 1e-6)
        sin_eta = (v[0] * ref[1] - v[1] * ref[0]) / (speed * dist)
        return 2.0 * speed * speed * sin_eta / max(self.l1, dist)

    @property
    def done(self) -> bool:
        return bool(self.s >= self.arc[-1] - 1.0)


def fly(
    track_km: npt.ArrayLike,
    scenario: Scenario,
    aircraft: str = "c172x",
    speed_kts: float = 100.0,
    altitude_m: float | None = None,
    l1_seconds: float = 4.0,
    max_bank_deg: float = 30.0,
) -> FlightCheck:
    """Flies ``track_km`` (K, 2, the scenario's frame) with JSBSim's ``aircraft`` at ``speed_kts`` true
    airspeed, the track scaled so the bank angles match the planned speed (module docstring), at
    ``altitude_m`` above mean sea level (default: the scenario's ``altitude_amsl_m``, else 1,219 m,
    i.e. 4,000 ft), with an L1 of ``l1_seconds`` times the speed, banking at most ``max_bank_deg``."""
    try:
        import jsbsim
    except ImportError:
        raise ImportError("the flight check needs JSBSim: pip install 'uavpso_rs[flight]'") from None
    track = points_array("track_km", track_km, allow_empty=False)
    if len(track) < 2:
        raise InvalidConfigError("track_km: needs at least 2 points")
    for name, value in (("speed_kts", speed_kts), ("l1_seconds", l1_seconds), ("max_bank_deg", max_bank_deg)):
        if not (math.isfinite(value) and value > 0):
            raise InvalidConfigError(f"{name} = {value!r}: must be finite and > 0")
    speed = speed_kts * KNOT_MS
    scale = (speed / (scenario.uav_speed * 1000.0)) ** 2
    altitude = altitude_m if altitude_m is not None else scenario.altitude_amsl_m or 4000 * FOOT_M
    origin = scenario.origin or DEFAULT_ORIGIN
    start = track[0]
    flown_track_m = (track - start) * scale * 1000.0  # the scaled track, metres, from the start
    flight_origin = (*to_geodetic(start[None, :], origin)[0], origin[2])

    with _quiet_stdout():  # JSBSim prints its banner and model notes on the C++ side
        fdm = jsbsim.FGFDMExec(None)
        fdm.set_debug_level(0)
        loaded = fdm.load_model(aircraft)
    if not loaded:
        raise InvalidConfigError(f"aircraft = {aircraft!r}: JSBSim has no such model")
    # The bundled models log a CSV into the working directory: send every output to the null device.
    for index in range(16):
        if not fdm.set_output_filename(index, os.devnull):
            break
    fdm.disable_output()
    first = flown_track_m[1] - flown_track_m[0]
    fdm["ic/lat-geod-deg"], fdm["ic/long-gc-deg"] = flight_origin[0], flight_origin[1]
    fdm["ic/h-sl-ft"] = altitude / FOOT_M
    fdm["ic/vt-kts"] = speed_kts
    fdm["ic/psi-true-deg"] = math.degrees(math.atan2(first[0], first[1])) % 360.0
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    fdm["fcs/mixture-cmd-norm"] = 1.0
    fdm["fcs/throttle-cmd-norm"] = 0.75
    fdm["simulation/do_simple_trim"] = 1
    fdm["ap/altitude_setpoint"] = altitude / FOOT_M
    fdm["ap/altitude_hold"] = 1
    fdm["ap/autopilot-roll-on"] = 1
    fdm["ap/roll-attitude-mode"] = 1
    fdm["guidance/heading-selector-switch"] = 1
    fdm["guidance/roll-angle-limit"] = math.radians(max_bank_deg)

    follower = _L1(flown_track_m, l1_seconds * speed)
    every = max(1, round(1.0 / (GUIDANCE_HZ * fdm.get_delta_t())))
    throttle, integral = float(fdm["fcs/throttle-cmd-norm"]), 0.0
    limit = 3.0 * follower.arc[-1] / speed + 60.0
    rows, banks = [], []
    bank_cmd = 0.0
    step = 0
    flight_frame = (flight_origin[0], flight_origin[1], flight_origin[2])
    while fdm["simulation/sim-time-sec"] < limit:
        psi = float(fdm["attitude/psi-rad"])
        if step % every == 0:
            lat, lon = float(fdm["position/lat-geod-deg"]), float(fdm["position/long-gc-deg"])
            p = to_local([(lat, lon)], flight_frame)[0] * 1000.0
            ve, vn = (
                float(fdm["velocities/v-east-fps"]) * FOOT_M,
                float(fdm["velocities/v-north-fps"]) * FOOT_M,
            )
            # North and east at the aircraft are rotated from the start's frame by the meridian
            # convergence: turn the velocity into the start's frame.
            gamma = math.radians(lon - flight_frame[1]) * math.sin(math.radians(lat))
            v = np.array(
                [ve * math.cos(gamma) - vn * math.sin(gamma), ve * math.sin(gamma) + vn * math.cos(gamma)]
            )
            accel = follower.lateral_acceleration(p, v)
            bank_cmd = -math.atan(accel / GRAVITY_MS2)  # a left (counter-clockwise) turn banks left
            rows.append((float(fdm["simulation/sim-time-sec"]), p[0], p[1]))
            banks.append(math.degrees(float(fdm["attitude/phi-rad"])))
            err = speed - float(fdm["velocities/vt-fps"]) * FOOT_M
            integral = min(max(integral + err / GUIDANCE_HZ, -50.0), 50.0)
            throttle = min(max(0.75 + 0.05 * err + 0.01 * integral, 0.0), 1.0)
            if follower.done:
                break
        fdm["navigation/actual-heading-rad"] = psi
        fdm["guidance/specified-heading-rad"] = (psi + bank_cmd) % (2 * math.pi)
        fdm["fcs/throttle-cmd-norm"] = throttle
        fdm.run()
        step += 1
    flown_m = np.array(rows)
    cross = _distances_to_polyline(flown_m[:, 1:], flown_track_m)
    flown_km = np.column_stack([flown_m[:, 0], start + flown_m[:, 1:] / (scale * 1000.0)])
    clearances = []
    pts = np.ascontiguousarray(flown_km[:, 1:])
    for t in scenario.threats:
        single = scenario.replace(threats=(t,), moving=(), min_turn_radius_km=None, start_heading_rad=None)
        clearances.append(float(single.world.path_clearance(pts, 0.0, 1.0)))
    return FlightCheck(
        aircraft=aircraft,
        speed_ms=speed,
        scale=scale,
        planned_km=track.copy(),
        flown_km=flown_km,
        cross_track_m=cross,
        bank_deg=np.array(banks),
        clearance_km=tuple(clearances),
        reached_goal=follower.done,
    )
