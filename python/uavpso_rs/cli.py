"""The ``uavpso`` command: argument parsing and printing only."""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import reference
from .catalogue import named_scenario, scenario_description, scenario_names
from .config import PlannerConfig
from .errors import InvalidConfigError, InvalidScenarioError, UavPsoError
from .planner import plan
from .realtime import simulate
from .scenario import CircleThreat, EllipseThreat, Scenario

if TYPE_CHECKING:
    from .terrain import Dem


def _plan_command(args: argparse.Namespace) -> int:
    scenario = _vehicle(_load_scenario(args.scenario, args), args)
    make = PlannerConfig.paper if args.mode == "paper" else PlannerConfig
    overrides = {
        k: v
        for k, v in {
            "algorithm": args.algorithm,
            "seed": args.seed,
            "control_points": args.control_points,
            "block_size": args.block_size,
            "particles": args.particles,
            "iterations": args.iterations,
            "deadline_ms": args.deadline_ms,
            "safety_margin": args.safety_margin,
        }.items()
        if v is not None
    }
    config = make(**overrides)
    result = plan(scenario, config)
    if scenario.is_3d:
        # A lower bound, not an estimate: no 3-D path is shorter than the straight line between its
        # ends (the fine lattice reference, reference3d.lattice_reference, takes a minute).
        ref_source = "straight line (3-D lower bound)"
        ends = np.array([scenario.start, scenario.goal])
        rise_km = (scenario.goal_altitude - scenario.start_altitude) / 1000.0
        ref_length = float(np.hypot(np.hypot(*(ends[1] - ends[0])), rise_km))
        ref_path = ends
    elif any(isinstance(t, EllipseThreat) for t in scenario.threats):
        # The reference planner takes ellipses as 96-gons, quadratic in their vertices: too slow for
        # DEMs. The core's route graph takes them exactly (tested between inscribed and
        # circumscribed polygons), in milliseconds.
        ref_source = "route graph"
        world, margin = scenario.world, config.safety_margin
        ref_length = world.shortest_distance(scenario.start, scenario.goal, margin)
        ref_path = world.shortest_route(scenario.start, scenario.goal, margin, 0.05)
    else:
        ref_source = "reference planner"
        ref_length, ref_path = reference.shortest_path(scenario, config.safety_margin)
    gap = result.gap(ref_length) if math.isfinite(ref_length) else math.nan
    summary = {
        "scenario": scenario.name,
        "algorithm": config.algorithm,
        "mode": args.mode,
        **result.summary(),
        "reference_length_km": ref_length,
        "reference_source": ref_source,
        "gap": gap,
    }
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        from .export import to_csv
        from .plots import plot_plan, plot_plan_3d, save

        to_csv(result.path, out / "path.csv", altitudes_m=result.altitude_m)
        if scenario.is_3d:
            save(plot_plan_3d(scenario, result), out / "plan.png")
        else:
            save(plot_plan(scenario, result, ref_path), out / "plan.png")
        dem = _dem_of(args.scenario)
        if dem is not None and scenario.altitude_amsl_m is not None:
            from .plots import plot_terrain

            fig = plot_terrain(dem, list(scenario.threats), scenario.altitude_amsl_m, scenario, result)
            save(fig, out / "terrain.png")
        (out / "summary.json").write_text(strict_json(summary, indent=2) + "\n")
        summary["out"] = str(out)
    if args.export:
        from .export import write

        origin = _parse_origin(args.origin) if args.origin else None
        written = write(
            result.path,
            args.export,
            scenario,
            origin,
            args.altitude_m,
            args.finish,
            altitudes_m=result.altitude_m,
            terrain_relative=args.terrain_relative,
        )
        summary["export"] = str(written)
    if args.json:
        print(strict_json(summary))
    else:
        print(f"scenario     {scenario.name} ({config.algorithm}, {args.mode} mode, seed {result.seed})")
        if scenario.is_3d:
            reference_text = f"{ref_source} {ref_length:.3f} km, {gap * 100:+.2f}%"
        elif math.isfinite(ref_length):
            reference_text = f"exact shortest {ref_length:.3f} km, gap {gap * 100:+.2f}%"
        else:
            reference_text = "no route around the threats exists"
        print(f"length       {result.length_km:.3f} km ({reference_text})")
        print(f"clearance    {result.min_clearance_km:.3f} km (safety margin {config.safety_margin:g} km)")
        print(f"turn radius  {_radius_text(result.min_turn_radius_km, result.turn_radius_limit_km)}")
        if result.altitude_m is not None:
            low, high = scenario.band_m
            print(
                f"altitude     {np.min(result.altitude_m):.0f}-{np.max(result.altitude_m):.0f} m AMSL, "
                f"band {low:g}-{high:g} m above the ground (least clearance "
                f"{result.min_terrain_clearance_m:.1f} m), climb {result.max_climb_deg:.1f} deg, descent "
                f"{result.max_descent_deg:.1f} deg (limits {scenario.max_climb_deg:g}/"
                f"{scenario.max_descent_deg:g})"
            )
            if scenario.preferred_agl_m is not None:
                above = result.altitude_m - scenario.ground_m(result.path)
                step = np.hypot(*np.diff(result.path, axis=0).T)
                mean = float(np.sum(step * 0.5 * (above[:-1] + above[1:])) / max(float(np.sum(step)), 1e-12))
                preferred = scenario.preferred_agl_m
                print(f"height       {mean:.0f} m above the ground on average (preferred {preferred:g} m)")
        print(f"feasible     {'yes' if result.feasible else 'NO'}")
        print(f"status       {result.status} ({result.reason})")
        print(f"time         {result.elapsed_ms:.2f} ms, {result.evaluations} evaluations")
        if args.out:
            print(f"wrote        {Path(args.out) / 'plan.png'}, {Path(args.out) / 'path.csv'}")
        if args.export:
            print(f"exported     {summary['export']}")
    return 0 if result.feasible else 3


