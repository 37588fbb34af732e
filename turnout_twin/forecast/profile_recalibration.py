"""``profile-damage SCANS --recalibrate``: the crossing steel's wear coefficient and ratchet rate fitted to
a CALIPRI series (turnout_twin.wear.recalibration) with the crossing's load cases from the forecast's VTI
(forecast/profile_damage.py), and the forecast of the profile change with its band.
docs/physics.md#profile-recalibration."""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from turnout_twin.contact.crossing import PARTS
from turnout_twin.ingest.calipri import format_time
from turnout_twin.inputs import UsageError
from turnout_twin.wear.recalibration import ProfileModel, fit_profile_parameters, forecast_band, nose_tip_offset_m
from turnout_twin.wear.surveys import SERIES_GAP_S, split_surveys

__all__ = ["recalibration_document"]


def recalibration_document(scans: str, *, turnout: str | None, traffic: str | None, start_mgt: float = 0.0,
                           start_date: str | None = None, gap_h: float = SERIES_GAP_S / 3600.0,
                           forecast_mgt: Sequence[float] | None = None, settings_name: str = "default",
                           noise_mm: float | None = None) -> dict[str, Any]:
    """The ``recalibration`` block of ``profile-damage SCANS --recalibrate`` (docs/interfaces.md#profile-damage):
    the fit of the wear coefficient and ratchet rate to the series, with the crossing's load cases from
    the VTI (built once), and the forecast of the profile change with its band at ``forecast_mgt``
    (MGT after the reference survey; default 2 and 4 times the series' span).

    Raises:
        UsageError: no traffic (the surveys' MGT), one survey, no crossing section, no turnout, a section
            the model does not have; ConfigError: a bad turnout, traffic or profile-damage config.
    """
    from turnout_twin.config import load_traffic, load_turnout
    from turnout_twin.lateral.params import load_switch_layout
    from turnout_twin.lateral.passage import wheel_set
    from turnout_twin.wear.evolution import MAX_SECTION_M, crossing_sections, load_evolution_settings
    from turnout_twin.wear.surveys import mgt_from_traffic, parse_date_ns, read_profile_series

    from .profile_damage import crossing_load_cases
    if not traffic:
        raise UsageError("profile-damage --recalibrate: no traffic: give --traffic CFG (its rate gives the MGT "
                         "between the surveys)")
    if not turnout:
        raise UsageError("profile-damage --recalibrate: no turnout: give --turnout CFG (its crossing is modelled)")
    secs = read_profile_series(scans)
    surveys = split_surveys(secs, gap_h * 3600.0)
    if len(surveys) < 2:
        raise UsageError(f"{scans}: the series has one survey ({format_time(surveys[0][0].time_ns)}): a "
                         "recalibration needs at least two (the reference and a later one)")
    crossing = [s for s in surveys[0] if s.rail in PARTS]
    if not crossing:
        raise UsageError(f"{scans}: no crossing nose or wing rail section in the first survey (rails "
                         f"{sorted({s.rail for s in surveys[0]})}): nothing to recalibrate the crossing's "
                         "profile damage to")
    tr = load_traffic(traffic)
    t = load_turnout(turnout)
    if t.crossing is None:
        raise UsageError(f"turnout {t.name} has no crossing: no crossing profiles to evolve")
    st = load_evolution_settings(settings_name)
    _t, lay = load_switch_layout(t.name)
    off = nose_tip_offset_m(lay.crossing_ratio)
    xs = tuple(sorted({round(float(s.position_m) + off, 6) for s in crossing}))
    if xs[0] <= 0 or xs[-1] > MAX_SECTION_M:
        raise UsageError(f"{scans}: crossing sections at {xs[0] - off:g}..{xs[-1] - off:g} m from the nose tip: "
                         f"the evolution models 0..{MAX_SECTION_M:g} m after the intersection point ({off:g} m "
                         "before the tip)")
    t0 = parse_date_ns(start_date) if start_date else min(s.time_ns for s in secs)
    mgt_of = mgt_from_traffic(tr.mgt_per_year, t0, start_mgt)
    new_wheel = wheel_set("S1002")[0][1]
    cases = crossing_load_cases(t, tr, xs, st)
    model = ProfileModel(crossing_sections(xs, lay.crossing_ratio, new_wheel), xs, cases, st,
                         tr.axles_per_day / (tr.gross_tonnes_per_day / 1e6))
    fit = fit_profile_parameters(secs, model, tip_offset_m=off, mgt_of=mgt_of, gap_s=gap_h * 3600.0,
                                 noise_mm=noise_mm)
    span = fit.survey_mgt[-1] - fit.survey_mgt[0]
    fm = list(forecast_mgt) if forecast_mgt else [2.0 * span, 4.0 * span]
    out = fit.to_json_dict()
    out["forecast"] = forecast_band(model, fit, fm)
    out["tip_offset_m"] = off
    out["load_cases"] = len(cases)
    out["contact_tables"] = ("of the new sections, computed once and shared by every evolution run" if model.freeze_tables
                             else "recomputed as each run's profile moves (the forecast's evolution)")
    return out
