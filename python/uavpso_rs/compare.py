"""Monte Carlo comparisons of the algorithms, with statistics.

Each run is a pure function of (scenario, configuration, seed), so runs spread over processes give
the same numbers as sequential ones. Static scenarios are planned once per run; scenarios with moving
obstacles are flown with the real-time loop.

Statistics: per algorithm, mean, std, median, best and worst of each metric and the success rate;
pairwise, ``improved`` against each other algorithm, a two-sided Mann-Whitney U test on the path
length (over feasible runs of both) with Holm's step-down correction across the comparisons, and the
Vargha-Delaney effect size A12 = P(improved shorter) + P(equal) / 2 (0.5: no effect; above 0.71:
large).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import mannwhitneyu

from .config import PlannerConfig
from .distributed import completed
from .distributed import progress as show
from .errors import InvalidConfigError
from .planner import plan
from .realtime import simulate
from .reference import shortest_path
from .scenario import CircleThreat, Scenario

BACKENDS = ("process", "dask")

ABLATIONS = {
    "improved-no-adaptive-inertia": {"adaptive_inertia": False},
    "improved-no-adaptive-learning": {"adaptive_learning": False},
    "improved-no-chaos": {"chaos": False},
    "improved-no-chain": {"chain": False},
}


@dataclass(frozen=True)
class Task:
    """One run: a pure function of its fields."""

    name: str
    scenario: Scenario
    config: PlannerConfig
    seed: int
    reference_km: float


def run_task(task: Task) -> dict[str, object]:
    """Plans (static scenario) or flies (moving obstacles) one run; returns its metrics."""
    sc, cfg = task.scenario, task.config.replace(seed=task.seed)
    began = time.perf_counter()
    if sc.moving:
        flight = simulate(sc, cfg, seed=task.seed)
        lat = flight.latency_summary()
        length = flight.flown_length_km
        feasible = (
            flight.reached_goal and flight.min_separation_km >= 0 and flight.min_static_clearance_km >= 0
        )
        out = {
            "length_km": length,
            "min_clearance_km": min(flight.min_static_clearance_km, flight.min_separation_km),
            "min_separation_km": flight.min_separation_km,
            "replan_p50_ms": lat["p50_ms"],
            "replan_max_ms": lat["max_ms"],
            "evaluations": sum(r.evaluations for r in flight.replans) + flight.initial_plan.evaluations,
            "cost": math.nan,
            "convergence": flight.initial_plan.convergence.tolist(),
        }
    else:
        r = plan(sc, cfg)
        length, feasible = r.length_km, r.feasible
        out = {
            "length_km": length,
            "min_clearance_km": r.min_clearance_km,
            "evaluations": r.evaluations,
            "cost": r.cost,
            "convergence": r.convergence.tolist(),
        }
    out.update(
        {
            "algorithm": task.name,
            "seed": task.seed,
            "feasible": bool(feasible),
            "gap": length / task.reference_km - 1.0 if math.isfinite(task.reference_km) else math.nan,
            "ms": (time.perf_counter() - began) * 1e3,
        }
    )
    return out


def a12(x: Sequence[float], y: Sequence[float]) -> float:
    """Vargha-Delaney A12: the probability that a value from ``x`` is smaller than one from ``y``
    (ties count half), i.e. that ``x`` wins when lower is better."""
    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if len(xa) == 0 or len(ya) == 0:
        return math.nan
    less = (xa[:, None] < ya[None, :]).sum()
    equal = (xa[:, None] == ya[None, :]).sum()
    return float((less + 0.5 * equal) / (len(xa) * len(ya)))


def holm(p_values: Sequence[float]) -> list[float]:
    """Holm's step-down adjusted p-values (family-wise error control), in the input order."""
    p = np.asarray(p_values, dtype=float)
    order = np.argsort(p)
    adjusted = np.empty_like(p)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(p) - rank) * p[i]))
        adjusted[i] = running
    return adjusted.tolist()


def _summary(rows: list[dict]) -> dict[str, float]:
    ok = [r for r in rows if r["feasible"]]
    out: dict[str, float] = {"runs": len(rows), "success_rate": len(ok) / len(rows) if rows else math.nan}
    for key in (
        "length_km",
        "gap",
        "min_clearance_km",
        "evaluations",
        "ms",
        "cost",
        "min_separation_km",
        "replan_p50_ms",
        "replan_max_ms",
    ):
        values = np.array(
            [r[key] for r in (ok if key in ("length_km", "gap") else rows) if key in r], dtype=float
        )
        values = values[np.isfinite(values)]
        if len(values) == 0:
            continue
        out.update(
            {
                f"mean_{key}": float(values.mean()),
                f"std_{key}": float(values.std(ddof=1)) if len(values) > 1 else 0.0,
                f"median_{key}": float(np.median(values)),
                f"best_{key}": float(values.min()),
                f"worst_{key}": float(values.max()),
            }
        )
    return out


