"""The encounter-model study at scale: risk ratios over sampled encounters, and the backends.

    # the risk ratios over 10,000 encounters on this machine's two cores (summary, figure, worst):
    python benches/bench_encounter_study.py --count 10000 --workers 2 --out results/encounters
    # the same on a Dask cluster (10^6 on a small one):
    python benches/bench_encounter_study.py --count 1000000 --backend dask --address tcp://HOST:8786
    # beside a no-fly zone (terrain always wins: no flight may enter it, whatever the traffic):
    python benches/bench_encounter_study.py --count 1000 --workers 2 --zone 1.2,0.5,0.3
    # the same seed serially, on a Dask local cluster and on a local Ray of 2 workers each:
    # per-encounter results compared bit for bit, throughput per core with 1 and 2 workers
    python benches/bench_encounter_study.py --identity 1000

Every figure in docs/benchmarks.md ("Encounter-model study") comes from one of these commands.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

from uavpso_rs import encounters as en
from uavpso_rs.cli import encounter_zones, strict_json
from uavpso_rs.plots import save


def _line(label: str, study: en.EncounterStudy) -> str:
    per_core = len(study.results) / (study.elapsed_s * study.workers)
    return (
        f"| {label} | {study.workers} | {len(study.results)} | {study.elapsed_s:.1f} | "
        f"{len(study.results) / study.elapsed_s:.2f} | {per_core:.2f} |"
    )


def identity(count: int, seed: int, model: str) -> int:
    """Serial, Dask and Ray runs of the same encounters; 0 when all are identical."""
    runs = [("local", 1), ("dask", 2), ("ray", 2)]
    studies = {}
    for backend, workers in runs:
        began = time.perf_counter()
        studies[(backend, workers)] = en.run(model, count, seed=seed, backend=backend, workers=workers)
        print(f"{backend} x{workers}: {time.perf_counter() - began:.1f} s", flush=True)
    reference = studies[("local", 1)].results.tobytes()
    print("\n| backend | workers | encounters | wall s | encounters/s | per core |")
    print("|---|---:|---:|---:|---:|---:|")
    for (backend, _), study in studies.items():
        print(_line(backend, study))
    same = {k: s.results.tobytes() == reference for k, s in studies.items()}
    print("\nidentical to the serial run:", ", ".join(f"{b} x{w}: {ok}" for (b, w), ok in same.items()))
    return 0 if all(same.values()) else 1


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--model", default="fwse")
    p.add_argument("--count", type=int, default=10000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--backend", choices=("local", "dask", "ray"), default="local")
    p.add_argument("--workers", type=int)
    p.add_argument("--address", help="a Dask scheduler or Ray cluster to run on")
    p.add_argument("--out", help="folder for summary.json, results.npy, encounters.png and the worst")
    p.add_argument("--identity", type=int, metavar="N", help="compare backends on N encounters instead")
    p.add_argument(
        "--zone", action="append", default=[], metavar="X,Y,R", help="a circular no-fly zone (km); repeatable"
    )
    args = p.parse_args()
    if args.identity:
        return identity(args.identity, args.seed, args.model)
    study = en.run(
        args.model,
        args.count,
        seed=args.seed,
        backend=args.backend,
        workers=args.workers,
        address=args.address,
        show_progress=True,
        setup=en.EncounterSetup(threats=encounter_zones(args.zone)),
    )
    print(study.table())
    print("\n| backend | workers | encounters | wall s | encounters/s | per core |")
    print("|---|---:|---:|---:|---:|---:|")
    print(_line(args.backend, study))
    r = study.results
    nmac, nmac0, lowc, lowc0 = (r[k] for k in ("nmac", "nmac_unequipped", "lowc", "lowc_unequipped"))
    print(
        f"\nNMACs resolved {int((nmac0 & ~nmac).sum())}, induced {int((nmac & ~nmac0).sum())}; "
        f"losses of well clear resolved {int((lowc0 & ~lowc).sum())}, induced {int((lowc & ~lowc0).sum())}"
    )
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        import numpy as np

        np.save(out / "results.npy", r)
        save(study.plot(), out / "encounters.png")
        summary = study.summary()
        summary["worst"] = [str(x) for x in study.write_worst(out / "worst", 10)]
        summary["machine"] = f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores"
        (out / "summary.json").write_text(strict_json(summary, indent=2) + "\n")
        print(json.dumps({"out": str(out)}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
