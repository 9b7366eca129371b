"""Three dimensions: altitude planned over terrain, zones with floors and ceilings, climb limits.

The core's exact check is compared with an independent numpy implementation
(:mod:`uavpso_rs.reference3d`) on random terrain and paths; plans are checked by it too."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import uavpso_rs as up
from uavpso_rs import reference3d as ref
from uavpso_rs import terrain


def wall_with_a_pass() -> np.ndarray:
    """100 x 200 cells of 0.1 km: ground at 100 m rising gently (150 m over 3 km) toward x = 9 km,
    a 600 m wall across x = 8-10 km but for a pass at y = 7-8 km."""
    y, x = (np.mgrid[0:100, 0:200] + 0.5) * 0.1
    hill = 100.0 + np.maximum(0.0, 150.0 * (1.0 - np.abs(x - 9.0) / 3.0))
    wall = (x >= 8.0) & (x < 10.0) & ~((y >= 7.0) & (y < 8.0))
    return np.where(wall, 600.0, hill)


def scenario(z=None, **fields) -> up.Scenario:
    z = wall_with_a_pass() if z is None else z
    values = {
        "bounds": (0.0, 20.0, 0.0, 10.0),
        "terrain": terrain.Dem(z, 0.1),
        "agl_limits_m": (30.0, 120.0),
        "max_climb_deg": 15.0,
        "max_descent_deg": 15.0,
        "uav_speed": 0.05,
        **fields,
    }
    return up.Scenario((1.0, 2.0), (19.0, 2.0), **values)


def reference_check(sc: up.Scenario, points, altitudes, margin=0.1, vertical_margin=10.0):
    dem = sc.terrain
    zones = [
        ref.Zone(ref.Circle(t.x, t.y, t.r), t.floor_m, t.ceiling_m)
        if isinstance(t, up.CircleThreat)
        else ref.Zone(ref.Polygon(np.array(t.vertices)), t.floor_m, t.ceiling_m)
        for t in sc.threats
    ]
    return ref.check_path(
        np.column_stack([points, altitudes]),
        ref.Terrain3D(dem.elevation, dem.cell_size_km),
        sc.band_m,
        sc.max_climb_deg,
        sc.max_descent_deg,
        zones,
        sc.bounds,
        margin,
        vertical_margin,
    )


def test_bad_3d_fields_are_refused_naming_the_field():
    cases = [
        ({"terrain": "dem.tif"}, "terrain"),
        ({"agl_limits_m": (120.0, 30.0)}, "agl_limits_m"),
        ({"agl_limits_m": (-5.0, 30.0)}, "agl_limits_m"),
        ({"max_climb_deg": 0.0}, "max_climb_deg"),
        ({"max_descent_deg": 95.0}, "max_descent_deg"),
        ({"start_altitude_m": 50.0}, "start_altitude_m"),  # below the ground's 100 m + 30
        ({"goal_altitude_m": 900.0}, "goal_altitude_m"),  # above the band
        ({"bounds": (0.0, 25.0, 0.0, 10.0)}, "terrain"),  # the map is off the grid
        ({"preferred_agl_m": 150.0}, "preferred_agl_m"),  # above the band's 120 m
        ({"preferred_agl_m": math.nan}, "preferred_agl_m"),
        ({"preferred_agl_m": "high"}, "preferred_agl_m"),
    ]
    for fields, name in cases:
        with pytest.raises(up.InvalidScenarioError, match=name):
            scenario(**fields)
    with pytest.raises(up.InvalidScenarioError, match="needs terrain"):
        up.Scenario((1.0, 2.0), (19.0, 2.0), bounds=(0.0, 20.0, 0.0, 10.0), max_climb_deg=15.0)
    with pytest.raises(up.InvalidScenarioError, match=r"preferred_agl_m.*needs terrain"):
        up.Scenario((1.0, 2.0), (19.0, 2.0), bounds=(0.0, 20.0, 0.0, 10.0), preferred_agl_m=90.0)
    with pytest.raises(up.InvalidConfigError, match="weight_height"):
        up.PlannerConfig(weight_height=-1.0)
    with pytest.raises(up.InvalidScenarioError, match="floor_m"):
        up.CircleThreat(5.0, 5.0, 1.0, floor_m=300.0, ceiling_m=200.0)
    with pytest.raises(up.InvalidScenarioError, match=r"dem\.elevation"):
        terrain.Dem(np.array([[1.0, np.inf]]), 0.1)


def test_3d_scenarios_are_values_through_replace_and_pickle():
    sc = scenario(threats=[up.CircleThreat(15.0, 5.0, 1.0, ceiling_m=400.0)])
    again = pickle.loads(pickle.dumps(sc))
    assert again == sc and hash(again) == hash(sc) and again.terrain == sc.terrain
    assert sc.replace(name="x").terrain is sc.terrain and sc.replace(name="x").is_3d
    # The ground + the band's floor, and a millimetre: (1, 2) and (19, 2) lie on cell corners.
    assert sc.start_altitude == sc.goal_altitude == pytest.approx(130.001, abs=1e-9)
    assert sc.replace(start=(1.05, 2.05)).start_altitude == 130.0  # inside a cell: the floor itself
    other = scenario(z=wall_with_a_pass() + 1.0)
    assert other != sc and other.terrain != sc.terrain
    assert up.CircleThreat(1, 2, 3, ceiling_m=5.0) != up.CircleThreat(1, 2, 3)


@pytest.mark.parametrize("seed", range(6))
def test_the_cores_exact_check_agrees_with_an_independent_one(seed):
    # Random rough ground and random paths (some in the band, some not; volumes with floors and
    # ceilings): band clearance, climb and descent angles, volume clearance and the verdict agree.
    rng = np.random.default_rng(seed)
    z = rng.uniform(0.0, 80.0, (30, 40)) + np.linspace(0.0, 200.0, 40)[None, :]
    threats = [
        up.CircleThreat(1.5, 1.5, 0.4, floor_m=150.0, ceiling_m=260.0),
        up.PolygonThreat([[2.5, 0.5], [3.5, 0.6], [3.2, 1.8]], ceiling_m=220.0),
    ]
    sc = up.Scenario(
        (0.2, 0.2),
        (3.8, 2.8),
        threats,
        bounds=(0.0, 4.0, 0.0, 3.0),
        terrain=terrain.Dem(z, 0.1),
        agl_limits_m=(30.0, 250.0),
        max_climb_deg=20.0,
        max_descent_deg=25.0,
        start_altitude_m=z[2, 2] + 100.0,
        goal_altitude_m=z[28, 38] + 100.0,
    )
    limits = sc.vertical_limits(15.0, 1.0)
    for _ in range(20):
        k = rng.integers(2, 8)
        pts = rng.uniform((0.0, 0.0), (4.0, 3.0), (k, 2))
        ground = sc.ground_m(pts)
        alts = ground + rng.uniform(0.0, 300.0, k)
        band, climb, descent, volumes, failure = limits.check(pts, alts, 0.2)
        other = reference_check(sc, pts, alts, margin=0.2, vertical_margin=15.0)
        # Both grow cells by 1e-9 km against rounding: a steep segment's altitude moves by its
        # gradient over that (micrometres).
        assert band == pytest.approx(other.min_agl_clearance_m, abs=1e-4)
        assert climb == pytest.approx(other.max_climb_deg, abs=1e-9)
        assert descent == pytest.approx(other.max_descent_deg, abs=1e-9)
        expected = other.min_zone_clearance_km
        if expected >= 0.0:
            assert volumes == pytest.approx(expected, abs=1e-6)
        else:
            # Inside a polygon the core's depth is a lower bound (its sign is exact: docs/design.md).
            assert expected - 1e-9 <= volumes < 0.0
        assert other.bounds_ok and (failure is None) == other.feasible


@pytest.mark.parametrize("seed", range(3))
def test_a_plan_over_terrain_finds_the_pass_and_an_independent_check_passes_it(seed):
    sc = scenario()
    r = up.plan(sc, up.PlannerConfig(seed=seed, safety_margin=0.1))
    assert r.feasible and r.is_3d and r.status == "exact_solution"
    assert r.altitude_m.shape == (len(r.path),) and r.control_altitude_m.shape == (len(r.control_points),)
    rep = reference_check(sc, r.path, r.altitude_m)
    assert rep.feasible, rep
    assert r.min_terrain_clearance_m == pytest.approx(rep.min_agl_clearance_m, abs=1e-6)
    assert r.max_climb_deg == pytest.approx(rep.max_climb_deg, abs=1e-9) and r.max_climb_deg <= 15.0
    # The wall leaves only the pass (600 m never meets the band over the 100-250 m ground beside it).
    k = int(np.argmax(r.path[:, 0] >= 9.0))
    assert 7.0 <= r.path[k, 1] <= 8.0
    # 3-D length: at least the straight line through the pass, and the path's own.
    via = math.dist((1.0, 2.0), (9.0, 7.5)) + math.dist((9.0, 7.5), (19.0, 2.0))
    assert (
        via - 0.2 <= r.length_km == pytest.approx(ref.path_length_3d(np.column_stack([r.path, r.altitude_m])))
    )
    assert r.path[0].tolist() == [1.0, 2.0] and r.altitude_m[0] == sc.start_altitude
    assert r.altitude_m[-1] == pytest.approx(sc.goal_altitude)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_start_on_a_fine_grid_below_a_step_climbs_before_it_and_plans_feasibly(seed):
    """1 m cells (MetaBox's), climbs of 60 degrees (1.73 m a cell), the band 100-200 m: a pocket of
    ground at 0 m, 20 x 12 m, walled by 300 m ground (never crossed) but to the east, where a step
    to 90 m is crossed only between 190 and 200 m. The start, on a cell's centre 4.5 m before the
    step at 151.3 m, must first climb in a loop (out west and back): the departure search, whose
    5 m layers held no state at the start's altitude and could never be reached by a step of
    1.73 m, found none, and the plan flew the field's route as it was, into the band's floor."""
    z = np.full((60, 200), 300.0)
    z[20:32, 30:50], z[:, 50:] = 0.0, 90.0
    sc = up.Scenario(
        (0.0455, 0.0255),
        (0.1805, 0.0255),
        bounds=(0.0, 0.2, 0.0, 0.06),
        terrain=terrain.Dem(z, 0.001),
        agl_limits_m=(100.0, 200.0),
        start_altitude_m=151.3,
        goal_altitude_m=240.0,
        max_climb_deg=60.0,
        max_descent_deg=60.0,
        uav_speed=0.05,
    )
    r = up.plan(sc, up.PlannerConfig(seed=seed, safety_margin=0.0))
    assert r.feasible and r.route_known, r
    rep = reference_check(sc, r.path, r.altitude_m, margin=0.0, vertical_margin=0.0)
    assert rep.feasible, rep
    # Out west first, then over the step at 190 m or more.
    k = int(np.argmax(r.path[:, 0] >= 0.050))
    assert r.path[:k, 0].min() < 0.040 and r.altitude_m[0] == 151.3 and r.altitude_m[k] >= 190.0 - 1e-6


@pytest.mark.parametrize("seed", [1, 2])
def test_a_preferred_height_is_flown_where_the_band_allows_and_costs_what_it_strays(seed):
    """Over the test map's pass (band 30-120 m) with ``preferred_agl_m = 90``: every plan is
    feasible by the independent check and, but for the climb out of the start and the descent onto
    the goal (both at the band's floor), flies within 5 m of 90 m above the ground, a little longer
    than the plan that rides the floor; the same plan without it rides the floor (30 m)."""
    config = up.PlannerConfig(seed=seed, safety_margin=0.1)
    low = up.plan(scenario(), config)
    sc = scenario(preferred_agl_m=90.0)
    r = up.plan(sc, config)
    assert r.feasible and reference_check(sc, r.path, r.altitude_m).feasible
    agl = r.altitude_m - sc.ground_m(r.path)
    step = np.linalg.norm(np.diff(r.path, axis=0), axis=1)
    along = np.concatenate([[0.0], np.cumsum(step)])
    # 60 m at 15 degrees takes 0.22 km each way: beyond 0.5 km from either end it holds 90 m.
    inner = (along > 0.5) & (along < along[-1] - 0.5)
    assert np.all(np.abs(agl[inner] - 90.0) <= 5.0), agl[inner].min()
    low_agl = low.altitude_m - sc.ground_m(low.path)
    assert np.median(low_agl) == pytest.approx(30.0, abs=1.0)
    assert low.length_km < r.length_km < low.length_km * 1.01


@pytest.mark.parametrize("seed", [1, 2])
def test_an_end_on_a_cell_edge_at_the_default_altitude_is_reached_feasibly(seed):
    """The goal on the edge between rows of 0.1 km cells, the ground 20 m higher beyond it, at its
    default altitude (the higher ground plus the band's floor): the path climbs onto it. The exact
    check reads the higher row's band a rounding allowance before the edge, where the climb is a
    few tenths of a micrometre lower, so the default is a millimetre above the floor there; at the
    floor itself every plan failed the check by 5e-7 m."""
    z = np.where(np.mgrid[0:100, 0:200][0] >= 50, 120.0, 100.0)
    sc = scenario(z=z).replace(start=(1.05, 2.05), goal=(19.05, 5.0))
    assert sc.goal_altitude == pytest.approx(120.0 + 30.0 + 1e-3, abs=1e-9)
    assert sc.start_altitude == 100.0 + 30.0  # inside a cell: the floor itself
    r = up.plan(sc, up.PlannerConfig(seed=seed, safety_margin=0.1))
    assert r.feasible, r
    assert reference_check(sc, r.path, r.altitude_m).feasible
    assert r.altitude_m[-1] == pytest.approx(sc.goal_altitude)


def test_a_zone_is_flown_over_where_shorter_and_never_entered():
    # Flat ground at 0 m, band up to 400 m: a zone from the ground to 200 m across the whole map is
    # flown over (no way round); one that leaves room round it but reaches up to 2 km is gone round.
    flat = np.zeros((100, 200))
    band = {"agl_limits_m": (30.0, 400.0), "start_altitude_m": 50.0, "goal_altitude_m": 50.0}
    wall = up.PolygonThreat([[9.0, -1.0], [11.0, -1.0], [11.0, 11.0], [9.0, 11.0]], ceiling_m=200.0)
    sc = scenario(flat, threats=[wall], **band)
    r = up.plan(sc, up.PlannerConfig(seed=1, safety_margin=0.2))
    assert r.feasible
    over = (r.path[:, 0] >= 8.8) & (r.path[:, 0] <= 11.2)
    assert over.any() and np.all(r.altitude_m[over] >= 210.0 - 1e-6)  # ceiling + vertical margin
    assert reference_check(sc, r.path, r.altitude_m, margin=0.2).feasible
    tower = up.CircleThreat(10.0, 2.0, 1.0, ceiling_m=2000.0)
    r = up.plan(scenario(flat, threats=[tower], **band), up.PlannerConfig(seed=1, safety_margin=0.2))
    assert r.feasible
    gap = np.hypot(r.path[:, 0] - 10.0, r.path[:, 1] - 2.0) - 1.0
    assert gap.min() >= 0.2 - 1e-6  # round it, horizontally clear


def test_a_2d_plan_treats_zones_with_limits_as_unbounded():
    # The 2-D planner (no terrain) is unchanged: a zone's floor and ceiling do not change its plan.
    plain = up.Scenario.paper()
    bounded = plain.replace(threats=[up.CircleThreat(t.x, t.y, t.r, ceiling_m=500.0) for t in plain.threats])
    a = up.plan(plain, up.PlannerConfig(seed=3))
    b = up.plan(bounded, up.PlannerConfig(seed=3))
    assert np.array_equal(a.path, b.path) and a.altitude_m is None


def test_a_3d_scenario_goes_through_a_file_and_back(tmp_path):
    sc = scenario(
        threats=[
            up.CircleThreat(15.0, 5.0, 1.0, ceiling_m=400.0),
            up.PolygonThreat([[3.0, 6.0], [5.0, 6.0], [4.0, 8.0]], floor_m=150.0, ceiling_m=900.0),
        ],
        agl_limits_m=(30.0, math.inf),
        goal_altitude_m=200.0,
        preferred_agl_m=90.0,
    )
    path = sc.to_file(tmp_path / "three_d.toml")
    assert (tmp_path / "three_d.terrain.npz").is_file()
    again = up.Scenario.from_file(path)
    assert again == sc and again.terrain == sc.terrain and again.agl_limits_m == (30.0, math.inf)
    assert again.preferred_agl_m == 90.0 and sc.replace(preferred_agl_m=None) != sc
    assert "floor_m = 150.0" in path.read_text() and "[terrain]" in path.read_text()
    with pytest.raises(up.InvalidScenarioError, match="terrain"):
        sc.to_text()
    (tmp_path / "three_d.terrain.npz").unlink()
    with pytest.raises(up.InvalidScenarioError, match=r"terrain\.file"):
        up.Scenario.from_file(path)


def test_geojson_zones_carry_ed269_vertical_limits():
    # AMSL limits in feet and metres; an AGL floor converted over the footprint's lowest ground (the
    # zone never read smaller than it is); a WGS84 reference refused; written back and read again.
    origin = (47.0, 8.0, 0.0)
    sc = scenario(origin=origin)

    def zone(props, x=15.0):
        lat, lon = sc.to_geodetic([[x, 5.0]])[0]
        return {
            "type": "Feature",
            "properties": {"radius_m": 500.0, **props},
            "geometry": {"type": "Point", "coordinates": [lon, lat]},
        }

    doc = {
        "type": "FeatureCollection",
        "features": [
            zone({"upperLimit": 1000.0, "uomDimensions": "FT", "verticalReference": "AMSL"}),
            zone({"lowerLimit": 50.0, "lowerVerticalReference": "AGL", "upperLimit": 900.0}, x=9.0),
        ],
    }
    dem = sc.terrain
    ground = lambda box: dem.ground_range(box, origin)  # noqa: E731
    low_cap, agl = up.geojson.zones(doc, origin, ground)
    assert low_cap.floor_m is None and low_cap.ceiling_m == pytest.approx(304.8)
    # The footprint around (9, 5) km lies on the wall: the floor 50 m above its lowest ground there.
    lowest = dem.ground_range((8.5, 9.5, 4.5, 5.5))[0]
    assert agl.floor_m == pytest.approx(lowest + 50.0) and agl.ceiling_m == 900.0
    with pytest.raises(up.InvalidScenarioError, match="AGL limit needs the terrain"):
        up.geojson.zones(doc, origin)
    with pytest.raises(up.InvalidScenarioError, match="WGS84"):
        up.geojson.zones(
            {
                "type": "FeatureCollection",
                "features": [zone({"upperLimit": 1.0, "verticalReference": "WGS84"})],
            },
            origin,
        )
    written = sc.replace(threats=[low_cap, agl]).to_geojson()
    again = up.Scenario.from_geojson(written, terrain=dem, bounds=sc.bounds, agl_limits_m=(30.0, 120.0))
    (a, b) = again.threats
    assert a.floor_m is None and a.ceiling_m == pytest.approx(304.8)
    assert b.floor_m == pytest.approx(agl.floor_m) and b.ceiling_m == pytest.approx(900.0)


def test_the_3d_figure_shows_the_map_and_the_profile_with_a_zones_floor(tmp_path):
    from uavpso_rs import plots

    sc = scenario(threats=[up.CircleThreat(3.5, 3.6, 0.8, floor_m=300.0)])  # on the way: flown under
    r = up.plan(sc, up.PlannerConfig(seed=0))
    fig = plots.plot_plan_3d(sc, r)
    profile = fig.axes[1]  # after the map; the colour bars follow
    assert profile.get_xlabel() == "distance along the track (km)"
    low, high = profile.get_ylim()
    assert low <= float(np.min(r.altitude_m)) and high >= float(np.max(r.altitude_m))
    # The altitude line is the plan's profile, along the track's horizontal length.
    line = next(ln for ln in profile.get_lines() if ln.get_label() == "planned altitude")
    horizontal = float(np.sum(np.hypot(*np.diff(r.path, axis=0).T)))
    assert line.get_xdata()[-1] == pytest.approx(horizontal, rel=1e-9)
    assert any(c.get_label() == "zone" for c in profile.collections)  # the track is under the zone
    out = plots.save(fig, tmp_path / "p.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="3-D"):
        plots.plot_plan_3d(up.Scenario.paper(), up.plan(up.Scenario.paper(), up.PlannerConfig(seed=0)))


def test_the_named_3d_scenario_flies_over_one_zone_and_under_the_other():
    sc = up.named_scenario("jacksboro-3d")
    assert sc.is_3d and sc.origin is not None and all(t.bounded for t in sc.threats)
    r = up.plan(sc, up.PlannerConfig(seed=1))
    assert r.feasible
    # Sampled independently of the core: every 10 m along the track, the altitude linear per segment.
    pts, alts = [], []
    for a, b, za, zb in zip(r.path[:-1], r.path[1:], r.altitude_m[:-1], r.altitude_m[1:], strict=True):
        n = max(2, math.ceil(float(np.hypot(*(b - a))) / 0.01) + 1)
        f = np.linspace(0.0, 1.0, n)[:, None]
        pts.append(a + f * (b - a))
        alts.append(za + f[:, 0] * (zb - za))
    pts, alts = np.vstack(pts), np.concatenate(alts)
    assert np.all(alts - sc.ground_m(pts) >= sc.band_m[0] - 1e-6)
    assert np.all(alts - sc.ground_m(pts) <= sc.band_m[1] + 1e-6)
    over, under = sc.threats
    margin = up.PlannerConfig().vertical_margin_m

    def inside(zone: up.CircleThreat) -> np.ndarray:
        return np.hypot(pts[:, 0] - zone.x, pts[:, 1] - zone.y) <= zone.r

    # The track crosses both footprints: over the ceiling in one, under the floor in the other.
    assert inside(over).any() and np.all(alts[inside(over)] >= over.ceiling_m + margin - 1e-6)
    assert inside(under).any() and np.all(alts[inside(under)] <= under.floor_m - margin + 1e-6)


@pytest.mark.parametrize("seed", range(5))
def test_a_3d_plan_with_a_turn_radius_turns_no_tighter_over_the_pass(seed):
    sc = scenario(min_turn_radius_km=0.5)
    r = up.plan(sc, up.PlannerConfig(seed=seed, safety_margin=0.1))
    assert r.feasible and r.smoothing == "fillet" and r.turn_radius_limit_km == 0.5
    assert r.min_turn_radius_km >= 0.5 * (1 - 1e-9)
    assert reference_check(sc, r.path, r.altitude_m).feasible


def test_a_3d_plan_that_cannot_turn_wide_enough_over_the_pass_says_so():
    # The search does not know the radius: its plan hugs the guide, whose corners at the pass
    # admit no 2 km fillet inside the band (it found one on 5 of 10 seeds when its blocks wandered
    # off the guide, before they were scored by the guide's own rest). It must say so, not fly it.
    sc = scenario(min_turn_radius_km=2.0)
    for seed in range(3):
        r = up.plan(sc, up.PlannerConfig(seed=seed, safety_margin=0.1))
        if r.feasible:
            assert r.min_turn_radius_km >= 2.0 * (1 - 1e-9)
            assert reference_check(sc, r.path, r.altitude_m).feasible
        else:
            assert "turn_radius_infeasible" in r.reason


@pytest.mark.parametrize(("band", "climb"), [((30.0, 120.0), 4.0), ((30.0, 300.0), 6.0)])
def test_a_3d_plan_is_never_feasible_with_a_turn_tighter_than_its_limit(band, climb):
    # Over Jacksboro the fillets of a terrain-following route may admit no profile in the band; the
    # control polygon, whose corners break any radius, used to stand in for them, called feasible.
    dem = terrain.jacksboro_dem()
    local = terrain.Dem(dem.elevation, dem.cell_size_km)
    width, height = local.extent_km
    sc = up.Scenario(
        (2.0, 2.0) if climb == 6.0 else (0.5, 15.55),
        (26.0, 16.0) if climb == 6.0 else (29.5, 15.55),
        bounds=(0.0, width, 0.0, height),
        terrain=local,
        agl_limits_m=band,
        max_climb_deg=climb,
        max_descent_deg=climb,
        uav_speed=0.0514,
        min_turn_radius_km=0.75,
    )
    r = up.plan(sc, up.PlannerConfig(seed=1))
    if r.feasible:
        assert r.min_turn_radius_km >= 0.75 * (1 - 1e-9) and r.smoothing in ("fillet", "rounded route")
        assert reference_check(sc, r.path, r.altitude_m, margin=0.0).feasible
    else:
        assert r.status == up.PlannerStatus.INFEASIBLE and "turn_radius_infeasible" in r.reason


def test_the_real_time_loop_refuses_a_3d_scenario_rather_than_fly_it_unchecked_in_2d():
    # The loop plans the horizontal problem: over the wall it would neither see the ground nor the
    # band, and would report the flight safe.
    sc = scenario()
    for fly in (lambda: up.simulate(sc, seed=1), lambda: up.RealtimePlanner(sc, seed=1)):
        with pytest.raises(up.InvalidScenarioError, match=r"scenario\.terrain = a DEM of \(\d+, \d+\) cells"):
            fly()
    # The same scenario without its terrain is the loop's 2-D problem, and flies.
    flat = sc.replace(terrain=None, agl_limits_m=None, max_climb_deg=None, max_descent_deg=None)
    assert up.RealtimePlanner(flat, seed=1).scenario is flat
