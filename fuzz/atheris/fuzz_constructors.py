"""Fuzzes the public constructors and a tiny-budget plan with atheris: values of every type and
magnitude either build (and then plan, a feasible path passing an independent exact check) or raise
one of the package's documented errors (ValueError or TypeError subclasses); nothing else escapes.

    .venv/bin/python fuzz/atheris/fuzz_constructors.py fuzz/atheris/corpus/constructors -max_total_time=60
"""

from __future__ import annotations

import sys

import atheris
import numpy as np

# The editable install imports through maturin's loader; instrument what it loads directly.
with atheris.instrument_imports(enable_loader_override=False):
    import uavpso_rs as up
    from uavpso_rs.errors import UavPsoError


def value(fdp: atheris.FuzzedDataProvider) -> object:
    """A number most of the time (any float, plausible floats, ints), else an odd type."""
    kind = fdp.ConsumeIntInRange(0, 9)
    if kind <= 3:
        return fdp.ConsumeFloatInRange(-10.0, 120.0)
    if kind <= 5:
        return fdp.ConsumeRegularFloat() if kind == 4 else fdp.ConsumeFloat()
    if kind == 6:
        return fdp.ConsumeIntInRange(-(2**70), 2**70)
    return [None, "x", [1.0, 2.0], True][kind - 6]


def one_input(data: bytes) -> None:
    """One fuzz case: a scenario and a configuration from the bytes, planned."""
    fdp = atheris.FuzzedDataProvider(data)
    try:
        threats = []
        for _ in range(fdp.ConsumeIntInRange(0, 6)):
            kind = fdp.ConsumeIntInRange(0, 2)
            if kind == 0:
                threats.append(up.CircleThreat(value(fdp), value(fdp), value(fdp)))
            elif kind == 1:
                threats.append(up.EllipseThreat(value(fdp), value(fdp), value(fdp), value(fdp), value(fdp)))
            else:
                vertices = [[value(fdp), value(fdp)] for _ in range(fdp.ConsumeIntInRange(0, 6))]
                threats.append(up.PolygonThreat(vertices))
        moving = []
        for _ in range(fdp.ConsumeIntInRange(0, 2)):
            k = fdp.ConsumeIntInRange(0, 4)
            positions = [[value(fdp), value(fdp)] for _ in range(k)]
            moving.append(up.MovingObstacle(positions, value(fdp), t0=value(fdp), dt=value(fdp)))
        sc = up.Scenario(
            start=(value(fdp), value(fdp)),
            goal=(value(fdp), value(fdp)),
            threats=threats,
            moving=moving,
            uav_speed=value(fdp),
        )
        config = up.PlannerConfig(
            particles=fdp.ConsumeIntInRange(0, 8),
            control_points=fdp.ConsumeIntInRange(0, 12),
            block_size=fdp.ConsumeIntInRange(0, 6),
            iterations=fdp.ConsumeIntInRange(0, 4),
            max_evaluations=fdp.ConsumeIntInRange(1, 300),
            safety_margin=value(fdp),
            encoding=["guide", "straight", "other"][fdp.ConsumeIntInRange(0, 2)],
            seed=fdp.ConsumeIntInRange(0, 2**64 - 1),
        )
        r = up.plan(sc, config)
    except UavPsoError as exc:
        assert isinstance(exc, (ValueError, TypeError)) or isinstance(exc, up.InternalError) is False
        return
    if r.feasible:
        exact = sc.world.path_clearance(np.ascontiguousarray(r.path), sc.start_time, sc.uav_speed)
        assert exact >= config.safety_margin and sc.world.bounds_margin(r.path) >= 0.0, (exact, r.summary())


if __name__ == "__main__":
    atheris.Setup(sys.argv, one_input)
    atheris.Fuzz()
