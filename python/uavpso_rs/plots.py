"""Figures. matplotlib is imported lazily, with the non-interactive Agg backend."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from .scenario import CircleThreat, EllipseThreat, PolygonThreat, Scenario

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .flight import FlightCheck
    from .planner import PlanResult
    from .simulation import SimulationResult
    from .terrain import Dem


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def draw_scenario(ax: Axes, scenario: Scenario) -> None:
    """Map bounds, threats (filled) and the start and goal on ``ax``."""
    from matplotlib.patches import Circle, Ellipse, Polygon, Rectangle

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
        elif isinstance(t, PolygonThreat):
            ax.add_patch(Polygon(t.array, closed=True, color="tab:red", alpha=0.25, lw=0))
            ax.add_patch(Polygon(t.array, closed=True, fill=False, color="tab:red", lw=1.0))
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
    conv.set_title(f"convergence ({result.reason}, {result.evaluations} evaluations)")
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


def _arrow_samples(track: np.ndarray, every: int) -> np.ndarray:
    return track[:: max(1, every)]


def plot_tracking(result: SimulationResult, every: int = 10) -> Figure:
    """Paper Fig. 6: each tracked obstacle's true positions ("."), its one-step-ahead predictions
    ("*"), and the prediction error over time."""
    plt = _pyplot()
    fig, (ax, err_ax) = plt.subplots(1, 2, figsize=(12, 5))
    for i, rows in enumerate(result.tracking):
        if len(rows) == 0:
            continue
        shown = rows[::every]
        ax.plot(shown[:, 1], shown[:, 2], ".", ms=5, color="0.1", label="true position" if i == 0 else None)
        ax.plot(
            shown[:, 5],
            shown[:, 6],
            "*",
            ms=6,
            color="tab:orange",
            mfc="none",
            label="predicted position" if i == 0 else None,
        )
        err = np.hypot(rows[:, 5] - rows[:, 1], rows[:, 6] - rows[:, 2])
        meas = np.hypot(rows[:, 3] - rows[:, 1], rows[:, 4] - rows[:, 2])
        err_ax.plot(
            rows[:, 0],
            1000 * err,
            lw=1,
            label=f"obstacle {i}: prediction (median {np.median(err) * 1000:.0f} m)",
        )
        err_ax.plot(rows[:, 0], 1000 * meas, lw=0.6, alpha=0.5, label=f"obstacle {i}: measurement noise")
    ax.set_xlabel("x (km)")
    ax.set_ylabel("y (km)")
    ax.set_title(f"{result.scenario.name}: tracking (every {every} s)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    err_ax.set_xlabel("t (s)")
    err_ax.set_ylabel("error (m)")
    err_ax.set_title("one-step-ahead prediction error against the truth")
    err_ax.legend(fontsize=8)
    err_ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def plot_simulation(result: SimulationResult, sample_every_s: float = 60.0) -> Figure:
    """Paper Fig. 7: the map, the obstacles' positions and threat radii at sample times with arrows,
    the original track and the flown (re-planned) one."""
    from matplotlib.patches import Circle

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 7.5))
    draw_scenario(ax, result.scenario)
    initial = result.initial_plan.path
    ax.plot(initial[:, 0], initial[:, 1], "--", color="0.4", lw=1.3, label="original track")
    uav = result.uav_trajectory
    ax.plot(uav[:, 1], uav[:, 2], "-", color="tab:blue", lw=2.0, label="flown track (re-planned)")
    period = result.scenario.simulation.period_s
    every = max(1, int(sample_every_s / period))
    for k, (obstacle, radius) in enumerate(
        zip(result.obstacle_trajectories, result.obstacle_radii, strict=True)
    ):
        samples = _arrow_samples(obstacle, every)
        uav_samples = _arrow_samples(uav, every)
        for j, (row, u) in enumerate(zip(samples, uav_samples, strict=True)):
            ax.add_patch(Circle(row[1:3], radius, fill=False, color="tab:purple", lw=0.6, alpha=0.6))
            ax.plot(*u[1:3], "o", ms=2.5, color="tab:blue")
            if j + 1 < len(samples):
                nxt = samples[j + 1]
                ax.annotate(
                    "",
                    xy=nxt[1:3],
                    xytext=row[1:3],
                    arrowprops={"arrowstyle": "->", "color": "tab:purple", "lw": 0.8},
                )
        ax.plot([], [], color="tab:purple", label=f"obstacle {k} every {sample_every_s:.0f} s")
    for r in result.replans:
        if r.adopted:
            ax.plot(*r.position, "x", color="tab:red", ms=6)
        elif r.flown == "escape":
            ax.plot(*r.position, "^", color="tab:orange", ms=6)
    ax.plot([], [], "x", color="tab:red", label="re-plan adopted")
    if any(r.flown == "escape" for r in result.replans):
        ax.plot([], [], "^", color="tab:orange", label="escape flown")
    s = result.summary()
    ax.set_title(
        f"{result.scenario.name}: separation {s['min_separation_km']:.2f} km, {s['replans']} re-plans, "
        f"p99 {s['p99_ms']:.1f} ms / {s['budget_ms']:.0f} ms"
    )
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    return fig


def terrain_from_threats(scenario: Scenario, cells: int = 160) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Synthetic terrain in the spirit of the paper's Fig. 8: a Gaussian peak on each threat, its
    height growing with its radius (km grids X, Y and heights Z in km)."""
    xmin, xmax, ymin, ymax = scenario.bounds
    x, y = np.meshgrid(np.linspace(xmin, xmax, cells), np.linspace(ymin, ymax, cells))
    z = np.zeros_like(x)
    for t in scenario.threats:
        if isinstance(t, PolygonThreat):
            v = t.array
            cx, cy = v.mean(axis=0)
            r = float(np.max(np.hypot(v[:, 0] - cx, v[:, 1] - cy)))
        else:
            cx, cy = t.x, t.y
            r = t.r if isinstance(t, CircleThreat) else max(t.a, t.b)
        z += 0.15 * r * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * (0.6 * r) ** 2))
    return x, y, z


