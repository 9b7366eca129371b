"""MIT Lincoln Laboratory's uncorrelated Bayesian-network encounter models: read, sample, build encounters.

The model files come from ``Airspace-Encounter-Models/em-model-manned-bayes`` (folder ``model/``, commit
55bcfd6, BSD 2-clause; see ``data/encounter_models/README.md``).  This module is an independent numpy
implementation of the semantics defined there; the facts it relies on, and where upstream states them:

File format (``code/matlab/em_read.m``)
    Sections are headed ``# name``.  ``G_*`` is an adjacency matrix with ``G[p, c] = 1`` meaning variable
    ``p`` is a parent of ``c`` (``bn_sample.m`` takes the parents of ``i`` as ``G(:, i)``).  Each variable's
    counts are an ``r_i x q_i`` matrix (``q_i`` = product of its parents' ``r``) filled column-major from the
    flat ``N_*`` line, so the bin index runs fastest; here they are stored as ``(q_i, r_i)`` arrays.  The
    parent configuration index is ``asub2ind(r(parents), x(parents))`` with the parents in ascending
    variable order: the *first* parent runs fastest (``code/matlab/asub2ind.m``).  ``N_transition`` holds
    counts only for the variables after the first ``n_initial`` (the ``(t+1)`` ones, ``getdims`` in
    ``em_read.m``); the time-``t`` copies get empty tables.  ``boundaries`` has one line per initial
    variable: ``*`` marks a categorical variable (sampled bin returned as is), otherwise the ``r_i + 1``
    bin edges.  ``resample_rates`` has one rate per initial variable.  For the vendored models the counts
    are the joint counts of a fully connected chain: summing a variable's counts over its bins gives the
    count of that parent configuration in the previous variable's table, exactly (checked by the tests).

Sampling (``bn_sample.m``, ``select_random.m``, ``bn_dirichlet_prior.m``, ``@EncounterModel``)
    Ancestral sampling in topological order, each bin drawn with probability proportional to
    ``counts + prior``.  Upstream's default prior is 0 (``EncounterModel.prior = 0``), so no Dirichlet
    pseudo-count is added; that is the default here.  ``select_random`` picks the first bin whose
    cumulative weight reaches ``u * total``, so an all-zero row gives the *first* bin; this module does
    the same.  (In the initial network such rows are unreachable because the counts are consistent; in
    the transition network they are reached in about 1e-5 of the draws.)  ``em_sample.m`` sets
    ``prior = 'constant'``, which ``bn_dirichlet_prior`` would reject; the class-based path
    (``UncorEncounterModel.sample``) uses the default 0.  A constant ``prior`` can be passed here.

Dediscretisation (``dediscretize.m``, ``em_read.m`` ``extract_zero_bins``, ``dbn_hierarchical_sample.m``)
    A value is drawn uniformly within its bin, except in a "zero bin" (a bin with a negative lower and a
    positive upper edge, e.g. [-0.25, 0.25] kt/s) where it is exactly 0.  Variables with ``*`` boundaries
    (G geographic domain, A airspace class) are categories: their value is the model's 1-based code (e.g.
    G = 1 is mainland USA, A = 4 is "other" airspace, upstream README "Common Categorical Variables").
    The altitude layer L has edges (ft AGL), so its value is an altitude drawn uniformly within the layer.

Dynamics (``dbn_sample.m``, ``resample_events.m``, ``sample2track.m``, ``@UncorEncounterModel``)
    Every second the ``(t+1)`` variables (acceleration, vertical rate, turn rate) are drawn from the
    transition network given their parents: the static G, A, L, v (the initial bins, never updated) and
    the previous second's dynamic bins; the new bins then become the time-``t`` bins.  A changed bin
    draws a new value in it; an unchanged bin redraws its value within the bin with probability
    ``resample_rate`` per second (upstream's within-bin resampling events).  Units (``UncorEncounterModel``
    ``sample``/``track``, ``sample2track.m``): v in knots (KTAS), dv in kt/s, dh in ft/min, dpsi in deg/s,
    L in ft AGL.  Tracks are integrated at 1 s with forward Euler as ``sample2track.m`` does.
    ``dbn_sample.m`` at 55bcfd6 has a fast path, taken for these models (no dynamic variable depends on
    another), that computes the parent configuration once from the initial state and never updates it;
    the default here is the Markov update of its original version and generic branch, and
    ``transition_parents="initial"`` reproduces the fast path.

Encounters (README "How can I use the models to calculate a risk ratio?", "Can the models inform how
encounters can be weighted?", and the companion ``mit-ll/em-pairing-uncor-importancesampling``
``initializeUncorrelatedEncounter.m`` / ``generateDAAEncounterSet.m``)
    HMD and VMD are drawn from user proposal distributions (piecewise uniform), the intruder is placed
    so that at the time of CPA its offset from the ownship is perpendicular to the relative velocity at
    the HMD, and each encounter carries an importance weight: nominal / proposal density of HMD (nominal
    uniform), of VMD (nominal given by the intruder's altitude distribution), times the relative speed
    (encounter rate is proportional to it; the relative heading is drawn uniformly).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "FT_M",
    "FT_PER_MIN_M_S",
    "GEOMETRY_DTYPE",
    "KNOT_M_S",
    "Encounter",
    "EncounterModel",
    "IntruderTrack",
    "build_encounter",
    "load_model",
    "model_names",
    "model_path",
    "place_intruder",
    "sample_geometry",
]

#: Metres per foot.
FT_M = 0.3048
#: Metres per second per knot.
KNOT_M_S = 1852.0 / 3600.0
#: Metres per second per foot per minute.
FT_PER_MIN_M_S = FT_M / 60.0
NMI_M = 1852.0

_DATA_DIR = Path(__file__).resolve().parent / "data" / "encounter_models"
_MODEL_FILES = {
    "fwse": "uncor_1200only_fwse_v1p2.txt",
    "1200only_fwse": "uncor_1200only_fwse_v1p2.txt",
    "1200code": "uncor_1200code_v2p1.txt",
}
_SECTIONS = (
    "labels_initial",
    "G_initial",
    "r_initial",
    "N_initial",
    "labels_transition",
    "G_transition",
    "r_transition",
    "N_transition",
    "boundaries",
    "resample_rates",
)
# Labels of the kinematic variables in the uncorrelated models (upstream UncorEncounterModel looks them up
# by these names too).
_L, _V, _DV, _DH, _DPSI = "L", "v", r"\dot v", r"\dot h", r"\dot \psi"
# Largest joint table that exact enumeration (conditioning on presets, exact marginals) will build.
_MAX_ENUMERATION = 5_000_000
# run_dynamics_fast's lower speed limit in upstream UncorEncounterModel.track (1.7 ft/s).
_MIN_SPEED_M_S = 1.7 * FT_M


def model_names() -> tuple[str, ...]:
    """Names accepted by :func:`load_model` for the vendored model files."""
    return tuple(_MODEL_FILES)


def _topological_order(g: np.ndarray, section: str) -> tuple[int, ...]:
    # Kahn's algorithm taking the lowest-index ready node first, like MATLAB's toposort(..., 'stable').
    indegree = g.sum(axis=0).astype(int)
    ready = sorted(np.flatnonzero(indegree == 0).tolist())
    order: list[int] = []
    while ready:
        node = ready.pop(0)
        order.append(node)
        for child in np.flatnonzero(g[node]):
            indegree[child] -= 1
            if indegree[child] == 0:
                ready.append(int(child))
                ready.sort()
    if len(order) != g.shape[0]:
        cyclic = sorted(set(range(g.shape[0])) - set(order))
        raise ValueError(f"section '{section}': the graph has a cycle through variables {cyclic}")
    return tuple(order)


def _strides(r_parents: np.ndarray) -> np.ndarray:
    # asub2ind: first parent fastest, 0-based.
    return np.concatenate(([1], np.cumprod(r_parents[:-1])))[: r_parents.size].astype(np.int64)


def _readonly(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class _Network:
    """Parents (ascending), configuration strides and a topological order of one network (cached)."""

    parents: tuple[np.ndarray, ...]
    strides: tuple[np.ndarray, ...]
    order: tuple[int, ...]


@dataclass(frozen=True, eq=False)
class EncounterModel:
    """An uncorrelated encounter model: an initial Bayesian network and a dynamic (transition) network.

    Variable indices are 0-based and bins are 0-based (upstream MATLAB is 1-based). ``N_initial[i]`` has
    shape ``(prod(r_initial[parents_i]), r_initial[i])``: row = parent configuration with the first
    parent running fastest, column = bin. ``N_transition`` holds one table per transition variable; the
    time-``t`` copies of the initial variables have no counts in the file and get ``(0, r)`` tables.
    """

    labels_initial: tuple[str, ...]
    G_initial: np.ndarray
    r_initial: np.ndarray
    N_initial: tuple[np.ndarray, ...]
    labels_transition: tuple[str, ...]
    G_transition: np.ndarray
    r_transition: np.ndarray
    N_transition: tuple[np.ndarray, ...]
    boundaries: tuple[np.ndarray, ...]
    resample_rates: np.ndarray
    source: str = ""
    _cache: dict[Any, Any] = field(default_factory=dict, repr=False, compare=False)

    # ------------------------------------------------------------------ construction and validation
    def __post_init__(self) -> None:
        k = len(self.labels_initial)
        if self.G_initial.shape != (k, k):
            raise ValueError(f"section 'G_initial': expected a {k}x{k} matrix, got {self.G_initial.shape}")
        n = len(self.labels_transition)
        if self.G_transition.shape != (n, n):
            raise ValueError(
                f"section 'G_transition': expected a {n}x{n} matrix, got {self.G_transition.shape}"
            )
        if self.r_initial.shape != (k,) or np.any(self.r_initial < 1):
            raise ValueError(f"section 'r_initial': expected {k} positive bin counts, got {self.r_initial}")
        if self.r_transition.shape != (n,) or np.any(self.r_transition < 1):
            raise ValueError(
                f"section 'r_transition': expected {n} positive bin counts, got {self.r_transition}"
            )
        if n < k or not np.array_equal(self.r_transition[:k], self.r_initial):
            raise ValueError("section 'r_transition': its first entries must repeat r_initial")
        for i in range(k):
            if _strip_time(self.labels_transition[i]) != self.labels_initial[i]:
                raise ValueError(
                    f"section 'labels_transition': variable {i} is {self.labels_transition[i]!r}, expected "
                    f"the initial variable {self.labels_initial[i]!r} (or its '(t)' form)"
                )
        if np.any(self.G_transition[:, :k]):
            child = int(np.flatnonzero(self.G_transition[:, :k].any(axis=0))[0])
            raise ValueError(
                f"section 'G_transition': {self.labels_transition[child]!r} has parents; only the (t+1) "
                "variables may, since the file has counts only for them"
            )
        _topological_order(self.G_initial, "G_initial")
        _topological_order(self.G_transition, "G_transition")
        for section, g, r, tables, first in (
            ("N_initial", self.G_initial, self.r_initial, self.N_initial, 0),
            ("N_transition", self.G_transition, self.r_transition, self.N_transition, k),
        ):
            if len(tables) != len(r):
                raise ValueError(f"section '{section}': expected {len(r)} tables, got {len(tables)}")
            for i, table in enumerate(tables):
                q = int(np.prod(r[g[:, i]])) if i >= first else 0
                if table.shape != (q, r[i]):
                    raise ValueError(
                        f"section '{section}': variable {i} needs shape {(q, int(r[i]))}, got {table.shape}"
                    )
                if not np.all(np.isfinite(table)) or np.any(table < 0):
                    raise ValueError(f"section '{section}': variable {i} has negative or non-finite counts")
        if len(self.boundaries) != k:
            raise ValueError(f"section 'boundaries': expected {k} lines, got {len(self.boundaries)}")
        for i, b in enumerate(self.boundaries):
            if b.size and (b.size != self.r_initial[i] + 1 or np.any(np.diff(b) <= 0)):
                raise ValueError(
                    f"section 'boundaries': variable {self.labels_initial[i]!r} needs '*' or "
                    f"{self.r_initial[i] + 1} increasing edges, got {b.tolist()}"
                )
        rates = self.resample_rates
        if rates.shape != (k,) or np.any((rates < 0) | (rates > 1)):
            raise ValueError(f"section 'resample_rates': expected {k} rates in [0, 1], got {rates.tolist()}")
        self.temporal_map  # noqa: B018 - validates that every (t+1) variable has a time-t partner

    @classmethod
    def load(cls, path: str | Path) -> EncounterModel:
        """Parse a model parameter file; raise ``ValueError`` naming the section on malformed input."""
        path = Path(path)
        return cls.parse(path.read_text(encoding="utf-8"), source=str(path))

    @classmethod
    def parse(cls, text: str, source: str = "") -> EncounterModel:
        """Parse the text of a model parameter file (see :meth:`load`)."""
        sections: dict[str, list[str]] = {}
        current: str | None = None
        for raw in text.splitlines():
            line = raw.strip()
            if line.startswith("#"):
                current = line[1:].strip()
                if current not in _SECTIONS:
                    raise ValueError(f"unknown section '{current}'")
                if current in sections:
                    raise ValueError(f"section '{current}' appears twice")
                sections[current] = []
            elif current is not None:
                sections[current].append(line)
            elif line:
                raise ValueError("text before the first section header")
        for name in _SECTIONS:
            if name not in sections:
                raise ValueError(f"section '{name}' is missing")

        labels_i = _parse_labels(sections["labels_initial"], "labels_initial")
        labels_t = _parse_labels(sections["labels_transition"], "labels_transition")
        g_i = _parse_matrix(sections["G_initial"], len(labels_i), "G_initial")
        g_t = _parse_matrix(sections["G_transition"], len(labels_t), "G_transition")
        r_i = _parse_numbers(sections["r_initial"], "r_initial", integer=True)
        r_t = _parse_numbers(sections["r_transition"], "r_transition", integer=True)
        if r_i.size != len(labels_i):
            raise ValueError(f"section 'r_initial': expected {len(labels_i)} entries, got {r_i.size}")
        if r_t.size != len(labels_t):
            raise ValueError(f"section 'r_transition': expected {len(labels_t)} entries, got {r_t.size}")
        _topological_order(g_i, "G_initial")
        _topological_order(g_t, "G_transition")
        n_i = _split_counts(sections["N_initial"], g_i, r_i, 0, "N_initial")
        n_t = _split_counts(sections["N_transition"], g_t, r_t, len(labels_i), "N_transition")
        lines = [ln for ln in sections["boundaries"] if ln]
        if len(lines) != len(labels_i):
            raise ValueError(f"section 'boundaries': expected {len(labels_i)} lines, got {len(lines)}")
        bounds = tuple(
            _readonly(np.empty(0)) if ln == "*" else _parse_numbers([ln], "boundaries", integer=False)
            for ln in lines
        )
        rates = _parse_numbers(sections["resample_rates"], "resample_rates", integer=False)
        return cls(
            labels_initial=labels_i,
            G_initial=g_i,
            r_initial=r_i,
            N_initial=n_i,
            labels_transition=labels_t,
            G_transition=g_t,
            r_transition=r_t,
            N_transition=n_t,
            boundaries=bounds,
            resample_rates=rates,
            source=source,
        )

    # ------------------------------------------------------------------ derived structure
    def _memo(self, key: Any, make: Callable[[], Any]) -> Any:
        if key not in self._cache:
            self._cache[key] = make()
        return self._cache[key]

    @property
    def n_initial(self) -> int:
        """Number of initial-network variables."""
        return len(self.labels_initial)

    @property
    def order_initial(self) -> tuple[int, ...]:
        """A topological order of the initial network (lowest index first among ready variables)."""
        return self._network(False).order

    @property
    def order_transition(self) -> tuple[int, ...]:
        """A topological order of the transition network."""
        return self._network(True).order

    @property
    def temporal_map(self) -> tuple[tuple[int, int], ...]:
        """Pairs ``(time-t variable, its (t+1) variable)`` of the transition network, by label."""

        def make() -> tuple[tuple[int, int], ...]:
            k, labels = self.n_initial, self.labels_transition
            pairs = []
            for d in range(k, len(labels)):
                if not labels[d].endswith("(t+1)"):
                    raise ValueError(f"section 'labels_transition': {labels[d]!r} is not a '(t+1)' variable")
                now = labels[d][: -len("(t+1)")] + "(t)"
                if now not in labels[:k]:
                    raise ValueError(f"section 'labels_transition': {labels[d]!r} has no {now!r} partner")
                pairs.append((labels.index(now), d))
            return tuple(pairs)

        return self._memo("temporal_map", make)

    @property
    def zero_bins(self) -> tuple[int | None, ...]:
        """Per initial variable, the bin whose values are set to 0 (negative lower, positive upper edge)."""
        out: list[int | None] = []
        for b in self.boundaries:
            hits = np.flatnonzero((b[:-1] < 0) & (b[1:] > 0)) if b.size > 2 else np.empty(0, int)
            out.append(int(hits[-1]) if hits.size else None)
        return tuple(out)

    @property
    def categorical(self) -> tuple[bool, ...]:
        """Per initial variable, whether it is a category (``*`` boundaries: value = 1-based bin code)."""
        return tuple(b.size == 0 for b in self.boundaries)

    def index(self, label: str | int) -> int:
        """Index of an initial variable given its label (e.g. ``"L"``, ``r"\\dot h"``) or index."""
        if isinstance(label, (int, np.integer)):
            if not 0 <= int(label) < self.n_initial:
                raise ValueError(f"variable index {label} out of range")
            return int(label)
        if label not in self.labels_initial:
            raise ValueError(f"no variable {label!r}; labels are {self.labels_initial}")
        return self.labels_initial.index(label)

    def _network(self, transition: bool) -> _Network:
        def make() -> _Network:
            g = self.G_transition if transition else self.G_initial
            r = self.r_transition if transition else self.r_initial
            parents = tuple(np.flatnonzero(g[:, i]) for i in range(g.shape[0]))
            strides = tuple(_strides(r[p]) for p in parents)
            name = "G_transition" if transition else "G_initial"
            return _Network(parents, strides, _topological_order(g, name))

        return self._memo(("network", transition), make)

    def _cumulative(self, transition: bool, prior: float) -> tuple[np.ndarray, ...]:
        # Cumulative weights per row, as select_random compares them against u * total.
        def make() -> tuple[np.ndarray, ...]:
            tables = self.N_transition if transition else self.N_initial
            return tuple(np.cumsum(t + prior, axis=1) if t.size else t for t in tables)

        if prior < 0:
            raise ValueError(f"prior must be >= 0, got {prior}")
        return self._memo(("cumulative", transition, float(prior)), make)

    def conditional_probabilities(self, i: int, prior: float = 0.0, transition: bool = False) -> np.ndarray:
        """``P(bin | parent configuration)`` of variable ``i`` as the sampler uses it.

        Rows with zero total weight put probability 1 on the first bin, as upstream ``select_random``.
        """
        cum = self._cumulative(transition, prior)[i]
        total = cum[:, -1:]
        w = (self.N_transition if transition else self.N_initial)[i] + prior
        out = np.divide(w, total, out=np.zeros_like(w), where=total > 0)
        out[total[:, 0] == 0, 0] = 1.0
        return out

    # ------------------------------------------------------------------ initial network
    def _presets(self, start: Mapping[str | int, int] | None) -> dict[int, int]:
        fixed: dict[int, int] = {}
        for key, b in (start or {}).items():
            i = self.index(key)
            if not 0 <= int(b) < self.r_initial[i]:
                raise ValueError(
                    f"preset bin {b} of {self.labels_initial[i]!r} outside 0..{self.r_initial[i] - 1}"
                )
            fixed[i] = int(b)
        return fixed

    def _ancestors(self, variables: Sequence[int]) -> set[int]:
        parents = self._network(False).parents
        seen: set[int] = set()
        stack = list(variables)
        while stack:
            for p in parents[stack.pop()]:
                if int(p) not in seen:
                    seen.add(int(p))
                    stack.append(int(p))
        return seen

    def _joint(self, closed: Sequence[int], fixed: Mapping[int, int], prior: float) -> np.ndarray:
        # Exact joint over an ancestrally closed set of variables, presets fixed: an array with one axis
        # per variable of `closed` (size 1 where preset).
        closed = sorted(closed)
        axis = {v: a for a, v in enumerate(closed)}
        shape = [1 if v in fixed else int(self.r_initial[v]) for v in closed]
        if int(np.prod(shape)) > _MAX_ENUMERATION:
            raise ValueError(f"exact enumeration over {closed} needs {int(np.prod(shape))} states")
        net = self._network(False)
        joint = np.ones(shape)
        grids = np.ix_(*[np.arange(s) for s in shape])
        # Actual bin per axis (preset axes carry their preset bin).
        bins = [grids[axis[u]] + fixed.get(u, 0) for u in closed]
        for v in closed:
            j = np.zeros([1] * len(shape), dtype=np.int64)
            for p, s in zip(net.parents[v], net.strides[v], strict=True):
                j = j + bins[axis[int(p)]] * s
            joint = joint * self.conditional_probabilities(v, prior)[j, bins[axis[v]]]
        return joint

    def marginal(
        self, label: str | int, start: Mapping[str | int, int] | None = None, prior: float = 0.0
    ) -> np.ndarray:
        """Exact marginal distribution of one initial variable (optionally given preset bins).

        Computed by enumerating the joint of the variable's ancestors (and the presets' ancestors).
        """
        i = self.index(label)
        fixed = self._presets(start)
        closed = {i} | set(fixed) | self._ancestors([i, *fixed])
        joint = self._joint(sorted(closed), fixed, prior)
        total = joint.sum()
        if total <= 0:
            raise ValueError(f"the presets {start} have probability 0")
        if i in fixed:
            out = np.zeros(self.r_initial[i])
            out[fixed[i]] = 1.0
            return out
        a = sorted(closed).index(i)
        return joint.sum(axis=tuple(x for x in range(joint.ndim) if x != a)) / total

    def sample_initial_bins(
        self,
        rng: np.random.Generator,
        n: int,
        start: Mapping[str | int, int] | None = None,
        prior: float = 0.0,
    ) -> np.ndarray:
        """Draw ``n`` bin vectors ``(n, k)`` from the initial network by ancestral sampling.

        ``start`` presets bins by label or index (0-based bins), like upstream's ``start`` cell array.
        Upstream refuses a preset whose parents are not preset; here the free ancestors of preset
        variables are drawn from their exact posterior (enumeration), so e.g. ``{"L": 0}`` draws G and A
        given the layer. ``prior`` is a constant Dirichlet pseudo-count added to every count (upstream
        default 0).
        """
        if n < 0:
            raise ValueError(f"n must be >= 0, got {n}")
        fixed = self._presets(start)
        net = self._network(False)
        cum = self._cumulative(False, prior)
        bins = np.zeros((n, self.n_initial), dtype=np.int64)
        done = set(fixed)
        for v, b in fixed.items():
            bins[:, v] = b
        free_ancestors = self._ancestors(list(fixed)) - set(fixed)
        if free_ancestors:
            closed = sorted(set(fixed) | self._ancestors(list(fixed)))
            joint = self._joint(closed, fixed, prior)
            flat = joint.ravel()
            if flat.sum() <= 0:
                raise ValueError(f"the presets {start} have probability 0")
            cdf = np.cumsum(flat)
            pick = np.minimum(np.searchsorted(cdf, rng.random(n) * cdf[-1], side="left"), flat.size - 1)
            sub = np.unravel_index(pick, joint.shape)
            for a, v in enumerate(closed):
                if v not in fixed:
                    bins[:, v] = sub[a]
            done |= set(closed)
        for v in net.order:
            if v in done:
                continue
            j = bins[:, net.parents[v]] @ net.strides[v] if net.parents[v].size else np.zeros(n, np.int64)
            bins[:, v] = _draw(cum[v], j, rng)
        return bins

    def dediscretize(
        self, rng: np.random.Generator, bins: np.ndarray, variables: Sequence[int] | None = None
    ) -> np.ndarray:
        """Values for bins ``(n, m)`` of the given initial variables (default all), as ``dediscretize.m``.

        Uniform within the bin; exactly 0 in a zero bin; categorical variables give the 1-based code.
        Units are the model's (ft AGL, kt, kt/s, ft/min, deg/s).
        """
        variables = list(range(self.n_initial)) if variables is None else list(variables)
        bins = np.asarray(bins)
        u = rng.random(bins.shape)
        out = np.empty(bins.shape, dtype=float)
        zero = self.zero_bins
        for c, v in enumerate(variables):
            b = bins[..., c]
            edges = self.boundaries[v]
            if edges.size == 0:
                out[..., c] = b + 1.0
                continue
            lo, hi = edges[b], edges[b + 1]
            val = lo + (hi - lo) * u[..., c]
            if zero[v] is not None:
                val = np.where(b == zero[v], 0.0, val)
            out[..., c] = val
        return out

    def sample_initial(
        self,
        rng: np.random.Generator,
        n: int,
        start: Mapping[str | int, int] | None = None,
        prior: float = 0.0,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Draw ``n`` initial states: ``(bins (n, k) int, values (n, k) float)`` in the model's units.

        See :meth:`sample_initial_bins` and :meth:`dediscretize`.
        """
        bins = self.sample_initial_bins(rng, n, start, prior)
        return bins, self.dediscretize(rng, bins)

    # ------------------------------------------------------------------ dynamic network
    def _kinematic_indices(self) -> tuple[int, int, int, int, int]:
        try:
            labels = self.labels_initial
            return (
                labels.index(_L),
                labels.index(_V),
                labels.index(_DV),
                labels.index(_DH),
                labels.index(_DPSI),
            )
        except ValueError:
            raise ValueError(
                f"model lacks one of the variables {(_L, _V, _DV, _DH, _DPSI)} needed for tracks"
            ) from None

    def sample_dynamic_bins(
        self,
        rng: np.random.Generator,
        initial_bins: np.ndarray,
        n_steps: int,
        prior: float = 0.0,
        transition_parents: str = "markov",
    ) -> np.ndarray:
        """Run the transition network from initial bins ``(n, k)``; return bins ``(n, n_steps + 1, m)``.

        ``m`` is the number of dynamic variables, in :attr:`temporal_map` order (for the uncorrelated
        models: dv, dh, dpsi). Step 0 holds the initial bins. ``transition_parents="markov"`` (default)
        redraws each second given the previous second's bins: upstream's original ``dbn_sample`` and its
        current generic branch. ``"initial"`` reproduces the fast path of ``dbn_sample.m`` at 55bcfd6,
        taken whenever no dynamic variable depends on another (true for these models): the parent
        configuration is computed once from the initial state and never updated, so every second is an
        independent draw from the same row. Parent configurations with no counts yield the first bin, as
        upstream; for the vendored models such rows are reached in about 1e-5 of the draws.
        """
        if transition_parents not in ("markov", "initial"):
            raise ValueError(f"transition_parents must be 'markov' or 'initial', got {transition_parents!r}")
        initial_bins = np.asarray(initial_bins, dtype=np.int64)
        n, k = initial_bins.shape
        if k != self.n_initial:
            raise ValueError(f"initial_bins needs {self.n_initial} columns, got {k}")
        net = self._network(True)
        cum = self._cumulative(True, prior)
        tmap = self.temporal_map
        dynamic = [d for d in net.order if d >= k]
        if transition_parents == "initial" and np.any(self.G_transition[np.ix_(dynamic, dynamic)]):
            raise ValueError("transition_parents='initial' needs dynamic variables independent of each other")
        x = np.zeros((n, len(self.labels_transition)), dtype=np.int64)
        x[:, :k] = initial_bins
        out = np.empty((n, n_steps + 1, len(tmap)), dtype=np.int64)
        out[:, 0] = initial_bins[:, [t for t, _ in tmap]]
        frozen = (
            {d: x[:, net.parents[d]] @ net.strides[d] for d in dynamic}
            if transition_parents == "initial"
            else {}
        )
        for step in range(1, n_steps + 1):
            for d in dynamic:
                j = frozen[d] if frozen else x[:, net.parents[d]] @ net.strides[d]
                x[:, d] = _draw(cum[d], j, rng)
            for c, (t, d) in enumerate(tmap):
                x[:, t] = x[:, d]  # the (t+1) bins become the time-t bins of the next second
                out[:, step, c] = x[:, d]
        return out

    def _dynamic_values(
        self, rng: np.random.Generator, bins: np.ndarray, initial_values: np.ndarray
    ) -> np.ndarray:
        # Values of the dynamic variables per second: a changed bin draws a new value; an unchanged bin
        # redraws within the bin with the variable's resample rate (resample_events.m), else keeps it.
        variables = [t for t, _ in self.temporal_map]
        rates = self.resample_rates[variables]
        vals = np.empty(bins.shape, dtype=float)
        vals[:, 0] = initial_values
        for step in range(1, bins.shape[1]):
            fresh = self.dediscretize(rng, bins[:, step], variables)
            redraw = rng.random(fresh.shape) < rates
            keep = (bins[:, step] == bins[:, step - 1]) & ~redraw
            vals[:, step] = np.where(keep, vals[:, step - 1], fresh)
        return vals

    def speed_limits_m_s(self) -> tuple[float, float]:
        """Airspeed bounds used to reject tracks: (run_dynamics_fast's 1.7 ft/s, top edge of the v bins)."""
        v_edges = self.boundaries[self._kinematic_indices()[1]]
        return _MIN_SPEED_M_S, float(v_edges[-1]) * KNOT_M_S

    def vertical_rate_sigma_m_s(self) -> float:
        """The root mean square of the initial vertical rate (m/s), exactly: its marginal, uniform
        within each bin and exactly 0 in the zero bin (:meth:`dediscretize`). The spread about level
        flight of the model's traffic: a tracker's prior for a new track's unknown vertical rate."""

        def make() -> float:
            i = self._kinematic_indices()[3]
            p = self.marginal(i)
            lo, hi = self.boundaries[i][:-1], self.boundaries[i][1:]
            square = (lo * lo + lo * hi + hi * hi) / 3.0  # E[x^2] of a uniform on [lo, hi]
            zero = self.zero_bins[i]
            if zero is not None:
                square[zero] = 0.0
            return math.sqrt(float(p @ square)) * FT_PER_MIN_M_S

        return float(self._memo("vertical_rate_sigma", make))

    def altitude_scope_m(self) -> tuple[float, float]:
        """The model's altitude scope (lowest and highest edge of the L layers), metres AGL."""
        edges = self.boundaries[self._kinematic_indices()[0]]
        if edges.size == 0:
            return 0.0, math.inf
        return float(edges[0]) * FT_M, float(edges[-1]) * FT_M

    def altitude_density(
        self, altitude_m: float | np.ndarray, start: Mapping[str | int, int] | None = None
    ) -> np.ndarray:
        """Density (per metre) of the initial altitude AGL: ``P(L = layer) / layer width``.

        The altitude is uniform within a layer (``dediscretize``); ``start`` conditions on preset bins.
        """
        i = self._kinematic_indices()[0]
        edges = self.boundaries[i] * FT_M
        p = self.marginal(i, start)
        h = np.asarray(altitude_m, dtype=float)
        layer = np.searchsorted(edges, h, side="right") - 1
        inside = (layer >= 0) & (layer < p.size)
        safe = np.clip(layer, 0, p.size - 1)
        return np.where(inside, p[safe] / np.diff(edges)[safe], 0.0)

    def layer_of(self, altitude_m: float) -> int:
        """0-based L bin containing an altitude AGL in metres (clipped to the model's layers)."""
        edges = self.boundaries[self._kinematic_indices()[0]] * FT_M
        return int(np.clip(np.searchsorted(edges, altitude_m, side="right") - 1, 0, edges.size - 2))

    def sample_tracks(
        self,
        rng: np.random.Generator,
        n: int,
        duration_s: float,
        initial: Mapping[str | int, int] | None = None,
        *,
        prior: float = 0.0,
        transition_parents: str = "markov",
        reject: bool = True,
        check_altitude: bool = True,
        max_batches: int = 200,
    ) -> list[IntruderTrack]:
        """Draw ``n`` independent tracks of ``duration_s`` seconds at 1 s (see :meth:`sample_track`)."""
        if duration_s < 0:
            raise ValueError(f"duration_s must be >= 0, got {duration_s}")
        steps = round(duration_s)
        accepted: list[IntruderTrack] = []
        for _ in range(max_batches):
            need = n - len(accepted)
            if need <= 0:
                break
            batch = self._track_batch(rng, max(2 * need, 8), steps, initial, prior, transition_parents)
            for track in batch:
                if not reject or self._acceptable(track, check_altitude):
                    accepted.append(track)
        if len(accepted) < n:
            raise RuntimeError(
                f"rejection sampling kept {len(accepted)} of {n} tracks after {max_batches} batches"
            )
        return accepted[:n]

    def sample_track(
        self,
        rng: np.random.Generator,
        duration_s: float,
        initial: Mapping[str | int, int] | None = None,
        *,
        prior: float = 0.0,
        transition_parents: str = "markov",
        reject: bool = True,
        check_altitude: bool = True,
    ) -> IntruderTrack:
        """Draw one intruder track: initial state from the initial network, then 1 s dynamics.

        The track starts at the origin heading north (0 rad, clockwise from north; positive turn rate
        turns right), at an altitude drawn uniformly within the sampled layer L (ft AGL -> m) and at the
        sampled airspeed v. Each second: ``speed += dv``, ``altitude += dh``, ``heading += dpsi`` and the
        position moves by the horizontal speed ``sqrt(v^2 - dh^2)`` along the heading (forward Euler, as
        ``sample2track.m``; no wind). ``initial`` presets initial bins (0-based) by label, e.g.
        ``{"G": 0, "A": 3, "L": 0}``. With ``reject`` (default) tracks are redrawn, in the spirit of
        upstream ``UncorEncounterModel.sample``/``track``, when the airspeed ever fails to exceed the
        vertical rate (upstream checks the initial draw), leaves :meth:`speed_limits_m_s`, or (with
        ``check_altitude``) the altitude leaves :meth:`altitude_scope_m`; about 2 % of 60 s and 8 % of
        120 s tracks are redrawn. The resample rates of L and v are not used: upstream's tracks use
        only the initial L and v values.
        """
        return self.sample_tracks(
            rng,
            1,
            duration_s,
            initial,
            prior=prior,
            transition_parents=transition_parents,
            reject=reject,
            check_altitude=check_altitude,
        )[0]

    def _acceptable(self, track: IntruderTrack, check_altitude: bool) -> bool:
        lo, hi = self.speed_limits_m_s()
        if np.any(track.speed_m_s < lo) or np.any(track.speed_m_s > hi):
            return False
        if np.any(np.abs(track.vertical_rate_m_s) >= track.speed_m_s):
            return False
        if check_altitude:
            a_lo, a_hi = self.altitude_scope_m()
            return bool(np.all((track.altitude_m >= a_lo) & (track.altitude_m <= a_hi)))
        return True

    def _track_batch(
        self,
        rng: np.random.Generator,
        n: int,
        steps: int,
        initial: Mapping[str | int, int] | None,
        prior: float,
        transition_parents: str,
    ) -> list[IntruderTrack]:
        i_l, i_v, i_dv, i_dh, i_dpsi = self._kinematic_indices()
        if self.boundaries[i_l].size == 0 or self.boundaries[i_v].size == 0:
            raise ValueError("the altitude layer L and the airspeed v need boundaries to give values")
        bins, values = self.sample_initial(rng, n, initial, prior)
        dyn_vars = [t for t, _ in self.temporal_map]
        col = {v: c for c, v in enumerate(dyn_vars)}
        if not {i_dv, i_dh, i_dpsi} <= set(col):
            raise ValueError("the transition network must update dv, dh and dpsi")
        dbins = self.sample_dynamic_bins(rng, bins, steps, prior, transition_parents)
        dvals = self._dynamic_values(rng, dbins, values[:, dyn_vars])
        accel = dvals[:, :, col[i_dv]] * KNOT_M_S
        climb = dvals[:, :, col[i_dh]] * FT_PER_MIN_M_S
        turn = np.deg2rad(dvals[:, :, col[i_dpsi]])
        speed = values[:, i_v, None] * KNOT_M_S + np.concatenate(
            (np.zeros((n, 1)), np.cumsum(accel[:, :-1], 1)), 1
        )
        alt = values[:, i_l, None] * FT_M + np.concatenate((np.zeros((n, 1)), np.cumsum(climb[:, :-1], 1)), 1)
        heading = np.concatenate((np.zeros((n, 1)), np.cumsum(turn[:, :-1], 1)), 1)
        ground = np.sqrt(np.maximum(speed**2 - climb**2, 0.0))
        step_e = ground[:, :-1] * np.sin(heading[:, :-1])
        step_n = ground[:, :-1] * np.cos(heading[:, :-1])
        east = np.concatenate((np.zeros((n, 1)), np.cumsum(step_e, 1)), 1) / 1000.0
        north = np.concatenate((np.zeros((n, 1)), np.cumsum(step_n, 1)), 1) / 1000.0
        times = np.arange(steps + 1, dtype=float)
        return [
            IntruderTrack(
                times=times,
                positions_km=np.column_stack((east[m], north[m])),
                altitude_m=alt[m],
                speed_m_s=speed[m],
                heading_rad=np.mod(heading[m], 2 * np.pi),
                vertical_rate_m_s=climb[m],
                acceleration_m_s2=accel[m],
                turn_rate_rad_s=turn[m],
                initial_bins=bins[m],
            )
            for m in range(n)
        ]


