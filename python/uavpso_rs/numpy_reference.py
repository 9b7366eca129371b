"""A readable numpy implementation of the paper's mode of the planner (``PlannerConfig.paper()``):
the straight-axis encoding, the chain search in blocks scored with the straight-line cost-to-go,
the improved PSO (eq. 1-5) and the core's cost, for circular threats and a static world.

It is a second implementation, not the product: the tests check its cost against the core's to
rounding, and ``benches/bench_peers.py`` times it against the core at equal evaluation counts. Two
differences from the core are deliberate and keep it vectorised: the swarm moves synchronously (all
particles, then the bests; the core updates the global best after each particle), and random numbers
come from numpy's PCG64, so the same seed gives a different (equally distributed) run.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .config import PlannerConfig
from .scenario import CircleThreat, Scenario

FloatArray = npt.NDArray[np.float64]


def circle_exposure(
    a: FloatArray, b: FloatArray, centre: FloatArray, radius: float, band: float
) -> FloatArray:
    """Closed-form exposure of segments ``a``-``b`` (arrays of shape (..., 2)) to one inflated disc:
    the integral of min(1, (1 - e / band)^2) over the part within ``band`` of the boundary."""
    ab = b - a
    length = np.linalg.norm(ab, axis=-1)
    safe = np.where(length > 0, length, 1.0)
    direction = ab / safe[..., None]
    rel = centre - a
    s0 = np.sum(rel * direction, axis=-1)
    h = np.linalg.norm(rel - direction * s0[..., None], axis=-1)
    outer = radius + band
    ua, ub = -s0, length - s0
    band_outer = np.sqrt(np.maximum(outer * outer - h * h, 0.0))
    band_inner = np.sqrt(np.maximum(radius * radius - h * h, 0.0))
    total = np.maximum(np.minimum(band_inner, ub) - np.maximum(-band_inner, ua), 0.0)
    h_safe = np.where(h > 0, h, 1.0)

    def antiderivative(u: FloatArray) -> FloatArray:
        rho = np.sqrt(h * h + u * u)
        asinh = np.where(h > 0, h * h * np.arcsinh(u / h_safe), 0.0)
        return outer * outer * u - outer * (u * rho + asinh) + h * h * u + u**3 / 3.0

    for lo_edge, hi_edge in ((-band_outer, -band_inner), (band_inner, band_outer)):
        lo, hi = np.maximum(lo_edge, ua), np.minimum(hi_edge, ub)
        part = (antiderivative(hi) - antiderivative(lo)) / (band * band)
        total = total + np.where(hi > lo, part, 0.0)
    return np.where((h < outer) & (length > 0), total, 0.0)


@dataclass
class ReferenceCost:
    """The core's cost of polylines in ``scenario`` (circles only, static), vectorised over paths."""

    scenario: Scenario
    config: PlannerConfig
    max_segments: int
    max_cost_to_go: float

    def __post_init__(self) -> None:
        if self.scenario.moving or not all(isinstance(t, CircleThreat) for t in self.scenario.threats):
            raise ValueError("scenario: the numpy reference handles static circular threats only")
        self.circles = np.array([(t.x, t.y, t.r) for t in self.scenario.threats]).reshape(-1, 3)
        xmin, xmax, ymin, ymax = self.scenario.bounds
        self.lo, self.hi = np.array([xmin, ymin]), np.array([xmax, ymax])
        c = self.config
        diagonal = float(np.hypot(xmax - xmin, ymax - ymin))
        max_length = self.max_segments * diagonal
        # The core's penalty floor (cost.rs, Evaluator::new): above every feasible path's cost.
        self.floor = (
            c.weight_length * (max_length + self.max_cost_to_go)
            + c.weight_threat * max_length * len(self.circles)
            + c.weight_turn * self.max_segments * np.pi
            + 1.0
        )

    def terms(self, points: FloatArray, heading: FloatArray | None = None) -> dict[str, FloatArray]:
        """Length, exposure, turn and violation of paths ``points`` of shape (P, K, 2)."""
        c = self.config
        margin, band = c.safety_margin, c.danger_band
        seg = np.diff(points, axis=1)
        lengths = np.linalg.norm(seg, axis=2)
        outside = np.linalg.norm(np.maximum(self.lo - points, 0) + np.maximum(points - self.hi, 0), axis=2)
        violation = outside.sum(1)
        dirs = (
            seg if heading is None else np.concatenate([np.broadcast_to(heading, (len(seg), 1, 2)), seg], 1)
        )
        u, v = dirs[:, :-1], dirs[:, 1:]
        cross = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
        dot = np.sum(u * v, axis=2)
        turn = np.abs(np.arctan2(cross, dot)).sum(1)
        a, b = points[:, :-1], points[:, 1:]
        exposure = np.zeros(len(points))
        for cx, cy, r in self.circles:
            centre = np.array([cx, cy])
            rel = centre - a
            t = np.clip(np.sum(rel * seg, 2) / np.maximum(np.sum(seg * seg, 2), 1e-300), 0, 1)
            dist = np.linalg.norm(a + seg * t[..., None] - centre, axis=2)
            violation = violation + np.maximum(margin + r - dist, 0).sum(1)
            exposure = exposure + circle_exposure(a, b, centre, r + margin, band).sum(1)
        return {"length": lengths.sum(1), "exposure": exposure, "turn": turn, "violation": violation}

    def total(self, terms: dict[str, FloatArray], cost_to_go: FloatArray | float) -> FloatArray:
        """The scalar cost: weighted terms, plus the penalty floor and slope where ``violation > 0``."""
        c = self.config
        base = (
            c.weight_length * (terms["length"] + cost_to_go)
            + c.weight_threat * terms["exposure"]
            + c.weight_turn * terms["turn"]
        )
        v = terms["violation"]
        return np.where(v > 0, self.floor + c.penalty_slope * v + base, base)