def _parse_origin(text: str) -> tuple[float, float, float]:
    try:
        lat, lon, alt = (float(v) for v in text.split(","))
    except ValueError:
        raise InvalidConfigError(f"origin = {text!r}: must be LAT,LON,ALT") from None
    return lat, lon, alt


def _terrain_command(args: argparse.Namespace) -> int:
    from .plots import plot_terrain, save
    from .terrain import load_dem, local_box, scenario_from_dem, terrain_report

    dem = load_dem(args.dem)
    name = Path(args.dem).stem
    out = Path(args.out or "terrain")
    out.mkdir(parents=True, exist_ok=True)
    width, height = dem.extent_km
    if args.start or args.goal:
        if not (args.start and args.goal and dem.georeference):
            raise InvalidConfigError(
                "start, goal: --start and --goal (LAT,LON) need each other and a georeferenced DEM"
            )
        scenario = scenario_from_dem(
            dem,
            args.altitude,
            _parse_latlon("start", args.start),
            _parse_latlon("goal", args.goal),
            clearance_m=args.clearance,
            name=name,
        )
        threats = list(scenario.threats)
        report = terrain_report(
            dem.elevation,
            dem.cell_size_km,
            args.altitude,
            clearance=args.clearance,
            corner_map=dem.corner_map(scenario.origin),
        )[1]
        edit = ""
    else:
        # Threats in the grid's frame (from its south-west corner); start and goal left to edit.
        origin = (*dem.origin_latlon, 0.0) if dem.georeference and dem.origin_latlon else None
        threats, report = terrain_report(
            dem.elevation,
            dem.cell_size_km,
            args.altitude,
            clearance=args.clearance,
            corner_map=dem.corner_map(origin),
        )
        box = local_box(dem, origin) if origin else (0.0, width, 0.0, height)
        try:
            scenario = Scenario(
                start=(box[0], box[2]),
                goal=(box[1], box[3]),
                threats=threats,
                bounds=box,
                name=name,
                origin=origin,
                altitude_amsl_m=args.altitude if origin else None,
            )
        except InvalidScenarioError as exc:
            raise InvalidScenarioError(f"{exc} (the placeholder corners: give --start and --goal)") from None
        edit = " (edit start and goal)"
    scenario.to_file(out / "threats.toml")
    save(plot_terrain(dem, threats, args.altitude, scenario if not edit else None), out / "terrain.png")
    rows, cols = dem.elevation.shape
    dx, dy = (1000 * v for v in dem.cell_size_km)
    size = f"{cols} x {rows} cells of {dx:.1f} x {dy:.1f} m ({width:.1f} x {height:.1f} km)"
    print(f"dem          {args.dem}: {size}")
    level = args.altitude - args.clearance
    print(f"danger       {report.danger_cells} cells above {level:g}, {report.regions} regions")
    print(f"threats      {report.ellipses} ellipses, area overhead {report.overhead:.2f}")
    print(f"wrote        {out / 'threats.toml'}{edit}, {out / 'terrain.png'}")
    return 0


