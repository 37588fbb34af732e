"""Recalibration of the profile-damage model to a CALIPRI series (turnout_twin.wear.recalibration, issue 30).

The series is synthetic: made by tests/synthetic_profiles.py with hidden multipliers on the
bundled wear coefficient and ratchet rate (the forward model only, materials scaled by hand),
Gaussian scan noise of a stated sigma (fixed seed), written with the CALIPRI writer and read
back through the real reader. The fit starts from the bundled values, not from the truth.

Most tests here are the fit's self-inversion on a smooth model: the series and the fit both freeze
the contact tables at the new sections (recompute_mm at its largest). That model is not the
forecast's: with stale tables the ratchet never shakes down (33 mm^2 of nose shape change at 1.2 MGT
against 2.2 mm^2 with tables that follow the profile). The must-show on the forecast's own model
(tables recomputed as the profile moves, the fit's default) is the last test (its band cluster-robust over the scanned sections).

Measured (this design, 18 noise seeds 1-5, 7, 11-22, 12 s per fit, 15 evolution runs, 4
iterations): f_C within 0.3 % of 0.6 in all 18 (sigma(ln f_C) 0.0018, |z| <= 1.92); f_k within
15 % of 1.6 in 17 of 18 (sigma(ln f_k) 0.069-0.083; errors -7.6..+9.9 %), the 18th (seed 4)
f_k = 1.169, -27 %, z = -3.0, outside its 2-sigma band. s = 0.0148-0.0153 mm against the
0.015 mm put in. Seed 7 (the test): f_k = 1.664 (+4.0 %, z 0.53), f_C = 0.6004 (z 0.34).
Noise-free: both to < 0.01 %. (A shorter series, 2 sections to 0.4 MGT, calibrated as
well over 20 seeds, std of z 0.75 and 1.0, but k only within 15 % in 35 %: wear needs MGT.)
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from synthetic_profiles import hidden_evolution, write_series  # noqa: E402

F_K, F_C = 1.6, 0.6                 # hidden multipliers on the bundled k and C
NOISE_MM = 0.015                    # CALIPRI-like scan noise (1 sigma)
MGTS = (0.0, 0.05, 0.3, 1.2)        # the surveys (MGT after the reference)
MGT_PER_YEAR = 10.0
XS = (0.4, 0.6, 0.8, 1.0)           # nose sections, m after the intersection point
FORECAST_MGT = (1.8, 2.4)
RATIO = 15.0
LOAD_N = 80e3
AXLES_PER_MGT = 1e6 / (2 * LOAD_N / 9.81 / 1e3)   # 16.3 t axles: 61,300 per MGT


@pytest.fixture(scope="module")
def setup():
    from turnout_twin.lateral.passage import wheel_set
    from turnout_twin.wear.evolution import LoadCase, crossing_sections, load_evolution_settings
    from turnout_twin.wear.recalibration import nose_tip_offset_m
    st = load_evolution_settings("default")
    wheel = wheel_set("S1002")[0][1]
    secs = crossing_sections(XS, RATIO, wheel)
    cases = [LoadCase(1.0, wheel, 0.0, np.full(len(XS), LOAD_N), 30.0, "S1002 centred")]
    return secs, cases, st, nose_tip_offset_m(RATIO)


@pytest.fixture(scope="module")
def truth(setup):
    secs, cases, st, _off = setup
    # the series' own evolution freezes the tables too (module doc), by its settings alone
    frozen = replace(st, recompute_mm=5.0)
    return hidden_evolution(secs, XS, cases, frozen, F_K, F_C, list(MGTS) + list(FORECAST_MGT), AXLES_PER_MGT)


def _series(tmp_path, truth, setup, noise_mm, seed=7):
    from turnout_twin.wear.surveys import read_profile_series
    _secs, _cases, _st, off = setup
    path = tmp_path / f"series_{noise_mm:g}.csv"
    write_series(path, [p for p, _ in truth[:len(MGTS)]], XS, tip_offset_m=off, mgts=MGTS,
                 mgt_per_year=MGT_PER_YEAR, noise_mm=noise_mm, seed=seed)
    return read_profile_series(path)


def _fit(scans, setup, frozen=True):
    from turnout_twin.wear.recalibration import ProfileModel, fit_profile_parameters
    from turnout_twin.wear.surveys import mgt_from_traffic
    secs, cases, st, off = setup
    model = ProfileModel(secs, XS, cases, st, AXLES_PER_MGT, freeze_tables=frozen)
    t0 = min(s.time_ns for s in scans)
    fit = fit_profile_parameters(scans, model, tip_offset_m=off, mgt_of=mgt_from_traffic(MGT_PER_YEAR, t0))
    return model, fit


@pytest.fixture(scope="module")
def noisy_fit(tmp_path_factory, truth, setup):
    return _fit(_series(tmp_path_factory.mktemp("noisy"), truth, setup, NOISE_MM), setup)


def test_the_series_changes_measurably(truth):
    """Not a trivial series: the nose sinks by many times the noise, mostly by plastic flow."""
    last = [r for r in truth[len(MGTS) - 1][1] if r["rail"] == "crossing_nose"]
    assert len(last) == len(XS)
    assert min(r["height_loss_mm"] for r in last) > 20 * NOISE_MM
    assert all(r["shape_change_area_mm2"] > 5 * r["wear_area_mm2"] > 0 for r in last)


def test_recovers_hidden_wear_and_ratchet_within_15pct_and_2sigma(noisy_fit):
    """The must-show of issue 30, on one series (seed 7). Over 20 seeds of the same series the
    numbers of the module docstring hold."""
    _model, fit = noisy_fit
    p = fit.parameters()
    k, c = p["wear_coefficient"], p["ratchet_rate"]
    assert k["bundled"] == pytest.approx(3.0e-5) and c["bundled"] == pytest.approx(2.0e-6)
    true_k, true_c = F_K * k["bundled"], F_C * c["bundled"]
    assert abs(k["value"] / true_k - 1) <= 0.15, p
    assert abs(c["value"] / true_c - 1) <= 0.15, p
    assert abs(k["value"] - true_k) <= 2 * k["std"], p
    assert abs(c["value"] - true_c) <= 2 * c["std"], p
    assert k["band_2sigma"][0] <= true_k <= k["band_2sigma"][1]
    assert c["band_2sigma"][0] <= true_c <= c["band_2sigma"][1]
    # s from the residuals is the scan noise: the model fits to the noise (within 5 %)
    assert fit.s_mm == pytest.approx(NOISE_MM, rel=0.05)
    assert fit.iterations <= 8
    doc = fit.to_json_dict()
    assert set(doc["parameters"]) == {"wear_coefficient", "ratchet_rate"}
    assert all({"value", "std", "unit"} <= set(v) for v in doc["parameters"].values())


def test_noise_free_series_recovers_to_1pct(tmp_path, truth, setup):
    scans = _series(tmp_path, truth, setup, 0.0)
    _model, fit = _fit(scans, setup)
    f = np.exp(fit.log_f)
    assert f[0] == pytest.approx(F_K, rel=0.01)
    assert f[1] == pytest.approx(F_C, rel=0.01)


def test_forecast_of_the_profile_change_carries_bands_holding_the_truth(noisy_fit, truth):
    from turnout_twin.wear.recalibration import forecast_band
    model, fit = noisy_fit
    fc = forecast_band(model, fit, list(FORECAST_MGT))
    assert fc["mgt"] == list(FORECAST_MGT)
    true_by = {(r["rail"], round(r["x_m"], 4)): r for r in truth[-1][1]}
    nose = [s for s in fc["sections"] if s["rail"] == "crossing_nose"]
    assert len(nose) == len(XS)
    for s in nose:
        for key in ("height_loss_mm", "shape_change_area_mm2"):
            v = s[key]
            assert all(lo <= x <= hi for lo, x, hi in zip(v["low"], v["value"], v["high"], strict=True)), s
            assert all(hi > lo for lo, hi in zip(v["low"], v["high"], strict=True)), s
            # the hidden model's change at the last forecast MGT lies in the band
            assert v["low"][-1] <= true_by[("crossing_nose", s["x_m"])][key] <= v["high"][-1], (key, s)


def _cli(*args, cwd):
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    return subprocess.run([sys.executable, "-m", "turnout_twin.cli", "profile-damage", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("case, needle", [
    ("one_survey", "one survey"),
    ("no_traffic", "no traffic"),
    ("no_crossing", "no crossing nose or wing rail"),
])
def test_bad_recalibration_inputs_are_one_clear_line(tmp_path, setup, case, needle):
    from turnout_twin.ingest.calipri import ProfileSection, write_calipri_csv
    secs = setup[0]
    prof = secs[0]
    y, z = prof.y_mm * 1e-3, prof.z_mm * 1e-3
    rail = "switch_rail" if case == "no_crossing" else "crossing_nose"
    days = [0] if case == "one_survey" else [0, 30]
    write_calipri_csv(tmp_path / "s.csv", [ProfileSection(rail, 0.35, int((1.77e9 + d * 86400) * 1e9), y, z, "t")
                                          for d in days])
    args = [str(tmp_path / "s.csv"), "--recalibrate", "--turnout", "se_60e1_760_1in15"]
    if case != "no_traffic":
        args += ["--traffic", "manchester_15_profiles"]
    r = _cli(*args, cwd=tmp_path)
    assert r.returncode != 0
    assert "Traceback" not in r.stderr
    assert needle in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) <= 2, r.stderr


def test_cli_recalibrate_writes_the_block_with_parameters_and_bands(tmp_path, setup):
    """profile-damage SCANS --recalibrate end to end (VTI load cases of the 1:15 turnout, 13 s): the
    block's shape; the values are those of its own loads and traffic rate, not the hidden ones."""
    secs, cases, st, off = setup
    xs = XS[:2]
    truth = hidden_evolution(secs[:2], xs, [replace(cases[0], load_n=cases[0].load_n[:2])],
                             replace(st, recompute_mm=5.0), F_K, F_C, (0.0, 0.05, 0.15), AXLES_PER_MGT)
    write_series(tmp_path / "s.csv", [p for p, _ in truth], xs, tip_offset_m=off, mgts=(0.0, 0.05, 0.15),
                 mgt_per_year=MGT_PER_YEAR, noise_mm=NOISE_MM, seed=7)
    r = _cli(str(tmp_path / "s.csv"), "--recalibrate", "--turnout", "se_60e1_760_1in15", "--traffic",
             "manchester_15_profiles", "--forecast-mgt", "0.5,1", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    rec = doc["recalibration"]
    assert set(rec["parameters"]) == {"wear_coefficient", "ratchet_rate"}
    for v in rec["parameters"].values():
        assert v["std"] > 0 and v["band_2sigma"][0] < v["value"] < v["band_2sigma"][1]
    assert rec["forecast"]["mgt"] == [0.5, 1.0]
    assert rec["tip_offset_m"] == pytest.approx(0.15)
    assert len(rec["surveys"]) == 3 and rec["load_cases"] > 0
    for s in rec["forecast"]["sections"]:
        v = s["height_loss_mm"]
        assert all(lo <= x <= hi for lo, x, hi in zip(v["low"], v["value"], v["high"], strict=True))
    assert doc["profile_damage"]["source"] == "measured"


@pytest.mark.slow
def test_recovers_from_the_forecasts_own_evolution_within_15pct_and_2sigma(tmp_path, setup):
    """Issue 30's must-show on the forecast's evolution (tables recomputed as the profile moves, in the
    series and the fit). Measured (seeds 7, 1, 2): f_k 1.83 / 1.68 / 1.78 for 1.6, f_C 0.606 / 0.619 /
    0.621 for 0.6; the i.i.d. band alone put seed 7's k 3.4 sigma off, the cluster-robust one 1.6."""
    secs, cases, st, _off = setup
    truth = hidden_evolution(secs, XS, cases, st, F_K, F_C, list(MGTS), AXLES_PER_MGT)
    _model, fit = _fit(_series(tmp_path, truth, setup, NOISE_MM), setup, frozen=False)
    f = np.exp(fit.log_f)
    assert abs(f[0] / F_K - 1) <= 0.15 and abs(f[1] / F_C - 1) <= 0.15, f
    z = (fit.log_f - np.log([F_K, F_C])) / fit.std_log
    assert np.all(np.abs(z) <= 2.0), z
