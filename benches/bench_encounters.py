"""Stress test of the real-time loop: does it keep separation wherever an escape exists, and never
enter a static threat?

    .venv/bin/python benches/bench_encounters.py [--runs 20] [--seeds 3] [--jobs 2] [--families a,b]
        [--clock simulated|wall] [--verbose]
    .venv/bin/python benches/bench_encounters.py --altitudes [--runs 10]   # real flights in 3-D

The real flights keep their ADS-B altitudes (a cylinder 1,000 ft tall each way); the stress flights
are 2-D (no flight altitude), so they ignore them, and ``--altitudes`` counts how many of the real
encounters are conflicts in 3-D for a UAV at 120, 1,500, 3,000 and 6,000 m.

Families without static threats (UAV at 0.1 km/s, obstacles of radius 1-3 km, a map large enough to
escape in):

- ``real``: six real ADS-B flights (``benches/real_tracks.py``, needs ``pip install traffic
  'pandas<3'``), ``--runs`` encounters each: a straight route crossing a turning stretch (> 1 deg/s)
  of the track, the UAV reaching the crossing when the aircraft does;
- ``cross10``, ``cross30``: 10 or 30 straight crossings of the route at random angles, speeds of
  0.05-0.2 km/s, timed to within 30 s of the UAV;
- ``headon_fast``: a head-on obstacle at 0.5 km/s (closing at 0.6 km/s), seen at the sensor's range;
- ``popup_headon10``, ``popup_headon15``, ``popup_headon2``: a head-on obstacle that becomes visible
  at 10 km (closing at 0.2 km/s), at 15 km 43 s before impact (closing at 0.35 km/s), or 11 s from
  impact (2.2 km: unavoidable);
- ``popup_cross6``: a crossing obstacle that becomes visible at 6 km;
- ``turn_after``: an obstacle on a course that misses, visible from 60 s before it turns onto a
  collision course;
- ``orbit``, ``racetrack``: obstacles circling or flying racetracks across the route;
- ``pursuer``: a 0.3 km/s pursuer homing on the UAV's nominal position (three times faster than the
  UAV; it does not see the UAV's escapes, so whether a loss is avoidable is decided per run).

Families with static threats (escapes must keep clear of them):

- ``paper_cross10``, ``paper_cross30``: the paper's map and route, 10 or 30 obstacles crossing the
  planned route at random headings (0.03-0.3 km/s, radius 1-3 km), timed to within 30 s of the UAV;
- ``paper_real``: the real ADS-B flights' turning stretches meeting the UAV in the 6 km gap between
  two 8 km threats that its route (20, 50) -> (80, 50) flies through (a 100 km map);
- ``terrain_cross10``: the ``jacksboro`` DEM cut at 800 m (its elliptical ridges, UAV at 0.05 km/s),
  10 obstacles (0.03-0.15 km/s, radius 0.5-1.5 km) crossing the planned route.

Every scenario is flown with ``--seeds`` seeds of the loop (sensor noise, plans). A loss is a true
separation below zero (exact, ``SimulationResult.losses``); a static entry is any flown point inside
a static threat or off the map (``SimulationResult.deepest_static_entry_km``). Each loss of
separation is classified by an independent escape search with the obstacle's *true* future motion
(``best_escape``): from the UAV's position and heading at the first re-plan for that obstacle (its
first measurement if none), a turn on the loop's escape radius to each of 72 headings, held at the
UAV's speed for 600 s, clear of the static threats, inside the map and clear of every other
obstacle's true motion (an escape through a threat or into another obstacle is no escape), its
separation exact; if none keeps the separation positive the loss was unavoidable, otherwise it is
the loop's fault. Latency: wall-clock re-plan time against the budget (5% of T = 50 ms).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

import uavpso_rs as up
from uavpso_rs.avoidance import segment_approaches

sys.path.insert(0, str(Path(__file__).parent))

SPEED = 0.1
#: The real flights' cylinders are 1,000 ft tall each way: the vertical separation of IFR traffic.
WELL_CLEAR_V_M = 304.8
#: The UAV altitudes (m) the real encounters are checked for conflicts in 3-D at (--altitudes).
UAV_ALTITUDES_M = (120.0, 1500.0, 3000.0, 6000.0)
BOUNDS = (-60.0, 160.0, -60.0, 160.0)
START, GOAL = (0.0, 50.0), (100.0, 50.0)

FAMILIES = (
    "real",
    "cross10",
    "cross30",
    "headon_fast",
    "popup_headon10",
    "popup_headon15",
    "popup_headon2",
    "popup_cross6",
    "turn_after",
    "orbit",
    "racetrack",
    "pursuer",
    "paper_cross10",
    "paper_cross30",
    "paper_real",
    "terrain_cross10",
)


def _line(start: np.ndarray, velocity: np.ndarray, radius: float, **kw: object) -> up.MovingObstacle:
    return up.MovingObstacle([start, start + velocity * 4000.0], radius, t0=0.0, dt=4000.0, **kw)


def _sampled(points: np.ndarray, radius: float, **kw: object) -> up.MovingObstacle:
    return up.MovingObstacle(points, radius, t0=0.0, dt=1.0, **kw)


def _scenario(
    name: str,
    moving: list,
    start: tuple[float, float] = START,
    goal: tuple[float, float] = GOAL,
    bounds: tuple[float, float, float, float] = BOUNDS,
) -> up.Scenario:
    return up.Scenario(start, goal, (), bounds, SPEED, moving, name=name)


def crossings(rng: np.random.Generator, count: int) -> up.Scenario:
    moving = []
    for _ in range(count):
        xc = rng.uniform(20.0, 90.0)
        angle = math.radians(rng.uniform(30.0, 150.0)) * rng.choice([-1.0, 1.0])
        speed = rng.uniform(0.05, 0.2)
        v = speed * np.array([math.cos(angle), math.sin(angle)])
        t_cross = xc / SPEED + rng.uniform(-30.0, 30.0)
        moving.append(_line(np.array([xc, 50.0]) - v * t_cross, v, rng.uniform(1.0, 3.0)))
    return _scenario(f"cross{count}", moving)


def popup_headon(rng: np.random.Generator, visible_km: float, speed: float = 0.1) -> up.Scenario:
    # Closing at SPEED + speed, meeting at x = 50 at t = 500 s.
    offset = rng.uniform(-0.5, 0.5)
    radius = rng.uniform(1.0, 3.0)
    start = np.array([50.0 + speed * 500.0, 50.0 + offset])
    t_visible = 500.0 - visible_km / (SPEED + speed)
    ob = _line(start, np.array([-speed, 0.0]), radius, detectable_from_s=t_visible)
    return _scenario(f"popup_headon{visible_km:g}", [ob])


def headon_fast(rng: np.random.Generator) -> up.Scenario:
    # 0.5 km/s head-on, closing at 0.6 km/s, meeting at x = 50 at t = 500 s; seen at the sensor's range.
    offset = rng.uniform(-0.5, 0.5)
    start = np.array([50.0 + 0.5 * 500.0, 50.0 + offset])
    ob = _line(start, np.array([-0.5, 0.0]), rng.uniform(1.0, 3.0))
    return _scenario("headon_fast", [ob], bounds=(-60.0, 320.0, -60.0, 160.0))


def _route_crossings(
    rng: np.random.Generator,
    base: up.Scenario,
    count: int,
    speeds: tuple[float, float],
    radii: tuple[float, float],
) -> list[up.MovingObstacle]:
    """``count`` straight obstacles at random headings, each crossing the base scenario's planned
    route at a random point within 30 s of the UAV's passing."""
    from uavpso_rs.polyline import arc_lengths

    path = up.plan(base, up.PlannerConfig(seed=0, safety_margin=base.simulation.safety_margin_km)).path
    arc = arc_lengths(path)
    moving = []
    for _ in range(count):
        s = rng.uniform(0.15, 0.85) * arc[-1]
        p = np.array([np.interp(s, arc, path[:, 0]), np.interp(s, arc, path[:, 1])])
        heading = rng.uniform(0.0, 2.0 * math.pi)
        v = rng.uniform(*speeds) * np.array([math.cos(heading), math.sin(heading)])
        t_cross = s / base.uav_speed + rng.uniform(-30.0, 30.0)
        moving.append(_line(p - v * t_cross, v, rng.uniform(*radii)))
    return moving