@dataclass(frozen=True, eq=False)
class IntruderTrack:
    """A track at 1 s: time ``t`` state and the controls applied from ``t`` to ``t + 1``.

    ``positions_km`` is (east, north); ``heading_rad`` is clockwise from north; ``speed_m_s`` is the
    airspeed (the model's v), the horizontal speed being ``sqrt(speed^2 - vertical_rate^2)``; altitude
    is AGL. ``acceleration_m_s2``, ``vertical_rate_m_s`` and ``turn_rate_rad_s`` at index ``i`` drive the
    step from ``times[i]`` to ``times[i + 1]``.
    """

    times: np.ndarray
    positions_km: np.ndarray
    altitude_m: np.ndarray
    speed_m_s: np.ndarray
    heading_rad: np.ndarray
    vertical_rate_m_s: np.ndarray
    acceleration_m_s2: np.ndarray
    turn_rate_rad_s: np.ndarray
    initial_bins: np.ndarray

    @property
    def ground_speed_m_s(self) -> np.ndarray:
        """Horizontal speed, ``sqrt(max(speed^2 - vertical_rate^2, 0))``."""
        return np.sqrt(np.maximum(self.speed_m_s**2 - self.vertical_rate_m_s**2, 0.0))

    def _segment(self, t: float) -> tuple[int, float]:
        if not self.times[0] <= t <= self.times[-1]:
            raise ValueError(f"time {t} outside the track's [{self.times[0]}, {self.times[-1]}]")
        k = int(np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, max(self.times.size - 2, 0)))
        frac = 0.0 if self.times.size == 1 else (t - self.times[k]) / (self.times[k + 1] - self.times[k])
        return k, frac

    def position_at(self, t: float) -> tuple[np.ndarray, float]:
        """``((east_km, north_km), altitude_m)`` at time ``t``, linear between samples."""
        k, f = self._segment(t)
        k1 = min(k + 1, self.times.size - 1)
        pos = (1 - f) * self.positions_km[k] + f * self.positions_km[k1]
        return pos, float((1 - f) * self.altitude_m[k] + f * self.altitude_m[k1])

    def velocity_at(self, t: float) -> tuple[np.ndarray, float]:
        """Horizontal velocity ``(east, north)`` m/s and vertical rate m/s of the segment holding ``t``."""
        k, _ = self._segment(t)
        g = self.ground_speed_m_s[k]
        return np.array([g * np.sin(self.heading_rad[k]), g * np.cos(self.heading_rad[k])]), float(
            self.vertical_rate_m_s[k]
        )