def _load_scenario(name_or_file: str, args: argparse.Namespace | None = None) -> Scenario:
    """A named scenario, a ``.toml`` file, GeoJSON zones (``--start``/``--goal`` LAT,LON) or a GeoTIFF
    DEM (with ``--altitude-m``, the flight altitude above mean sea level, and ``--start``/``--goal``)."""
    suffix = Path(name_or_file).suffix.lower()
    if suffix == ".toml":
        return Scenario.from_file(name_or_file)
    if suffix in (".geojson", ".json", ".tif", ".tiff"):
        start = _parse_latlon("start", getattr(args, "start", None))
        goal = _parse_latlon("goal", getattr(args, "goal", None))
        if suffix in (".geojson", ".json"):
            return Scenario.from_geojson(
                Path(name_or_file), start=start, goal=goal, name=Path(name_or_file).stem
            )
        altitude = getattr(args, "altitude_m", None)
        if altitude is None or start is None or goal is None:
            raise InvalidConfigError(
                f"scenario = {name_or_file!r}: a DEM needs --altitude-m (AMSL), --start and --goal (LAT,LON)"
            )
        from .terrain import scenario_from_dem

        dem = _dem_of(name_or_file)
        return scenario_from_dem(dem, altitude, start, goal, name=Path(name_or_file).stem)
    return named_scenario(name_or_file)


@functools.lru_cache(maxsize=2)
def _dem_of(name_or_file: str) -> Dem | None:
    """The DEM behind a terrain scenario, else None; read once per command (the scenario and its
    figure share it)."""
    from .terrain import jacksboro_dem, load_dem

    if name_or_file == "jacksboro":
        return jacksboro_dem()
    if Path(name_or_file).suffix.lower() in (".tif", ".tiff"):
        return load_dem(name_or_file)
    return None


def _parse_latlon(field_name: str, text: str | None) -> tuple[float, float] | None:
    if text is None:
        return None
    try:
        lat, lon = (float(v) for v in text.split(","))
    except ValueError:
        raise InvalidConfigError(f"{field_name} = {text!r}: must be LAT,LON") from None
    return lat, lon