def paper_crossings(rng: np.random.Generator, count: int) -> up.Scenario:
    base = up.Scenario.paper()
    moving = _route_crossings(rng, base, count, (0.03, 0.3), (1.0, 3.0))
    return base.replace(moving=moving, name=f"paper_cross{count}")


def terrain_crossings(rng: np.random.Generator, count: int) -> up.Scenario:
    base = up.named_scenario("jacksboro")
    moving = _route_crossings(rng, base, count, (0.03, 0.15), (0.5, 1.5))
    return base.replace(moving=moving, name=f"terrain_cross{count}")


#: ``paper_real``: two threats on the paper map's axis leaving a 6 km gap the route flies through.
GAP_THREATS = (up.CircleThreat(50.0, 64.0, 8.0), up.CircleThreat(50.0, 36.0, 8.0))


def popup_cross(rng: np.random.Generator, visible_km: float) -> up.Scenario:
    speed = rng.uniform(0.05, 0.15)
    side = rng.choice([-1.0, 1.0])
    t_meet = 500.0
    v = np.array([0.0, -side * speed])
    start = np.array([50.0, 50.0]) - v * t_meet
    # Visible when the range first drops to visible_km (UAV at (0.1 t, 50)).
    ts = np.arange(0.0, t_meet, 0.1)
    rel = np.column_stack([start[0] - 0.1 * ts, start[1] + v[1] * ts - 50.0])
    t_visible = float(ts[np.argmax(np.hypot(*rel.T) <= visible_km)])
    return _scenario(
        f"popup_cross{visible_km:g}", [_line(start, v, rng.uniform(1.0, 3.0), detectable_from_s=t_visible)]
    )


