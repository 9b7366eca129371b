"""Figures. matplotlib is imported lazily, with the non-interactive Agg backend."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from .scenario import CircleThreat, EllipseThreat, Scenario

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .planner import PlanResult


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def draw_scenario(ax: Axes, scenario: Scenario) -> None:
    """Map bounds, threats (filled) and the start and goal on ``ax``."""
    from matplotlib.patches import Circle, Ellipse, Rectangle

    xmin, xmax, ymin, ymax = scenario.bounds
    ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, fill=False, lw=1.0, color="0.3"))
    for t in scenario.threats:
        if isinstance(t, CircleThreat):
            ax.add_patch(Circle((t.x, t.y), t.r, color="tab:red", alpha=0.25, lw=0))
            ax.add_patch(Circle((t.x, t.y), t.r, fill=False, color="tab:red", lw=1.0))
        elif isinstance(t, EllipseThreat):
            kw = {"width": 2 * t.a, "height": 2 * t.b, "angle": math.degrees(t.angle)}
            ax.add_patch(Ellipse((t.x, t.y), color="tab:red", alpha=0.25, lw=0, **kw))
            ax.add_patch(Ellipse((t.x, t.y), fill=False, color="tab:red", lw=1.0, **kw))
    ax.plot(*scenario.start, "o", color="tab:green", ms=8, label="start")
    ax.plot(*scenario.goal, "*", color="tab:green", ms=12, label="goal")
    pad = 0.03 * max(xmax - xmin, ymax - ymin)
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (km)")
    ax.set_ylabel("y (km)")


def plot_plan(
    scenario: Scenario,
    result: PlanResult,
    reference: npt.ArrayLike | None = None,
    title: str | None = None,
) -> Figure:
    """The map with the planned track, its control points and (optionally) the reference optimum."""
    plt = _pyplot()
    fig, (ax, conv) = plt.subplots(1, 2, figsize=(12, 5.6), gridspec_kw={"width_ratios": [1.25, 1]})
    draw_scenario(ax, scenario)
    if reference is not None:
        ref = np.asarray(reference)
        ax.plot(ref[:, 0], ref[:, 1], "--", color="0.35", lw=1.2, label="exact shortest path")
    ax.plot(result.path[:, 0], result.path[:, 1], "-", color="tab:blue", lw=2.0, label="planned track")
    cp = result.control_points[1:-1]
    ax.plot(cp[:, 0], cp[:, 1], "o", color="tab:blue", ms=3.5, label="control points")
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(
        title or f"{scenario.name}: {result.length_km:.2f} km, clearance {result.min_clearance_km:.2f} km"
    )
    conv.plot(np.arange(len(result.convergence)), result.convergence, color="tab:blue")
    conv.set_xlabel("iteration (chain blocks in order)")
    conv.set_ylabel("best estimate of path cost (log)")
    # Infeasible estimates sit above the penalty floor, orders of magnitude up: a log axis shows both.
    conv.set_yscale("log")
    conv.set_title(f"convergence ({result.status}, {result.evaluations} evaluations)")
    conv.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def save(fig: Figure, path: str | Path, dpi: int = 120) -> Path:
    """Writes ``fig`` to ``path`` (creating folders) and closes it."""
    plt = _pyplot()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out
