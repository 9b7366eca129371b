"""The encounter-model study: encounters built around a sampled closest approach, flown with and
without avoidance, NMAC and loss-of-well-clear counts, their intervals, and the backends."""

from __future__ import annotations

import dataclasses
import itertools
import json
import math

import numpy as np
import pytest
from independent_cost import seg_point_distance
from scipy.stats import binomtest

import uavpso_rs as up
from uavpso_rs import encounters as en
from uavpso_rs.cli import main
from uavpso_rs.encounter_model import FT_M, load_model
from uavpso_rs.errors import InvalidConfigError


@pytest.fixture(scope="module")
def study() -> en.EncounterStudy:
    return en.run("fwse", 6, seed=5)


@pytest.mark.parametrize(("k", "n"), [(0, 10), (3, 10), (10, 10), (17, 500)])
def test_clopper_pearson_matches_scipy_exact(k, n):
    expected = binomtest(k, n).proportion_ci(0.95, method="exact")
    assert en.clopper_pearson(k, n) == pytest.approx((expected.low, expected.high), abs=1e-12)


def test_rates_of_equal_weights_are_the_plain_proportion():
    events = np.array([True] * 7 + [False] * 93)
    r = en.rate(events, np.full(100, 3.0))
    assert r.probability == pytest.approx(0.07) and r.effective_n == pytest.approx(100.0)
    assert r.interval == pytest.approx(en.clopper_pearson(7, 100))


def test_weighted_rate_by_hand():
    # Weights 1, 1, 1, 5 with the event on the heavy one: p = 5/8;
    # var = (3 (5/8)^2 + 25 (3/8)^2) / 8^2 = 300/4096; n* = (5/8)(3/8) / var = 3.2.
    r = en.rate([False, False, False, True], [1.0, 1.0, 1.0, 5.0])
    assert r.probability == pytest.approx(0.625)
    assert r.effective_n == pytest.approx(3.2)
    assert r.interval == pytest.approx(en.clopper_pearson(0.625 * 3.2, 3.2))
    # Weights 1, 1, 2 with events T, F, T: n* = 0.75 * 0.25 / (14/256) = 3.43, capped at the 3 flown.
    assert en.rate([True, False, True], [1.0, 1.0, 2.0]).effective_n == pytest.approx(3.0)


def test_risk_ratio_interval_covers_the_truth():
    # Independent binomials, true ratio 0.1: the MOVER-R interval covers it in at least 93% of 400 draws.
    rng = np.random.default_rng(0)
    covered = 0
    for _ in range(400):
        a, b = rng.binomial(500, 0.02), rng.binomial(500, 0.2)
        lo, hi = en.ratio_interval(a / 500, en.clopper_pearson(a, 500), b / 500, en.clopper_pearson(b, 500))
        covered += lo <= 0.1 <= hi
    assert covered >= 0.93 * 400
    assert en.ratio_interval(0.1, (0.05, 0.2), 0.0, (0.0, 0.01)) == (0.0, math.inf)


def test_nmac_and_well_clear_are_simultaneous_horizontal_and_vertical():
    t = np.array([0.0, 20.0])
    uav = np.column_stack([t, [-0.5, 0.5], [0.0, 0.0], [120.0, 120.0]])  # east through the origin

    def crossing(dz: float) -> np.ndarray:
        return np.column_stack([t, [0.0, 0.0], [-0.5, 0.5], [120.0 + dz] * 2])  # north through it

    close = en.approach(uav, crossing(20.0))
    assert close.nmac and close.lowc and close.min_h_m == pytest.approx(0.0, abs=1e-9)
    assert close.min_v_m == pytest.approx(20.0)
    above = en.approach(uav, crossing(40.0))  # over 100 ft, under 250 ft
    assert not above.nmac and above.lowc
    assert not en.approach(uav, crossing(80.0)).lowc  # over 250 ft = 76.2 m
    assert en.NMAC_H_M == pytest.approx(500 * FT_M) and en.WELL_CLEAR_V_M == pytest.approx(76.2)


def test_intruders_are_placed_at_the_sampled_miss_distances():
    model = load_model("fwse")
    setup = en.EncounterSetup()
    for i in range(3):
        scenario, encounter, track = en.build(model, setup, None, 9, i)
        intruder = scenario.moving[0]
        t = encounter.t_cpa_s
        h = np.linalg.norm(track.at(t) - intruder.position_at(t)) * 1000.0
        v = intruder.altitudes_at([t])[0] - setup.altitude_m
        assert h == pytest.approx(encounter.hmd_m, abs=1e-6)
        assert v == pytest.approx(encounter.vmd_m, abs=1e-6)
        unequipped = en.unequipped_approach(track, intruder, setup.altitude_m, setup.duration_s)
        assert unequipped.min_h_m <= encounter.hmd_m + 1e-6