def turn_after(rng: np.random.Generator) -> up.Scenario:
    # Built backwards from the meeting point: final leg onto the UAV at (60, 50) at t = 600 s, the
    # turn before it, and a first leg that misses the route.
    speed = rng.uniform(0.08, 0.15)
    side = rng.choice([-1.0, 1.0])
    h1 = -side * math.pi / 2.0 + math.radians(rng.uniform(-20.0, 20.0))  # final heading, toward the route
    turn = math.radians(rng.uniform(60.0, 120.0)) * side  # heading change of the turn
    rate = math.radians(3.0)
    t_meet, leg = 600.0, 100.0
    turn_s = abs(turn) / rate
    t_turn = t_meet - leg - turn_s
    points = {int(t_meet): np.array([60.0, 50.0])}
    p, h = np.array([60.0, 50.0]), h1
    for t in range(int(t_meet) - 1, -1, -1):
        if t >= t_turn + turn_s:
            pass
        elif t >= t_turn:
            h -= math.copysign(rate, turn)
        p = p - speed * np.array([math.cos(h), math.sin(h)])
        points[t] = p
    rows = np.array([points[t] for t in range(int(t_meet) + 1)])
    v = rows[-1] - rows[-2]
    rows = np.vstack([rows, rows[-1] + np.outer(np.arange(1, 400), v)])
    return _scenario("turn_after", [_sampled(rows, rng.uniform(1.0, 3.0), detectable_from_s=t_turn - 60.0)])


def orbit(rng: np.random.Generator) -> up.Scenario:
    r_orbit = rng.uniform(3.0, 8.0)
    speed = rng.uniform(0.08, 0.2)
    centre = np.array([rng.uniform(35.0, 70.0), 50.0 + rng.uniform(-0.8, 0.8) * r_orbit])
    w = speed / r_orbit * rng.choice([-1.0, 1.0])
    t = np.arange(0.0, 3000.0)
    a = rng.uniform(0, 2 * math.pi) + w * t
    rows = centre + r_orbit * np.column_stack([np.cos(a), np.sin(a)])
    return _scenario("orbit", [_sampled(rows, rng.uniform(1.0, 3.0))])


