"""This build's ``plan()`` against an earlier release's, in the same run (issue 24's ratios).

    git archive 4fe3fa3 | tar -x -C /tmp/fr && (cd /tmp/fr && maturin build --release -o wheels)
    mkdir -p /tmp/fr/pkg && unzip -q -o /tmp/fr/wheels/*.whl -d /tmp/fr/pkg
    .venv/bin/python benches/bench_release.py --old /tmp/fr/pkg [--rounds 5] [--seeds 41]

Each round times both builds, one after the other, each in a fresh interpreter (the old one with
``--old`` first on ``sys.path``); the figures are the medians over the rounds of each round's
median, so that a slow moment of a shared machine falls on both. Cases: the paper's scenario with
the default config and in the paper's mode, and ``maps.scattered(1000 | 10000, seed=3)`` with the
default config; each case's median length is printed too (the same seeds in both builds).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

CASES = ("paper/default", "paper/paper", "scattered1000", "scattered10000")

_TIMER = """
import json, sys, time
import numpy as np
import uavpso_rs as up
seeds = int(sys.argv[1])
cases = {
    "paper/default": (up.Scenario.paper(), up.PlannerConfig()),
    "paper/paper": (up.Scenario.paper(), up.PlannerConfig.paper()),
    "scattered1000": (up.maps.scattered(1000, seed=3), up.PlannerConfig()),
    "scattered10000": (up.maps.scattered(10000, seed=3), up.PlannerConfig()),
}
out = {"module": up.__file__}
for name, (sc, cfg) in cases.items():
    n = seeds if name != "scattered10000" else max(5, seeds // 4)
    up.plan(sc, cfg.replace(seed=10_000))  # warm-up: the scenario's guidance is built
    configs = [cfg.replace(seed=s) for s in range(n)]
    wall, lengths = [], []
    for c in configs:
        t = time.perf_counter()
        r = up.plan(sc, c)
        wall.append((time.perf_counter() - t) * 1e3)
        lengths.append(r.length_km)
    out[name] = {"median_ms": float(np.median(wall)), "median_km": float(np.median(lengths))}
print(json.dumps(out))
"""


def _time(pythonpath: str | None, seeds: int) -> dict:
    env = dict(os.environ)
    if pythonpath is not None:
        env["PYTHONPATH"] = pythonpath
    done = subprocess.run(
        [sys.executable, "-c", _TIMER, str(seeds)], env=env, capture_output=True, text=True, check=True
    )
    return json.loads(done.stdout)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--old", required=True, help="a folder holding the earlier build's uavpso_rs package")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--seeds", type=int, default=41)
    args = p.parse_args()
    if not (Path(args.old) / "uavpso_rs" / "__init__.py").exists():
        p.error(f"--old {args.old}: no uavpso_rs package there")
    runs: dict[str, list[dict]] = {"old": [], "new": []}
    for k in range(args.rounds):
        runs["old"].append(_time(args.old, args.seeds))
        runs["new"].append(_time(None, args.seeds))
        print(f"round {k + 1}/{args.rounds} done (load {os.getloadavg()[0]:.2f})", file=sys.stderr)
    print(f"old: {runs['old'][0]['module']}\nnew: {runs['new'][0]['module']}")
    print("| case | earlier build ms | this build ms | ratio | earlier median km | this median km |")
    print("|---|---:|---:|---:|---:|---:|")
    for case in CASES:
        old = float(np.median([r[case]["median_ms"] for r in runs["old"]]))
        new = float(np.median([r[case]["median_ms"] for r in runs["new"]]))
        km_old, km_new = runs["old"][0][case]["median_km"], runs["new"][0][case]["median_km"]
        print(f"| {case} | {old:.2f} | {new:.2f} | {new / old:.2f} | {km_old:.3f} | {km_new:.3f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