def plot_3d(result: SimulationResult) -> Figure:
    """Paper Fig. 8: the threats as terrain peaks, with the original and flown tracks above them."""
    plt = _pyplot()
    fig = plt.figure(figsize=(9, 7))
    ax = fig.add_subplot(projection="3d")
    x, y, z = terrain_from_threats(result.scenario)
    ax.plot_surface(x, y, z, cmap="terrain", alpha=0.75, linewidth=0, rstride=2, cstride=2)
    cruise = float(z.max()) * 1.15
    initial = result.initial_plan.path
    ax.plot(
        initial[:, 0], initial[:, 1], np.full(len(initial), cruise), "--", color="0.3", label="original track"
    )
    uav = result.uav_trajectory
    ax.plot(uav[:, 1], uav[:, 2], np.full(len(uav), cruise), color="tab:blue", lw=2, label="flown track")
    for obstacle in result.obstacle_trajectories:
        ax.plot(
            obstacle[:, 1],
            obstacle[:, 2],
            np.full(len(obstacle), cruise),
            color="tab:purple",
            lw=1,
            label="moving obstacle",
        )
    xmin, xmax, ymin, ymax = result.scenario.bounds
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_xlabel("x (km)")
    ax.set_ylabel("y (km)")
    ax.set_zlabel("height (km)")
    ax.set_title(f"{result.scenario.name}: threats as terrain peaks")
    ax.legend(fontsize=8)
    ax.view_init(elev=38, azim=-120)
    fig.tight_layout()
    return fig