def racetrack(rng: np.random.Generator) -> up.Scenario:
    r_turn = rng.uniform(3.0, 6.0)
    length = rng.uniform(10.0, 30.0)
    speed = rng.uniform(0.1, 0.2)
    angle = rng.uniform(0, math.pi)
    centre = np.array([rng.uniform(35.0, 70.0), 50.0])
    # Arc-length parametrisation of a stadium: two legs and two semicircles.
    perimeter = 2 * length + 2 * math.pi * r_turn
    s = (rng.uniform(0, perimeter) + speed * np.arange(0.0, 3000.0)) % perimeter
    pts = np.empty((len(s), 2))
    for k, sk in enumerate(s):
        if sk < length:
            pts[k] = (-length / 2 + sk, -r_turn)
        elif sk < length + math.pi * r_turn:
            a = -math.pi / 2 + (sk - length) / r_turn
            pts[k] = (length / 2 + r_turn * math.cos(a), r_turn * math.sin(a))
        elif sk < 2 * length + math.pi * r_turn:
            pts[k] = (length / 2 - (sk - length - math.pi * r_turn), r_turn)
        else:
            a = math.pi / 2 + (sk - 2 * length - math.pi * r_turn) / r_turn
            pts[k] = (-length / 2 + r_turn * math.cos(a), r_turn * math.sin(a))
    c, si = math.cos(angle), math.sin(angle)
    rows = centre + pts @ np.array([[c, si], [-si, c]])
    return _scenario("racetrack", [_sampled(rows, rng.uniform(1.0, 3.0))])


def pursuer(rng: np.random.Generator) -> up.Scenario:
    side = rng.choice([-1.0, 1.0])
    p = np.array([rng.uniform(30.0, 60.0), 50.0 + side * 30.0])
    rows = [p]
    for t in range(1, 1500):
        target = np.array([min(SPEED * t, 100.0), 50.0])
        d = target - p
        n = float(np.hypot(*d))
        p = p + (d / n * min(0.3, n) if n > 0 else 0.0)
        rows.append(p)
    return _scenario("pursuer", [_sampled(np.array(rows), rng.uniform(1.0, 3.0))])


def paper_real_encounter(rng: np.random.Generator, index: int) -> up.Scenario:
    """A real flight's turning stretch meeting the UAV in the gap between :data:`GAP_THREATS` that
    the route (20, 50) -> (80, 50) flies through, 300 s after the start."""
    from real_tracks import FLIGHTS, load

    track = load(FLIGHTS[index % len(FLIGHTS)])
    rates = track.turn_rates_deg_s()
    speeds = np.concatenate([[0.0], track.speeds()])
    start, goal = np.array([20.0, 50.0]), np.array([80.0, 50.0])
    lead = 300  # s from the UAV's start to the gap
    ok = np.flatnonzero((rates > 1.0) & (speeds > 0.03))
    ok = ok[(ok > 0) & (ok < len(track.positions) - 60)]
    k = int(rng.choice(ok))
    meet = np.array([50.0, 50.0])
    first = max(0, k - lead)
    last = min(len(track.positions), k + 3 * lead)
    rows = track.positions[first:last] - track.positions[k] + meet
    t0 = float(first - (k - lead))
    ob = up.MovingObstacle(
        rows,
        rng.uniform(1.0, 3.0),
        t0=t0,
        dt=1.0,
        altitudes_m=track.altitudes_m[first:last],
        half_height_m=WELL_CLEAR_V_M,
    )
    sc = up.Scenario(
        tuple(start),
        tuple(goal),
        GAP_THREATS,
        (0.0, 100.0, 0.0, 100.0),
        SPEED,
        [ob],
        name=f"paper_real:{track.name}",
    )
    return sc


