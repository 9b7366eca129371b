"""3-D planning over real terrain: feasibility, length against a fine lattice reference, time.

Jacksboro's DEM on its own grid (344 x 403 cells of 75 x 92 m, ground 236-1,076 m), the band 30-120 m
above the ground, climb and descent at most 15 degrees, start and goal 25-30 km apart across the
fault at the band's floor. For each pair and seed: ``plan()``'s own verdict, the independent numpy
check's (``uavpso_rs.reference3d.check_path``: band per cell crossed, climb, zones, bounds), the 3-D
length and its gap to the lattice reference (DEM cells x 10 m altitude layers, 16 neighbours,
shortest path, string-pulled and polished: ``reference3d.lattice_reference``; cached in
``benches/data/jacksboro3d_reference.json``, ``--recompute`` to rebuild it, about a minute a pair).

Times: a *cold* plan (a fresh scenario: the terrain's conversion and the guidance built), a *warm*
one (the same scenario planned again: its guidance kept with it, as a user re-planning one problem
gets), against a 2-D plan of the paper's scenario in the same run (default configuration, fresh
scenario each time). Then zones with floors and ceilings over the same terrain: over a zone's
ceiling or under its floor where that is shorter, never inside.

    .venv/bin/python benches/bench_terrain3d.py [--seeds 10] [--recompute]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import time
from pathlib import Path

import numpy as np

import uavpso_rs as up
from uavpso_rs import reference3d as ref
from uavpso_rs import terrain
from uavpso_rs.threats import Threat

REFERENCE_FILE = Path(__file__).parent / "data" / "jacksboro3d_reference.json"
BAND_M = (30.0, 120.0)
CLIMB_DEG = 15.0
#: Start and goal pairs (km, the DEM's local frame) 25-30 km apart across the fault.
PAIRS = (((0.5, 15.55), (29.5, 15.55)), ((2.0, 2.0), (26.0, 16.0)), ((4.0, 28.0), (26.0, 10.0)))


def jacksboro(
    start: tuple[float, float], goal: tuple[float, float], threats: tuple[Threat, ...] = ()
) -> up.Scenario:
    dem = terrain.jacksboro_dem()
    local = terrain.Dem(dem.elevation, dem.cell_size_km)
    width, height = local.extent_km
    return up.Scenario(
        start,
        goal,
        threats,
        bounds=(0.0, width, 0.0, height),
        terrain=local,
        agl_limits_m=BAND_M,
        max_climb_deg=CLIMB_DEG,
        max_descent_deg=CLIMB_DEG,
        uav_speed=0.05,
        name="jacksboro-3d",
    )


def zones_of(sc: up.Scenario) -> list[ref.Zone]:
    zones = []
    for t in sc.threats:
        if isinstance(t, up.CircleThreat):
            shape = ref.Circle(t.x, t.y, t.r)
        elif isinstance(t, up.PolygonThreat):
            shape = ref.Polygon(np.array(t.vertices))
        else:
            raise TypeError(f"{type(t).__name__}: not in this benchmark")
        zones.append(ref.Zone(shape, t.floor_m, t.ceiling_m))
    return zones


def independent_check(sc: up.Scenario, r: up.PlanResult, config: up.PlannerConfig) -> ref.CheckReport:
    dem = sc.terrain
    return ref.check_path(
        np.column_stack([r.path, r.altitude_m]),
        ref.Terrain3D(dem.elevation, dem.cell_size_km),
        sc.band_m,
        sc.max_climb_deg,
        sc.max_descent_deg,
        zones_of(sc),
        sc.bounds,
        config.safety_margin,
        config.vertical_margin_m,
    )


def reference_lengths(recompute: bool) -> dict[str, float]:
    cached = json.loads(REFERENCE_FILE.read_text()) if REFERENCE_FILE.exists() and not recompute else {}
    changed = False
    for start, goal in PAIRS:
        key = f"{start}->{goal}"
        if key in cached:
            continue
        sc = jacksboro(start, goal)
        began = time.perf_counter()
        length, _ = ref.lattice_reference(
            ref.Terrain3D(sc.terrain.elevation, sc.terrain.cell_size_km),
            (*start, sc.start_altitude),
            (*goal, sc.goal_altitude),
            BAND_M,
            CLIMB_DEG,
            CLIMB_DEG,
            bounds=sc.bounds,
            layer_m=10.0,
            neighbours=16,
            crop_km=3.0,
        )
        print(f"# reference {key}: {length:.3f} km in {time.perf_counter() - began:.0f} s", flush=True)
        cached[key] = length
        changed = True
    if changed:
        REFERENCE_FILE.write_text(json.dumps(cached, indent=1) + "\n")
    return cached


def paper_plan_ms(repeats: int) -> float:
    times = []
    for seed in range(repeats):
        sc = up.Scenario.paper()
        began = time.perf_counter()
        up.plan(sc, up.PlannerConfig(seed=seed))
        times.append(time.perf_counter() - began)
    return statistics.median(times) * 1e3


def terrain_table(seeds: int, references: dict[str, float]) -> list[float]:
    print(
        "| start -> goal | straight km | reference km | seeds | feasible (plan) | feasible (independent) "
        "| median km | median gap | worst gap | min clearance m | max climb deg | cold ms | warm ms |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    cold_all = []
    for start, goal in PAIRS:
        reference = references[f"{start}->{goal}"]
        base = jacksboro(start, goal)
        lengths, gaps, cold, warm, clearance, climb = [], [], [], [], [], []
        feasible = independent = 0
        for seed in range(seeds):
            config = up.PlannerConfig(seed=seed)
            sc = base.replace(name=f"jacksboro-3d-{seed}")  # fresh: nothing derived yet
            began = time.perf_counter()
            r = up.plan(sc, config)
            cold.append(time.perf_counter() - began)
            began = time.perf_counter()
            again = up.plan(sc, config)
            warm.append(time.perf_counter() - began)
            assert np.array_equal(again.path, r.path) and np.array_equal(again.altitude_m, r.altitude_m)
            feasible += r.feasible
            independent += independent_check(sc, r, config).feasible
            lengths.append(r.length_km)
            gaps.append(r.length_km / reference - 1.0)
            clearance.append(r.min_terrain_clearance_m)
            climb.append(max(r.max_climb_deg, r.max_descent_deg))
        cold_all.extend(cold)
        straight = float(np.hypot(goal[0] - start[0], goal[1] - start[1]))
        print(
            f"| {start} -> {goal} | {straight:.1f} | {reference:.3f} | {seeds} | {feasible}/{seeds} "
            f"| {independent}/{seeds} | {statistics.median(lengths):.3f} | {statistics.median(gaps):+.2%} "
            f"| {max(gaps):+.2%} | {min(clearance):.2f} | {max(climb):.2f} "
            f"| {statistics.median(cold) * 1e3:.0f} | {statistics.median(warm) * 1e3:.0f} |",
            flush=True,
        )
    return cold_all


def preferred_table(seeds: int, preferred_m: float, references: dict[str, float]) -> None:
    """The crossings with ``preferred_agl_m``: the height above the ground the track holds (mean and
    share of its length within 5 m of the preference, over the track without its first and last
    km), its length against the floor-riding reference, and the cold time."""
    print(
        "| start -> goal | preferred m | seeds | feasible (plan) | feasible (independent) | median km "
        "| median gap | mean height m | within 5 m | cold ms |\n|---|---|---|---|---|---|---|---|---|---|"
    )
    for start, goal in PAIRS:
        base = jacksboro(start, goal).replace(preferred_agl_m=preferred_m)
        lengths, cold, means, within = [], [], [], []
        feasible = independent = 0
        for seed in range(seeds):
            config = up.PlannerConfig(seed=seed)
            sc = base.replace(name=f"jacksboro-3d-{seed}")
            began = time.perf_counter()
            r = up.plan(sc, config)
            cold.append(time.perf_counter() - began)
            feasible += r.feasible
            independent += independent_check(sc, r, config).feasible
            lengths.append(r.length_km)
            height = r.altitude_m - sc.ground_m(r.path)
            step = np.linalg.norm(np.diff(r.path, axis=0), axis=1)
            along = np.concatenate([[0.0], np.cumsum(step)])
            inner = (along[:-1] > 1.0) & (along[1:] < along[-1] - 1.0)
            mid = 0.5 * (height[:-1] + height[1:])
            means.append(float(np.sum(step[inner] * mid[inner]) / np.sum(step[inner])))
            within.append(
                float(np.sum(step[inner] * (np.abs(mid[inner] - preferred_m) <= 5.0)) / np.sum(step[inner]))
            )
        reference = references[f"{start}->{goal}"]
        print(
            f"| {start} -> {goal} | {preferred_m:g} | {seeds} | {feasible}/{seeds} | {independent}/{seeds} "
            f"| {statistics.median(lengths):.3f} | {statistics.median(lengths) / reference - 1.0:+.2%} "
            f"| {statistics.median(means):.1f} | {statistics.median(within):.0%} "
            f"| {statistics.median(cold) * 1e3:.0f} |",
            flush=True,
        )


def zone_table(seeds: int) -> None:
    # The middle pair's straight line crosses the fault's high ground; a zone astride it, 4 km wide.
    # TMA: floor 200 m above the highest ground under it; the band tops out below it there, so under it.
    # CTR: from the ground to a ceiling the band can clear over the low ground before the ridge.
    start, goal = (0.5, 15.55), (29.5, 15.55)
    base = jacksboro(start, goal)
    ground = base.ground_m(np.array([[8.0, 15.55], [12.0, 15.55], [10.0, 13.55], [10.0, 17.55]]))
    cases = {
        "ceiling 20 m above the highest ground under it (fly over)": up.CircleThreat(
            10.0, 15.55, 2.0, ceiling_m=float(ground.max()) + 20.0
        ),
        "floor 300 m above it (fly under)": up.CircleThreat(
            10.0, 15.55, 2.0, floor_m=float(ground.max()) + 300.0
        ),
        "unbounded (go round)": up.CircleThreat(10.0, 15.55, 2.0),
    }
    print(
        "\n| zone | seeds | feasible (plan) | feasible (independent) | min zone clearance km | over | under "
        "| round | median km |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name, zone in cases.items():
        sc = base.replace(threats=[zone])
        feasible = independent = over = under = around = 0
        lengths, clearance = [], []
        for seed in range(seeds):
            config = up.PlannerConfig(seed=seed)
            r = up.plan(sc, config)
            report = independent_check(sc, r, config)
            feasible += r.feasible
            independent += report.feasible
            clearance.append(report.min_zone_clearance_km)
            lengths.append(r.length_km)
            inside = np.hypot(r.path[:, 0] - zone.x, r.path[:, 1] - zone.y) < zone.r
            if not inside.any():
                around += 1
            elif zone.ceiling_m is not None and r.altitude_m[inside].min() > zone.ceiling_m:
                over += 1
            elif zone.floor_m is not None and r.altitude_m[inside].max() < zone.floor_m:
                under += 1
        print(
            f"| {name} | {seeds} | {feasible}/{seeds} | {independent}/{seeds} | {min(clearance):.3f} "
            f"| {over} | {under} | {around} | {statistics.median(lengths):.3f} |",
            flush=True,
        )


def turn_radius_table(seeds: int, references: dict[str, float], radii: tuple[float, ...]) -> None:
    """The same crossings under a turn radius: a track counts only when its horizontal projection
    turns no tighter and it keeps a checked profile of its own."""
    print(
        "\n| start -> goal | turn radius km | seeds | feasible | independent | median km | median gap "
        "| min radius km |"
    )
    print("|---|---|---|---|---|---|---|---|")
    config = up.PlannerConfig()
    for start, goal in PAIRS:
        for radius in radii:
            sc = jacksboro(start, goal).replace(min_turn_radius_km=radius)
            rs = [up.plan(sc, config.replace(seed=seed)) for seed in range(seeds)]
            ok = [r for r in rs if r.feasible]
            indep = sum(independent_check(sc, r, config).feasible for r in ok)
            ref_km = references[f"{start}->{goal}"]
            med = statistics.median(r.length_km for r in ok) if ok else math.nan
            least = min((r.min_turn_radius_km for r in ok), default=math.nan)
            print(
                f"| {start} -> {goal} | {radius:g} | {seeds} | {len(ok)}/{seeds} | {indep}/{len(ok)} "
                f"| {med:.3f} | {med / ref_km - 1:+.2%} | {least:.3f} |"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--recompute", action="store_true", help="rebuild the cached lattice references")
    parser.add_argument(
        "--turn-radius",
        type=float,
        nargs="*",
        help="only the table of the crossings under these turn radii, km",
    )
    parser.add_argument(
        "--preferred-agl-m",
        type=float,
        help="only the table of the crossings with this preferred height above the ground, m",
    )
    args = parser.parse_args()
    if args.preferred_agl_m is not None:
        preferred_table(args.seeds, args.preferred_agl_m, reference_lengths(False))
        return
    if args.turn_radius:
        turn_radius_table(args.seeds, reference_lengths(False), tuple(args.turn_radius))
        return
    references = reference_lengths(args.recompute)
    print(
        f"# {os.cpu_count()} cores, {args.seeds} seeds, band {BAND_M} m AGL, climb/descent {CLIMB_DEG} deg\n"
    )
    paper_before = paper_plan_ms(20)
    cold = terrain_table(args.seeds, references)
    paper_after = paper_plan_ms(20)
    paper = statistics.median([paper_before, paper_after])
    cold_ms = statistics.median(cold) * 1e3
    print(
        f"\n2-D paper plan (default configuration, fresh scenario) median {paper:.2f} ms in the same run; "
        f"3-D cold plan median {cold_ms:.0f} ms = {cold_ms / paper:.0f}x"
    )
    zone_table(args.seeds)
    print(f"\n(load {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
