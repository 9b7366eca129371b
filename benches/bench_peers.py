"""Speed and quality against the PSO a user would build today: PySwarms' GlobalBestPSO over the
paper's encoding (the 20 lateral offsets of the straight start-goal axis) with the cost written in
vectorised numpy, at the evaluation count uavpso_rs used for the same seed; and against the project's
numpy reference of the same algorithm (``uavpso_rs.numpy_reference``: the paper's mode, chain blocks,
eq. 1-5 and the core's exact cost), which shows what the Rust core itself buys.

    .venv/bin/pip install pyswarms && .venv/bin/python benches/bench_peers.py [--seeds 10] [--repeats 3]
    .venv/bin/pip install ompl && .venv/bin/python benches/bench_peers.py --ompl [--maps 10]
        [--families standard,dense,narrow,double_back,polygons] [--budgets 0.01,0.05,0.2,1.0]

With ``--ompl``: OMPL's RRTConnect (with path simplification), RRT*, Informed RRT* and BIT* on the
random map families, with an exact motion validator (``benches/ompl_peer.py``), at several time
budgets; CPU time; and the smallest budget at which each reaches uavpso_rs's median gap on every map.

Every planner runs each seed ``repeats`` times in a row (warm, as in a re-planning loop) and the
median of those is the seed's time; the table gives the median over seeds. uavpso_rs's rows are
``plan()`` end to end from Python, smoothing and its exact check included, and, like PySwarms' result,
the control polygon alone (``smooth=False``). All results are checked the same way: exact clearance of
the returned polyline, and its length against the exact shortest path. PySwarms is not a dependency
of the package.
"""

from __future__ import annotations

import argparse
import logging
import time

import numpy as np

import uavpso_rs as up
from uavpso_rs import numpy_reference


def numpy_cost(scenario: up.Scenario, n: int, band: float = 1.0):  # noqa: ANN201 - returns a closure
    """The cost a user would write for PySwarms: length, turning, a danger-band term and a collision
    penalty, vectorised over the swarm (offsets of shape (particles, n))."""
    start, goal = np.array(scenario.start), np.array(scenario.goal)
    axis = goal - start
    normal = np.array([-axis[1], axis[0]]) / np.linalg.norm(axis)
    stations = start + np.outer(np.arange(1, n + 1) / (n + 1), axis)
    circles = np.array([(t.x, t.y, t.r) for t in scenario.threats])

    def cost(x: np.ndarray) -> np.ndarray:
        pts = stations[None] + x[:, :, None] * normal[None, None]
        pts = np.concatenate(
            [np.broadcast_to(start, (len(x), 1, 2)), pts, np.broadcast_to(goal, (len(x), 1, 2))], 1
        )
        seg = np.diff(pts, axis=1)
        lengths = np.linalg.norm(seg, axis=2)
        heading = np.arctan2(seg[..., 1], seg[..., 0])
        turn = np.abs((np.diff(heading, axis=1) + np.pi) % (2 * np.pi) - np.pi).sum(1)
        a, ab = pts[:, :-1], seg
        total = lengths.sum(1) + 0.5 * turn
        for cx, cy, r in circles:
            rel = np.array([cx, cy]) - a
            t = np.clip((rel * ab).sum(2) / np.maximum((ab * ab).sum(2), 1e-12), 0, 1)
            d = np.linalg.norm(a + ab * t[..., None] - np.array([cx, cy]), axis=2) - r
            total += (np.clip(1 - d / band, 0, 1) ** 2 * np.minimum(lengths, band)).sum(1)
            total += np.where(d < 0, 1e4 + 100 * (-d), 0.0).sum(1)
        return total

    return cost, stations, normal


def timed(run, repeats: int):  # noqa: ANN001, ANN201 - any callable, its result
    """The median wall time (ms) of ``repeats`` calls of ``run`` and the last call's result."""
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        out = run()
        times.append((time.perf_counter() - t) * 1e3)
    return float(np.median(times)), out


