"""Deadline overrun with every core loaded by another process, and without.

    .venv/bin/python benches/bench_deadline.py [--plans 200]

Workloads whose plans take far longer than their deadline without one: the jacksboro terrain map
(56 ellipses) and 3,000 scattered threats, planned with ``deadline_ms`` of 10, 20 and 50; and the
real-time loop's re-plans over the paper's four encounter cases (budget 50 ms). Overrun is the
wall time of the whole ``plan()`` call (or re-plan) beyond its deadline. The load is one busy
process per core (pure Python spinning, started before and stopped after each workload).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import time

import numpy as np

import uavpso_rs as up
from uavpso_rs.maps import scattered


def spin() -> None:
    """Burn a core until terminated."""
    x = 0
    while True:
        x += 1


def overruns(sc: up.Scenario, deadline_ms: float, plans: int) -> tuple[np.ndarray, np.ndarray]:
    """Wall times and overruns (ms) of ``plans`` plans with ``deadline_ms``."""
    wall = []
    for s in range(plans):
        t = time.perf_counter()
        up.plan(sc, up.PlannerConfig(seed=s, deadline_ms=deadline_ms))
        wall.append((time.perf_counter() - t) * 1e3)
    w = np.array(wall)
    return w, np.maximum(w - deadline_ms, 0.0)


def replan_overruns(flights: int) -> tuple[np.ndarray, np.ndarray]:
    """Latencies and overruns (ms) of the real-time loop's re-plans over the four encounter cases."""
    lat, over = [], []
    for case in (1, 2, 3, 4):
        sc = up.named_scenario(f"paper-case{case}")
        for seed in range(flights):
            for r in up.simulate(sc, seed=seed, clock="wall").replans:
                lat.append(r.latency_ms)
                over.append(r.overrun_ms)
    return np.array(lat), np.array(over)


def row(name: str, load: str, wall: np.ndarray, over: np.ndarray, budget: float) -> str:
    """One table row."""
    p50, p99 = np.median(wall), np.percentile(wall, 99)
    return (
        f"| {name} | {budget:.0f} | {load} | {len(wall)} | {p50:.2f} | {p99:.2f} "
        f"| {np.percentile(over, 99):.3f} | {over.max():.3f} | {int((over > 0).sum())} |"
    )


def main() -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--plans", type=int, default=200)
    parser.add_argument("--flights", type=int, default=5)
    args = parser.parse_args()
    jacksboro = up.named_scenario("jacksboro")
    maps = {f"jacksboro ({len(jacksboro.threats)} ellipses)": jacksboro, "3,000 threats": scattered(3000, 0)}
    print(f"{os.cpu_count()} cores; load = {os.cpu_count()} spinning processes")
    columns = "workload, deadline ms, load, plans, p50 ms, p99 ms, p99 overrun ms, max overrun ms, overruns"
    print("| " + " | ".join(columns.split(", ")) + " |")
    print("|---|---|---|---|---|---|---|---|---|")
    for load in ("idle", "all cores busy"):
        workers = []
        if load != "idle":
            workers = [mp.Process(target=spin, daemon=True) for _ in range(os.cpu_count() or 1)]
            for w in workers:
                w.start()
            time.sleep(0.5)
        try:
            for name, sc in maps.items():
                up.plan(sc, up.PlannerConfig(seed=0, deadline_ms=10.0))  # warm-up
                for deadline in (10.0, 20.0, 50.0):
                    print(row(name, load, *overruns(sc, deadline, args.plans), deadline), flush=True)
            lat, over = replan_overruns(args.flights)
            print(row("re-plans, paper cases 1-4", load, lat, over, 50.0), flush=True)
        finally:
            for w in workers:
                w.terminate()
                w.join()


if __name__ == "__main__":
    main()