def animate(result: SimulationResult, path: str | Path, frames: int = 80, fps: int = 10) -> Path:
    """A GIF of the flight: the UAV, the obstacles with their radii, the track in force, each re-plan."""
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Circle

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 6))
    draw_scenario(ax, result.scenario)
    uav = result.uav_trajectory
    (flown,) = ax.plot([], [], "-", color="tab:blue", lw=1.8)
    (track,) = ax.plot([], [], ":", color="tab:blue", lw=1.0)
    (dot,) = ax.plot([], [], "o", color="tab:blue", ms=6)
    discs = [ax.add_patch(Circle((0, 0), r, color="tab:purple", alpha=0.35)) for r in result.obstacle_radii]
    title = ax.set_title("")
    changed = [r for r in result.replans if r.flown != "current"]  # a new plan or an escape was flown
    idx = np.linspace(0, len(uav) - 1, frames).astype(int)

    def draw(k: int) -> list:
        i = idx[k]
        t = uav[i, 0]
        flown.set_data(uav[: i + 1, 1], uav[: i + 1, 2])
        dot.set_data([uav[i, 1]], [uav[i, 2]])
        current = [r for r in changed if r.time_s <= t]
        plan = current[-1].flown_path if current else result.initial_plan.path
        track.set_data(plan[:, 0], plan[:, 1])
        for disc, obstacle in zip(discs, result.obstacle_trajectories, strict=True):
            disc.center = tuple(obstacle[i, 1:3])
        title.set_text(f"t = {t:.0f} s, re-plans so far: {len(current)}")
        return [flown, track, dot, title, *discs]

    anim = FuncAnimation(fig, draw, frames=len(idx), blit=False)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    anim.save(out, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return out


def plot_avoidance_cases() -> Figure:
    """The geometry of the four encounter cases: the UAV's heading (blue), the obstacle's motion
    (purple), its threat disc at the meeting time, and the manoeuvre: pass behind it, on the side it
    comes from (dashed)."""
    from matplotlib.patches import Circle

    from .avoidance import classify, manoeuvre

    plt = _pyplot()
    fig, axes = plt.subplots(1, 4, figsize=(16, 4.4))
    for ax, alpha in zip(axes, (45.0, 135.0, 225.0, 315.0), strict=True):
        a = np.radians(alpha)
        v = np.array([np.cos(a), np.sin(a)])
        case = classify(alpha)
        side, _ = manoeuvre(case, (0, 0), (1, 0), -4 * v + (6, 0), v, ahead_lead_s=1e9)
        meet = np.array([6.0, 0.0])
        ax.annotate(
            "", xy=(12, 0), xytext=(0, 0), arrowprops={"arrowstyle": "->", "color": "tab:blue", "lw": 2}
        )
        ax.annotate(
            "",
            xy=meet + 3 * v,
            xytext=meet - 4 * v,
            arrowprops={"arrowstyle": "->", "color": "tab:purple", "lw": 2},
        )
        ax.add_patch(Circle(meet, 1.5, color="tab:purple", alpha=0.25))
        sign = 1.0 if side == "left" else -1.0
        # Behind the obstacle: bend toward the side it comes from, around where it has been.
        back = meet - 2.5 * v
        lateral = sign * max(2.5, abs(back[1]) + 1.5)
        xs = [0, 3, 6, 9, 12]
        ys = [0, 0.6 * lateral, lateral, 0.6 * lateral, 0]
        ax.plot(xs, ys, "--", color="tab:blue", lw=1.5)
        ax.text(0, -4.6, f"case {case}: alpha = {alpha:.0f} deg\npass {side}, behind it", fontsize=9)
        ax.set_xlim(-1, 13)
        ax.set_ylim(-5.5, 5.5)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"case {case}")
    fig.suptitle(
        "Encounter cases by the angle alpha from the UAV heading (blue) to the obstacle motion (purple)"
    )
    fig.tight_layout()
    return fig


