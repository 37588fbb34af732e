"""The forecast's rail profile evolution (turnout_twin.wear.evolution, forecast/profile_damage.py), issue 30."""
from __future__ import annotations

import numpy as np
import pytest

from turnout_twin.config.errors import ConfigError
from turnout_twin.interfaces import RAIL_NAMES

SERIES = ("wear_area_mm2", "shape_change_area_mm2", "height_loss_mm", "side_wear_mm", "fi_surf_max", "rcf_index")


def _evolution(xs, load_kn):
    from turnout_twin.lateral.passage import wheel_set
    from turnout_twin.wear.evolution import CrossingEvolution, LoadCase, crossing_sections, load_evolution_settings
    st = load_evolution_settings("default")
    wheel = wheel_set("S1002")[0][1]
    secs = crossing_sections(xs, 15.0, wheel)
    cases = [LoadCase(0.5, wheel, -2.0, np.full(len(xs), load_kn * 1e3), 30.0, "a"),
             LoadCase(0.5, wheel, 2.0, np.full(len(xs), load_kn * 1e3), 30.0, "b")]
    return CrossingEvolution(secs, xs, cases, st)


def test_contact_tables_once_per_profile_state_not_per_passage():
    ev = _evolution((0.4, 0.8), 60.0)
    ev.advance(20.0)                       # 20 axles: far below the recompute threshold
    assert ev.contact_tables == 2          # one table set per section, at the new profile
    ev.advance(20.0)
    assert ev.contact_tables == 2          # the same profile state: the same tables
    ev.advance(20000.0)
    rec = ev.record()
    moved = max(r["max_depth_mm"] for r in rec)
    # recomputed as the profile moves (at most about once per recompute_mm of change), never per passage
    assert 2 < ev.contact_tables <= ev.updates + 2
    assert ev.contact_tables < 20040 / 100
    assert moved > ev.settings.recompute_mm


def _nose_after(axles, stages=1, **resolution):
    from dataclasses import replace

    from turnout_twin.lateral.passage import wheel_set
    from turnout_twin.wear.evolution import CrossingEvolution, LoadCase, crossing_sections, load_evolution_settings
    xs = (0.5, 0.7, 0.9)
    st = replace(load_evolution_settings("default"), sections_m=xs, **resolution)
    wheel = wheel_set("S1002")[0][1]
    ev = CrossingEvolution(crossing_sections(xs, 15.0, wheel), xs,
                           [LoadCase(1.0, wheel, 0.0, np.full(len(xs), 80e3), 27.8, "80 kN")], st)
    for _ in range(stages):
        ev.advance(axles / stages)
    nose = [r for r in ev.record() if r["rail"] == "crossing_nose"]
    return (sum(r["shape_change_area_mm2"] for r in nose), max(r["height_loss_mm"] for r in nose),
            sum(r["wear_area_mm2"] for r in nose))


def test_the_evolution_converges_in_its_resolution_and_not_with_its_calls():
    """The bundled resolution against a march 4x finer in both its step and its table recomputation (the
    reference: the same model, resolved), and the same traffic in one call or in eight. At the old
    0.1 / 0.05 mm the shape change area came out 2.5x the fine march's (4.04 against 1.62 mm^2)."""
    fine = _nose_after(40000, recompute_mm=0.0025, step_mm=0.0025)
    got = _nose_after(40000)
    staged = _nose_after(40000, stages=8)
    for g in (got, staged):
        assert g[0] == pytest.approx(fine[0], rel=0.2), (g, fine)      # shape change area
        assert g[1] == pytest.approx(fine[1], rel=0.1), (g, fine)      # height loss
        assert g[2] == pytest.approx(fine[2], rel=0.1), (g, fine)      # wear area


def test_evolution_keeps_the_plastic_area_and_wears_down():
    """The ratchet keeps the section's area (lips rise as much as the band sinks); wear only removes."""
    ev = _evolution((0.6,), 80.0)
    ev.advance(5000.0)
    s = ev.sections[0]
    dy = np.diff(s.edges_m)
    assert abs(float(np.sum(s.plastic_m * dy))) < 1e-6 * float(np.sum(np.abs(s.plastic_m) * dy)) + 1e-15
    assert np.all(s.wear_m >= -1e-15) and float(np.sum(s.wear_m * dy)) > 0
    assert ev.record()[0]["shape_change_area_mm2"] > 0