def test_each_encounter_replays_to_its_row(study):
    assert study.results["index"].tolist() == list(range(6))
    for row in study.results[:3]:
        i = int(row["index"])
        flight = up.simulate(study.scenario(i), study.config, seed=study.seed(i))
        again = en.equipped_approach(flight, study.setup.duration_s)
        assert (again.min_h_m, again.min_v_m, again.nmac, again.lowc) == (
            row["min_h_m"],
            row["min_v_m"],
            row["nmac"],
            row["lowc"],
        )
    assert np.all(study.results["weight"] > 0)


def test_results_are_identical_whatever_the_workers_and_batching(study):
    pooled = en.run("fwse", 6, seed=5, workers=2, batch=1)
    assert pooled.results.tobytes() == study.results.tobytes()
    other = en.run("fwse", 2, seed=6)
    assert other.results.tobytes() != study.results[:2].tobytes()


def test_results_are_identical_on_dask(study):
    on_dask = en.run("fwse", 6, seed=5, backend="dask", workers=2)
    assert on_dask.results.tobytes() == study.results.tobytes()


def test_study_rates_come_from_the_rows(study):
    r = study.results
    assert study.lowc_unequipped.events == int(r["lowc_unequipped"].sum())
    p = float((r["weight"] * r["lowc"]).sum() / r["weight"].sum())
    q = float((r["weight"] * r["lowc_unequipped"]).sum() / r["weight"].sum())
    assert study.lowc.probability == pytest.approx(p)
    if q > 0:
        assert study.lowc_risk_ratio == pytest.approx(p / q)
    lo, hi = study.lowc_risk_ratio_ci
    assert lo <= study.lowc_risk_ratio <= hi
    assert "LoWC risk ratio" in study.table()


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"count": 0}, "count"),
        ({"count": 2, "backend": "spark"}, "backend"),
        ({"count": 2, "workers": 0}, "workers"),
        ({"count": 2, "address": "tcp://x:1"}, "address"),
    ],
)
def test_bad_study_arguments_are_refused_naming_them(kwargs, field):
    with pytest.raises(InvalidConfigError, match=field):
        en.run("fwse", **kwargs)


def test_unknown_models_and_bad_setups_are_refused():
    with pytest.raises(InvalidConfigError, match="model_path"):
        en.run("no-such-model", 1)
    with pytest.raises(InvalidConfigError, match=r"setup\.t_cpa_s"):
        en.EncounterSetup(t_cpa_s=200.0)
    with pytest.raises(InvalidConfigError, match=r"setup\.uav_speed_m_s"):
        en.EncounterSetup(uav_speed_m_s=-1.0)
    with pytest.raises(InvalidConfigError, match=r"setup\.escape_altitudes_m"):
        en.EncounterSetup(escape_altitudes_m=(200.0, 40.0))
    with pytest.raises(InvalidConfigError, match=r"setup\.predictor"):
        en.EncounterSetup(predictor="crystal ball")