def plot_terrain(
    dem: Dem,
    threats: list,
    altitude: float,
    scenario: Scenario | None = None,
    result: PlanResult | None = None,
) -> Figure:
    """Left: the DEM's contours, the danger contour at ``altitude`` and the fitted ellipses (with the
    planned track, if any). Right: the terrain in 3-D with the track at flight altitude."""
    from matplotlib.patches import Ellipse
    from matplotlib.patches import Polygon as MplPolygon

    plt = _pyplot()
    fig = plt.figure(figsize=(14, 6.2))
    ax = fig.add_subplot(1, 2, 1)
    z = np.ma.masked_invalid(dem.elevation)
    rows, cols = np.mgrid[0 : z.shape[0], 0 : z.shape[1]] + 0.5
    # Cell centres in the scenario's own frame (a georeferenced grid is not a uniform one there).
    centres = dem.corner_map(scenario.origin if scenario else None)(rows.ravel(), cols.ravel())
    x, y = centres[:, 0].reshape(z.shape), centres[:, 1].reshape(z.shape)
    ax.contour(x, y, z, levels=12, cmap="terrain", linewidths=0.6)
    ax.contour(x, y, z, levels=[altitude], colors="tab:red", linewidths=1.2)
    for t in threats:
        if isinstance(t, EllipseThreat):
            patch = Ellipse((t.x, t.y), 2 * t.a, 2 * t.b, angle=math.degrees(t.angle))
        else:  # no-fly zones added to the terrain's ellipses
            patch = MplPolygon(t.outline(), closed=True)
        patch.set(
            fill=False, color="tab:red" if isinstance(t, EllipseThreat) else "tab:purple", lw=0.9, ls="--"
        )
        ax.add_patch(patch)
    if result is not None:
        ax.plot(result.path[:, 0], result.path[:, 1], color="tab:blue", lw=2, label="planned track")
    if scenario is not None:
        ax.plot(*scenario.start, "o", color="tab:green")
        ax.plot(*scenario.goal, "*", color="tab:green", ms=12)
    ax.set_aspect("equal")
    ax.set_xlim(float(x.min()), float(x.max()))
    ax.set_ylim(float(y.min()), float(y.max()))
    ax.set_xlabel("x (km east)")
    ax.set_ylabel("y (km north)")
    zones = sum(not isinstance(t, EllipseThreat) for t in threats)
    extra = f", {zones} no-fly zones (purple)" if zones else ""
    ax.set_title(f"danger above {altitude:.0f} m (red), {len(threats) - zones} fitted ellipses{extra}")
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    step = max(1, z.shape[0] // 120)
    ax3.plot_surface(
        x[::step, ::step], y[::step, ::step], z[::step, ::step], cmap="terrain", linewidth=0, alpha=0.8
    )
    if result is not None:
        ax3.plot(
            result.path[:, 0], result.path[:, 1], np.full(len(result.path), altitude), color="tab:blue", lw=2
        )
    ax3.set_xlabel("x (km)")
    ax3.set_ylabel("y (km)")
    ax3.set_zlabel("elevation (m)")
    ax3.view_init(elev=45, azim=-110)
    ax3.set_title(f"terrain with the track at {altitude:.0f} m")
    fig.tight_layout()
    return fig


def _along_track(path: np.ndarray, altitudes: np.ndarray, step_km: float) -> tuple[np.ndarray, ...]:
    """Points every ``step_km`` or less along ``path`` (its vertices kept), their distance along it
    (km) and the altitude there (linear along each segment, as flown)."""
    pts, alts = [path[:1]], [altitudes[:1]]
    for a, b, za, zb in zip(path[:-1], path[1:], altitudes[:-1], altitudes[1:], strict=True):
        n = max(1, math.ceil(float(np.hypot(*(b - a))) / step_km))
        t = np.arange(1, n + 1) / n
        pts.append(a + np.outer(t, b - a))
        alts.append(za + t * (zb - za))
    p = np.concatenate(pts)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    return p, s, np.concatenate(alts)


def plot_plan_3d(scenario: Scenario, result: PlanResult) -> Figure:
    """A 3-D plan: above, the map over the terrain's hillshade with the zones and the track; below,
    its vertical profile along the track: the altitude over the ground under it (the highest ground
    of the cells it is over), the band above the ground, and each zone's floor and ceiling where the
    track is over its footprint."""
    from matplotlib.colors import LightSource
    from matplotlib.path import Path as MplPath

    if not scenario.is_3d or result.altitude_m is None:
        raise ValueError("plot_plan_3d: needs a 3-D scenario and its plan (terrain and altitudes)")
    dem = scenario.terrain
    plt = _pyplot()
    fig, (ax, pr) = plt.subplots(2, 1, figsize=(11, 10), gridspec_kw={"height_ratios": [3, 2]})
    z = np.ma.masked_invalid(dem.elevation)
    rows, cols = np.mgrid[0 : z.shape[0], 0 : z.shape[1]] + 0.5
    centres = dem.corner_map(scenario.origin)(rows.ravel(), cols.ravel())
    x, y = centres[:, 0].reshape(z.shape), centres[:, 1].reshape(z.shape)
    dx, dy = (v * 1000.0 for v in dem.cell_size_km)
    shade = LightSource(azdeg=315, altdeg=45).hillshade(
        z.filled(float(np.nanmin(dem.elevation))), dx=dx, dy=dy
    )
    ax.pcolormesh(x, y, shade, cmap="gray", shading="nearest", rasterized=True)
    relief = ax.pcolormesh(x, y, z, cmap="terrain", shading="nearest", alpha=0.45, rasterized=True)
    fig.colorbar(relief, ax=ax, label="ground (m AMSL)", shrink=0.8)
    draw_scenario(ax, scenario)
    for t in scenario.threats:
        if t.floor_m is not None or t.ceiling_m is not None:
            lo = "GND" if t.floor_m is None else f"{t.floor_m:.0f}"
            hi = "UNL" if t.ceiling_m is None else f"{t.ceiling_m:.0f}"
            cx, cy = np.mean(t.outline(), axis=0)
            ax.annotate(f"{lo}-{hi} m", (cx, cy), ha="center", fontsize=8, color="darkred")
    agl = ax.scatter(
        result.path[:, 0],
        result.path[:, 1],
        c=result.altitude_m - scenario.ground_m(result.path),
        s=4,
        cmap="viridis",
        zorder=3,
    )
    fig.colorbar(agl, ax=ax, label="height above the ground (m)", shrink=0.8)
    ax.set_title(
        f"{scenario.name or 'scenario'}: {result.length_km:.2f} km, feasible {result.feasible}, "
        f"band {scenario.band_m[0]:.0f}-{scenario.band_m[1]:.0f} m above the ground"
    )
    cell = min(dem.cell_size_km)
    pts, s, alt = _along_track(np.asarray(result.path), np.asarray(result.altitude_m), cell / 4)
    ground = scenario.ground_m(pts)
    lo, hi = scenario.band_m
    pr.fill_between(s, ground, color="saddlebrown", alpha=0.6, label="ground (highest under the track)")
    pr.fill_between(s, ground + lo, ground + hi, color="tab:green", alpha=0.15, label="band")
    bottom, top = float(np.nanmin(ground)) - 50.0, float(np.nanmax(ground + hi)) + 100.0
    for k, t in enumerate(scenario.threats):
        inside = MplPath(t.outline()).contains_points(pts)
        if not inside.any():
            continue
        floor = bottom if t.floor_m is None else t.floor_m
        ceiling = top if t.ceiling_m is None else t.ceiling_m
        pr.fill_between(
            s, floor, ceiling, where=inside, color="tab:red", alpha=0.3, label="zone" if k == 0 else None
        )
    pr.plot(s, alt, color="tab:blue", lw=1.6, label="planned altitude")
    pr.set_ylim(bottom, top)
    pr.set_xlim(0.0, float(s[-1]))
    pr.set_xlabel("distance along the track (km)")
    pr.set_ylabel("altitude (m AMSL)")
    pr.set_title(
        f"vertical profile: least clearance above the band's floor {result.min_terrain_clearance_m:.1f} m, "
        f"climb {result.max_climb_deg:.1f} deg, descent {result.max_descent_deg:.1f} deg "
        f"(limits {scenario.max_climb_deg:g}/{scenario.max_descent_deg:g})"
    )
    handles, labels = pr.get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))
    pr.legend(unique.values(), unique.keys(), loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig


def plot_flight(scenario: Scenario, check: FlightCheck) -> Figure:
    """Left: the planned track and the track flown by the flight-dynamics model on the map. Right:
    the cross-track error (flown frame) and the bank angle along the flight; below them, for a
    flown altitude profile, the planned and flown altitudes over the ground under the flight."""
    plt = _pyplot()
    if check.flown_altitude_m is None:
        fig, (ax, ax2) = plt.subplots(1, 2, figsize=(14, 6.2), gridspec_kw={"width_ratios": [1.1, 1]})
    else:
        fig = plt.figure(figsize=(14, 9.5))
        grid = fig.add_gridspec(2, 2, width_ratios=[1.1, 1], height_ratios=[1.5, 1])
        ax, ax2, ax3 = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, :])
        _flown_profile(ax3, scenario, check)
    draw_scenario(ax, scenario)
    ax.plot(check.planned_km[:, 0], check.planned_km[:, 1], color="tab:blue", lw=2.5, label="planned")
    ax.plot(
        check.flown_km[:, 1],
        check.flown_km[:, 2],
        color="k",
        lw=1.0,
        ls="--",
        label=f"flown ({check.aircraft})",
    )
    ax.legend(loc="upper left")
    s = check.summary()
    ax.set_title(
        f"planned vs flown: max cross-track {s['max_cross_track_m']:.1f} m (flown frame), "
        f"clearance {s['min_flown_clearance_km']:.3f} km"
    )
    t = check.flown_km[:, 0]
    ax2.plot(t, check.cross_track_m, color="tab:blue", label="cross-track error (m, flown frame)")
    ax2.set_xlabel("flight time (s)")
    ax2.set_ylabel("cross-track error (m)")
    twin = ax2.twinx()
    twin.plot(t, check.bank_deg, color="tab:orange", lw=0.8, label="bank (deg)")
    twin.set_ylabel("bank angle (deg)")
    ax2.set_title(f"{check.aircraft} at {check.speed_ms:.1f} m/s, track scaled by {check.scale:.3f}")
    fig.tight_layout()
    return fig


