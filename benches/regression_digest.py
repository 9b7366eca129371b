"""Digests of the regression set, for bit-identity between two builds (public API only).

    PYTHONPATH=/tmp/ref/pkg .venv/bin/python benches/regression_digest.py > before.txt
    .venv/bin/python benches/regression_digest.py > after.txt && diff before.txt after.txt

``/tmp/ref/pkg`` holds the earlier build (``git archive REV | tar -x -C /tmp/ref``, ``maturin build
--release``, the wheel unzipped there). One SHA-256 prefix per item: plans of the paper's map, two
scattered maps and three maps of each random family, each with the default config, the paper's
mode and the immune PSO over three seeds, and once with a 1.8 km turn radius; the paper's four
real-time cases flown; ``jacksboro-3d``; and every field of ``--encounters`` encounter-model rows.
Any change to a path, a cost, an evaluation count, a convergence curve or a flight shows as a line
of the diff.
"""

from __future__ import annotations

import argparse
import hashlib

import numpy as np

import uavpso_rs as up
from uavpso_rs import encounters, maps
from uavpso_rs.encounter_model import model_path

FAMILIES = ("standard", "dense", "narrow", "double_back", "polygons")


def main() -> int:
    raw = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=raw)
    parser.add_argument("--encounters", type=int, default=40)
    args = parser.parse_args()
    digests: dict[str, str] = {}

    def digest(name: str, *arrays: object) -> None:
        h = hashlib.sha256()
        for a in arrays:
            h.update(np.ascontiguousarray(np.asarray(a, dtype=float)).tobytes())
        digests[name] = h.hexdigest()[:16]

    scenarios = [("paper", up.Scenario.paper())]
    scenarios += [(f"scattered{n}", maps.scattered(n, seed=3)) for n in (100, 1000)]
    scenarios += [(f"{f}{i}", maps.random_map(i, f)) for f in FAMILIES for i in range(3)]
    configs = {"default": up.PlannerConfig(), "paper": up.PlannerConfig.paper()}
    configs["immune"] = up.PlannerConfig(algorithm="immune")
    for name, sc in scenarios:
        for cname, cfg in configs.items():
            for seed in range(3):
                r = up.plan(sc, cfg.replace(seed=seed))
                numbers = [r.cost, r.evaluations, r.min_clearance_km, float(r.feasible)]
                digest(f"{name}/{cname}/{seed}", r.path, numbers, r.convergence)
        r = up.plan(sc.replace(min_turn_radius_km=1.8), up.PlannerConfig(seed=1, safety_margin=0.5))
        digest(f"{name}/turn-radius", r.path, [r.cost, r.evaluations])
    for case in (1, 2, 3, 4):
        flight = up.simulate(up.named_scenario(f"paper-case{case}"), seed=0)
        digest(f"paper-case{case}", flight.uav_trajectory, [flight.min_separation_km, len(flight.replans)])
    r = up.plan(up.named_scenario("jacksboro-3d"), up.PlannerConfig(seed=1))
    digest("jacksboro-3d", r.path, r.altitude_m, [r.cost])
    setup = encounters.EncounterSetup()
    rows = encounters.run_batch(model_path("fwse"), setup, None, 0, list(range(args.encounters)))
    for field in rows.dtype.names:
        digest(f"encounters/{field}", rows[field])
    for key in sorted(digests):
        print(key, digests[key])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
