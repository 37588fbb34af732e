"""Rail profile decisions on hand-built ``profile_damage`` blocks (the shape of the forecast's
block, docs/interfaces.md#forecast) whose damage grows linearly, so that every due MGT is known
by hand from the bundled limits and regime (read here from the config, the arithmetic done here):
weld repairs every L/a MGT and the crossing replaced after the allowed repairs; grinding every
R/r MGT, each pass adding its depth x width to the worn area until the switch rail is replaced;
the 5-95 % band from the rate spread; the limits' and regime's validation; and the hook through
``run_plan`` / ``compare`` with an injected block."""
from __future__ import annotations

import datetime as dt
import math
from pathlib import Path

import numpy as np
import pytest

from turnout_twin.config import ConfigError
from turnout_twin.plan import load_limits, load_regime
from turnout_twin.plan.profile import BlockError, profile_block_of, profile_plan

Z95 = 1.6448536269514722


@pytest.fixture(scope="module")
def bundled():
    lim = load_limits("default", speed_kmh=100.0)
    reg = load_regime("condition_based", known_limits=tuple(lim.names()), profile_limits=lim.profile_limit_map())
    assert reg.rail_profile is not None
    return lim, reg


def _date(mgt: float) -> str:
    return (dt.date(2027, 1, 1) + dt.timedelta(days=round(mgt * 10))).isoformat()


def _block(grid: np.ndarray, **rails: dict[str, np.ndarray]) -> dict:
    return {"sections": [{"rail": rail.split("__")[0], "x_m": 0.6, **{k: v.tolist() for k, v in cols.items()}}
                         for rail, cols in rails.items()], "max_location_m_after_intersection": 0.62}


def test_weld_repairs_every_l_over_a_then_the_crossing_is_replaced(bundled) -> None:
    lim, reg = bundled
    a = 0.5                                                      # mm of nose height lost per MGT
    L = lim.profile_limit_map()["crossing_nose_height_loss_al"].value
    n = reg.rail_profile.get("crossing_replacement").after_weld_repairs
    grid = np.linspace(0.0, 40.0, 41)
    block = _block(grid, crossing_nose={"height_loss_mm": a * grid})
    horizon = (n + 1) * L / a + 1.0
    out = profile_plan(block, grid, lim.profile_limits, reg.rail_profile, horizon_mgt=horizon, date_of=_date)
    kinds = [e["kind"] for e in out["interventions"]]
    assert kinds == ["weld_repair"] * n + ["crossing_replacement"]
    # every repair builds the nose back: the next is L / a later
    for k, e in enumerate(out["interventions"], start=1):
        assert e["mgt"] == pytest.approx(k * L / a, abs=1e-4)
    assert out["interventions"][-1]["trigger"].endswith(f"after {n} weld repairs")
    # the band: a lognormal rate factor of cv -> due at m / exp(+-1.645 sigma)
    sig = math.sqrt(math.log1p(reg.rail_profile.rate_cv ** 2))
    first = out["interventions"][0]
    assert first["mgt_p05"] == pytest.approx(L / a / math.exp(Z95 * sig), abs=1e-4)
    assert first["mgt_p95"] == pytest.approx(L / a * math.exp(Z95 * sig), abs=1e-4)
    assert first["date"] == _date(L / a) and first["where"] == ["crossing_nose"]
    # without intervention: the AL at L / a, the IL (6 mm in the file) at IL / a
    rows = {r["name"]: r for r in out["profile_limits"]}
    il = lim.profile_limit_map()["crossing_nose_height_loss_il"].value
    assert rows["crossing_nose_height_loss_il"]["reached_mgt"]["p50"] == pytest.approx(il / a, abs=1e-4)
    assert rows["crossing_nose_height_loss_al"]["x_m"] == 0.6