def straight_frame(scenario: Scenario, n: int) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Stations on the start-goal axis, its unit normal and each station's offset bounds in the map."""
    start, goal = np.array(scenario.start), np.array(scenario.goal)
    axis = goal - start
    normal = np.array([-axis[1], axis[0]]) / np.linalg.norm(axis)
    stations = start + np.outer(np.arange(1, n + 1) / (n + 1), axis)
    xmin, xmax, ymin, ymax = scenario.bounds
    lower, upper = np.full(n, -np.inf), np.full(n, np.inf)
    for k, (lo, hi) in enumerate(((xmin, xmax), (ymin, ymax))):
        if abs(normal[k]) > 1e-12:
            t1, t2 = (lo - stations[:, k]) / normal[k], (hi - stations[:, k]) / normal[k]
            lower, upper = np.maximum(lower, np.minimum(t1, t2)), np.minimum(upper, np.maximum(t1, t2))
    return stations, normal, lower, upper


def _block_cost(
    x: FloatArray,
    *,
    cost: ReferenceCost,
    stations: FloatArray,
    normal: FloatArray,
    anchor: FloatArray,
    heading: FloatArray | None,
    prefix: dict[str, float],
    goal: FloatArray,
    last: bool,
) -> FloatArray:
    """A chain block's score for offsets ``x`` (particles, N): the fixed prefix, the block's polyline
    from ``anchor`` (to the goal for the last block) and the straight-line distance to the goal."""
    pts = stations[None] + x[:, :, None] * normal
    parts = [np.broadcast_to(anchor, (len(x), 1, 2)), pts]
    if last:
        parts.append(np.broadcast_to(goal, (len(x), 1, 2)))
    path = np.concatenate(parts, 1)
    terms = {k: v + prefix[k] for k, v in cost.terms(path, heading).items()}
    to_go = 0.0 if last else np.linalg.norm(goal - path[:, -1], axis=1)
    return cost.total(terms, to_go)


@dataclass
class ReferenceResult:
    """Start, control points and goal; the cost of that polyline; evaluations spent."""

    points: FloatArray
    cost: float
    evaluations: int


