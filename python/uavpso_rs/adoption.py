"""The adoption policy: which of the current track, the new plans and the emergency escapes the UAV
flies. The order is fixed (docs/avoidance.md):

1. **Static clearance.** A track that enters a static threat (terrain, a no-fly zone) or leaves the
   map is never chosen over one that does not: terrain always wins, whatever the traffic.
2. **Separation.** Among those, the safest: the one that keeps the margin from the predicted
   obstacles with the most confidence, measured as the fewest standard deviations of predicted
   position by which it clears them (the margin and the obstacle's size taken off; the loop's
   inflation is :data:`~uavpso_rs.prediction.Stacked.scale` of them: at that many a track keeps the
   margin, and more is no safer), first within :data:`~uavpso_rs.prediction.INFLATION_HORIZON_S`,
   then over the horizon. The static clearance counts with it, the static margin standing for the
   same confidence, so eating into the static margin is weighed against eating into the traffic's.
   Counting deviations rather than kilometres keeps the choice meaningful when no track clears the
   inflated regions (a fast or pop-up obstacle's region grows kilometres a second): it still prefers
   the escape that is clear of the likely positions. Inside a volume (the predicted position
   within the obstacle and the margin) its depth counts instead, which no deviation measures.
3. **Time inside**, among equals: the one that spends the least time, and the least deep, inside the
   predicted volumes (a track already inside them is as deep now whatever it does: the one that
   leaves soonest is safer).
4. **Length**, among equals.

A track already flown without the margin is given up only for one at least
:data:`SWITCH_GAIN_SIGMA` deviations safer (or for one that leaves a static threat it enters), so
successive re-plans do not swing between escapes of nearly equal merit; inside the volumes (the
depth counted, not deviations: :func:`~uavpso_rs.prediction.depth_or_sigmas`) the gain asked is
:data:`SWITCH_GAIN_DEPTH` of the volume, or :data:`SWITCH_GAIN_INTRUSION` less time inside at no
worse a depth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from . import _core
from .avoidance import segment_approaches
from .flown import AltitudeProfile, FlownTrack
from .prediction import INFLATION_HORIZON_S, Stacked, depth_or_sigmas

FloatArray = npt.NDArray[np.float64]

#: A track already flown without the margin is given up only for one safer by this many standard
#: deviations of predicted position.
SWITCH_GAIN_SIGMA = 0.1

#: Inside the volume (the depth counted, see :func:`~uavpso_rs.prediction.depth_or_sigmas`), the
#: share of it by which a track must be shallower: every metre counts there, and swinging between
#: near equals matters less than staying on a track that goes deeper.
SWITCH_GAIN_DEPTH = 0.02

#: A track no shallower at its worst than the current one is flown instead of it only when it spends
#: this much less inside the volumes (shares of the volume times seconds, :attr:`Candidate.intrusion`).
SWITCH_GAIN_INTRUSION = 0.2

#: Escapes that keep the margin are compared up to this many more deviations (`choose`).
ESCAPE_BUFFER_SIGMA = 1.0


@dataclass(frozen=True)
class Candidate:
    """A track the UAV could fly from here, assessed exactly: its smallest predicted separation (km)
    from the inflated obstacles within :data:`~uavpso_rs.prediction.INFLATION_HORIZON_S` (``near``)
    and over the horizon, the same as standard deviations of predicted position by which it keeps the
    margin (``near_sigmas``, ``full_sigmas``), its exact clearance from the static threats (negative
    inside one, or outside the map by that much) and its length."""

    kind: str  # "current", "plan" or "escape"
    path: FloatArray
    near_separation: float
    predicted_separation: float
    static_clearance: float
    length: float
    near_sigmas: float = math.inf
    full_sigmas: float = math.inf
    #: The altitude profile it flies (a 2-D flight at an altitude; None: level 2-D flight).
    altitude: AltitudeProfile | None = None
    #: How long and how deep it stays inside the predicted volumes with their margin: the depth
    #: (:func:`~uavpso_rs.prediction.depth_or_sigmas`) integrated over the horizon, in shares of the
    #: volume times seconds (0: never inside, the means' view; negative otherwise).
    intrusion: float = 0.0

    @property
    def enters_static(self) -> bool:
        """Whether it enters a static threat or leaves the map."""
        return self.static_clearance < 0.0

    def keeps(self, margin: float) -> bool:
        """Whether it keeps the margin from every predicted obstacle and from the static threats."""
        return min(self.near_separation, self.predicted_separation, self.static_clearance) >= margin

    def confidence(self, margin: float, scale: float) -> tuple[float, float]:
        """Standard deviations by which it keeps the margin soon, then over the horizon, up to
        ``scale`` (the inflation's: more is no safer), the static clearance counted with them: its
        margin maps onto ``scale``."""
        static = (
            scale if self.static_clearance >= margin else scale * max(self.static_clearance, 0.0) / margin
        )
        return min(self.near_sigmas, scale, static), min(self.full_sigmas, scale, static)


def rank(candidate: Candidate, margin: float, scale: float) -> tuple[float, ...]:
    """The policy's order as a key (larger is better): out of static threats first, then safest (see
    the module docstring; deviations counted up to ``scale``), then shortest; among tracks that enter
    a static threat, the shallowest."""
    if candidate.enters_static:
        return (0.0, round(candidate.static_clearance, 6), round(candidate.near_sigmas, 6), -candidate.length)
    near, full = candidate.confidence(margin, scale)
    return (1.0, round(near, 6), round(full, 6), round(candidate.intrusion, 6), -candidate.length)


class Assessor:
    """Assesses tracks flown from ``t`` at ``speed`` against every prediction at once (``margin`` the
    separation the policy asks) and against the static world (threats, and the map ``bounds``),
    exactly. In a flight at an altitude among 3-D traffic, ``altitude`` is the flight's profile (the
    one a track keeps unless it says otherwise): the UAV keeps the margin from a cylinder by the
    larger of its horizontal and vertical margins, each in standard deviations of the predicted
    position (:meth:`~uavpso_rs.prediction.Stacked.vertical_sigmas`), and an interval spent outside
    the vertical reach with the loop's confidence has no horizontal separation to keep."""

    def __init__(
        self,
        static_world: _core.World,
        bounds: tuple[float, float, float, float],
        stacked: Stacked,
        t: float,
        speed: float,
        margin: float,
        altitude: AltitudeProfile | None = None,
    ) -> None:
        self.world, self.bounds, self.stacked = static_world, bounds, stacked
        self.t, self.speed, self.margin = t, speed, margin
        self.altitude = altitude

    def rank(self, candidate: Candidate) -> tuple[float, ...]:
        """The policy's key of ``candidate`` (:func:`rank`)."""
        return rank(candidate, self.margin, self.stacked.scale)

    def escape_rank(self, candidate: Candidate) -> tuple[float, ...]:
        """The key escapes are compared by among themselves (:func:`choose`): up to
        :data:`ESCAPE_BUFFER_SIGMA` more deviations."""
        return rank(candidate, self.margin, self.stacked.scale + ESCAPE_BUFFER_SIGMA)

    def static_clearance(self, path: FloatArray) -> float:
        """The exact clearance of ``path`` from the static threats; outside the map, how far out
        (negative)."""
        pts = np.ascontiguousarray(path)
        static = float(self.world.path_clearance(pts, self.t, self.speed))
        edge = float(self.world.bounds_margin(pts))
        return min(static, edge) if edge < 0.0 else static

    def intervals(
        self,
        positions: FloatArray,
        which: npt.NDArray[np.bool_] | None = None,
        altitudes: FloatArray | None = None,
    ) -> tuple[FloatArray, FloatArray]:
        """Over every prediction interval (E, K - 1), for tracks whose positions at the predictions'
        times are ``positions`` (E, K, 2): the smallest predicted separation (km) and the fewest
        standard deviations by which the margin is kept, over the predictions ``which`` (all when
        None). Exact between samples; each interval counts the larger radius of its ends. With the
        tracks' ``altitudes`` (E, K) at those times, the vertical margin counts too (see the class)."""
        s = self.stacked
        centres, radii, sizes, sigmas = s.centres, s.radii, s.sizes, s.sigmas
        if which is not None:
            centres, radii, sizes, sigmas = centres[which], radii[which], sizes[which], sigmas[which]
        _, d = segment_approaches(s.times, positions[:, None], centres[None])
        sep = d - np.maximum(radii[:, :-1], radii[:, 1:])[None]
        sigma = np.maximum(np.maximum(sigmas[:, :-1], sigmas[:, 1:]), 1e-12)[None]
        extent = (sizes + self.margin)[None, :, None]
        kept = depth_or_sigmas(d - extent, sigma, extent)
        if altitudes is not None and s.altitudes is not None:
            # Outside a cylinder is outside its radius or its height: the larger of the margins.
            vertical = s.vertical_sigmas(altitudes)
            if which is not None:
                vertical = vertical[:, which]
            kept = np.maximum(kept, vertical)
            sep = np.where(vertical >= s.scale, math.inf, sep)
        return sep.min(axis=1, initial=math.inf), kept.min(axis=1, initial=math.inf)

    def altitudes(self, count: int, altitude: AltitudeProfile | None = None) -> FloatArray | None:
        """The altitudes (count, K) at the predictions' times of ``count`` tracks flying ``altitude``
        (default: the flight's profile); None in a level 2-D flight."""
        profile = altitude or self.altitude
        if profile is None:
            return None
        return np.broadcast_to(profile.at(self.stacked.times), (count, len(self.stacked.times)))

    def assess(self, kind: str, path: FloatArray, altitude: AltitudeProfile | None = None) -> Candidate:
        """One track, exactly; flown at ``altitude`` (default: the flight's profile)."""
        track = FlownTrack(path, self.t, self.speed)  # flown from now; its arc lengths give the length
        sep, kept = self.intervals(track.at(self.stacked.times)[None], None, self.altitudes(1, altitude))
        times = self.stacked.times
        soon = times[1:] <= self.t + INFLATION_HORIZON_S
        near = float(sep[0, soon].min(initial=math.inf))
        near_k = float(kept[0, soon].min(initial=math.inf))
        intrusion = float(np.sum(np.minimum(kept[0], 0.0) * np.diff(times)))
        return Candidate(
            kind,
            path,
            near,
            float(sep[0].min(initial=math.inf)),
            self.static_clearance(path),
            float(track.arc[-1]),
            near_k,
            float(kept[0].min(initial=math.inf)),
            altitude,
            intrusion,
        )