def place_intruder(
    track: IntruderTrack,
    ownship_position_at_cpa_km: Sequence[float] | np.ndarray,
    ownship_altitude_at_cpa_m: float,
    t_cpa_s: float,
    hmd_m: float,
    vmd_m: float,
    bearing_rad: float,
    *,
    heading_at_cpa_rad: float | None = None,
) -> IntruderTrack:
    """Move an intruder track so that at ``t_cpa_s`` it sits at the given miss distances from the ownship.

    The horizontal offset from the ownship's CPA position is ``hmd_m`` in direction ``bearing_rad``
    (clockwise from north) and the vertical offset (intruder minus ownship) is ``vmd_m``. If
    ``heading_at_cpa_rad`` is given, the track is first rotated about its own position at ``t_cpa_s``
    so that its heading there is that value; otherwise only translated. Times are unchanged (the
    ownship and the intruder share the clock); ``t_cpa_s`` may fall between samples.
    """
    if hmd_m < 0:
        raise ValueError(f"hmd_m must be >= 0 (use the bearing for the side), got {hmd_m}")
    own = np.asarray(ownship_position_at_cpa_km, dtype=float)
    pos_cpa, alt_cpa = track.position_at(t_cpa_s)
    positions = track.positions_km - pos_cpa
    heading = track.heading_rad
    if heading_at_cpa_rad is not None:
        k, _ = track._segment(t_cpa_s)
        delta = heading_at_cpa_rad - track.heading_rad[k]
        c, s = np.cos(delta), np.sin(delta)
        # Clockwise rotation of (east, north) by delta: a heading h becomes h + delta.
        positions = np.column_stack(
            (positions[:, 0] * c + positions[:, 1] * s, -positions[:, 0] * s + positions[:, 1] * c)
        )
        heading = np.mod(heading + delta, 2 * np.pi)
    target = own + hmd_m / 1000.0 * np.array([np.sin(bearing_rad), np.cos(bearing_rad)])
    return IntruderTrack(
        times=track.times,
        positions_km=positions + target,
        altitude_m=track.altitude_m + (ownship_altitude_at_cpa_m + vmd_m - alt_cpa),
        speed_m_s=track.speed_m_s,
        heading_rad=heading,
        vertical_rate_m_s=track.vertical_rate_m_s,
        acceleration_m_s2=track.acceleration_m_s2,
        turn_rate_rad_s=track.turn_rate_rad_s,
        initial_bins=track.initial_bins,
    )