@pytest.mark.parametrize("body, key", [
    ("lateral_weights: [1.0]\n", "lateral_weights"),
    ("step_mm: -1\n", "step_mm"),
    ("typo: 1\n", "typo"),
])
def test_bad_profile_damage_config_names_the_key(tmp_path, body, key):
    from turnout_twin.config.paths import config_path
    from turnout_twin.wear.evolution import load_evolution_settings
    src = config_path("profile_damage", "default").read_text()
    lines = [ln for ln in src.splitlines(keepends=True) if not ln.startswith(body.split(":")[0] + ":")]
    f = tmp_path / "bad.yaml"
    f.write_text("".join(lines) + body)
    with pytest.raises(ConfigError, match=key):
        load_evolution_settings(f)


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_forecast_block_has_the_interface_shape_and_off_keeps_the_forecast():
    from turnout_twin.forecast.commands import forecast_document
    off = forecast_document("se_60e1_760_1in15", "manchester_15_profiles", 0.3, samples=1)
    on = forecast_document("se_60e1_760_1in15", "manchester_15_profiles", 0.3, samples=1, profile_damage=True)
    assert "profile_damage" not in off
    block = on.pop("profile_damage")
    for d in (on, off):
        d.pop("wall_time_s")
    assert on == off                        # the option only adds the block
    n = len(on["mgt"])
    assert block["sections"]
    for s in block["sections"]:
        assert s["rail"] in RAIL_NAMES and 0.0 < s["x_m"] < 2.0
        for k in SERIES:
            assert len(s[k]) == n and all(np.isfinite(s[k]))
        assert s["wear_area_mm2"][0] == 0.0 and s["shape_change_area_mm2"][0] == 0.0
        assert all(b >= a - 1e-9 for a, b in zip(s["wear_area_mm2"], s["wear_area_mm2"][1:]))
    assert any(s["rail"] == "crossing_nose" for s in block["sections"])
    assert any(s["shape_change_area_mm2"][-1] > 0 for s in block["sections"])
    assert 0.0 < block["max_location_m_after_intersection"] < 2.0
    # contact tables per profile state: far fewer than the passages' wheel contacts
    assert block["contact_tables"] < block["updates"] + len(block["sections"])
    # the plan's reader takes the block as it is
    from turnout_twin.plan.profile import check_block
    check_block(block, on["mgt"])


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_profile_crossing_model_feeds_the_evolved_nose_back_to_the_vti():
    """--crossing-model profile: the loop's crossing change is the evolved nose's height loss at every
    step, it raises the 250 Hz peak beyond what the settlement alone does, and the sections evolve as
    they would after the forecast on the same loads."""
    from turnout_twin.config import load_traffic, load_turnout
    from turnout_twin.forecast.loop import forecast
    from turnout_twin.forecast.profile_damage import ProfileCoupling, profile_damage_block
    t, tr = load_turnout("se_60e1_760_1in15"), load_traffic("manchester_15_profiles")
    coupled = forecast(t, tr, _COUPLED_MGT, samples=1, dip_groups=1, crossing_profiles=ProfileCoupling.factory(t, tr))
    settled = forecast(t, tr, _COUPLED_MGT, samples=1, dip_groups=1, evolve_crossing=False)
    block = coupled.profile_damage
    assert coupled.crossing_model == "profile" and block["fed_back_to_vti"] is True
    nose = np.max([s["height_loss_mm"] for s in block["sections"] if s["rail"] == "crossing_nose"], axis=0)
    assert nose.size == coupled.mgt.size and nose[-1] > 0.05
    assert coupled.crossing_change_m * 1e3 == pytest.approx(nose, abs=1e-5)
    assert coupled.final_state.crossing_change_m * 1e3 == pytest.approx(nose[-1], abs=1e-5)
    q_coupled = coupled.peak_contact_force_n[-1] / coupled.peak_contact_force_n[0]
    q_settled = settled.peak_contact_force_n[-1] / settled.peak_contact_force_n[0]
    assert q_coupled > q_settled + 0.01, (q_coupled, q_settled)
    post = profile_damage_block(t, tr, coupled)
    assert post["fed_back_to_vti"] is False
    for a, b in zip(post["sections"], block["sections"], strict=True):
        assert (a["rail"], a["x_m"]) == (b["rail"], b["x_m"])
        np.testing.assert_allclose(a["height_loss_mm"], b["height_loss_mm"], atol=1e-4)
        np.testing.assert_allclose(a["shape_change_area_mm2"], b["shape_change_area_mm2"], atol=1e-3)
    # the empirical law alongside, on the same loads: the check the block reports
    chk = block["vertical_change_check"]
    assert chk["empirical_mm"] > 0 and chk["profile_model_mm"] == pytest.approx(nose[-1], abs=1e-4)