def real_encounter(rng: np.random.Generator, index: int) -> up.Scenario:
    from real_tracks import FLIGHTS, load

    track = load(FLIGHTS[index % len(FLIGHTS)])
    rates = track.turn_rates_deg_s()
    speeds = np.concatenate([[0.0], track.speeds()])
    lead = 300  # s from the UAV's start to the crossing
    ok = np.flatnonzero((rates > 1.0) & (speeds > 0.03))
    ok = ok[(ok > 0) & (ok < len(track.positions) - 60)]
    k = int(rng.choice(ok))
    meet = track.positions[k]
    theta = rng.uniform(0, 2 * math.pi)
    u = np.array([math.cos(theta), math.sin(theta)])
    start, goal = meet - u * SPEED * lead, meet + u * SPEED * lead
    first = max(0, k - lead)
    last = min(len(track.positions), k + 2 * lead)
    rows = track.positions[first:last]
    t0 = float(first - (k - lead))  # the aircraft's first row's time on the UAV's clock
    ob = up.MovingObstacle(
        rows - meet,
        rng.uniform(1.0, 3.0),
        t0=t0,
        dt=1.0,
        altitudes_m=track.altitudes_m[first:last],
        half_height_m=WELL_CLEAR_V_M,
    )
    bounds = (-80.0, 80.0, -80.0, 80.0)
    return _scenario(f"real:{track.name}", [ob], tuple(start - meet), tuple(goal - meet), bounds)


def make(family: str, run: int) -> up.Scenario:
    rng = np.random.default_rng(1000 * FAMILIES.index(family) + run)
    match family:
        case "real":
            return real_encounter(rng, run)
        case "cross10":
            return crossings(rng, 10)
        case "cross30":
            return crossings(rng, 30)
        case "headon_fast":
            return headon_fast(rng)
        case "popup_headon10":
            return popup_headon(rng, 10.0)
        case "popup_headon15":
            return popup_headon(rng, 15.0, speed=0.25)
        case "popup_headon2":
            return popup_headon(rng, 2.2)
        case "popup_cross6":
            return popup_cross(rng, 6.0)
        case "turn_after":
            return turn_after(rng)
        case "orbit":
            return orbit(rng)
        case "racetrack":
            return racetrack(rng)
        case "pursuer":
            return pursuer(rng)
        case "paper_cross10":
            return paper_crossings(rng, 10)
        case "paper_cross30":
            return paper_crossings(rng, 30)
        case "paper_real":
            return paper_real_encounter(rng, run)
        case "terrain_cross10":
            return terrain_crossings(rng, 10)
    raise ValueError(family)


def best_escape(
    sc: up.Scenario, obstacle: int, t_ref: float, position: np.ndarray, heading: np.ndarray
) -> float:
    """Independent check: the largest true separation from the obstacle over 600 s that any escape
    from ``position`` at ``t_ref`` keeps while staying clear of the static threats and inside the map
    and keeping positive separation from every other obstacle's true motion too (-inf when none
    does: in a crowd, an escape into another obstacle is no escape). An escape turns from
    ``heading`` on the loop's escape radius (``escape_turn_radius_km``, or the vehicle's when
    larger) to one of 72 headings and holds it. The motions are sampled every 0.25 s and taken as
    linear in between, exactly: the UAV's chord departs from its arc by (v dt)^2 / (8 R), under
    0.1 mm."""
    ob = sc.moving[obstacle]
    radius_turn = max(sc.simulation.escape_turn_radius_km, sc.min_turn_radius_km or 0.0)
    world = sc.world.with_moving([])
    xmin, xmax, ymin, ymax = sc.bounds
    dt = 0.25
    t = t_ref + np.arange(0.0, 600.0 + dt, dt)
    o = ob.positions_at(t)
    others = [(m.positions_at(t), m.radius) for k, m in enumerate(sc.moving) if k != obstacle]
    h0 = math.atan2(heading[1], heading[0])
    rate = sc.uav_speed / radius_turn  # rad/s on the turn circle
    best = -math.inf
    for deg in range(-180, 180, 5):
        target = math.radians(deg)
        # Heading over time: turn at the full rate toward the target change, then hold; positions by
        # integrating the exact arc (the chord of each step is at the step's mean heading).
        change = np.clip(rate * (t - t_ref), 0.0, abs(target)) * np.sign(target)
        h = h0 + change
        mid = 0.5 * (h[1:] + h[:-1])
        sweep = np.diff(h)
        chord = np.where(sweep != 0.0, 2.0 * radius_turn * np.abs(np.sin(0.5 * sweep)), sc.uav_speed * dt)
        steps = chord[:, None] * np.column_stack([np.cos(mid), np.sin(mid)])
        uav = position + np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])
        inside = (uav[:, 0] >= xmin) & (uav[:, 0] <= xmax) & (uav[:, 1] >= ymin) & (uav[:, 1] <= ymax)
        if not inside.all():
            continue
        if sc.threats and float(world.path_clearance(np.ascontiguousarray(uav), 0.0, 1.0)) < 0.0:
            continue
        if any(float(segment_approaches(t, uav, q)[1].min()) - r <= 0.0 for q, r in others):
            continue
        _, d = segment_approaches(t, uav, o)
        best = max(best, float(d.min()) - ob.radius)
    return best


