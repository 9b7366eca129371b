"""Terrain pre-treatment (the paper's section V): the parts of a digital elevation map above the
flight altitude become elliptical threats.

Danger cells are those whose elevation exceeds ``altitude - clearance``. Each connected region of
danger cells (8-connected: cells touching at a corner block a straight path through that corner) is
fitted with the minimum-volume ellipse of its cells' corners (Khachiyan's algorithm on the corners'
convex hull), then scaled so that every corner lies inside it: the ellipse contains the whole region.
A region whose ellipse wastes too much area (``max_overhead`` times the region's own area) is split in
two across its major axis, recursively, while that shrinks the total ellipse area.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .errors import InvalidScenarioError
from .scenario import EllipseThreat

FloatArray = npt.NDArray[np.float64]

# Inflation of each fitted ellipse beyond the farthest corner, against rounding.
_CONTAIN = 1.0 + 1e-9


@dataclass(frozen=True)
class TerrainReport:
    """How well the ellipses fit: danger cells and area, ellipse area (overlaps counted twice)."""

    danger_cells: int
    regions: int
    ellipses: int
    danger_area_km2: float
    ellipse_area_km2: float

    @property
    def overhead(self) -> float:
        """Ellipse area over danger area (1 would be a perfect fit)."""
        return self.ellipse_area_km2 / self.danger_area_km2 if self.danger_area_km2 else math.nan


def min_volume_ellipse(points: npt.ArrayLike, tolerance: float = 1e-2) -> tuple[FloatArray, FloatArray]:
    """Centre ``c`` and matrix ``A`` of an ellipse ``(p - c)^T A (p - c) <= 1`` containing every point:
    Khachiyan's minimum-volume enclosing ellipse, iterated until the farthest point is within
    ``tolerance`` of the ellipse (its area is then within about that fraction of the minimum), then
    scaled to contain the farthest point exactly, so containment never depends on convergence."""
    p = np.asarray(points, dtype=np.float64)
    n, d = p.shape
    q = np.vstack([p.T, np.ones(n)])
    u = np.full(n, 1.0 / n)
    for _ in range(10_000):
        x = (q * u) @ q.T
        m = np.einsum("ji,jk,ki->i", q, np.linalg.inv(x), q)
        j = int(np.argmax(m))
        if m[j] <= (d + 1.0) * (1.0 + tolerance):
            break
        step = (m[j] - d - 1.0) / ((d + 1.0) * (m[j] - 1.0))
        u = (1.0 - step) * u
        u[j] += step
    c = p.T @ u
    cov = (p.T * u) @ p - np.outer(c, c)
    a = np.linalg.inv(cov) / d
    rel = p - c
    worst = float(np.max(np.einsum("ij,jk,ik->i", rel, a, rel)))
    return c, a / (worst * _CONTAIN)


def _ellipse_of(a_matrix: FloatArray, centre: FloatArray) -> EllipseThreat:
    values, vectors = np.linalg.eigh(a_matrix)  # ascending: the first is the major axis
    major = vectors[:, 0]
    return EllipseThreat(
        float(centre[0]),
        float(centre[1]),
        float(1.0 / math.sqrt(values[0])),
        float(1.0 / math.sqrt(values[1])),
        float(math.atan2(major[1], major[0])),
    )


def _corners(cells: np.ndarray, x0: float, y0: float, dx: float, dy: float) -> FloatArray:
    """Unique corners of cells given as (row, col) pairs."""
    rows, cols = cells[:, 0], cells[:, 1]
    pts = np.concatenate([np.column_stack([cols + i, rows + j]) for i in (0, 1) for j in (0, 1)])
    pts = np.unique(pts, axis=0).astype(np.float64)
    return np.column_stack([x0 + pts[:, 0] * dx, y0 + pts[:, 1] * dy])


def _fit(
    cells: np.ndarray, x0: float, y0: float, dx: float, dy: float, max_overhead: float, depth: int
) -> list:
    from scipy.spatial import ConvexHull, QhullError  # scipy is slow to import: only when used

    corners = _corners(cells, x0, y0, dx, dy)
    try:
        hull = corners[ConvexHull(corners).vertices]
    except QhullError:  # pragma: no cover - cells always have area
        hull = corners
    centre, a = min_volume_ellipse(hull)
    e = _ellipse_of(a, centre)
    area = math.pi * e.a * e.b
    if depth >= 8 or len(cells) < 4 or area <= max_overhead * len(cells) * dx * dy:
        return [e]
    # Split across the major axis at the median cell, keep the split if it saves area.
    centres = np.column_stack([x0 + (cells[:, 1] + 0.5) * dx, y0 + (cells[:, 0] + 0.5) * dy])
    axis = np.array([math.cos(e.angle), math.sin(e.angle)])
    s = (centres - centre) @ axis
    cut = np.median(s)
    left, right = cells[s <= cut], cells[s > cut]
    if len(left) == 0 or len(right) == 0:
        return [e]
    parts = _fit(left, x0, y0, dx, dy, max_overhead, depth + 1) + _fit(
        right, x0, y0, dx, dy, max_overhead, depth + 1
    )
    if sum(math.pi * p.a * p.b for p in parts) < 0.9 * area:
        return parts
    return [e]


def _cell_size(cell_size_km: float | tuple[float, float]) -> tuple[float, float]:
    try:
        dx, dy = (cell_size_km, cell_size_km) if np.isscalar(cell_size_km) else cell_size_km  # type: ignore[misc]
        dx, dy = float(dx), float(dy)
    except (TypeError, ValueError):
        raise InvalidScenarioError(
            f"cell_size_km = {cell_size_km!r}: must be a number or a pair (dx, dy)"
        ) from None
    for name, v in (("dx", dx), ("dy", dy)):
        if not (math.isfinite(v) and v > 0):
            raise InvalidScenarioError(f"cell_size_km.{name} = {v!r}: must be finite and > 0")
    return dx, dy


def threats_from_dem(
    elevation: npt.ArrayLike,
    cell_size_km: float | tuple[float, float],
    altitude: float,
    origin: tuple[float, float] = (0.0, 0.0),
    clearance: float = 0.0,
    max_overhead: float = 2.5,
) -> list[EllipseThreat]:
    """Elliptical threats covering every cell of ``elevation`` (rows along y, row 0 at ``origin``'s y)
    above ``altitude - clearance``. Cell (i, j) covers [x0 + j dx, x0 + (j+1) dx] x [y0 + i dy,
    y0 + (i+1) dy]; every danger cell, corners included, lies inside a returned ellipse."""
    return terrain_report(elevation, cell_size_km, altitude, origin, clearance, max_overhead)[0]


def terrain_report(
    elevation: npt.ArrayLike,
    cell_size_km: float | tuple[float, float],
    altitude: float,
    origin: tuple[float, float] = (0.0, 0.0),
    clearance: float = 0.0,
    max_overhead: float = 2.5,
) -> tuple[list[EllipseThreat], TerrainReport]:
    """``threats_from_dem`` and its :class:`TerrainReport`."""
    return _threats(elevation, cell_size_km, altitude, origin, clearance, max_overhead)


def _threats(elevation, cell_size_km, altitude, origin, clearance, max_overhead):  # noqa: ANN001
    try:
        z = np.asarray(elevation, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidScenarioError(f"elevation = {elevation!r}: must be a 2-D array of numbers") from None
    if z.ndim != 2 or z.size == 0:
        raise InvalidScenarioError(f"elevation: shape {z.shape}: must be a non-empty 2-D array")
    if not np.all(np.isfinite(z)):
        raise InvalidScenarioError("elevation: must be finite everywhere (fill no-data cells first)")
    dx, dy = _cell_size(cell_size_km)
    for name, v in (("altitude", altitude), ("clearance", clearance), ("max_overhead", max_overhead)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InvalidScenarioError(f"{name} = {v!r}: must be a finite number")
    if max_overhead < 1:
        raise InvalidScenarioError(f"max_overhead = {max_overhead!r}: must be >= 1")
    x0, y0 = float(origin[0]), float(origin[1])
    danger = z > altitude - clearance
    from scipy import ndimage  # scipy is slow to import: only when used

    labels, count = ndimage.label(danger, structure=np.ones((3, 3), dtype=int))
    threats: list[EllipseThreat] = []
    for k in range(1, count + 1):
        cells = np.argwhere(labels == k)
        threats += _fit(cells, x0, y0, dx, dy, float(max_overhead), 0)
    report = TerrainReport(
        danger_cells=int(danger.sum()),
        regions=int(count),
        ellipses=len(threats),
        danger_area_km2=float(danger.sum()) * dx * dy,
        ellipse_area_km2=float(sum(math.pi * t.a * t.b for t in threats)),
    )
    return threats, report


@dataclass(frozen=True)
class Dem:
    """An elevation grid in local km: ``elevation`` rows along +y from ``origin``, ``cell_size_km``
    (dx, dy), and the geodetic coordinates of ``origin`` (lat, lon in degrees) when known."""

    elevation: FloatArray
    cell_size_km: tuple[float, float]
    origin_latlon: tuple[float, float] | None = None

    @property
    def extent_km(self) -> tuple[float, float]:
        """Width and height of the grid."""
        return self.elevation.shape[1] * self.cell_size_km[0], self.elevation.shape[0] * self.cell_size_km[1]


def load_dem(file: object) -> Dem:
    """A DEM from an ``.npz``: either ``elevation`` (rows along +y) with ``cell_size_km`` (a number
    or a pair), or a geographic grid as matplotlib ships (``elevation``, ``dx``, ``dy`` in degrees,
    ``xmin`` the western longitude, ``ymin``/``ymax`` the latitudes of the first and last rows),
    converted to local km with WGS-84 cell sizes at the grid's centre."""
    import pymap3d

    try:
        data = np.load(file) if not hasattr(file, "files") else file
    except (OSError, ValueError) as exc:
        raise InvalidScenarioError(f"dem = {file!r}: cannot be read ({exc})") from None
    if "elevation" not in data.files:
        raise InvalidScenarioError(f"dem.elevation: missing (keys: {', '.join(data.files)})")
    z = np.asarray(data["elevation"], dtype=np.float64)
    if "cell_size_km" in data.files:
        size = np.atleast_1d(np.asarray(data["cell_size_km"], dtype=np.float64))
        dx, dy = (float(size[0]), float(size[-1]))
        return Dem(z, _cell_size((dx, dy)))
    for key in ("dx", "dy", "xmin", "ymin", "ymax"):
        if key not in data.files:
            raise InvalidScenarioError(f"dem.{key}: missing (give cell_size_km, or a geographic grid)")
    first, last = float(data["ymin"]), float(data["ymax"])
    if first > last:  # stored north to south: flip so row 0 is the southern edge
        z = z[::-1]
    south, north = sorted((first, last))
    west = float(data["xmin"])
    dlon, dlat = float(data["dx"]), float(data["dy"])
    lat_mid = 0.5 * (south + north)
    lon_mid = west + 0.5 * z.shape[1] * dlon
    e, _, _ = pymap3d.geodetic2enu(lat_mid, lon_mid + dlon, 0.0, lat_mid, lon_mid, 0.0)
    _, n, _ = pymap3d.geodetic2enu(lat_mid + dlat, lon_mid, 0.0, lat_mid, lon_mid, 0.0)
    return Dem(z, (float(e) / 1000.0, float(n) / 1000.0), (south, west))


def jacksboro_dem() -> Dem:
    """matplotlib's real DEM (3 arc-second grid, north-east Tennessee, 236-1076 m), in local km: its
    rows, stored north to south, are flipped so row 0 is the southern edge; cell sizes come from the
    WGS-84 ellipsoid at the grid's centre (about 74.6 m east, 92.5 m north)."""
    from matplotlib import cbook

    return load_dem(cbook.get_sample_data("jacksboro_fault_dem.npz"))


JACKSBORO_ALTITUDE_M = 800.0


def jacksboro_scenario(altitude_m: float = JACKSBORO_ALTITUDE_M) -> tuple:
    """The ``jacksboro`` scenario: matplotlib's real DEM flown west to east at ``altitude_m`` (800 m by
    default: the ridges of the Jacksboro fault above it become 54 elliptical threats). Start and goal
    are 0.5 km inside the west and east edges, at the first height from the middle that is clear.
    Returns ``(scenario, dem)``."""
    from .scenario import Scenario

    dem = jacksboro_dem()
    width, height = dem.extent_km
    threats = threats_from_dem(dem.elevation, dem.cell_size_km, altitude_m)
    for y in sorted(np.arange(1.0, height - 1.0, 0.5), key=lambda v: abs(v - height / 2)):
        try:
            sc = Scenario(
                start=(0.5, float(y)),
                goal=(width - 0.5, float(y)),
                threats=threats,
                bounds=(0.0, width, 0.0, height),
                uav_speed=0.05,
                name="jacksboro",
            )
        except InvalidScenarioError:
            continue
        return sc, dem
    raise InvalidScenarioError("jacksboro: no clear start and goal")  # pragma: no cover