def test_profile_crossing_model_needs_a_new_crossing():
    from turnout_twin.config import load_traffic, load_turnout
    from turnout_twin.forecast.loop import forecast
    from turnout_twin.forecast.state import initial_state
    t, tr = load_turnout("se_60e1_760_1in15"), load_traffic("manchester_15_profiles")
    st = initial_state(t)
    st.crossing_change_m = 1e-3
    with pytest.raises(ConfigError, match="start from a new crossing.*changed by 1 mm"):
        forecast(t, tr, 0.1, state=st, crossing_profiles=lambda: None)


_COUPLED_MGT = 0.3


# -- the trends of [Six 2023] on the bundled turnouts (issue 30's must-shows) ----------------------------
# se_60e1_760_1in15: the benchmark turnout of [Six 2023] (switch 72 / crossing 144 kN/mm, the variable
# trackbed); se_60e1_760_1in15_usp its constant 72 kN/mm variant. Both under the benchmark coach's mix,
# 4 MGT, one sample: ~2 min each on loaded cores (the evolution ~60 s of it).
_TO_MGT = 4.0


@pytest.fixture(scope="module")
def six_runs():
    from turnout_twin.forecast.commands import forecast_document
    return {name: forecast_document(name, "manchester_15_profiles", _TO_MGT, samples=1, profile_damage=True)
            for name in ("se_60e1_760_1in15", "se_60e1_760_1in15_usp")}


def _largest(doc):
    secs = doc["profile_damage"]["sections"]
    return max(secs, key=lambda s: s["shape_change_area_mm2"][-1] + s["wear_area_mm2"][-1])


def _nose_change_mm2(doc):
    return sum(s["shape_change_area_mm2"][-1] + s["wear_area_mm2"][-1]
               for s in doc["profile_damage"]["sections"] if s["rail"] == "crossing_nose")


@pytest.mark.slow
@pytest.mark.timeout(1800)
def test_six2023_plastic_deformation_exceeds_wear_in_the_first_4_mgt(six_runs):
    doc = six_runs["se_60e1_760_1in15"]
    s = _largest(doc)
    for i in range(1, len(doc["mgt"])):
        assert s["shape_change_area_mm2"][i] > s["wear_area_mm2"][i], (doc["mgt"][i], s)
    nose = [x for x in doc["profile_damage"]["sections"] if x["rail"] == "crossing_nose"]
    assert sum(x["shape_change_area_mm2"][-1] for x in nose) > sum(x["wear_area_mm2"][-1] for x in nose)


@pytest.mark.slow
@pytest.mark.timeout(1800)
def test_six2023_shape_change_rises_fast_then_slows(six_runs):
    doc = six_runs["se_60e1_760_1in15"]
    m = np.asarray(doc["mgt"])
    sc = np.asarray(_largest(doc)["shape_change_area_mm2"])
    early = float(np.interp(0.5, m, sc)) / 0.5                         # mm^2 per MGT over the first 0.5 MGT
    late = (sc[-1] - float(np.interp(2.0, m, sc))) / (m[-1] - 2.0)     # over 2-4 MGT
    assert late > 0
    assert early > 3.0 * late, (early, late)


@pytest.mark.slow
@pytest.mark.timeout(1800)
def test_six2023_largest_change_0p3_to_0p9_m_after_the_intersection_point(six_runs):
    for doc in six_runs.values():
        pd = doc["profile_damage"]
        assert 0.3 <= pd["max_location_m_after_intersection"] <= 0.9, pd["max_location_m_after_intersection"]
        assert pd["max_location_rail"] == "crossing_nose"


