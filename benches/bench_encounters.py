"""Stress test of the real-time loop: does it keep separation wherever an escape exists?

    .venv/bin/python benches/bench_encounters.py [--runs 20] [--jobs 2] [--families a,b]
        [--clock simulated|wall] [--verbose]

Families (each run seeded; UAV at 0.1 km/s, obstacles of radius 1-3 km, no static threats, a map
large enough to escape in):

- ``real``: six real ADS-B flights (``benches/real_tracks.py``, needs ``pip install traffic
  'pandas<3'``), ``--runs`` encounters each: a straight route crossing a turning stretch (> 1 deg/s)
  of the track, the UAV reaching the crossing when the aircraft does;
- ``cross10``, ``cross30``: 10 or 30 straight crossings of the route at random angles, speeds of
  0.05-0.2 km/s, timed to within 30 s of the UAV;
- ``popup_headon10``, ``popup_headon2``: a head-on obstacle that becomes visible at 10 km, or 11 s
  from impact (2.2 km: unavoidable);
- ``popup_cross6``: a crossing obstacle that becomes visible at 6 km;
- ``turn_after``: an obstacle on a course that misses, visible from 60 s before it turns onto a
  collision course;
- ``orbit``, ``racetrack``: obstacles circling or flying racetracks across the route;
- ``pursuer``: a 0.3 km/s pursuer homing on the UAV's nominal position (three times faster than the
  UAV; it does not see the UAV's escapes, so whether a loss is avoidable is decided per run).

A loss is a true separation below zero (exact, ``SimulationResult.separation_per_obstacle_km``).
Each loss is classified by an independent escape search with the obstacle's *true* future motion:
from the UAV's position and heading at the first re-plan for that obstacle (its first measurement if
none), a turn on the vehicle's turn radius to each of 72 headings, held at the UAV's speed for 600 s;
if none keeps the separation positive the loss was unavoidable, otherwise it is the loop's fault.
Latency: wall-clock re-plan time against the budget (5% of T = 50 ms).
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

sys.path.insert(0, str(Path(__file__).parent))

SPEED = 0.1
BOUNDS = (-60.0, 160.0, -60.0, 160.0)
START, GOAL = (0.0, 50.0), (100.0, 50.0)

FAMILIES = (
    "real",
    "cross10",
    "cross30",
    "popup_headon10",
    "popup_headon2",
    "popup_cross6",
    "turn_after",
    "orbit",
    "racetrack",
    "pursuer",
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


def popup_headon(rng: np.random.Generator, visible_km: float) -> up.Scenario:
    # Closing at 0.2 km/s, meeting at x = 50 at t = 500 s.
    offset = rng.uniform(-0.5, 0.5)
    radius = rng.uniform(1.0, 3.0)
    start = np.array([100.0, 50.0 + offset])
    t_visible = 500.0 - visible_km / 0.2
    ob = _line(start, np.array([-0.1, 0.0]), radius, detectable_from_s=t_visible)
    return _scenario(f"popup_headon{visible_km:g}", [ob])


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
    rows = track.positions[first : min(len(track.positions), k + 2 * lead)]
    t0 = float(first - (k - lead))  # the aircraft's first row's time on the UAV's clock
    ob = up.MovingObstacle(rows - meet, rng.uniform(1.0, 3.0), t0=t0, dt=1.0)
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
        case "popup_headon10":
            return popup_headon(rng, 10.0)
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
    raise ValueError(family)


def escape_exists(
    sc: up.Scenario, obstacle: int, t_ref: float, position: np.ndarray, heading: np.ndarray
) -> bool:
    """Independent check: does any escape from ``position`` at ``t_ref`` keep positive separation from
    the obstacle's true motion for 600 s? An escape turns from ``heading`` on the vehicle's turn
    radius (``escape_turn_radius_km``) to one of 72 headings and holds it; both sampled every 0.5 s."""
    ob = sc.moving[obstacle]
    radius_turn = sc.simulation.escape_turn_radius_km
    dt = 0.5
    t = t_ref + np.arange(0.0, 600.0, dt)
    o = np.array([ob.position_at(tk) for tk in t])
    h0 = math.atan2(heading[1], heading[0])
    rate = SPEED / radius_turn  # rad/s on the turn circle
    for deg in range(-180, 180, 5):
        target = math.radians(deg)
        # Heading over time: turn at the full rate toward the target change, then hold.
        change = np.clip(rate * (t - t_ref), 0.0, abs(target)) * np.sign(target)
        h = h0 + change
        steps = SPEED * dt * np.column_stack([np.cos(h), np.sin(h)])
        uav = position + np.vstack([[0.0, 0.0], np.cumsum(steps[:-1], axis=0)])
        # Half a step's travel of both, so sampling never hides a crossing.
        slack = 0.5 * dt * (SPEED + float(np.max(np.hypot(*np.diff(o, axis=0).T), initial=0.0)) / dt)
        if np.min(np.hypot(*(uav - o).T)) - ob.radius - slack > 0.0:
            return True
    return False


def _flown_at(uav: np.ndarray, t: float) -> np.ndarray:
    return np.array([np.interp(t, uav[:, 0], uav[:, 1]), np.interp(t, uav[:, 0], uav[:, 2])])


def run_one(args: tuple[str, int, str]) -> dict:
    family, run, clock = args
    sc = make(family, run)
    began = time.perf_counter()
    r = up.simulate(sc, seed=run, clock=clock)
    wall = time.perf_counter() - began
    losses, fault = 0, 0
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
        fault += escape_exists(sc, j, t_ref, pos, heading)
    return {
        "family": family,
        "run": run,
        "name": sc.name,
        "obstacles": len(sc.moving),
        "losses": losses,
        "fault": fault,
        "worst": min(r.separation_per_obstacle_km),
        "reached": r.reached_goal,
        "latency": [p.latency_ms for p in r.replans],
        "budget": r.replans[0].budget_ms if r.replans else 50.0,
        "escapes": sum(p.flown == "escape" for p in r.replans),
        "wall_s": wall,
        "trajectory_digest": hash(r.uav_trajectory.tobytes()),
    }


def main() -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--families", default=",".join(FAMILIES))
    parser.add_argument("--clock", default="simulated", choices=("simulated", "wall"))
    parser.add_argument("--verbose", action="store_true")
    args = parser.parse_args()
    families = args.families.split(",")
    tasks = []
    for f in families:
        runs = (
            args.runs * 6 if f == "real" else (args.runs if f.startswith(("cross", "orbit", "race")) else 5)
        )
        tasks += [(f, k, args.clock) for k in range(runs)]
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(run_one, tasks))
    print(f"clock: {args.clock}\n")
    print(
        "| family | runs | obstacles | losses | loop's fault | unavoidable | worst separation km "
        "| reached goal "
        "| escapes flown | re-plans | p50 ms | p99 ms | max ms | over budget |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for f in families:
        rs = [r for r in rows if r["family"] == f]
        lat = np.concatenate([r["latency"] for r in rs]) if any(r["latency"] for r in rs) else np.array([0.0])
        budget = rs[0]["budget"]
        losses = sum(r["losses"] for r in rs)
        fault = sum(r["fault"] for r in rs)
        print(
            f"| {f} | {len(rs)} | {sum(r['obstacles'] for r in rs)} | {losses} | {fault} | {losses - fault} "
            f"| {min(r['worst'] for r in rs):.2f} | {sum(r['reached'] for r in rs)}/{len(rs)} "
            f"| {sum(r['escapes'] for r in rs)} | {len(lat)} | {np.percentile(lat, 50):.1f} "
            f"| {np.percentile(lat, 99):.1f} | {lat.max():.1f} | {int(np.sum(lat > budget))} |"
        )
        if args.verbose:
            for r in rs:
                if r["losses"]:
                    print(
                        f"    {r['name']} run {r['run']}: {r['losses']} lost "
                        f"({r['fault']} avoidable), worst {r['worst']:.2f}"
                    )


if __name__ == "__main__":
    main()