def _finite_or_none(value: object) -> object:
    """``value`` with every non-finite float (NaN, infinities) replaced by None, recursively."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite_or_none(v) for v in value]
    return value


def strict_json(value: object, **kw: object) -> str:
    """JSON as the standard defines it: ``null`` where Python would write NaN or Infinity."""
    return json.dumps(_finite_or_none(value), allow_nan=False, **kw)  # type: ignore[arg-type]


def _vehicle(scenario: Scenario, args: argparse.Namespace) -> Scenario:
    """The scenario with the command line's turn radius, climb limit, start heading and preferred
    height, where given (a climb limit or a preferred height needs a 3-D scenario: the scenario
    says so, naming the field)."""
    changes: dict[str, float] = {}
    if args.turn_radius_km is not None:
        changes["min_turn_radius_km"] = args.turn_radius_km
    if args.max_climb_deg is not None:
        changes["max_climb_deg"] = changes["max_descent_deg"] = args.max_climb_deg
    if args.start_heading_deg is not None:
        changes["start_heading_rad"] = math.radians(args.start_heading_deg)
    if args.preferred_agl_m is not None:
        changes["preferred_agl_m"] = args.preferred_agl_m
    return scenario.replace(**changes) if changes else scenario


def _radius_text(measured: float, limit: float | None) -> str:
    shown = "straight" if not math.isfinite(measured) else f"{measured:.3f} km"
    return f"{shown} ({'no limit' if limit is None else f'limit {limit:g} km'})"


def _simulate_command(args: argparse.Namespace) -> int:
    scenario = _vehicle(_load_scenario(args.scenario), args)
    if args.no_avoidance:
        scenario = scenario.replace(simulation=dataclasses.replace(scenario.simulation, avoidance=False))
    result = simulate(scenario, PlannerConfig(), seed=args.seed, clock=args.clock)
    summary = result.summary()
    if args.out:
        from .plots import animate, plot_3d, plot_simulation, plot_tracking, save

        out = Path(args.out)
        save(plot_tracking(result), out / "fig6_tracking.png")
        save(plot_simulation(result), out / "fig7_map.png")
        save(plot_3d(result), out / "fig8_3d.png")
        animate(result, out / "flight.gif")
        np.savetxt(
            out / "uav_trajectory.csv",
            result.uav_trajectory,
            delimiter=",",
            header="t_s,x_km,y_km,altitude_m" if result.three_d else "t_s,x_km,y_km",
            comments="",
        )
        (out / "summary.json").write_text(strict_json(summary, indent=2) + "\n")
        summary["out"] = str(out)
    if args.json:
        print(strict_json(summary))
    else:
        lat = result.latency_summary()
        print(f"scenario     {scenario.name} (seed {args.seed})")
        print(
            f"re-plans     {lat['replans']} ({summary['adopted_replans']} adopted, "
            f"{summary['escapes']} escapes), cases {summary['cases']}"
        )
        print(
            f"latency      p50 {lat['p50_ms']:.2f} ms, p99 {lat['p99_ms']:.2f} ms, "
            f"max {lat['max_ms']:.2f} ms (budget {lat['budget_ms']:.1f} ms, overruns {lat['overruns']})"
        )
        for i, sep in enumerate(result.separation_per_obstacle_km):
            print(f"separation   obstacle {i}: {sep:.3f} km from its boundary")
        print(f"clearance    {result.min_static_clearance_km:.3f} km from static threats")
        reached = "reached" if result.reached_goal else "NOT reached"
        print(f"flown        {result.flown_length_km:.3f} km, goal {reached}")
        for loss in result.losses:
            what = {
                "separation": f"separation from obstacle {loss.obstacle}",
                "static": "inside a static threat",
            }
            print(
                f"LOSS         {what.get(loss.kind, 'off the map')}, {-loss.depth_km:.3f} km deep, "
                f"t = {loss.start_s:.1f}-{loss.end_s:.1f} s"
            )
        print(f"safe         {'yes' if result.safe else 'NO'}")
        print(f"turn radius  {_radius_text(result.min_turn_radius_km, scenario.min_turn_radius_km)}")
        if args.out:
            print(f"wrote        {args.out}/fig6_tracking.png, fig7_map.png, fig8_3d.png, flight.gif")
    safe = result.reached_goal and result.safe
    if scenario.min_turn_radius_km is not None:
        safe = safe and result.min_turn_radius_km >= scenario.min_turn_radius_km
    return 0 if safe else 3


def _compare_command(args: argparse.Namespace) -> int:
    from .compare import compare, plot_comparison

    scenario = _load_scenario(args.scenario)
    base = PlannerConfig.paper() if args.mode == "paper" else PlannerConfig()
    algorithms = [a.strip() for a in args.algorithms.split(",") if a.strip()]
    show = not args.json and sys.stderr.isatty()
    result = compare(
        scenario,
        algorithms,
        args.runs,
        args.ablations,
        args.jobs,
        base,
        progress=show,
        backend=args.backend,
        scheduler=args.scheduler,
    )
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        result["figures"] = plot_comparison(result, str(out))
        (out / "comparison.json").write_text(strict_json(result, indent=1, default=float) + "\n")
    if args.json:
        print(strict_json({k: v for k, v in result.items() if k != "rows"}, default=float))
        return 0
    head = f"scenario {result['scenario']}, {result['runs']} runs each"
    print(f"{head}, reference {result['reference_km']:.3f} km")
    print(f"{'algorithm':32s} {'success':>8s} {'median km':>10s} {'median gap':>11s} {'median ms':>10s}")
    for name, s in result["algorithms"].items():
        gap = s.get("median_gap", math.nan)
        print(
            f"{name:32s} {s['success_rate']:8.0%} {s.get('median_length_km', math.nan):10.3f} "
            f"{gap * 100:10.2f}% {s.get('median_ms', math.nan):10.2f}"
        )
    for t in result["tests"]:
        print(
            f"improved vs {t['b']:28s} Mann-Whitney p = {t['p_value']:.2e} (Holm {t['p_holm']:.2e}), "
            f"A12 = {t['a12']:.2f}"
        )
    return 0


def _scenarios_command(_: argparse.Namespace) -> int:
    for name in scenario_names():
        print(f"{name:14s} {scenario_description(name)}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests)."""
    parser = argparse.ArgumentParser(prog="uavpso", description="UAV path planning with an improved PSO")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plan", help="plan a path across a scenario")
    p.add_argument(
        "--scenario",
        default="paper",
        help="scenario name (see `uavpso scenarios`), a .toml file, GeoJSON zones or a GeoTIFF DEM",
    )
    p.add_argument("--start", help="LAT,LON of the start, for a GeoJSON or GeoTIFF scenario")
    p.add_argument("--goal", help="LAT,LON of the goal, for a GeoJSON or GeoTIFF scenario")
    p.add_argument("--algorithm", choices=["standard", "linear", "improved", "immune"])
    p.add_argument(
        "--mode",
        choices=["default", "paper"],
        default="default",
        help="paper: the paper's straight-line cost-to-go and random initial swarms",
    )
    p.add_argument("--seed", type=int)
    p.add_argument("--control-points", type=int)
    p.add_argument("--block-size", type=int)
    p.add_argument("--particles", type=int)
    p.add_argument("--iterations", type=int)
    p.add_argument("--deadline-ms", type=float)
    p.add_argument("--safety-margin", type=float)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", help="folder for path.csv, plan.png and summary.json")
    p.add_argument("--export", help="write the track as .csv, .geojson, .plan (QGroundControl) or .waypoints")
    p.add_argument(
        "--origin",
        help="geodetic origin of the map's (0, 0) for --export, LAT,LON,ALT_M (default: the scenario's own)",
    )
    p.add_argument(
        "--terrain-relative",
        action="store_true",
        help="3-D scenario: export waypoint altitudes above the terrain (MAV_FRAME_GLOBAL_TERRAIN_ALT), "
        "not above mean sea level",
    )
    p.add_argument(
        "--finish",
        choices=("land", "rtl"),
        default="land",
        help="how an exported mission ends: land at the goal, or the autopilot's return to launch",
    )
    p.add_argument(
        "--altitude-m",
        type=float,
        default=None,
        help="mission altitude for --export: above home on a local map (default 100), above mean sea "
        "level on a terrain-cut one (default and least: the cut altitude); for a GeoTIFF scenario, "
        "the flight altitude (AMSL) the terrain is cut at",
    )
    _vehicle_arguments(p)
    p.set_defaults(func=_plan_command)
    m = sub.add_parser("simulate", help="fly a scenario with real-time re-planning")
    m.add_argument("--scenario", default="paper-case4", help="scenario name or a .toml file")
    m.add_argument("--seed", type=int, default=0)
    m.add_argument("--no-avoidance", action="store_true", help="re-plan without the four-case strategy")
    m.add_argument("--json", action="store_true", help="print one JSON object")
    m.add_argument("--out", help="folder for the figures (Fig. 6-8), the flight GIF and summary.json")
    m.add_argument(
        "--clock",
        choices=("simulated", "wall"),
        default="simulated",
        help="bound re-plans by the evaluations their budget buys (reproducible) or by real deadlines",
    )
    _vehicle_arguments(m)
    m.set_defaults(func=_simulate_command)
    c = sub.add_parser("compare", help="Monte Carlo comparison of the algorithms, with statistics")
    c.add_argument("--scenario", default="paper", help="scenario name or a .toml file")
    c.add_argument("--runs", type=int, default=30)
    c.add_argument("--algorithms", default="standard,linear,immune,improved")
    c.add_argument("--ablations", action="store_true", help="add improved with each improvement switched off")
    c.add_argument("--mode", choices=["default", "paper"], default="default")
    c.add_argument("--jobs", type=int, default=1, help="worker processes (or local Dask workers)")
    c.add_argument("--backend", choices=["process", "dask"], default="process")
    c.add_argument("--scheduler", help="Dask scheduler address (default: a local cluster of --jobs workers)")
    c.add_argument("--json", action="store_true", help="print one JSON object")
    c.add_argument("--out", help="folder for comparison.json, boxplots.png and convergence.png")
    c.set_defaults(func=_compare_command)
    t = sub.add_parser("terrain", help="turn a DEM into elliptical threats")
    t.add_argument(
        "--dem",
        required=True,
        help="a GeoTIFF, or an .npz with elevation and cell_size_km (or a geographic grid)",
    )
    t.add_argument(
        "--altitude", type=float, required=True, help="flight altitude, in the DEM's units (m AMSL)"
    )
    t.add_argument("--start", help="LAT,LON: write a complete scenario from this start (georeferenced DEMs)")
    t.add_argument("--goal", help="LAT,LON of the goal, with --start")
    t.add_argument("--clearance", type=float, default=0.0, help="vertical clearance above the terrain")
    t.add_argument("--out", help="folder for threats.toml and terrain.png (default: terrain/)")
    t.set_defaults(func=_terrain_command)
    f = sub.add_parser("fly", help="plan, then fly the track through JSBSim (needs uavpso_rs[flight])")
    f.add_argument("--scenario", default="paper", help="scenario name or a .toml file")
    f.add_argument("--seed", type=int)
    f.add_argument("--safety-margin", type=float)
    f.add_argument(
        "--aircraft", default="c172x", help="a JSBSim aircraft (default c172x, with its autopilot)"
    )
    f.add_argument("--speed-kts", type=float, default=100.0, help="flown true airspeed (the track is scaled)")
    f.add_argument("--json", action="store_true", help="print one JSON object")
    f.add_argument("--out", help="folder for flight.png, flown.csv and summary.json")
    _vehicle_arguments(f)
    f.set_defaults(func=_fly_command)
    e = sub.add_parser(
        "encounters", help="risk ratios over encounters sampled from an MIT LL encounter model"
    )
    e.add_argument("--model", default="fwse", help="a model file, or a vendored model: fwse, 1200code")
    e.add_argument(
        "--count", type=int, default=1000, help="encounters to fly (each with and without avoidance)"
    )
    e.add_argument("--seed", type=int, default=0)
    e.add_argument("--backend", choices=("local", "dask", "ray"), default="local")
    e.add_argument("--workers", type=int, help="worker processes (local default 1, dask and ray 2)")
    e.add_argument("--scheduler", help="a running Dask scheduler's address (--backend dask)")
    e.add_argument("--address", help="a running Ray cluster's address (--backend ray)")
    e.add_argument("--out", help="folder for summary.json, results.npy, encounters.png and the worst")
    e.add_argument("--worst", type=int, default=5, help="how many worst encounters to write (with --out)")
    e.add_argument("--json", action="store_true", help="print the summary as JSON")
    e.add_argument("--quiet", action="store_true", help="no progress line")
    e.add_argument(
        "--zone",
        action="append",
        default=[],
        metavar="X,Y,R",
        help="a circular no-fly zone (km, the UAV starting at 0,0 heading east); repeatable",
    )
    e.set_defaults(func=_encounters_command)
    s = sub.add_parser("scenarios", help="list the shipped scenarios")
    s.set_defaults(func=_scenarios_command)
    return parser


