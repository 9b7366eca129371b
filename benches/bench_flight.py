"""Closed-loop flight check of whole planned tracks: JSBSim's c172x at 100 KTAS with its autopilot
and an L1 follower (uavpso_rs.flight), each track scaled so its bank angles are those of the planned
speed.

    .venv/bin/python benches/bench_flight.py [--seeds 3]

Rows: the paper map's default plan; the same with a 1.8 km turn radius and a 0.5 km margin; the
paper's own mode (its tracks have corners). Cross-track errors in the flown frame (metres off the
scaled track) and, divided by the scale, in the planned frame; flown clearance in the planned frame.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import uavpso_rs as up
from uavpso_rs import flight


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, default=3)
    args = ap.parse_args()
    paper = up.Scenario.paper()
    rows = {
        "paper map, default plan": (paper, up.PlannerConfig()),
        "paper map, turn radius 1.8 km, margin 0.5 km": (
            paper.replace(min_turn_radius_km=1.8),
            up.PlannerConfig(safety_margin=0.5),
        ),
        "paper map, the paper's mode": (paper, up.PlannerConfig.paper()),
    }
    print(
        "| track | seeds | max cross-track m (flown) | rms m | max m (planned frame) | max bank deg "
        "| min flown clearance km | CPU s per flight |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name, (sc, config) in rows.items():
        worst, rms, bank, clear, cpu = [], [], [], [], []
        for seed in range(args.seeds):
            r = up.plan(sc, config.replace(seed=seed))
            t = time.process_time()
            c = flight.fly(r.path, sc)
            cpu.append(time.process_time() - t)
            worst.append(c.max_cross_track_m)
            rms.append(c.rms_cross_track_m)
            bank.append(float(np.abs(c.bank_deg).max()))
            clear.append(c.min_clearance_km)
            scale = c.scale
        print(
            f"| {name} | {args.seeds} | {max(worst):.2f} | {max(rms):.2f} | {max(worst) / scale:.1f} "
            f"| {max(bank):.1f} | {min(clear):.3f} | {np.mean(cpu):.1f} |"
        )


if __name__ == "__main__":
    main()