# Defaults of upstream's example INI (em-pairing-uncor-importancesampling Example_Inputs/*.ini), in feet.
_HMD_EDGES_FT = (-2000.0, -1000.0, -500.0, 0.0, 500.0, 1000.0, 2000.0)
_VMD_EDGES_FT = (-300.0, -200.0, -100.0, 0.0, 100.0, 200.0, 300.0)
_PROPORTIONS = (1.0, 1.0, 5.0, 5.0, 1.0, 1.0)
_HMD_EDGES_M = tuple(e * FT_M for e in _HMD_EDGES_FT)
_VMD_EDGES_M = tuple(e * FT_M for e in _VMD_EDGES_FT)
GEOMETRY_DTYPE = np.dtype(
    [
        ("hmd_m", float),
        ("vmd_m", float),
        ("t_cpa_s", float),
        ("bearing_rad", float),
        ("relative_heading_rad", float),
        ("weight", float),
    ]
)


def _piecewise_uniform(
    edges: Sequence[float], proportions: Sequence[float], name: str
) -> tuple[np.ndarray, np.ndarray]:
    e = np.asarray(edges, dtype=float)
    p = np.asarray(proportions, dtype=float)
    if e.ndim != 1 or p.shape != (e.size - 1,) or np.any(np.diff(e) <= 0) or np.any(p < 0) or p.sum() <= 0:
        raise ValueError(f"{name}: need increasing edges and one non-negative proportion per bin")
    prob = p / p.sum()
    return e, prob / np.diff(e)  # density per unit in each bin


