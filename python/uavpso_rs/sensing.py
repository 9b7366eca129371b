"""What the real-time loop senses of the traffic: each period a range-limited, noisy sensor measures
every moving obstacle in range (its altitude too, for 3-D traffic met in a flight at an altitude)
and reports the returns unlabelled and in no particular order; the tracker takes them
(:mod:`~uavpso_rs.tracking`). Beside it, for evaluating the loop only (the loop never reads them),
the ground truth: per obstacle, the tracking rows, and when a track of it was first trusted."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .prediction import make_tracker
from .scenario import Scenario
from .tracking import Measurement, Tracker

FloatArray = npt.NDArray[np.float64]


class Sensor:
    """The sensor and the tracker of one flight over ``scenario``, drawing its noise and its return
    order from ``rng`` (the loop's: one stream, so a seed fixes the whole flight)."""

    def __init__(self, scenario: Scenario, rng: np.random.Generator) -> None:
        self.moving = scenario.moving
        self.settings = scenario.simulation
        self.rng = rng
        self.tracker: Tracker = make_tracker(self.settings)
        self.tracking: list[list[tuple[float, ...]]] = [[] for _ in self.moving]
        self.confirmed_s: dict[int, float] = {}  # obstacle -> when a track of it was first trusted

    def sense(self, t: float, position: FloatArray, measure_altitude: bool) -> None:
        """One period's returns, from ``position`` at ``t``, taken by the tracker; altitudes are
        measured when ``measure_altitude`` (a flight at an altitude) and the obstacle has them."""
        s = self.settings
        returns = []
        for i, obstacle in enumerate(self.moving):
            if obstacle.detectable_from_s is not None and t < obstacle.detectable_from_s:
                continue
            true = obstacle.position_at(t)
            if np.linalg.norm(true - position) > s.sensor_range_km:
                continue
            z = true + self.rng.normal(0.0, s.sensor_noise_km, size=2)
            altitude = None
            if measure_altitude and obstacle.altitudes_m is not None:
                true_altitude = float(obstacle.altitudes_at([t])[0])
                altitude = true_altitude + float(self.rng.normal(0.0, s.sensor_altitude_noise_m))
            returns.append(
                Measurement((float(z[0]), float(z[1])), obstacle.radius, i, altitude, obstacle.half_height_m)
            )
        # The sensor reports in no particular order: the tracker must associate, not read labels.
        order = self.rng.permutation(len(returns))
        for m, track, prior in self.tracker.step(t, [returns[k] for k in order]):
            if track.updates > 1:
                true = self.moving[m.source].position_at(t)
                self.tracking[m.source].append((t, *true, *m.position, *prior))
        for track in self.tracker.confirmed():
            if track.last_update_s == t:
                self.confirmed_s.setdefault(track.sources[-1], t)

    def tracking_rows(self) -> list[FloatArray]:
        """Per obstacle, rows ``(t, true x, true y, measured x, measured y, predicted x, predicted y)``
        (``SimulationResult.tracking``)."""
        return [np.array(rows).reshape(-1, 7) for rows in self.tracking]

    def track_sources(self) -> dict[int, int]:
        """For each track id, the obstacle most of its measurements came from."""
        return {tr.id: max(set(tr.sources), key=tr.sources.count) for tr in self.tracker.history}