def _fly_command(args: argparse.Namespace) -> int:
    from .flight import fly

    scenario = _vehicle(_load_scenario(args.scenario, args), args)
    config = PlannerConfig(
        **{k: v for k, v in {"seed": args.seed, "safety_margin": args.safety_margin}.items() if v is not None}
    )
    result = plan(scenario, config)
    profile = result.altitude_m if scenario.is_3d else None
    check = fly(
        result.path, scenario, aircraft=args.aircraft, speed_kts=args.speed_kts, altitude_profile_m=profile
    )
    summary = {"scenario": scenario.name, "plan": result.summary(), "flight": check.summary()}
    if args.out:
        from .plots import plot_flight, save

        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        save(plot_flight(scenario, check), out / "flight.png")
        rows, header = check.flown_km, "t_s,x_km,y_km"
        if check.flown_altitude_m is not None:
            rows, header = np.column_stack([rows, check.flown_altitude_m]), header + ",altitude_m"
        np.savetxt(out / "flown.csv", rows, delimiter=",", header=header, comments="")
        (out / "summary.json").write_text(strict_json(summary, indent=2) + "\n")
    s = check.summary()
    if args.json:
        print(strict_json(summary))
    else:
        print(f"scenario     {scenario.name} (plan {result.length_km:.3f} km, feasible {result.feasible})")
        print(f"flown        {s['note']}")
        print(
            f"cross-track  max {s['max_cross_track_m']:.2f} m, rms {s['rms_cross_track_m']:.2f} m "
            f"(planned frame: max {s['max_cross_track_planned_m']:.1f} m)"
        )
        print(f"bank         max {s['max_bank_deg']:.1f} deg")
        print(f"clearance    {s['min_flown_clearance_km']:.3f} km flown from the threats")
        if check.vertical_error_m is not None:
            print(
                f"vertical     max {s['max_vertical_error_m']:.1f} m, rms {s['rms_vertical_error_m']:.1f} m "
                "off the profile (flown frame)"
            )
        if check.above_ground is not None:
            verdict = ("" if check.above_ground else "NOT ") + "above the ground throughout"
            print(f"ground       {s['min_terrain_clearance_m']:.1f} m least height above it ({verdict})")
        if args.out:
            print(f"wrote        {Path(args.out) / 'flight.png'}, flown.csv, summary.json")
    ground_ok = check.above_ground is not False
    return 0 if check.reached_goal and check.min_clearance_km >= 0 and ground_ok else 3