def _density(x: np.ndarray, edges: np.ndarray, dens: np.ndarray) -> np.ndarray:
    b = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, dens.size - 1)
    return np.where((x >= edges[0]) & (x <= edges[-1]), dens[b], 0.0)


def _sample_piecewise(rng: np.random.Generator, n: int, edges: np.ndarray, dens: np.ndarray) -> np.ndarray:
    prob = dens * np.diff(edges)
    b = np.minimum(np.searchsorted(np.cumsum(prob), rng.random(n) * prob.sum(), side="right"), prob.size - 1)
    return edges[b] + rng.random(n) * (edges[b + 1] - edges[b])


def sample_geometry(
    rng: np.random.Generator,
    n: int,
    *,
    hmd_edges_m: Sequence[float] = _HMD_EDGES_M,
    hmd_proportions: Sequence[float] = _PROPORTIONS,
    vmd_edges_m: Sequence[float] = _VMD_EDGES_M,
    vmd_proportions: Sequence[float] = _PROPORTIONS,
    max_hmd_m: float = 10 * NMI_M,
    t_cpa_s: float | tuple[float, float] = 30.0,
) -> np.ndarray:
    """Draw ``n`` encounter geometries for importance-sampled risk-ratio studies (structured array).

    Fields (dtype :data:`GEOMETRY_DTYPE`): ``hmd_m`` (>= 0), ``vmd_m`` (intruder minus ownship at CPA),
    ``t_cpa_s``, ``bearing_rad``, ``relative_heading_rad`` and ``weight``. Following upstream's encounter
    generation tool, a signed HMD and the VMD are drawn from piecewise-uniform proposals (defaults: its
    example INI, bins of -2000, -1000, -500, 0, 500, 1000, 2000 ft and -300 ... 300 ft by 100 ft with
    proportions 1 1 5 5 1 1, t_cpa 30 s). The HMD sign is the side: the intruder's CPA offset lies
    perpendicular to the relative velocity, so ``bearing_rad`` is the offset direction *relative to the
    relative-velocity direction*, ``+pi/2`` or ``-pi/2``; :func:`build_encounter` turns it into a compass
    bearing once the velocities are known. ``relative_heading_rad`` (intruder heading at CPA minus the
    ownship's) is uniform. ``t_cpa_s`` may be a ``(low, high)`` range (uniform).

    ``weight`` holds the proposal corrections that do not depend on the aircraft: ``p_nom(hmd) /
    q(hmd)`` with the nominal HMD uniform on ``[-max_hmd_m, max_hmd_m]`` (upstream's 10 NM), times
    ``1 / q(vmd)``. :func:`build_encounter` multiplies in the nominal VMD density (the intruder's altitude
    density at ownship altitude + VMD) and the relative speed. Only ratios of weights matter.
    """
    he, hd = _piecewise_uniform(hmd_edges_m, hmd_proportions, "hmd")
    ve, vd = _piecewise_uniform(vmd_edges_m, vmd_proportions, "vmd")
    if max_hmd_m <= 0:
        raise ValueError(f"max_hmd_m must be > 0, got {max_hmd_m}")
    out = np.zeros(n, dtype=GEOMETRY_DTYPE)
    signed = _sample_piecewise(rng, n, he, hd)
    out["vmd_m"] = _sample_piecewise(rng, n, ve, vd)
    out["relative_heading_rad"] = rng.random(n) * 2 * np.pi
    if isinstance(t_cpa_s, tuple):
        lo, hi = t_cpa_s
        out["t_cpa_s"] = lo + (hi - lo) * rng.random(n)
    else:
        out["t_cpa_s"] = t_cpa_s
    out["hmd_m"] = np.abs(signed)
    out["bearing_rad"] = np.where(signed >= 0, np.pi / 2, -np.pi / 2)
    nominal = np.where(np.abs(signed) <= max_hmd_m, 1.0 / (2 * max_hmd_m), 0.0)
    out["weight"] = nominal / _density(signed, he, hd) / _density(out["vmd_m"], ve, vd)
    return out