def test_the_command_writes_the_study_and_replayable_worst(tmp_path, capsys):
    assert (
        main(["encounters", "--count", "2", "--seed", "3", "--out", str(tmp_path), "--worst", "1", "--json"])
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    assert summary["encounters"] == 2 and summary["seed"] == 3
    rows = np.load(tmp_path / "results.npy")
    assert rows.dtype == en.RESULT_DTYPE and len(rows) == 2
    assert (tmp_path / "encounters.png").stat().st_size > 0
    (worst,) = summary["worst"]
    i = int(rows["index"][np.lexsort((rows["min_h_m"], ~rows["nmac"]))[0]])
    replay = up.simulate(up.Scenario.from_file(worst), seed=en.encounter_seed(3, i))
    assert en.equipped_approach(replay, 100.0).min_h_m == rows["min_h_m"][i]


def test_the_escape_oracle_knows_when_one_existed():
    # A blind UAV (no sensor range) meets level traffic head-on: an NMAC. Seen at the start, a
    # 0.16 km turn clears it easily; 1 s before the collision nothing moves the UAV 152 m aside
    # or 30 m up in time.
    setup = en.EncounterSetup()
    base = setup.ownship_scenario()
    t_hit = 60.0
    meet = np.array([0.03 * t_hit, 0.0])
    intruder = up.MovingObstacle(
        [[meet[0] + 0.06 * t_hit, 0.0, 120.0], [meet[0] - 0.06 * 40.0, 0.0, 120.0]],
        en.WELL_CLEAR_H_M / 1000.0,
        dt=t_hit + 40.0,
        half_height_m=en.WELL_CLEAR_V_M,
    )
    blind = dataclasses.replace(base.simulation, sensor_range_km=1e-6)
    flight = up.simulate(base.replace(moving=[intruder], simulation=blind), seed=0)
    assert en.equipped_approach(flight, setup.duration_s).nmac
    assert en.confirmed_at(flight) is None
    assert en.escape_existed(flight, setup, t_from=0.0)
    assert not en.escape_existed(flight, setup, t_from=t_hit - 1.0)


# Encounters of the 10,000-encounter study (seed 0) that the build before the depth-counting policy
# lost to an NMAC although the escape oracle found an escape at confirmation: slow, side-by-side
# intruders first seen inside well clear (277, 1122, 3228: 8-17 m/s of relative speed), a level
# intruder 29 m above at 160 m (7190), and a fast one that turns back for a second pass 5 m below
# (8085: lost with a switch asking 0.5 volume-seconds, flown clear by the climb with 0.2). Each is
# avoidable, and is now avoided.
@pytest.mark.parametrize("index", [277, 1122, 3228, 7190, 8085])
def test_slow_encounters_first_seen_inside_well_clear_avoid_the_nmac(index):
    model = load_model("fwse")
    setup = en.EncounterSetup()
    scenario, _, track = en.build(model, setup, None, 0, index)
    unequipped = en.unequipped_approach(track, scenario.moving[0], setup.altitude_m, setup.duration_s)
    assert unequipped.lowc  # a real conflict: flown as planned, it loses well clear
    flight = up.simulate(scenario, seed=en.encounter_seed(0, index))
    assert en.escape_existed(flight, setup)  # and there was a way out once the track was trusted
    assert not en.equipped_approach(flight, setup.duration_s).nmac


def test_the_loop_confirms_a_track_before_it_replans_for_it():
    model = load_model("fwse")
    setup = en.EncounterSetup()
    scenario, _, _ = en.build(model, setup, None, 0, 277)
    flight = up.simulate(scenario, seed=en.encounter_seed(0, 277))
    confirmed = en.confirmed_at(flight)
    # A track is trusted from its third measurement at the earliest (one per period from t = 0 here,
    # the intruder in range from the start).
    assert confirmed is not None and confirmed >= 2.0 * setup.period_s
    assert flight.replans and all(r.time_s >= confirmed for r in flight.replans)


def test_the_vertical_rate_prior_is_the_models_spread():
    model = load_model("fwse")
    rng = np.random.default_rng(3)
    _, values = model.sample_initial(rng, 200_000)
    rates = values[:, model.labels_initial.index(r"\dot h")] * FT_M / 60.0
    rms = float(np.sqrt(np.mean(rates**2)))
    # The exact root mean square within the sampling error of 200,000 draws (a few tenths of a %).
    assert model.vertical_rate_sigma_m_s() == pytest.approx(rms, rel=0.01)
    scenario, _, _ = en.build(model, en.EncounterSetup(), None, 0, 0)
    assert scenario.simulation.vertical_rate_sigma_m_s == model.vertical_rate_sigma_m_s()
    fixed = en.EncounterSetup(vertical_rate_sigma_m_s=4.0)
    assert en.build(model, fixed, None, 0, 0)[0].simulation.vertical_rate_sigma_m_s == 4.0
    with pytest.raises(InvalidConfigError, match=r"setup\.vertical_rate_sigma_m_s"):
        en.EncounterSetup(vertical_rate_sigma_m_s=0.0)


def test_encounters_beside_a_no_fly_zone_never_enter_it(tmp_path, capsys):
    assert (
        main(
            [
                "encounters",
                "--count",
                "4",
                "--seed",
                "2",
                "--zone",
                "1.2,0.5,0.3",
                "--out",
                str(tmp_path),
                "--json",
            ]
        )
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    assert summary["static_entries"] == 0 and summary["deepest_static_entry_m"] == 0.0
    setup = en.EncounterSetup(threats=(up.CircleThreat(1.2, 0.5, 0.3),))
    model = load_model("fwse")
    for i in range(4):
        scenario, _, _ = en.build(model, setup, None, 2, i)
        flight = up.simulate(scenario, seed=en.encounter_seed(2, i))
        # Every flown segment clears the zone, by closed-form segment-to-centre distances.
        xy = flight.uav_trajectory[:, 1:3]
        d = [seg_point_distance(a, b, np.array([1.2, 0.5])) for a, b in itertools.pairwise(xy)]
        assert min(d) >= 0.3
    assert main(["encounters", "--count", "1", "--zone", "1.2,0.5"]) == 2
    assert "--zone[0] = '1.2,0.5': must be X,Y,R" in capsys.readouterr().err
    with pytest.raises(InvalidConfigError, match=r"setup\.start"):
        en.EncounterSetup(threats=(up.CircleThreat(0.0, 0.0, 0.2),))