def plan(scenario: Scenario, config: PlannerConfig | None = None, seed: int = 0) -> ReferenceResult:
    """The paper's mode of the planner, in numpy (see the module docstring)."""
    c = config or PlannerConfig.paper()
    for name, wanted in (("algorithm", "improved"), ("encoding", "straight"), ("cost_to_go", "straight")):
        if getattr(c, name) != wanted:
            raise ValueError(
                f"config.{name} = {getattr(c, name)!r}: the numpy reference runs only {wanted!r}"
            )
    if c.seed_guess or not (c.adaptive_inertia and c.adaptive_learning and c.chaos):
        raise ValueError("config: the numpy reference runs the paper's improved PSO with every switch on")
    rng = np.random.default_rng(seed)
    n, size, m = c.control_points, (c.block_size if c.chain else c.control_points), c.particles
    stations, normal, lower, upper = straight_frame(scenario, n)
    goal = np.array(scenario.goal)
    diagonal = float(
        np.hypot(scenario.bounds[1] - scenario.bounds[0], scenario.bounds[3] - scenario.bounds[2])
    )
    cost = ReferenceCost(scenario, c, n + 1, diagonal)
    anchor, heading = np.array(scenario.start), None
    prefix = {"length": 0.0, "exposure": 0.0, "turn": 0.0, "violation": 0.0}
    offsets: list[float] = []
    evaluations = 0
    t_max = float(c.iterations)
    for lo in range(0, n, size):
        hi = min(lo + size, n)
        last = hi == n
        box_lo, box_hi = lower[lo:hi], upper[lo:hi]
        span = box_hi - box_lo
        vmax = c.velocity_fraction * span

        objective = functools.partial(
            _block_cost,
            cost=cost,
            stations=stations[lo:hi],
            normal=normal,
            anchor=anchor,
            heading=heading,
            prefix=prefix,
            goal=goal,
            last=last,
        )
        x = box_lo + rng.random((m, hi - lo)) * span
        v = (2 * rng.random((m, hi - lo)) - 1) * vmax
        f = objective(x)
        evaluations += m
        best_x, best_f = x.copy(), f.copy()
        g = int(np.argmin(f))
        gx, gf = x[g].copy(), float(f[g])
        chaos = rng.uniform(0.01, 0.99, hi - lo)
        stall = 0
        for t in range(c.iterations):
            before = gf
            frac = t / t_max
            w = c.w_min + (c.w_max - c.w_min) * np.exp(-c.lambda_ * frac * frac)  # eq. 3
            c1 = (c.c1_min - c.c1_max) * frac + c.c1_max  # eq. 4
            c2 = (c.c2_max - c.c2_min) * frac + c.c2_min
            r1, r2 = rng.random(x.shape), rng.random(x.shape)
            v = np.clip(w * v + c1 * r1 * (best_x - x) + c2 * r2 * (gx - x), -vmax, vmax)  # eq. 1
            x = x + v  # eq. 2
            out = (x < box_lo) | (x > box_hi)
            x, v = np.clip(x, box_lo, box_hi), np.where(out, 0.0, v)
            f = objective(x)
            evaluations += m
            better = f < best_f
            best_x[better], best_f[better] = x[better], f[better]
            g = int(np.argmin(best_f))
            if best_f[g] < gf:
                gx, gf = best_x[g].copy(), float(best_f[g])
            radius = c.chaos_radius * (1 - frac)
            for _ in range(c.chaos_candidates):  # eq. 5 about the global best
                chaos = c.mu * chaos * (1 - chaos)
                bad = (chaos < 1e-9) | (chaos > 1 - 1e-9)
                chaos[bad] = rng.uniform(0.01, 0.99, int(bad.sum()))
                candidate = np.clip(gx + radius * (2 * chaos - 1) * span, box_lo, box_hi)
                fc = float(objective(candidate[None])[0])
                evaluations += 1
                if fc < gf:
                    worst = int(np.argmax(f))
                    x[worst], f[worst] = candidate, fc
                    best_x[worst], best_f[worst] = candidate, fc
                    gx, gf = candidate.copy(), fc
            # As the core's: an infeasible best's tolerance is relative to its cost above the floor.
            scale = before - cost.floor if before >= cost.floor else abs(before)
            improved = before - gf > c.stall_tolerance * max(scale, 1.0)
            stall = 0 if improved else stall + 1
            if c.stall_iterations is not None and stall >= c.stall_iterations:
                break
        block = np.vstack([anchor, stations[lo:hi] + gx[:, None] * normal])
        terms = cost.terms(block[None], heading)
        prefix = {k: prefix[k] + float(terms[k][0]) for k in prefix}
        heading = block[-1] - block[-2]
        anchor = block[-1]
        offsets.extend(gx.tolist())
    points = np.vstack([scenario.start, stations + np.array(offsets)[:, None] * normal, goal])
    final = ReferenceCost(scenario, c, n + 1, 0.0)
    return ReferenceResult(points, float(final.total(final.terms(points[None]), 0.0)[0]), evaluations)