def test_grinding_resets_rcf_and_adds_its_depth_until_the_switch_rail_is_replaced(bundled) -> None:
    lim, reg = bundled
    r, w = 0.1, 2.0                       # RCF index per MGT, worn area mm^2 per MGT
    grind = reg.rail_profile.get("grinding")
    R = lim.profile_limit_map()["switch_rail_rcf_index_al"].value
    A = lim.profile_limit_map()["switch_rail_wear_area_al"].value
    step, add = R / r, grind.depth_mm * grind.ground_width_mm
    grid = np.linspace(0.0, 100.0, 101)
    block = _block(grid, switch_rail={"rcf_index": r * grid, "wear_area_mm2": w * grid,
                                      "shape_change_area_mm2": 2.0 + 0 * grid})
    # by hand: after k passes (at k step) the worn area is w m + k add; the first m where it reaches A
    due = math.inf
    for k in range(0, 100):
        lo, hi = k * step, (k + 1) * step
        m = max(lo, (A - k * add) / w)
        if m < hi - 1e-12:
            due = m
            break
    grinds_before = int(math.floor(due / step + 1e-9))
    out = profile_plan(block, grid, lim.profile_limits, reg.rail_profile, horizon_mgt=due + 0.5 * step, date_of=_date)
    ev = out["interventions"]
    assert [e["kind"] for e in ev[:grinds_before + 1]] == ["grinding"] * grinds_before + ["switch_rail_replacement"]
    for k in range(grinds_before):
        assert ev[k]["mgt"] == pytest.approx((k + 1) * step, abs=1e-4)
    assert ev[grinds_before]["mgt"] == pytest.approx(due, abs=1e-4)
    assert ev[grinds_before]["trigger"] == "switch_rail_wear_area_al"


def test_bad_blocks_are_named(bundled) -> None:
    lim, reg = bundled
    grid = np.linspace(0.0, 4.0, 5)
    with pytest.raises(BlockError, match=r"sections\[0\]\.height_loss_mm: expected 5 values"):
        profile_plan({"sections": [{"rail": "crossing_nose", "height_loss_mm": [0.0, 1.0]}]}, grid,
                     lim.profile_limits, reg.rail_profile, horizon_mgt=4.0, date_of=_date)
    with pytest.raises(BlockError, match="expected a rail"):
        profile_plan({"sections": [{"rail": "frog"}]}, grid, lim.profile_limits, reg.rail_profile, horizon_mgt=4.0,
                     date_of=_date)
    assert profile_block_of({"mgt": [0.0, 1.0]}) is None


def _with(tmp_path: Path, kind: str, old: str, new: str) -> Path:
    src = Path(__file__).resolve().parents[1] / "config" / kind / ("default.yaml" if kind == "limits"
                                                                    else "condition_based.yaml")
    text = src.read_text(encoding="utf-8")
    assert old in text
    p = tmp_path / f"{kind}.yaml"
    p.write_text(text.replace(old, new, 1), encoding="utf-8")
    return p


@pytest.mark.parametrize("old, new, expect", [
    ("    height_loss:\n      alert_mm: 3.0", "    height_los:\n      alert_mm: 3.0", "height_los"),
    ("      intervention_mm: 8.0 ", "      intervention_mm: 4.0 ", "alert < intervention"),
    ("  switch_rail:\n    side_wear:", "  frog_rail:\n    side_wear:", "frog_rail"),
])
def test_bad_profile_limits_name_the_key(tmp_path, old, new, expect) -> None:
    with pytest.raises(ConfigError, match=expect):
        load_limits(_with(tmp_path, "limits", old, new), speed_kmh=100.0)


@pytest.mark.parametrize("old, new, expect", [
    ("crossing_nose_rcf_index_al, wing", "crossing_nose_height_loss_al, wing", "grinding resets the RCF index"),
    ("limits: [switch_rail_side_wear_al", "limits: [crossing_nose_height_loss_al", "cannot clear"),
    ("limits: [switch_rail_side_wear_al", "limits: [switch_rail_side_wear_xx", "unknown rail profile limit"),
    ("      depth_mm: 0.3", "      depth_mmm: 0.3", "depth_mmm"),
])
def test_bad_profile_regime_names_the_key(tmp_path, bundled, old, new, expect) -> None:
    lim, _ = bundled
    with pytest.raises(ConfigError, match=expect):
        load_regime(_with(tmp_path, "regimes", old, new), known_limits=tuple(lim.names()),
                    profile_limits=lim.profile_limit_map())


