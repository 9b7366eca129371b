"""Closed-loop flight check of whole planned tracks: JSBSim's c172x at 100 KTAS with its autopilot
and an L1 follower (uavpso_rs.flight), each track scaled so its bank angles are those of the planned
speed.

    .venv/bin/python benches/bench_flight.py [--seeds 3]

Rows: the paper map's default plan; the same with a 1.8 km turn radius and a 0.5 km margin; the
paper's own mode (its tracks have corners). Cross-track errors in the flown frame (metres off the
scaled track) and, divided by the scale, in the planned frame; flown clearance in the planned frame.
Then 3-D plans over Jacksboro flown along their altitude profiles: the vertical error (flown frame)
and the least height above the DEM's ground (the flight's, against the plan's own in brackets).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from bench_terrain3d import jacksboro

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
    three_d(args.seeds)


def three_d(seeds: int) -> None:
    """Whole 3-D plans over Jacksboro's DEM flown with their altitude profiles: the named scenario
    (15 degree climbs, no turn radius), and plans within what a c172 at 100 kt flies (3 degrees, a
    0.75 km radius: its 30 degree bank at 51 m/s is 0.47 km)."""
    named = up.named_scenario("jacksboro-3d")
    gentle = jacksboro((2.0, 2.0), (26.0, 16.0)).replace(
        agl_limits_m=(100.0, 600.0),
        max_climb_deg=3.0,
        max_descent_deg=3.0,
        uav_speed=100 * flight.KNOT_MS / 1000.0,
        min_turn_radius_km=0.75,
        name="jacksboro-gentle",
    )
    rows = {
        "jacksboro-3d (band 30-120 m, 15 deg, no turn radius)": named,
        "Jacksboro (2, 2) -> (26, 16), band 100-600 m, 3 deg, radius 0.75 km": gentle,
    }
    print()
    print(
        "| 3-D track | seeds | feasible plans | max cross-track m | max vertical error m | rms m "
        "| least height above ground m (planned) | above ground | CPU s per flight |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name, sc in rows.items():
        cross, vert, rms, clear, above, ok, cpu = [], [], [], [], [], 0, []
        for seed in range(seeds):
            r = up.plan(sc, up.PlannerConfig(seed=seed))
            ok += r.feasible
            t = time.process_time()
            c = flight.fly(r.path, sc, altitude_profile_m=r.altitude_m)
            cpu.append(time.process_time() - t)
            cross.append(c.max_cross_track_m)
            vert.append(c.max_vertical_error_m)
            rms.append(c.rms_vertical_error_m)
            planned = float(np.min(r.altitude_m - sc.ground_m(r.path)))
            clear.append((c.min_terrain_clearance_m, planned))
            above.append(bool(c.above_ground))
        worst = min(clear)
        print(
            f"| {name} | {seeds} | {ok}/{seeds} | {max(cross):.1f} | {max(vert):.1f} | {max(rms):.1f} "
            f"| {worst[0]:.1f} ({worst[1]:.1f}) | {sum(above)}/{seeds} | {np.mean(cpu):.1f} |"
        )


if __name__ == "__main__":
    main()