def compare(
    scenario: Scenario,
    algorithms: Sequence[str] = ("standard", "linear", "immune", "improved"),
    runs: int = 30,
    ablations: bool = False,
    jobs: int = 1,
    base: PlannerConfig | None = None,
    progress: bool = False,
    backend: str = "process",
    scheduler: str | None = None,
) -> dict[str, object]:
    """Runs each algorithm ``runs`` times (seeds 0..runs-1, the same for every algorithm) and returns
    ``{"scenario", "runs", "algorithms": {name: summary}, "tests": [...], "rows": [...]}``.

    ``backend="process"`` spreads runs over ``jobs`` local processes; ``backend="dask"`` submits each
    run as a pure task to the Dask scheduler at ``scheduler`` (``None``: a local cluster of ``jobs``
    workers), for sweeps larger than one machine. Both give the same rows as a sequential run."""
    if backend not in BACKENDS:
        raise InvalidConfigError(f"backend = {backend!r}: must be one of {', '.join(BACKENDS)}")
    if scheduler is not None and backend != "dask":
        raise InvalidConfigError(f"scheduler = {scheduler!r}: only the dask backend takes a scheduler")
    if jobs < 1:
        raise InvalidConfigError(f"jobs = {jobs}: must be >= 1")
    base = base or PlannerConfig()
    variants = {a: base.replace(algorithm=a) for a in algorithms}
    if ablations:
        variants.update(
            {name: base.replace(algorithm="improved", **change) for name, change in ABLATIONS.items()}
        )
    static = scenario.replace(moving=())
    reference = (
        shortest_path(static, base.safety_margin)[0]
        if all(isinstance(t, CircleThreat) for t in scenario.threats)
        else math.nan
    )
    tasks = [
        Task(name, scenario, cfg, seed, reference) for name, cfg in variants.items() for seed in range(runs)
    ]
    # Dask keys each run by its content (pure), so a resubmitted sweep reuses its results.
    found: list[dict | None] = [None] * len(tasks)
    engine = "dask" if backend == "dask" else "local"
    for done, (k, row) in enumerate(completed(run_task, tasks, engine, jobs, scheduler, pure=True), start=1):
        found[k] = row
        show(progress, done, len(tasks))
    rows = [r for r in found if r is not None]
    by_name = {name: [r for r in rows if r["algorithm"] == name] for name in variants}
    summaries = {name: _summary(rs) for name, rs in by_name.items()}
    tests = []
    if "improved" in by_name:
        mine = [r["length_km"] for r in by_name["improved"] if r["feasible"]]
        for name, rs in by_name.items():
            if name == "improved":
                continue
            other = [r["length_km"] for r in rs if r["feasible"]]
            p = (
                float(mannwhitneyu(mine, other, alternative="two-sided").pvalue)
                if mine and other
                else math.nan
            )
            tests.append(
                {"a": "improved", "b": name, "metric": "length_km", "p_value": p, "a12": a12(mine, other)}
            )
        adjusted = holm([t["p_value"] if math.isfinite(t["p_value"]) else 1.0 for t in tests])
        for t, q in zip(tests, adjusted, strict=True):
            t["p_holm"] = q
    return {
        "scenario": scenario.name,
        "runs": runs,
        "reference_km": reference,
        "algorithms": summaries,
        "tests": tests,
        "rows": rows,
    }


def plot_comparison(result: dict[str, object], folder: str) -> list[str]:
    """Box plots per metric and convergence curves (median with the inter-quartile band), as PNG."""
    from pathlib import Path

    from .plots import _pyplot, save

    plt = _pyplot()
    rows = result["rows"]
    names = list(result["algorithms"])
    written = []
    metrics = [
        m
        for m in ("length_km", "gap", "evaluations", "ms", "min_clearance_km", "min_separation_km")
        if any(m in r for r in rows)
    ]
    fig, axes = plt.subplots(1, len(metrics), figsize=(4 * len(metrics), 4.5))
    for ax, metric in zip(np.atleast_1d(axes), metrics, strict=True):
        data = [
            [r[metric] for r in rows if r["algorithm"] == n and metric in r and np.isfinite(r[metric])]
            for n in names
        ]
        ax.boxplot(data, tick_labels=names)
        ax.set_title(metric)
        ax.tick_params(axis="x", rotation=45)
        ax.grid(alpha=0.3)
    fig.suptitle(f"{result['scenario']}: {result['runs']} runs per algorithm")
    fig.tight_layout()
    written.append(str(save(fig, Path(folder) / "boxplots.png")))
    fig, ax = plt.subplots(figsize=(8, 5))
    for n in names:
        curves = [r["convergence"] for r in rows if r["algorithm"] == n and r["convergence"]]
        if not curves:
            continue
        length = max(len(c) for c in curves)
        padded = np.array([c + [c[-1]] * (length - len(c)) for c in curves])
        feasible = np.where(padded < 1e6, padded, np.nan)  # estimates above the penalty floor: no path yet
        med = np.nanmedian(feasible, axis=0)
        q1, q3 = np.nanpercentile(feasible, 25, axis=0), np.nanpercentile(feasible, 75, axis=0)
        x = np.arange(length)
        ax.plot(x, med, label=n)
        ax.fill_between(x, q1, q3, alpha=0.2)
    ax.set_xlabel("iteration (chain blocks in order)")
    ax.set_ylabel("best estimate of path cost")
    ax.set_title("convergence: median and inter-quartile band")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    written.append(str(save(fig, Path(folder) / "convergence.png")))
    return written