def _flown_at(uav: np.ndarray, t: float) -> np.ndarray:
    return np.array([np.interp(t, uav[:, 0], uav[:, 1]), np.interp(t, uav[:, 0], uav[:, 2])])


def run_one(args: tuple[str, int, int, str]) -> dict:
    family, run, seed, clock = args
    sc = make(family, run)
    began = time.perf_counter()
    r = up.simulate(sc, seed=1000 * seed + run, clock=clock)
    wall = time.perf_counter() - began
    losses, fault, faults = 0, 0, []
    for j, sep in enumerate(r.separation_per_obstacle_km):
        if sep >= 0.0:
            continue
        losses += 1
        times = [p.time_s for p in r.replans if any(r.track_sources.get(tr) == j for tr in p.tracks)]
        if times:
            t_ref = times[0]
        elif len(r.tracking[j]):
            t_ref = float(r.tracking[j][0, 0])
        else:
            continue  # never seen: nothing the loop could do
        pos, before = (_flown_at(r.uav_trajectory, tk) for tk in (t_ref, t_ref - 1.0))
        heading = pos - before
        if not np.any(heading):
            heading = np.array(sc.goal) - pos
        possible = best_escape(sc, j, t_ref, pos, heading)
        if possible > 0.0:
            fault += 1
            faults.append((j, t_ref, round(sep, 3), round(possible, 3)))
    return {
        "family": family,
        "run": run,
        "seed": seed,
        "name": sc.name,
        "obstacles": len(sc.moving),
        "losses": losses,
        "fault": fault,
        "faults": faults,
        "worst": min(r.separation_per_obstacle_km),
        "static_entry": r.deepest_static_entry_km,
        "min_static": r.min_static_clearance_km,
        "reached": r.reached_goal,
        "latency": [p.latency_ms for p in r.replans],
        "budget": r.replans[0].budget_ms if r.replans else 50.0,
        "escapes": sum(p.flown == "escape" for p in r.replans),
        "wall_s": wall,
        "trajectory_digest": hash(r.uav_trajectory.tobytes()),
    }