def encounter_zones(values: list[str]) -> tuple[CircleThreat, ...]:
    """``--zone X,Y,R`` values as circular static threats in the ownship's frame."""
    zones = []
    for k, value in enumerate(values):
        parts = value.split(",")
        try:
            x, y, r = (float(p) for p in parts)
        except ValueError:
            raise InvalidConfigError(f"--zone[{k}] = {value!r}: must be X,Y,R (three numbers, km)") from None
        zones.append(CircleThreat(x, y, r))
    return tuple(zones)


def _encounters_command(args: argparse.Namespace) -> int:
    from .encounters import EncounterSetup, run

    address = args.scheduler if args.backend == "dask" else args.address
    if args.scheduler and args.backend != "dask":
        raise InvalidConfigError("--scheduler: a Dask scheduler's address (with --backend dask)")
    study = run(
        args.model,
        args.count,
        seed=args.seed,
        backend=args.backend,
        workers=args.workers,
        address=address,
        show_progress=not args.quiet,
        setup=EncounterSetup(threats=encounter_zones(args.zone)),
    )
    summary = study.summary()
    if args.out:
        from .plots import save

        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        np.save(out / "results.npy", study.results)
        save(study.plot(), out / "encounters.png")
        worst = [str(p) for p in study.write_worst(out / "worst", args.worst)]
        summary["worst"] = worst
        (out / "summary.json").write_text(strict_json(summary, indent=2) + "\n")
    if args.json:
        print(strict_json(summary, indent=2))
        return 0
    print(study.table())
    rate_s = summary["encounters_per_s_per_core"]
    print(
        f"{len(study.results)} encounters in {study.elapsed_s:.1f} s on {study.workers} worker(s) "
        f"({args.backend}): {rate_s:.2f} encounters/s per core"
    )
    if args.out:
        print(
            f"wrote {out / 'summary.json'}, results.npy, encounters.png and {len(worst)} worst "
            f"encounters in {out / 'worst'} (replay: uavpso simulate FILE --seed SEED)"
        )
    return 0


def _vehicle_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--turn-radius-km",
        type=float,
        help="the vehicle's tightest turn (km): every track turns no tighter (100 m/s at 30 deg: 1.77)",
    )
    p.add_argument(
        "--max-climb-deg",
        type=float,
        help="the vehicle's steepest climb and descent (3-D scenarios; a c172 at 100 kt: about 3.5)",
    )
    p.add_argument(
        "--start-heading-deg", type=float, help="heading at the start, degrees counter-clockwise from east"
    )
    p.add_argument(
        "--preferred-agl-m",
        type=float,
        help="a height above the ground to hold where the band leaves room (3-D scenarios; default: "
        "the band's floor)",
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``uavpso``; returns the exit status (3 when no feasible path was found)."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except UavPsoError as exc:
        print(f"uavpso: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