def test_plan_takes_the_block_of_the_forecast_document_and_lists_the_interventions(bundled) -> None:
    """run_plan with an injected forecast document (what the forecast will give it when it has the block)."""
    from turnout_twin.config import load_traffic, load_turnout
    from turnout_twin.plan.planner import PlanSettings, run_plan
    lim, reg = bundled
    t, tr = load_turnout("se_60e1_760_1in15"), load_traffic("manchester_15_profiles")
    years = 1.0
    horizon = years * tr.mgt_per_year
    L = lim.profile_limit_map()["crossing_nose_height_loss_al"].value
    a = 2.0 * L / horizon                               # two weld repairs inside the horizon: at h/2 and h
    grid = np.linspace(0.0, horizon * 1.5, 31)
    pf = {"mgt": grid.tolist(), "profile_damage": _block(grid, crossing_nose={"height_loss_mm": a * grid})}
    doc = run_plan(t, tr, limits=lim, regime=reg, settings=PlanSettings(years=years, samples=1,
                                                                         start_date=dt.date(2027, 1, 1)),
                   profile_forecast=pf)
    assert doc["rail_profile_source"] == "given"
    welds = [e for e in doc["interventions"] if e["kind"] == "weld_repair"]
    assert [e["mgt"] for e in welds] == pytest.approx([L / a, 2 * L / a], abs=1e-3)
    days = L / a / tr.mgt_per_year * 365.25
    assert welds[0]["date"] == (dt.date(2027, 1, 1) + dt.timedelta(days=days)).isoformat()
    assert welds[0]["date_p05"] < welds[0]["date"] < welds[0]["date_p95"]
    assert doc["counts"]["weld_repair"] == 2
    assert doc["first_profile_intervention"]["kind"] == "weld_repair"
    mg = [e["mgt"] for e in doc["interventions"]]
    assert mg == sorted(mg)
    assert doc["first_intervention"]["mgt"] == mg[0]
    assert doc["interventions_per_10_years"] == pytest.approx(len(mg) * 10.0 / years)


def test_compare_reports_how_a_scenario_moves_the_first_profile_intervention(bundled) -> None:
    """Two scenarios with injected blocks whose nose loses height at a and at 2a: the second's
    first weld repair comes at half the MGT, so (same traffic) at half the days."""
    from turnout_twin.config import load_traffic, load_turnout
    from turnout_twin.plan.planner import PlanSettings, compare
    from turnout_twin.plan.scenario import load_scenario
    lim, _ = bundled
    t, tr = load_turnout("se_60e1_760_1in15"), load_traffic("manchester_15_profiles")
    years = 1.0
    horizon = years * tr.mgt_per_year
    L = lim.profile_limit_map()["crossing_nose_height_loss_al"].value
    a = 1.2 * L / horizon                  # the first scenario: once, at h / 1.2; the second at h / 2.4
    grid = np.linspace(0.0, 2 * horizon, 21)
    docs = {name: {"mgt": grid.tolist(), "profile_damage": _block(grid, crossing_nose={"height_loss_mm": f * a * grid})}
            for name, f in (("baseline", 1.0), ("stiff_crossing_support", 2.0))}
    out = compare(t, tr, [load_scenario("baseline"), load_scenario("stiff_crossing_support")],
                  settings=PlanSettings(years=years, samples=1, start_date=dt.date(2027, 1, 1)),
                  profile_forecasts=docs)
    rows = {r["name"]: r for r in out["scenarios"]}
    assert rows["baseline"]["first_profile_intervention_kind"] == "weld_repair"
    assert rows["baseline"]["first_profile_intervention_mgt"] == pytest.approx(L / a, abs=1e-3)
    assert rows["stiff_crossing_support"]["first_profile_intervention_mgt"] == pytest.approx(L / (2 * a), abs=1e-3)
    d0 = dt.date(2027, 1, 1)
    day = 365.25 / tr.mgt_per_year
    expect = ((d0 + dt.timedelta(days=L / (2 * a) * day)) - (d0 + dt.timedelta(days=L / a * day))).days
    assert rows["stiff_crossing_support"]["first_profile_intervention_shift_days"] == expect < 0
    assert rows["baseline"]["first_profile_intervention_shift_days"] == 0


