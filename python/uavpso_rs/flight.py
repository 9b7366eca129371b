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
to the planned frame.

In three dimensions (``altitude_profile_m``, a 3-D plan's ``altitude_m``) the same altitude hold
flies the profile: its set point is moved so that it commands the profile's climb rate a moment
ahead (``altitude_lead_s``) plus the error off the profile taken back over a few seconds, within
the climb rate it allows (about 3.4 m/s: a c172 at 100 kt follows climbs and descents up to some 3.5
degrees). Heights above the profile's lowest point are scaled by ``k`` too, so every climb and
descent keeps its angle. The vertical error is the flown altitude less the scaled profile at the
closest point of the track (flown frame); the clearance above the ground is the flown trajectory's,
scaled back to the planned frame, over the scenario's DEM at every row of the flight (20 Hz).
JSBSim's own ground stays at sea level: the DEM is this check's, never the aircraft's, so nothing
hides a flight into the ground. The set point is the c172x's altitude hold's (``c172ap.xml``,
``ap/altitude_setpoint``): an aircraft without that autopilot does not follow the profile, and the
vertical error says so.

Needs the ``flight`` extra: ``pip install 'uavpso_rs[flight]'`` (JSBSim from the Python package
index, with its aircraft).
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
    flew the whole track.

    A flown altitude profile (3-D) adds ``planned_altitude_m`` (N,, the profile given),
    ``flown_altitude_m`` (K,, m AMSL, planned frame), ``vertical_error_m`` (K,, flown frame: flown
    minus the scaled profile at the closest point of the track) and, over terrain,
    ``terrain_clearance_m`` (K,, m above the ground under each flown position, planned frame; NaN
    off the DEM). They are None for a flight at one altitude."""

    aircraft: str
    speed_ms: float
    scale: float
    planned_km: FloatArray
    flown_km: FloatArray
    cross_track_m: FloatArray
    bank_deg: FloatArray
    clearance_km: tuple[float, ...]
    reached_goal: bool
    planned_altitude_m: FloatArray | None = None
    flown_altitude_m: FloatArray | None = None
    vertical_error_m: FloatArray | None = None
    terrain_clearance_m: FloatArray | None = None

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

    @property
    def max_vertical_error_m(self) -> float:
        """Largest altitude error off the profile in the flown frame (m; NaN without a profile)."""
        return math.nan if self.vertical_error_m is None else float(np.abs(self.vertical_error_m).max())

    @property
    def rms_vertical_error_m(self) -> float:
        """Root-mean-square altitude error off the profile in the flown frame (m; NaN without one)."""
        e = self.vertical_error_m
        return math.nan if e is None else float(np.sqrt(np.mean(e**2)))

    @property
    def min_terrain_clearance_m(self) -> float:
        """The flown trajectory's least height above the ground (m, planned frame; NaN without
        terrain, or where the flight left the DEM)."""
        c = self.terrain_clearance_m
        return math.nan if c is None or np.isnan(c).any() else float(c.min())

    @property
    def above_ground(self) -> bool | None:
        """Whether every row of the flight was above the ground on the DEM (None without terrain).
        Off the DEM counts as not above it: nothing is known there."""
        c = self.terrain_clearance_m
        return None if c is None else bool(not np.isnan(c).any() and (c > 0.0).all())

    def summary(self) -> dict[str, object]:
        """Scalars only, for printing or JSON."""
        vertical = {}
        if self.vertical_error_m is not None:
            vertical = {
                "max_vertical_error_m": self.max_vertical_error_m,
                "rms_vertical_error_m": self.rms_vertical_error_m,
                "max_vertical_error_planned_m": self.max_vertical_error_m / self.scale,
            }
        if self.terrain_clearance_m is not None:
            vertical["min_terrain_clearance_m"] = self.min_terrain_clearance_m
            vertical["above_ground"] = self.above_ground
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
            **vertical,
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


#: c172ap.xml's altitude hold: the altitude error (clipped to +-100 ft, lagged 1 s) times this
#: gain, scheduled on the altitude (ft), is the climb rate it commands (ft/s).
_HDOT_GAIN_FT = np.array([0.0, 1000, 2000, 3000, 4000, 5000, 6000, 7000, 8000, 9000, 10000, 11000, 12000])
_HDOT_GAIN = np.array(
    [0.12, 0.11, 0.10, 0.096, 0.093, 0.086, 0.078, 0.069, 0.061, 0.053, 0.045, 0.037, 0.028]
)
_ALTITUDE_ERROR_CLIP_FT = 100.0
#: Seconds over which a vertical error off the profile is taken back.
_VERTICAL_TIME_CONSTANT_S = 4.0


def _setpoint_ft(follower: _L1, profile: FloatArray, height_m: float, speed: float, lead_s: float) -> float:
    """The altitude hold's set point that commands the profile's climb rate: the profile's slope a
    little ahead times the speed (feed-forward) plus the error off the profile taken back over
    :data:`_VERTICAL_TIME_CONSTANT_S`, turned into the altitude error that asks for that rate."""
    s, arc = follower.s, follower.arc
    ahead = min(s + lead_s * speed, arc[-1])
    span = max(0.5 * lead_s * speed, 1.0)
    lo, hi = max(ahead - span, 0.0), min(ahead + span, arc[-1])
    slope = (np.interp(hi, arc, profile) - np.interp(lo, arc, profile)) / max(hi - lo, 1e-9)
    error = float(np.interp(s, arc, profile)) - height_m
    climb_fps = (slope * speed + error / _VERTICAL_TIME_CONSTANT_S) / FOOT_M
    height_ft = height_m / FOOT_M
    wanted = climb_fps / float(np.interp(height_ft, _HDOT_GAIN_FT, _HDOT_GAIN))
    return height_ft + min(max(wanted, -_ALTITUDE_ERROR_CLIP_FT), _ALTITUDE_ERROR_CLIP_FT)


def _profile(
    altitude_profile_m: npt.ArrayLike | None, altitude_m: float | None, track: FloatArray, scenario: Scenario
) -> FloatArray | None:
    """The altitude profile to fly, checked: (N,) finite metres aligned with ``track``; None for a
    flight at one altitude, which a 3-D scenario's track cannot be."""
    if altitude_profile_m is None:
        if scenario.is_3d:
            raise InvalidConfigError(
                "altitude_profile_m = None: a 3-D scenario's track is flown along its altitudes "
                "(pass the plan's altitude_m)"
            )
        return None
    if altitude_m is not None:
        raise InvalidConfigError(
            f"altitude_m = {altitude_m!r}: give either one altitude or altitude_profile_m, not both"
        )
    try:
        z = np.array(altitude_profile_m, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidConfigError(f"altitude_profile_m = {altitude_profile_m!r}: must be numbers") from None
    if z.shape != (len(track),):
        raise InvalidConfigError(
            f"altitude_profile_m: shape {z.shape}: must be ({len(track)},), one altitude per track point"
        )
    if not np.isfinite(z).all():
        k = int(np.argmin(np.isfinite(z)))
        raise InvalidConfigError(f"altitude_profile_m[{k}] = {float(z[k])!r}: must be finite")
    return z


def fly(
    track_km: npt.ArrayLike,
    scenario: Scenario,
    aircraft: str = "c172x",
    speed_kts: float = 100.0,
    altitude_m: float | None = None,
    l1_seconds: float = 4.0,
    max_bank_deg: float = 30.0,
    altitude_profile_m: npt.ArrayLike | None = None,
    altitude_lead_s: float = 1.0,
) -> FlightCheck:
    """Flies ``track_km`` (K, 2, the scenario's frame) with JSBSim's ``aircraft`` at ``speed_kts`` true
    airspeed, the track scaled so the bank angles match the planned speed (module docstring), at
    ``altitude_m`` above mean sea level (default: the scenario's ``altitude_amsl_m``, else 1,219 m,
    i.e. 4,000 ft), with an L1 of ``l1_seconds`` times the speed, banking at most ``max_bank_deg``.

    ``altitude_profile_m`` (K,, m AMSL, a 3-D plan's ``altitude_m``; needed over terrain) flies the
    track's altitudes instead, the climb rate commanded the profile's ``altitude_lead_s`` ahead."""
    try:
        import jsbsim
    except ImportError:
        raise ImportError("the flight check needs JSBSim: pip install 'uavpso_rs[flight]'") from None
    track = points_array("track_km", track_km, allow_empty=False)
    if len(track) < 2:
        raise InvalidConfigError("track_km: needs at least 2 points")
    for name, value in (
        ("speed_kts", speed_kts),
        ("l1_seconds", l1_seconds),
        ("max_bank_deg", max_bank_deg),
        ("altitude_lead_s", altitude_lead_s),
    ):
        if not (math.isfinite(value) and value > 0):
            raise InvalidConfigError(f"{name} = {value!r}: must be finite and > 0")
    profile = _profile(altitude_profile_m, altitude_m, track, scenario)
    speed = speed_kts * KNOT_MS
    scale = (speed / (scenario.uav_speed * 1000.0)) ** 2
    altitude = altitude_m if altitude_m is not None else scenario.altitude_amsl_m or 4000 * FOOT_M
    origin = scenario.origin or DEFAULT_ORIGIN
    start = track[0]
    flown_track_m = (track - start) * scale * 1000.0  # the scaled track, metres, from the start
    flight_origin = (*to_geodetic(start[None, :], origin)[0], origin[2])
    # Heights above the profile's lowest point scale like distances, so climb angles are kept.
    lowest = float(profile.min()) if profile is not None else altitude
    flown_profile = lowest + scale * (profile - lowest) if profile is not None else None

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
    initial = float(flown_profile[0]) if flown_profile is not None else altitude
    fdm["ic/lat-geod-deg"], fdm["ic/long-gc-deg"] = flight_origin[0], flight_origin[1]
    fdm["ic/h-sl-ft"] = initial / FOOT_M
    fdm["ic/vt-kts"] = speed_kts
    fdm["ic/psi-true-deg"] = math.degrees(math.atan2(first[0], first[1])) % 360.0
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    fdm["fcs/mixture-cmd-norm"] = 1.0
    fdm["fcs/throttle-cmd-norm"] = 0.75
    fdm["simulation/do_simple_trim"] = 1
    # c172ap holds position/h-agl-ft; JSBSim's ground is at sea level, so that is the altitude AMSL.
    fdm["ap/altitude_setpoint"] = initial / FOOT_M
    fdm["ap/altitude_hold"] = 1
    fdm["ap/autopilot-roll-on"] = 1
    fdm["ap/roll-attitude-mode"] = 1
    fdm["guidance/heading-selector-switch"] = 1
    fdm["guidance/roll-angle-limit"] = math.radians(max_bank_deg)

    follower = _L1(flown_track_m, l1_seconds * speed)
    every = max(1, round(1.0 / (GUIDANCE_HZ * fdm.get_delta_t())))
    throttle, integral = float(fdm["fcs/throttle-cmd-norm"]), 0.0
    limit = 3.0 * follower.arc[-1] / speed + 60.0
    rows, banks, heights, arcs = [], [], [], []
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
            heights.append(float(fdm["position/h-sl-ft"]) * FOOT_M)
            arcs.append(follower.s)
            if flown_profile is not None:
                fdm["ap/altitude_setpoint"] = _setpoint_ft(
                    follower, flown_profile, heights[-1], speed, altitude_lead_s
                )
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
    pts = np.ascontiguousarray(flown_km[:, 1:])
    vertical: dict[str, FloatArray | None] = {}
    flown_altitude = None
    if flown_profile is not None and profile is not None:
        flown_height = np.array(heights)
        flown_altitude = lowest + (flown_height - lowest) / scale
        vertical = {
            "planned_altitude_m": profile.copy(),
            "flown_altitude_m": flown_altitude,
            "vertical_error_m": flown_height - np.interp(np.array(arcs), follower.arc, flown_profile),
            "terrain_clearance_m": flown_altitude - scenario.ground_m(pts) if scenario.is_3d else None,
        }
    return FlightCheck(
        aircraft=aircraft,
        speed_ms=speed,
        scale=scale,
        planned_km=track.copy(),
        flown_km=flown_km,
        cross_track_m=cross,
        bank_deg=np.array(banks),
        clearance_km=_threat_clearances(scenario, pts, flown_altitude),
        reached_goal=follower.done,
        **vertical,
    )


def _threat_clearances(
    scenario: Scenario, flown: FloatArray, altitudes: FloatArray | None
) -> tuple[float, ...]:
    """The flown trajectory's clearance from each threat, km (planned frame). With altitudes (and a
    3-D scenario) a zone with a floor or a ceiling counts only where the flight is within them:
    each run of rows inside its vertical extent is measured as a polyline (inf where none is)."""
    out = []
    for t in scenario.threats:
        single = scenario.replace(threats=(t,), moving=(), min_turn_radius_km=None, start_heading_rad=None)
        world = single.world
        if altitudes is None or not scenario.is_3d or not t.bounded:
            out.append(float(world.path_clearance(flown, 0.0, 1.0)))
            continue
        low = -math.inf if t.floor_m is None else t.floor_m
        high = math.inf if t.ceiling_m is None else t.ceiling_m
        inside = (altitudes >= low) & (altitudes <= high)
        # Runs of consecutive rows within the zone's vertical extent.
        edges = np.flatnonzero(np.diff(np.concatenate([[0], inside.astype(np.int8), [0]])))
        best = math.inf
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            run = flown[a:b] if b - a > 1 else flown[[a, a]]
            best = min(best, float(world.path_clearance(np.ascontiguousarray(run), 0.0, 1.0)))
        out.append(best)
    return tuple(out)