def ompl_main(maps_per_family: int, families: list[str], budgets: tuple[float, ...]) -> None:
    """The OMPL comparison (``--ompl``): per family, uavpso_rs's default plan against RRTConnect
    (with path simplification), RRT*, Informed RRT* and BIT* at each time budget."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from ompl_peer import compare

    from uavpso_rs.maps import random_map

    for family in families:
        maps = [random_map(seed, family) for seed in range(maps_per_family)]
        optima = [up.reference.shortest_path(m)[0] for m in maps]
        print(f"\n{family}: {maps_per_family} maps, gap to the reference shortest path\n")
        print("| planner | budget s | solved | median gap | median CPU ms |")
        print("|---|---|---|---|---|")
        compare(maps, optima, budgets, lambda line: print(line, flush=True))


def main() -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--ompl", action="store_true", help="compare with OMPL's planners instead")
    parser.add_argument("--maps", type=int, default=10, help="--ompl: maps per family")
    parser.add_argument("--families", default="standard,dense,narrow,double_back,polygons")
    parser.add_argument("--budgets", default="0.01,0.05,0.2,1.0", help="--ompl: seconds per plan")
    args = parser.parse_args()
    if args.ompl:
        budgets = tuple(float(b) for b in args.budgets.split(","))
        ompl_main(args.maps, args.families.split(","), budgets)
        return
    import pyswarms as ps

    logging.getLogger("pyswarms").setLevel(logging.ERROR)
    sc = up.Scenario.paper()
    optimum, _ = up.reference.shortest_path(sc)
    n, particles = 20, 20
    cost, stations, normal = numpy_cost(sc, n)
    frame_bounds = []
    for s in stations:  # the same per-station offset bounds as the core's straight frame
        ts = []
        for k, (lo, hi) in enumerate(((0, 100), (0, 100))):
            if abs(normal[k]) > 1e-12:
                ts += sorted(((lo - s[k]) / normal[k], (hi - s[k]) / normal[k]))
        frame_bounds.append((max(ts[0], ts[2]), min(ts[1], ts[3])))
    lower, upper = np.array(frame_bounds).T

    def checked(points: np.ndarray) -> tuple[float, bool]:
        feasible = sc.world.path_clearance(points, 0.0, 1.0) >= 0 and sc.world.bounds_margin(points) >= 0
        return up.scenario.polyline_length(points) / optimum - 1, bool(feasible)

    rows: dict[str, list[tuple[float, int, float, bool]]] = {
        "uavpso_rs default": [],
        "uavpso_rs paper mode": [],
        "uavpso_rs paper mode, control polygon": [],
        "numpy reference (paper mode)": [],
        "PySwarms GlobalBestPSO": [],
    }
    up.plan(sc, up.PlannerConfig.paper())  # warm-up: imports, first allocations
    for seed in range(args.seeds):
        for name, cfg, smooth in (
            ("uavpso_rs default", up.PlannerConfig(seed=seed), True),
            ("uavpso_rs paper mode", up.PlannerConfig.paper(seed=seed), True),
            ("uavpso_rs paper mode, control polygon", up.PlannerConfig.paper(seed=seed), False),
        ):
            ms, r = timed(lambda cfg=cfg, smooth=smooth: up.plan(sc, cfg, smooth=smooth), args.repeats)
            rows[name].append((ms, r.evaluations, r.gap(optimum), r.feasible))
        ms, mine = timed(
            lambda seed=seed: numpy_reference.plan(sc, up.PlannerConfig.paper(), seed=seed), args.repeats
        )
        rows["numpy reference (paper mode)"].append((ms, mine.evaluations, *checked(mine.points)))
        evaluations = rows["uavpso_rs paper mode"][-1][1]

        def pyswarms_run(seed: int = seed, evaluations: int = evaluations) -> np.ndarray:
            np.random.seed(seed)  # PySwarms draws from numpy's global generator
            opt = ps.single.GlobalBestPSO(
                n_particles=particles,
                dimensions=n,
                bounds=(lower, upper),
                options={"c1": 2.0, "c2": 2.0, "w": 0.7},
            )
            return opt.optimize(cost, iters=max(1, evaluations // particles), verbose=False)[1]

        ms, best = timed(pyswarms_run, args.repeats)
        path = np.vstack([sc.start, stations + best[:, None] * normal, sc.goal])
        rows["PySwarms GlobalBestPSO"].append((ms, evaluations, *checked(path)))
    base = np.median([r[0] for r in rows["PySwarms GlobalBestPSO"]])
    numpy_ms = np.median([r[0] for r in rows["numpy reference (paper mode)"]])
    print(
        f"paper scenario, {args.seeds} seeds x {args.repeats} runs, PySwarms at the evaluations "
        "of uavpso_rs's paper mode"
    )
    print(
        "| planner | median ms | speed-up vs PySwarms | speed-up vs numpy reference "
        "| median evaluations | median gap | feasible |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, rs in rows.items():
        ms = float(np.median([r[0] for r in rs]))
        evals = np.median([r[1] for r in rs])
        print(
            f"| {name} | {ms:.2f} | {base / ms:.0f}x | {numpy_ms / ms:.0f}x | {evals:.0f} "
            f"| {100 * np.median([r[2] for r in rs]):.2f}% | {sum(r[3] for r in rs)}/{len(rs)} |"
        )


if __name__ == "__main__":
    main()