@pytest.mark.slow
@pytest.mark.timeout(1800)
def test_six2023_profile_change_larger_on_the_variable_trackbed(six_runs):
    """Measured at 4 MGT: the nose sections' total change 31.6 mm^2 (variable) against 30.5 (constant),
    the largest section 5.06 against 4.80 mm^2: a small margin (the stiffer support raises the peak
    force at the nose only a little in the VTI)."""
    var = _nose_change_mm2(six_runs["se_60e1_760_1in15"])
    const = _nose_change_mm2(six_runs["se_60e1_760_1in15_usp"])
    assert var > const, (var, const)


#: docs/physics.md#profile-evolution: the evolved nose's height loss and the empirical crossing law agree
#: within this factor over the demo traffic (4 MGT of the benchmark coach's mix)
VERTICAL_FACTOR = 2.0


@pytest.mark.slow
@pytest.mark.timeout(1800)
@pytest.mark.xfail(strict=True, reason="issue 30 (the two vertical changes within the factor stated): at the "
                                       "converged march the evolved nose's height loss is 0.69 mm against the "
                                       "empirical law's 1.58 mm at 4 MGT, ratio 0.44 (0.48 on the constant "
                                       "trackbed); the 0.54 of the coarse march was the march's overshoot "
                                       "(docs/physics.md#profile-evolution)")
def test_profile_height_loss_against_the_empirical_crossing_law(six_runs):
    doc = six_runs["se_60e1_760_1in15"]
    chk = doc["profile_damage"]["vertical_change_check"]
    model = max(s["height_loss_mm"][-1] for s in doc["profile_damage"]["sections"] if s["rail"] == "crossing_nose")
    assert chk["profile_model_mm"] == pytest.approx(model, abs=1e-4)
    assert chk["empirical_mm"] == pytest.approx(doc["crossing_geometry_change_mm"][-1], abs=1e-4)
    ratio = model / chk["empirical_mm"]
    assert 1.0 / VERTICAL_FACTOR <= ratio <= VERTICAL_FACTOR, (model, chk["empirical_mm"])


def test_smoothing_keeps_each_rail_area_and_its_matrix_is_the_same():
    from turnout_twin.wear.evolution import _smooth, _smoothing_matrix
    rng = np.random.default_rng(3)
    part = np.array([-1] * 3 + [0] * 20 + [-1] * 4 + [1] * 15)
    f = np.where(part >= 0, rng.standard_normal(part.size), 0.0)
    g = _smooth(f, part, 30)
    for p in (0, 1):
        assert g[part == p].sum() == pytest.approx(f[part == p].sum(), abs=1e-12)
    assert np.all(g[part < 0] == 0.0)
    # a few non-zero cells on a long section of two rails
    h = np.zeros(200)
    h[100:104] = [1.0, -2.0, 3.0, 0.5]
    part2 = np.zeros(200, dtype=int)
    part2[150:] = 1
    # the matrix of the passes (what the evolution applies: powers of one pass per run of a part's cells)
    for p, ff in ((part, f), (part2, h)):
        np.testing.assert_allclose(_smoothing_matrix(p, 30) @ ff, _smooth(ff, p, 30), atol=1e-14)


@pytest.mark.parametrize("which", ["forecast", "plan"])
def test_profile_damage_on_a_turnout_without_switch_geometry_fails_before_the_forecast(which, monkeypatch):
    """uk_56e1_1in13_usp has no ``switch`` block: a clear error naming it, before any forecast runs."""
    import turnout_twin.forecast.commands as fc
    import turnout_twin.forecast.loop as loop
    import turnout_twin.plan.planner as pl

    def no_forecast(*a, **k):
        raise AssertionError("the forecast ran before the inputs were checked")
    monkeypatch.setattr(loop, "forecast", no_forecast)
    monkeypatch.setattr(pl, "forecast", no_forecast)
    with pytest.raises(ConfigError, match="uk_56e1_1in13_usp.yaml: no 'switch' block"):
        if which == "forecast":
            fc.forecast_document("uk_56e1_1in13_usp", "uk_mixed", 1.0, samples=1, profile_damage=True)
        else:
            from turnout_twin.plan.commands import plan_document
            plan_document("uk_56e1_1in13_usp", "uk_mixed", years=1.0, samples=1, profile_damage=True)