def conflicts_in_3d(runs: int) -> None:
    """How many of the real-flight encounters (``real``, ``paper_real``) are conflicts in 3-D: the
    UAV flying its straight route (0.1 km/s, the gap's axis for ``paper_real``) level at each of
    :data:`UAV_ALTITUDES_M` and the aircraft's real track, altitude included; a conflict is the UAV
    inside the aircraft's disc and within its half-height at once, on a 1 s grid of both motions
    (linear between samples: the exact test on each second)."""
    from uavpso_rs.flown import cylinder_clearances

    print(
        "| family | encounters | 2-D conflicts | "
        + " | ".join(f"3-D at {a:.0f} m" for a in UAV_ALTITUDES_M)
        + " |"
    )
    print("|---|---:|---:|" + "---:|" * len(UAV_ALTITUDES_M))
    for family in ("real", "paper_real"):
        counts = np.zeros(len(UAV_ALTITUDES_M), dtype=int)
        flat = 0
        n = runs * 6
        for run in range(n):
            sc = make(family, run)
            (ob,) = sc.moving
            start, goal = np.array(sc.start), np.array(sc.goal)
            duration = float(np.linalg.norm(goal - start)) / sc.uav_speed
            t = np.arange(0.0, duration + 1.0)
            u = (goal - start) / np.linalg.norm(goal - start)
            uav_xy = start + np.outer(np.minimum(t, duration) * sc.uav_speed, u)
            them = np.column_stack([t, ob.positions_at(t), ob.altitudes_at(t)])
            flat += bool(np.any(cylinder_clearances(np.column_stack([t, uav_xy]), them, ob.radius, None) < 0))
            for j, a in enumerate(UAV_ALTITUDES_M):
                uav = np.column_stack([t, uav_xy, np.full(len(t), a)])
                counts[j] += bool(np.any(cylinder_clearances(uav, them, ob.radius, ob.half_height_m) < 0))
        print(f"| {family} | {n} | {flat} | " + " | ".join(str(c) for c in counts) + " |")


def main() -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--seeds", type=int, default=3, help="loop seeds per scenario")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--families", default=",".join(FAMILIES))
    parser.add_argument("--clock", default="simulated", choices=("simulated", "wall"))
    parser.add_argument("--verbose", action="store_true")
    parser.add_argument(
        "--altitudes", action="store_true", help="count the real encounters' conflicts in 3-D, then stop"
    )
    args = parser.parse_args()
    if args.altitudes:
        conflicts_in_3d(args.runs)
        return
    families = args.families.split(",")
    tasks = []
    for f in families:
        if f in ("real", "paper_real"):
            runs = args.runs * 6
        elif f.startswith(("cross", "orbit", "race", "paper_cross", "terrain")):
            runs = args.runs
        else:
            runs = 5
        tasks += [(f, k, seed, args.clock) for k in range(runs) for seed in range(args.seeds)]
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(run_one, tasks, chunksize=1))
    print(f"clock: {args.clock}, {args.seeds} loop seeds per scenario\n")
    print(
        "| family | flights | obstacles | losses | loop's fault | unavoidable | worst separation km "
        "| deepest static entry m | least static clearance km | reached goal "
        "| escapes flown | re-plans | p50 ms | p99 ms | max ms | over budget |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for f in families:
        rs = [r for r in rows if r["family"] == f]
        lat = np.concatenate([r["latency"] for r in rs]) if any(r["latency"] for r in rs) else np.array([0.0])
        budget = rs[0]["budget"]
        losses = sum(r["losses"] for r in rs)
        fault = sum(r["fault"] for r in rs)
        print(
            f"| {f} | {len(rs)} | {sum(r['obstacles'] for r in rs)} | {losses} | {fault} | {losses - fault} "
            f"| {min(r['worst'] for r in rs):.2f} | {1000 * max(r['static_entry'] for r in rs):.0f} "
            f"| {min(r['min_static'] for r in rs):.2f} | {sum(r['reached'] for r in rs)}/{len(rs)} "
            f"| {sum(r['escapes'] for r in rs)} | {len(lat)} | {np.percentile(lat, 50):.1f} "
            f"| {np.percentile(lat, 99):.1f} | {lat.max():.1f} | {int(np.sum(lat > budget))} |"
        )
        if args.verbose:
            for r in rs:
                if r["losses"] or r["static_entry"] > 0:
                    print(
                        f"    {r['name']} run {r['run']} seed {r['seed']}: {r['losses']} lost "
                        f"({r['fault']} avoidable: {r['faults']}), worst {r['worst']:.2f}, "
                        f"static entry {1000 * r['static_entry']:.0f} m"
                    )


if __name__ == "__main__":
    main()
