"""How fast ``plan(..., cancel=)`` returns once the cancel is set from another thread.

    .venv/bin/python benches/bench_cancel.py [--runs 200] [--map paper|scattered1000|scattered10000]

A thread sets a ``uavpso_rs.Cancel`` (and, separately, a ``threading.Event``) at a random moment
within the plan's usual duration; the latency is from the set to ``plan`` returning, in ms, with
the plan's own uncancelled median for scale. The figures in docs/benchmarks.md ("Cancel") come from
this command.
"""

from __future__ import annotations

import argparse
import threading
import time

import numpy as np

import uavpso_rs as up
from uavpso_rs import maps


def scenario(name: str) -> up.Scenario:
    if name == "paper":
        return up.Scenario.paper()
    return maps.scattered(int(name.removeprefix("scattered")), seed=3)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--runs", type=int, default=200)
    p.add_argument("--map", default="paper")
    args = p.parse_args()
    sc = scenario(args.map)
    cfg = up.PlannerConfig(seed=1)
    full = []
    for _ in range(21):
        t = time.perf_counter()
        up.plan(sc, cfg)
        full.append((time.perf_counter() - t) * 1e3)
    median = float(np.median(full))
    rng = np.random.default_rng(0)
    print(f"map {args.map}: uncancelled plan median {median:.2f} ms")
    print("| cancel | runs | cancelled | p50 ms | p99 ms | max ms |")
    print("|---|---:|---:|---:|---:|---:|")
    for kind in ("Cancel", "threading.Event"):
        latencies, cancelled = [], 0
        for _ in range(args.runs):
            flag = up.Cancel() if kind == "Cancel" else threading.Event()
            delay = float(rng.uniform(0.1, 0.9)) * median / 1e3
            stamp: dict[str, float] = {}

            def setter(
                flag: up.Cancel | threading.Event = flag, delay: float = delay, stamp: dict = stamp
            ) -> None:
                time.sleep(delay)
                stamp["set"] = time.perf_counter()
                flag.set()

            th = threading.Thread(target=setter)
            th.start()
            r = up.plan(sc, cfg, cancel=flag)
            end = time.perf_counter()
            th.join()
            if "set" in stamp and stamp["set"] < end:
                latencies.append((end - stamp["set"]) * 1e3)
                cancelled += r.reason.startswith("cancelled")
        lat = np.array(latencies)
        print(
            f"| {kind} | {len(lat)} | {cancelled} | {np.percentile(lat, 50):.3f} | "
            f"{np.percentile(lat, 99):.3f} | {lat.max():.3f} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