def test_cli_plan_with_a_profile_forecast_file(tmp_path) -> None:
    import json
    import subprocess
    import sys
    grid = np.linspace(0.0, 10.0, 11)
    f = tmp_path / "forecast.json"
    f.write_text(json.dumps({"mgt": grid.tolist(), "profile_damage": _block(grid, crossing_nose={
        "height_loss_mm": 1.0 * grid, "rcf_index": 0.2 * grid})}), encoding="utf-8")
    repo = Path(__file__).resolve().parents[1]
    env = {"PYTHONPATH": str(repo), "OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"}
    r = subprocess.run([sys.executable, "-m", "turnout_twin.cli", "plan", "--turnout", "se_60e1_760_1in15",
                        "--traffic", "manchester_15_profiles", "--years", "1", "--samples", "1",
                        "--start-date", "2027-01-01", "--profile-forecast", str(f), "--out", str(tmp_path / "out"),
                        "--json"], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    kinds = [e["kind"] for e in doc["interventions"]]
    # by hand: the RCF AL (0.5) at 2.5 MGT -> grinding, which adds its depth to the nose's height loss;
    # the height loss AL (3 mm) at 3 - depth MGT -> weld repair
    lim = load_limits("default", speed_kmh=100.0)
    grind = load_regime("condition_based").rail_profile.get("grinding")
    assert "grinding" in kinds and "weld_repair" in kinds
    g = next(e for e in doc["interventions"] if e["kind"] == "grinding")
    w = next(e for e in doc["interventions"] if e["kind"] == "weld_repair")
    assert g["mgt"] == pytest.approx(lim.profile_limit_map()["crossing_nose_rcf_index_al"].value / 0.2, abs=1e-3)
    assert w["mgt"] == pytest.approx(lim.profile_limit_map()["crossing_nose_height_loss_al"].value - grind.depth_mm,
                                     abs=1e-3)
    html = (tmp_path / "out" / "report.html").read_text(encoding="utf-8")
    assert "Rail profiles: time to each limit" in html and "weld_repair" in html
    r = subprocess.run([sys.executable, "-m", "turnout_twin.cli", "plan", "--turnout", "se_60e1_760_1in15",
                        "--traffic", "manchester_15_profiles", "--years", "1", "--profile-forecast",
                        str(tmp_path / "none.json"), "--json"], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode != 0 and "none.json" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.slow
@pytest.mark.timeout(2400)
@pytest.mark.xfail(strict=True, reason="must-show of issue 30 not met: with --profile-damage the plan has the "
                                       "forecast's block (rail_profile_source 'forecast'), but its do-nothing "
                                       "forecast stops at 6.67 MGT (peak contact force 500 kN, model validity) and "
                                       "by then no profile limit is reached: nose height loss 0.69 mm at 4 MGT "
                                       "(alert 3 mm, weld repair), RCF index 0.062 (alert 0.5, grinding); the plan "
                                       "names crossing_repair and tamping only. With --crossing-model profile (1 "
                                       "sample) the do-nothing forecast runs to 29.2 MGT and the nose reaches "
                                       "1.06 mm, RCF 0.26: no profile intervention either, and no crossing_repair")
def test_six2023_ten_year_plan_names_a_crossing_profile_intervention_with_date_and_band() -> None:
    from turnout_twin.plan.commands import plan_document
    doc = plan_document("se_60e1_760_1in15", "manchester_15_profiles", years=10.0, samples=1,
                        start_date=dt.date(2027, 1, 1), profile_damage=True)
    assert doc["rail_profile_source"] == "forecast"
    crossing = [e for e in doc["interventions"] if e["kind"] in ("grinding", "weld_repair")
                and "crossing_nose" in e["where"]]
    assert crossing, doc["profile_limits"]
    first = crossing[0]
    assert first["date"] and first["date_p05"] <= first["date"] <= first["date_p95"]


def test_worst_section_per_rail_read_at_one_mgt() -> None:
    from turnout_twin.plan.profile import check_block, worst_at, worst_series
    grid = np.array([0.0, 1.0, 2.0])
    block = {"sections": [
        {"rail": "crossing_nose", "x_m": 0.3, "height_loss_mm": [0.0, 0.4, 0.5], "rcf_index": [0.0, 0.1, 0.3]},
        {"rail": "crossing_nose", "x_m": 0.6, "height_loss_mm": [0.0, 0.2, 0.9], "rcf_index": [0.0, 0.2, 0.25]},
        {"rail": "wing_rail", "x_m": 0.6, "height_loss_mm": [0.0, 0.1, None]}]}
    w = worst_series(check_block(block, grid.tolist()), grid)
    assert w["crossing_nose"]["height_loss_mm"] == [0.0, 0.4, 0.9]
    assert w["crossing_nose"]["rcf_index"] == [0.0, 0.2, 0.3]
    at = worst_at(w, 1.5)
    # between the steps the worst curve is read linearly: (0.4 + 0.9) / 2 and (0.2 + 0.3) / 2
    assert at["crossing_nose"]["height_loss_mm"] == pytest.approx(0.65)
    assert at["crossing_nose"]["rcf_index"] == pytest.approx(0.25)
    # the wing rail's block ends at 1 MGT: no value at 1.5 rather than an extrapolated one
    assert at["wing_rail"]["height_loss_mm"] is None


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_compare_with_profile_damage_sets_the_supports_side_by_side(tmp_path) -> None:
    """`compare --profile-damage` on the [Six 2023] turnout, soft against stiff rail pads at the crossing
    over half a year: each row's untreated profiles at one MGT both reach, through the CLI."""
    import json
    import subprocess
    import sys
    proc = subprocess.run([sys.executable, "-m", "turnout_twin.cli", "compare", "--turnout", "se_60e1_760_1in15",
                           "--traffic", "manchester_15_profiles", "--scenario", "soft_crossing_support",
                           "--scenario", "stiff_crossing_support", "--years", "0.5", "--profile-damage", "--json",
                           "--out", str(tmp_path / "cmp")],
                          capture_output=True, text=True, timeout=880)
    assert proc.returncode == 0, proc.stderr[-2000:]
    doc = json.loads(proc.stdout)
    soft, stiff = doc["scenarios"]
    assert soft["rail_profile_source"] == stiff["rail_profile_source"] == "forecast"
    a, b = soft["rail_profile_at_common_mgt"], stiff["rail_profile_at_common_mgt"]
    # half a year of 3.9 MGT/year (the traffic's own rate) and both read at the same MGT
    assert a["mgt"] == b["mgt"] == pytest.approx(0.5 * soft["mgt_per_year"], rel=0.02)
    for nose in (a["crossing_nose"], b["crossing_nose"]):
        # early in life plastic deformation leads wear [Six 2023]
        assert nose["shape_change_area_mm2"] > nose["wear_area_mm2"] > 0
        assert 0.05 < nose["height_loss_mm"] < 3.0
    # the pads move the P1 peak a lot (252 against 389 kN when written) and the profiles by far less
    # (nose height loss 0.551 against 0.617 mm, RCF index 0.020 against 0.030), in the order of [Six 2023]:
    # more change on the stiffer support
    assert soft["peak_contact_force_kn"] < 0.8 * stiff["peak_contact_force_kn"]
    ratio = a["crossing_nose"]["height_loss_mm"] / b["crossing_nose"]["height_loss_mm"]
    assert 0.7 < ratio < 1.0
    assert a["crossing_nose"]["rcf_index"] < b["crossing_nose"]["rcf_index"]
    assert "nose dh mm @" in proc.stderr
    # and in the report a person opens: the nose's figures per scenario in its table
    page = (tmp_path / "cmp" / "report.html").read_text()
    assert f"nose height loss, mm at {a['mgt']:g} MGT" in page
    assert f"<td>{a['crossing_nose']['height_loss_mm']:.3f}</td>" in page
    assert f"<td>{b['crossing_nose']['rcf_index']:.3f}</td>" in page


@pytest.mark.slow
@pytest.mark.timeout(1200)
def test_coupled_plan_repairs_the_evolved_nose_and_starts_its_sections_new(tmp_path):
    """plan --crossing-model profile: the crossing change the limits see is the evolved nose's height
    loss, and a crossing repair gives a new nose that runs in again. With the crossing geometry alert
    lowered to 0.3 mm (reached in the nose's first run-in) the first repair comes at the step where the
    do-nothing forecast's nose passes 0.3 mm, and the next ones after about as much traffic each; a
    repair that kept the old sections would call the next one a step later."""
    import yaml

    from turnout_twin.config.paths import config_path
    from turnout_twin.plan.commands import plan_document
    d = yaml.safe_load(config_path("limits", "default").read_text())
    d["crossing_geometry_change"].update(alert_mm=0.3, intervention_mm=2.5, immediate_action_mm=4.0)
    lim = tmp_path / "low_crossing_alert.yaml"
    lim.write_text(yaml.safe_dump(d))
    doc = plan_document("se_60e1_760_1in15", "manchester_15_profiles", years=0.1, samples=1, limits=str(lim),
                        start_date=dt.date(2027, 1, 1), crossing_model="profile")
    assert doc["crossing_model"] == "profile" and doc["rail_profile_source"] == "forecast"
    repairs = [e["mgt"] for e in doc["interventions"] if e["kind"] == "crossing_repair"]
    assert len(repairs) >= 2, doc["interventions"]
    # until the first repair the regime's run is the do-nothing forecast: the repair comes at the end of
    # the step in which the untreated nose (that forecast's own block) passes the alert
    worst = doc["rail_profile_worst"]
    grid, h = np.array(worst["mgt"]), np.array(worst["crossing_nose"]["height_loss_mm"])
    i = int(np.argmax(h >= 0.3))
    assert i > 0, h
    assert repairs[0] == pytest.approx(grid[i], abs=1e-3), (repairs, grid[i - 1:i + 1], h[i - 1:i + 1])
    gaps = np.diff([0.0] + repairs)
    assert gaps.min() > 0.5 * gaps.max(), gaps