@dataclass(frozen=True, eq=False)
class Encounter:
    """An intruder placed against an ownship, with the geometry and importance weight used."""

    intruder: IntruderTrack
    t_cpa_s: float
    hmd_m: float
    vmd_m: float
    bearing_rad: float
    intruder_heading_at_cpa_rad: float
    relative_speed_m_s: float
    weight: float


def build_encounter(
    rng: np.random.Generator,
    model: EncounterModel,
    ownship: Callable[[float], tuple[float, float, float]],
    geometry: np.void | Mapping[str, float],
    duration_s: float,
    *,
    intruder_start: Mapping[str | int, int] | None = None,
    condition_layer: bool = True,
    max_batches: int = 200,
) -> Encounter:
    """Sample an intruder from ``model`` and place it against ``ownship`` with one ``geometry`` row.

    ``ownship(t) -> (x_km, y_km, alt_m)`` (east, north, AGL) is any function of time, called at ``t_cpa``
    and ``t_cpa +- 0.5 s`` (its velocity at CPA is that central difference). The intruder's heading at
    CPA is the ownship's course plus ``relative_heading_rad``; its offset is perpendicular to the
    horizontal relative velocity (so that ``t_cpa_s`` is the time of horizontal CPA to first order) on
    the side given by ``bearing_rad``, at ``hmd_m``, and ``vmd_m`` above the ownship.

    With ``condition_layer`` the intruder's L is preset to the layer holding its CPA altitude (G and A
    drawn from their posterior) so that its dynamics fit that altitude; tracks leaving the model's
    altitude scope after placement, or its speed limits, are redrawn. ``intruder_start`` presets further
    bins (e.g. ``{"G": 0}``). The weight is the geometry weight times the intruder's initial-altitude
    density at the CPA altitude (the nominal VMD density) times the 3-D relative speed at CPA (encounter
    rate, upstream README); a CPA altitude outside the scope gives weight 0, the intruder then being
    drawn in the nearest layer and left outside the scope.
    """
    t_cpa = float(geometry["t_cpa_s"])
    if not 0 <= t_cpa <= round(duration_s):
        raise ValueError(f"t_cpa_s {t_cpa} outside the encounter [0, {round(duration_s)}]")
    x0, y0, h0 = ownship(t_cpa)
    xa, ya, ha = ownship(t_cpa - 0.5)
    xb, yb, hb = ownship(t_cpa + 0.5)
    own_vel = np.array([xb - xa, yb - ya]) * 1000.0  # km per s -> m/s over the 1 s difference
    own_climb = float(hb - ha)
    own_course = math.atan2(own_vel[0], own_vel[1]) if np.hypot(*own_vel) > 1e-9 else 0.0
    vmd = float(geometry["vmd_m"])
    target_alt = float(h0) + vmd
    start = dict(intruder_start or {})
    if condition_layer:
        start[_L] = model.layer_of(target_alt)
    heading2 = own_course + float(geometry["relative_heading_rad"])
    a_lo, a_hi = model.altitude_scope_m()
    for _ in range(max_batches):
        for track in model.sample_tracks(
            rng, 8, duration_s, start, check_altitude=False, max_batches=max_batches
        ):
            gs2 = track.ground_speed_m_s[track._segment(t_cpa)[0]]
            rel = gs2 * np.array([np.sin(heading2), np.cos(heading2)]) - own_vel
            rel_dir = math.atan2(rel[0], rel[1]) if np.hypot(*rel) > 1e-9 else own_course
            bearing = rel_dir + float(geometry["bearing_rad"])
            placed = place_intruder(
                track,
                (x0, y0),
                float(h0),
                t_cpa,
                float(geometry["hmd_m"]),
                vmd,
                bearing,
                heading_at_cpa_rad=heading2,
            )
            if np.all((placed.altitude_m >= a_lo) & (placed.altitude_m <= a_hi)) or not (
                a_lo <= target_alt <= a_hi
            ):
                climb2 = placed.velocity_at(t_cpa)[1]
                rel_speed = float(np.sqrt(rel @ rel + (climb2 - own_climb) ** 2))
                density = float(model.altitude_density(target_alt, intruder_start))
                return Encounter(
                    intruder=placed,
                    t_cpa_s=t_cpa,
                    hmd_m=float(geometry["hmd_m"]),
                    vmd_m=vmd,
                    bearing_rad=float(np.mod(bearing, 2 * np.pi)),
                    intruder_heading_at_cpa_rad=float(np.mod(heading2, 2 * np.pi)),
                    relative_speed_m_s=rel_speed,
                    weight=float(geometry["weight"]) * density * rel_speed,
                )
    raise RuntimeError(f"no intruder stayed within the altitude scope after {max_batches} batches")


