"""uavpso_rs on MetaBox's UAV problem set, scored by MetaBox's own cost and collision test, next to
its baselines (``benches/data/metabox/baselines.json``, from ``metabox_peer.py baselines``).

Each instance (``metabox_peer.load_instance``: MetaBox's generator, its 900 x 900 terrain of 1 m
cells) becomes a 3-D scenario on the terrain at its own resolution: the DEM ``H`` (row = y - 1,
column = x - 1, so a cell holds the nodes MetaBox reads it under), every threat an unbounded
cylinder of radius ``R + drone_size`` (MetaBox's collision radius), the band 100-200 m above the
ground (MetaBox's node band; here it holds along the whole track, which MetaBox asks only of its
nodes), start and goal 150 m above the ground as MetaBox puts them, climbs and descents within
``--climb-deg``, and the map ``[1, 899]`` m (MetaBox's node bounds, within the grid its terrain test
reads), the plan's safety margin MetaBox's ``danger_dist`` (10 m), the preferred height above the
ground 150 m (``--preferred-agl-m``: MetaBox's J3 charges every node its distance from 150 m; without
it the planner rides the band's floor, where the shortest 3-D routes are). One ``plan()`` per instance and
seed, default configuration; where it is infeasible, planned again with what MetaBox does not
require let go (:func:`relaxations`: MetaBox's collision test reads only the cylinders and the
ground, while its danger zone and its node band are costs): the ceiling raised to 2,000 m above the
ground, then the margin to 0, then both, until a plan is feasible (``--no-relax``: the first plan
only). The cold time counts every plan tried.

Scored three ways, by ``metabox_peer.score`` (MetaBox's ``Terrain.func``, its threat rule and
``are_paths_clear``, and the dense 1 m check). MetaBox's cost is SPSO's (its spherical-vector
encoding and its four terms: length J1, threat J2, altitude J3, smoothness J4; plus the terrain
penalty J5), so the breakdown reports SPSO's cost terms too.

* **track**: the planned track itself, every point a node. MetaBox's collision tests and the dense
  check apply as they are; its cost's J3 (10 |z - 150| per interior node) grows with the node count,
  so the track's cost is not comparable to a 12-point path's.
* **12 points**: the start, ten points of the track at equal fractions of its 3-D length, the goal,
  as MetaBox's paths are. Its straight legs are not the planned track, so they are checked afresh
  (and mostly fail: a chord across rugged ground cuts it).
* **pulled**: the track string-pulled in 3-D (:func:`pulled`): from each kept point the farthest
  later point a straight leg reaches clear of every threat cylinder exactly and 5 m above the ground
  by both the dense check's and MetaBox's reading of it. A few legs, each checked, and the nodes the
  planned track's own points (100-200 m above the ground with the default band).

``--ceiling-m`` widens the band's top from the start: MetaBox asks the band of its nodes only, its
legs need only clear the ground, so where the ground rises faster than a 100 m band can follow, a
higher ceiling finds the route (its nodes may then lie above 200 m, which MetaBox's encoding clips
but its cost takes as any node).

    make dev && /work/metabox-venv/bin/pip install pymap3d
    PYTHONPATH=python /work/metabox-venv/bin/python benches/metabox_ours.py --seeds 3 \\
        --out /tmp/metabox_ours.json
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import metabox_peer as mp

import uavpso_rs as up
from uavpso_rs import terrain

BAND_M = (100.0, 200.0)
NODE_ALTITUDE_M = 150.0
#: MetaBox's nodes lie in [1, 900]; its terrain test reads H at grid index (y, x), NaN past 899.
LOW_M, HIGH_M = 1.0, 899.0


def local_km(x_m: float, y_m: float) -> tuple[float, float]:
    """MetaBox's (x, y), m, in the DEM's local frame, km: cell (row, col) holds x in [col + 0.5,
    col + 1.5), the cell MetaBox reads under a node (``H[round(y) - 1, round(x) - 1]``)."""
    return ((x_m - 0.5) / 1000.0, (y_m - 0.5) / 1000.0)


def metabox_xy(points_km: np.ndarray) -> np.ndarray:
    """The inverse of :func:`local_km` on (N, 2) points."""
    return np.asarray(points_km) * 1000.0 + 0.5


def scenario_of(
    inst: mp.Instance, climb_deg: float, ceiling_m: float = BAND_M[1], preferred_m: float | None = None
) -> up.Scenario:
    """The instance as a uavpso_rs 3-D scenario (module docstring)."""
    ds = float(inst.model["drone_size"])
    threats = tuple(up.CircleThreat(*local_km(tx, ty), (r + ds) / 1000.0) for tx, ty, _, r in inst.threats)
    s, g = inst.start, inst.goal
    ground = inst.ground(np.array([s[0], g[0]]), np.array([s[1], g[1]]))
    lo, hi = local_km(LOW_M, LOW_M)[0], local_km(HIGH_M, HIGH_M)[0]
    return up.Scenario(
        local_km(s[0], s[1]),
        local_km(g[0], g[1]),
        threats,
        bounds=(lo, hi, lo, hi),
        terrain=terrain.Dem(inst.H, 0.001),
        agl_limits_m=(BAND_M[0], ceiling_m),
        start_altitude_m=float(ground[0] + s[2]),
        goal_altitude_m=float(ground[1] + g[2]),
        max_climb_deg=climb_deg,
        max_descent_deg=climb_deg,
        preferred_agl_m=preferred_m,
        uav_speed=0.05,
        name=f"metabox-{inst.index:02d}",
    )


def twelve_points(path_xyz: np.ndarray, nodes: int = mp.N_NODES) -> np.ndarray:
    """Start, ``nodes`` points at equal fractions of the 3-D length (altitude linear between the
    track's points), goal: (nodes + 2, 3), absolute z."""
    seg = np.linalg.norm(np.diff(path_xyz, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    at = arc[-1] * np.arange(1, nodes + 1) / (nodes + 1)
    inner = np.column_stack([np.interp(at, arc, path_xyz[:, k]) for k in range(3)])
    return np.vstack([path_xyz[0], inner, path_xyz[-1]])


#: Metres a pulled leg keeps above the dense check's ground, for MetaBox's sparser, shifted test.
PULL_GROUND_MARGIN_M = 5.0


def pulled(inst: mp.Instance, track: np.ndarray, margin_m: float = 0.0) -> np.ndarray:
    """The track string-pulled in 3-D: from each kept point, the farthest later point of the track
    that a straight leg (altitude linear) reaches clear by the dense check, with
    :data:`PULL_GROUND_MARGIN_M` above the ground and ``margin_m`` (the plan's) from every cylinder
    (jumps doubled, then halved, as the planner's guide is pulled). Fewer nodes than the track:
    MetaBox's J3 is paid per node."""

    h, ds = inst.H, float(inst.model["drone_size"])

    def clear(a: int, b: int) -> bool:
        leg = track[[a, b]]
        # Threats exactly: a chord between points of a track that hugs a cylinder cuts into it.
        (ax, ay), (bx, by) = leg[0, :2], leg[1, :2]
        for tx, ty, _, radius in inst.threats:
            gap = mp._point_segment(tx, ty, np.array([ax]), np.array([ay]), np.array([bx]), np.array([by]))
            if gap[0] < radius + ds + margin_m:
                return False
        d = mp._dense(inst, leg[:, 0], leg[:, 1], leg[:, 2], mp.DENSE_STEP_M)
        if not (d["threat_clear"] and d["min_ground_clearance_m"] > PULL_GROUND_MARGIN_M):
            return False
        # MetaBox's own test reads the ground one cell off (at grid index (y, x)): keep above that too.
        k = max(2, math.ceil(math.hypot(*(leg[1, :2] - leg[0, :2])) / mp.DENSE_STEP_M) + 1)
        t = np.linspace(0.0, 1.0, k)[:, None]
        pts = leg[0] + t * (leg[1] - leg[0])
        return bool(np.all(pts[:, 2] - mp._bilinear(h, pts[:, 0], pts[:, 1]) > PULL_GROUND_MARGIN_M))

    out, i, last = [0], 0, len(track) - 1
    while i < last:
        good, step = i + 1, 2
        while i + step <= last and clear(i, i + step):
            good, step = i + step, step * 2
        bad = min(i + step, last + 1)
        while bad - good > 1:
            mid = (good + bad) // 2
            if clear(i, mid):
                good = mid
            else:
                bad = mid
        out.append(good)
        i = good
    return track[out]


def _scored(inst: mp.Instance, path_abs: np.ndarray) -> dict:
    """MetaBox's scores of a path; a path MetaBox cannot take (off its map, or not ending at its
    goal's height, as an infeasible plan's profile may) is neither scored nor collision-free."""
    try:
        s = mp.score(inst, path_abs, z_ref="sea")
    except ValueError as exc:
        return {"error": str(exc), "metabox_free": False, "dense_free": False, "cost": math.inf}
    return {
        "cost": s["cost"],
        "breakdown": s["breakdown"],
        "metabox_free": s["metabox"]["collision_free"],
        "dense_free": s["dense"]["collision_free"],
        "min_ground_clearance_m": s["dense"]["min_ground_clearance_m"],
        "min_threat_clearance_m": s["dense"]["min_threat_clearance_m"],
    }


def relaxations(margin_m: float, ceiling_m: float) -> list[tuple[float, float]]:
    """The (margin m, ceiling m above the ground) a plan tries in turn until one is feasible: the
    danger zone and the node band held, then each let go to what MetaBox itself requires (its
    collision test reads only the cylinders and the ground; ``danger_dist`` and the band are costs,
    and the band its nodes' alone): the ceiling raised to :data:`RELAXED_CEILING_M`, then the margin
    to 0, then both. Without duplicates (a margin of 0 or a ceiling that high asked for is kept)."""
    out: list[tuple[float, float]] = []
    for rung in (
        (margin_m, ceiling_m),
        (margin_m, max(ceiling_m, RELAXED_CEILING_M)),
        (0.0, ceiling_m),
        (0.0, max(ceiling_m, RELAXED_CEILING_M)),
    ):
        if rung not in out:
            out.append(rung)
    return out


#: The ceiling (m above the ground) a relaxed plan may climb to where the node band cannot be held.
RELAXED_CEILING_M = 2000.0


def run(
    inst: mp.Instance,
    seed: int,
    climb_deg: float,
    ceiling_m: float = BAND_M[1],
    margin_m: float = 0.0,
    relax: bool = True,
    preferred_m: float | None = None,
    weight_height: float = 1.0,
) -> dict:
    """One plan of one instance, scored (module docstring); with ``relax``, planned again under
    each of :func:`relaxations` in turn while the plan is infeasible (the cold time counts them
    all; the warm one replans the last)."""
    rungs = relaxations(margin_m, ceiling_m) if relax else [(margin_m, ceiling_m)]
    cold_ms = 0.0
    for held_margin_m, held_ceiling_m in rungs:
        sc = scenario_of(inst, climb_deg, held_ceiling_m, preferred_m)
        config = up.PlannerConfig(safety_margin=held_margin_m / 1000.0, weight_height=weight_height)
        t0 = time.perf_counter()
        r = up.plan(sc, config.replace(seed=seed))
        cold_ms += (time.perf_counter() - t0) * 1e3
        if r.feasible:
            break
    t0 = time.perf_counter()
    up.plan(sc, config.replace(seed=seed + 1000))  # the same scenario again: its guidance kept
    warm_ms = (time.perf_counter() - t0) * 1e3
    xy = metabox_xy(r.path)
    # The ends exactly the instance's (the frame's round trip moves them by ~1e-13 m).
    xy[0], xy[-1] = inst.start[:2], inst.goal[:2]
    track = np.column_stack([xy, r.altitude_m])
    out = {
        "instance": inst.index,
        "seed": seed,
        "feasible": bool(r.feasible),
        "status": str(r.status.value),
        "held": [held_margin_m, held_ceiling_m],
        "attempts": rungs.index((held_margin_m, held_ceiling_m)) + 1,
        "length_3d_m": r.length_km * 1000.0,
        "cold_ms": cold_ms,
        "warm_ms": warm_ms,
        "track_points": len(track),
    }
    out["track"] = _scored(inst, track)
    twelve = twelve_points(track)
    out["twelve"] = _scored(inst, twelve)
    out["twelve_path"] = twelve.tolist()
    pull = pulled(inst, track, held_margin_m)
    out["pulled"] = _scored(inst, pull) if len(pull) >= 3 else _scored(inst, twelve_points(pull, 1))
    out["pulled_path"] = pull.tolist()
    return out


def _held(rec: dict) -> str:
    margin_m, ceiling_m = rec.get("held", (math.nan, math.nan))
    return f"{margin_m:g} / {ceiling_m:g}"


def _free(recs: list[dict], part: str) -> str:
    n = len(recs)
    return (
        f"{sum(r[part]['metabox_free'] for r in recs)}/{n} / {sum(r[part]['dense_free'] for r in recs)}/{n}"
    )


def baseline_medians(path: Path) -> dict[int, dict[str, float]]:
    """Per instance, each optimiser's median final cost over its runs."""
    runs = json.loads(path.read_text())["runs"]
    by: dict[int, dict[str, list[float]]] = {}
    for rec in runs:
        by.setdefault(rec["instance"], {}).setdefault(rec["optimiser"], []).append(rec["cost"])
    return {i: {o: statistics.median(c) for o, c in d.items()} for i, d in by.items()}


HEADER = (
    "| instance | corridor | feasible | held (margin / ceiling m) | track free (MetaBox / dense) "
    "| 12-pt free (MetaBox / dense) "
    "| 12-pt cost median | pulled free (MetaBox / dense) | pulled nodes | pulled cost median "
    "| best baseline median | lower | cold ms | warm ms |\n" + "|---" * 14 + "|"
)


def row(index: int, recs: list[dict], medians: dict[int, dict[str, float]]) -> str:
    """One instance's line of the table: its records (one per seed, or one refusal)."""
    corridor = "yes" if recs[0]["corridor"] else "no"
    if "refused" in recs[0]:
        return f"| {index} | {corridor} | refused: {recs[0]['refused']} |"
    n = len(recs)
    cost = statistics.median(r["twelve"]["cost"] for r in recs)
    pulled_cost = statistics.median(r["pulled"]["cost"] for r in recs)
    base = medians.get(index, {})
    best = min(base.values(), default=math.nan)
    cells = [
        str(index),
        corridor,
        f"{sum(r['feasible'] for r in recs)}/{n}",
        ", ".join(sorted({_held(r) for r in recs})),
        _free(recs, "track"),
        _free(recs, "twelve"),
        f"{cost:.1f}",
        _free(recs, "pulled"),
        f"{statistics.median(len(r['pulled_path']) - 2 for r in recs):.0f}",
        f"{pulled_cost:.1f}",
        f"{best:.1f} ({', '.join(f'{o} {v:.0f}' for o, v in sorted(base.items()))})",
        "yes" if pulled_cost < best else "no",
        f"{statistics.median(r['cold_ms'] for r in recs):.0f}",
        f"{statistics.median(r['warm_ms'] for r in recs):.0f}",
    ]
    return "| " + " | ".join(cells) + " |"


def summary(rows: list[dict], baselines: Path) -> str:
    """The whole set: collision-free counts, cost wins, SPSO's terms (MetaBox's J1..J4) and times."""
    medians = baseline_medians(baselines)
    runs = json.loads(baselines.read_text())["runs"]
    by: dict[int, list[dict]] = {}
    for r in rows:
        by.setdefault(r["instance"], []).append(r)
    planned = {i: rs for i, rs in by.items() if "refused" not in rs[0]}
    routes = [i for i, rs in by.items() if rs[0]["corridor"] and "refused" not in rs[0]]
    flat = [r for rs in planned.values() for r in rs]

    def free(part: str, among: list[int]) -> int:
        return sum(all(r[part]["metabox_free"] and r[part]["dense_free"] for r in by[i]) for i in among)

    relaxed = [r for r in flat if r.get("attempts", 1) > 1]
    held = ", ".join(f"{k} m held on {n}" for k, n in sorted(Counter(map(_held, relaxed)).items()))
    wins = sum(
        statistics.median(r["pulled"]["cost"] for r in rs)
        < min(medians.get(i, {}).values(), default=math.nan)
        for i, rs in planned.items()
    )
    lines = [
        f"instances {len(by)}; refused (goal inside a threat) {len(by) - len(planned)}; "
        f"with a threat-free corridor and a plan {len(routes)}",
        f"track collision-free (MetaBox and dense) on {free('track', routes)} of {len(routes)}; "
        f"pulled on {free('pulled', routes)} of {len(routes)}; 12 points on {free('twelve', routes)}",
        f"pulled cost below the best baseline median on {wins} of {len(by)} instances",
        f"relaxed (a later plan returned) on {len(relaxed)} of {len(flat)} plans: " + (held or "none"),
        "baseline runs collision-free by MetaBox's test: "
        + ", ".join(
            f"{o} {sum(r['metabox']['collision_free'] for r in runs if r['optimiser'] == o)}"
            f"/{sum(r['optimiser'] == o for r in runs)}"
            for o in mp.OPTIMISERS
        ),
    ]
    ours_free = [r for r in flat if r["pulled"]["metabox_free"] and r["pulled"]["dense_free"]]
    glpso_free = [r for r in runs if r["optimiser"] == "GLPSO" and r["metabox"]["collision_free"]]
    for name, recs, get in (
        ("ours (pulled, collision-free)", ours_free, lambda r: r["pulled"]["breakdown"]),
        ("GLPSO (collision-free runs)", glpso_free, lambda r: r["breakdown"]),
    ):
        if recs:
            terms = {j: statistics.median(get(r)[j] for r in recs) for j in ("J1", "J2", "J3", "J4")}
            lines.append(
                f"SPSO's terms, median over {len(recs)} paths, {name}: length J1 {terms['J1']:.0f} m, "
                f"threat J2 {terms['J2']:.1f}, altitude J3 {terms['J3']:.0f}, smoothness J4 {terms['J4']:.1f}"
            )
    cold = [r["cold_ms"] for r in flat]
    warm = [r["warm_ms"] for r in flat]
    lines.append(
        f"plan ms: cold median {statistics.median(cold):.0f} (max {max(cold):.0f}), "
        f"warm median {statistics.median(warm):.0f} (max {max(warm):.0f})"
    )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--instances", help="indices, e.g. 0-55 or 0,28 (default: all)")
    ap.add_argument("--climb-deg", type=float, default=60.0)
    ap.add_argument(
        "--ceiling-m",
        type=float,
        default=BAND_M[1],
        help="the band's top above the ground, m (default: MetaBox's node band's)",
    )
    ap.add_argument(
        "--margin-m",
        type=float,
        help="the plan's safety margin from the threat cylinders, m (default MetaBox's danger_dist)",
    )
    ap.add_argument(
        "--no-relax",
        action="store_true",
        help="one plan under the margin and ceiling given, never relaxed (see relaxations())",
    )
    ap.add_argument(
        "--preferred-agl-m",
        type=lambda text: None if text == "none" else float(text),
        default=NODE_ALTITUDE_M,
        help="the height above the ground the plan prefers (default MetaBox's node altitude, 150 m, "
        "which its J3 asks of every node; 'none': the band's floor)",
    )
    ap.add_argument(
        "--weight-height", type=float, default=1.0, help="its weight (PlannerConfig.weight_height)"
    )
    ap.add_argument("--baselines", type=Path, default=mp.DATA_DIR / "baselines.json")
    ap.add_argument("--out", type=Path)
    ap.add_argument(
        "--summarize", type=Path, nargs="+", help="print the table and summary of saved --out files instead"
    )
    a = ap.parse_args(argv)
    medians = baseline_medians(a.baselines)
    if a.summarize:
        rows = [r for f in a.summarize for r in json.loads(f.read_text())["runs"]]
        by: dict[int, list[dict]] = {}
        for r in rows:
            by.setdefault(r["instance"], []).append(r)
        print(HEADER)
        for i in sorted(by):
            print(row(i, by[i], medians))
        print()
        print(summary(rows, a.baselines))
        return 0
    paths = mp._select(a.instances, sorted(mp.DATA_DIR.glob("instance_*.npz")))
    rows = []
    print(HEADER)
    for p in paths:
        inst = mp.load_instance(p)
        corridor = mp.threat_corridor(p)["corridor"]
        try:
            margin = float(inst.model["danger_dist"]) if a.margin_m is None else a.margin_m
            relax = not a.no_relax
            seeds = range(1, a.seeds + 1)
            recs = [
                run(inst, seed, a.climb_deg, a.ceiling_m, margin, relax, a.preferred_agl_m, a.weight_height)
                for seed in seeds
            ]
        except up.InvalidScenarioError as exc:
            # MetaBox keeps only the start clear of threats: a goal inside one has no path at all.
            recs = [{"instance": inst.index, "refused": str(exc)}]
        for rec in recs:
            rec["corridor"] = corridor
        rows.extend(recs)
        print(row(inst.index, recs, medians), flush=True)
    print()
    print(summary(rows, a.baselines))
    if a.out:
        doc = {"climb_deg": a.climb_deg, "ceiling_m": a.ceiling_m, "margin_m": a.margin_m, "runs": rows}
        a.out.write_text(json.dumps(doc, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