def choose(current: Candidate, others: list[Candidate], margin: float, scale: float) -> Candidate:
    """The policy's choice among ``current`` and ``others`` (see the module docstring). An escape is
    flown only when nothing else keeps the margin, from an obstacle close enough to be the least
    certain: among escapes, one that clears by :data:`ESCAPE_BUFFER_SIGMA` more deviations ranks
    first (then the shortest), so the next re-plan does not find it in conflict again."""
    chosen = max([current, *others], key=lambda c: rank(c, margin, scale))
    if chosen.kind == "escape":
        tier = rank(chosen, margin, scale)
        escapes = [c for c in others if c.kind == "escape" and rank(c, margin, scale)[:2] == tier[:2]]
        chosen = max(escapes, key=lambda c: rank(c, margin, scale + ESCAPE_BUFFER_SIGMA))
    if current.keeps(margin) or chosen is current:
        return chosen
    if current.enters_static and not chosen.enters_static:
        return chosen
    now = np.asarray(current.confidence(margin, scale))
    gain = np.subtract(chosen.confidence(margin, scale), now)
    needed = np.where(now < 0.0, SWITCH_GAIN_DEPTH, SWITCH_GAIN_SIGMA)
    if np.any(gain >= needed):
        return chosen
    # As deep at its worst (inside now, every track is): leave for one that gets out sooner.
    sooner = chosen.intrusion - current.intrusion >= SWITCH_GAIN_INTRUSION
    return chosen if sooner and np.all(gain >= 0.0) else current


def reason(chosen: Candidate, candidates: list[Candidate], margin: float) -> str:
    """Why the policy flies ``chosen`` among ``candidates`` (``Replan.reason``)."""
    if chosen.enters_static:
        return "every track enters a static threat or leaves the map: flying the shallowest"
    base = _why(chosen, candidates, margin)
    separation = min(chosen.near_separation, chosen.predicted_separation)
    refused = [min(c.near_separation, c.predicted_separation) for c in candidates if c.enters_static]
    if not chosen.keeps(margin) and max(refused, default=-math.inf) > separation:
        return f"{base}; a track with more separation entered a static threat: terrain wins"
    return base


def _why(chosen: Candidate, candidates: list[Candidate], margin: float) -> str:
    plan_safe = any(c.kind == "plan" and c.keeps(margin) for c in candidates)
    if chosen.kind == "plan":
        return "the new plan keeps the margin" if plan_safe else "the new plan is the safest choice"
    if chosen.kind == "current":
        if chosen.keeps(margin):
            return "the current track keeps the margin and is shorter"
        return "nothing is clearly safer than the current track"
    return "no plan keeps the margin: escaping maximises the predicted separation"