# ---------------------------------------------------------------------- parsing helpers and loading
def _strip_time(label: str) -> str:
    return label[: -len("(t)")] if label.endswith("(t)") else label


def _parse_labels(lines: list[str], section: str) -> tuple[str, ...]:
    text = " ".join(ln for ln in lines if ln)
    labels = tuple(x.strip().strip('"').strip() for x in text.split(",")) if text else ()
    if not labels or any(not x for x in labels):
        raise ValueError(f"section '{section}': expected comma-separated quoted labels, got {text!r}")
    return labels


def _parse_numbers(lines: list[str], section: str, integer: bool) -> np.ndarray:
    text = " ".join(lines)
    try:
        values = np.array(text.split(), dtype=float)
    except ValueError:
        bad = next(t for t in text.split() if not re.fullmatch(r"[-+0-9.eE]+", t))
        raise ValueError(f"section '{section}': {bad!r} is not a number") from None
    if integer:
        if np.any(values != np.round(values)):
            raise ValueError(f"section '{section}': expected integers")
        values = values.astype(np.int64)
    return _readonly(values)


def _parse_matrix(lines: list[str], n: int, section: str) -> np.ndarray:
    rows = [ln for ln in lines if ln]
    if len(rows) != n:
        raise ValueError(f"section '{section}': expected {n} rows (one per label), got {len(rows)}")
    parsed = [_parse_numbers([ln], section, integer=True) for ln in rows]
    if any(row.size != n for row in parsed):
        raise ValueError(f"section '{section}': every row needs {n} entries")
    g = np.array(parsed, dtype=np.int64)
    if np.any((g != 0) & (g != 1)):
        raise ValueError(f"section '{section}': entries must be 0 or 1")
    if np.any(np.diag(g)):
        raise ValueError(f"section '{section}': the graph has a cycle (a variable is its own parent)")
    return _readonly(g.astype(bool))