def _flown_profile(ax: Axes, scenario: Scenario, check: FlightCheck) -> None:
    """The planned and flown altitudes (planned frame) against flight time, over the ground under
    the flight."""
    t = check.flown_km[:, 0]
    planned = check.flown_altitude_m - check.vertical_error_m / check.scale
    if check.terrain_clearance_m is not None:
        ground = check.flown_altitude_m - check.terrain_clearance_m
        ax.fill_between(t, np.nanmin(ground) - 50.0, ground, color="0.75", label="ground under the flight")
        low, _ = scenario.band_m
        ax.plot(t, ground + low, color="0.45", lw=0.8, ls=":", label=f"band's floor ({low:g} m)")
    ax.plot(t, planned, color="tab:blue", lw=2.0, label="planned (at the closest point of the track)")
    ax.plot(t, check.flown_altitude_m, color="k", lw=1.0, ls="--", label=f"flown ({check.aircraft})")
    s = check.summary()
    clear = s.get("min_terrain_clearance_m", math.nan)
    ax.set_title(
        f"altitude: max vertical error {s['max_vertical_error_m']:.1f} m (flown frame), "
        f"least height above the ground {clear:.1f} m"
    )
    ax.set_xlabel("flight time (s)")
    ax.set_ylabel("altitude (m AMSL)")
    ax.legend(loc="upper right", fontsize=8)