def _split_counts(
    lines: list[str], g: np.ndarray, r: np.ndarray, first: int, section: str
) -> tuple[np.ndarray, ...]:
    flat = _parse_numbers(lines, section, integer=False)
    sizes = [int(np.prod(r[g[:, i]])) * int(r[i]) if i >= first else 0 for i in range(r.size)]
    if flat.size != sum(sizes):
        raise ValueError(
            f"section '{section}': expected {sum(sizes)} counts (sum over variables of r_i * prod "
            f"r_parents), got {flat.size}"
        )
    out, offset = [], 0
    for i, size in enumerate(sizes):
        # MATLAB fills an r_i x q_i matrix column-major: bin fastest, hence (q_i, r_i) row-major here.
        out.append(_readonly(flat[offset : offset + size].reshape(-1, int(r[i])).copy()))
        offset += size
    return tuple(out)


def _draw(cumulative: np.ndarray, rows: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    # select_random: the first bin whose cumulative weight reaches u * total (all-zero row -> bin 0).
    c = cumulative[rows]
    u = rng.random(rows.shape[0]) * c[:, -1]
    return (c < u[:, None]).sum(axis=1)


@lru_cache(maxsize=8)
def _load_cached(path: str) -> EncounterModel:
    return EncounterModel.load(path)


def model_path(name_or_path: str | Path) -> Path:
    """The file of a vendored model named ``name_or_path`` (``"fwse"``, ``"1200code"``, or a vendored
    file's name), else of the model file at that path; ValueError when there is neither."""
    key = str(name_or_path)
    if key in _MODEL_FILES:
        return _DATA_DIR / _MODEL_FILES[key]
    stem = key[:-4] if key.endswith(".txt") else key
    if (_DATA_DIR / f"{stem}.txt").is_file() and not Path(key).is_file():
        return _DATA_DIR / f"{stem}.txt"
    path = Path(name_or_path)
    if not path.is_file():
        raise ValueError(f"no model named {key!r} (known: {', '.join(_MODEL_FILES)}) and no such file")
    return path.resolve()


def load_model(name_or_path: str | Path) -> EncounterModel:
    """Load a vendored model by name (``"fwse"``, ``"1200code"``) or any model file by path (cached)."""
    return _load_cached(str(model_path(name_or_path)))
