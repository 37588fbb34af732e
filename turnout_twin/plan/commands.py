"""The ``plan`` and ``compare`` commands as Python functions (docs/interfaces.md#plan,
docs/interfaces.md#compare): typed keyword arguments in, the command's JSON document out.

With ``out`` (an output folder of the twin: new, empty or its own) they also write
``plan.json`` / ``compare.json``, ``report.html`` with its PNGs, and for the plan ``plan.rrd``
(the regime's timeline on a date timeline in rerun). ``plan.cli`` converts the command line into
a call; the fleet calls these directly. Bad input raises a ``TwinError`` naming it.
"""
from __future__ import annotations

import datetime as dt
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from turnout_twin.config import SIDES, Traffic, Turnout, load_traffic, load_turnout
from turnout_twin.inputs import UsageError

if TYPE_CHECKING:
    from .scenario import Scenario

__all__ = ["plan_document", "compare_document", "parse_start_date"]


def parse_start_date(text: str | None) -> dt.date:
    """An ISO date (YYYY-MM-DD); today (UTC) when none is given."""
    if not text:
        return dt.datetime.now(dt.UTC).date()
    try:
        return dt.date.fromisoformat(text)
    except ValueError:
        raise UsageError(f"--start-date: expected an ISO date YYYY-MM-DD, got {text[:40]!r}") from None


def _stiffness(path: str, turnout: Turnout) -> tuple[np.ndarray, np.ndarray]:
    """Trackbed stiffness (n, 2) and std from an ``estimate-stiffness --json`` file (config values elsewhere)."""
    from turnout_twin.inputs import InputError, read_json, shown
    try:
        doc = read_json(path, what="stiffness file")
    except InputError as exc:
        raise UsageError(str(exc)) from None
    rows = doc.get("bearers") if isinstance(doc, dict) else None
    if not isinstance(rows, list) or not rows:
        raise UsageError(f"{path}: expected the estimate-stiffness --json document (a 'bearers' list)")
    k = np.array(turnout.trackbed_stiffness_n_per_m, float)
    sd = k * 0.15
    for i, r in enumerate(rows):
        try:
            b, s = turnout.bearer_index(str(r["id"])), SIDES.index(str(r["side"]))
            kk, ss = float(r["stiffness_kn_per_mm"]) * 1e6, float(r.get("std_kn_per_mm", 0.0)) * 1e6
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise UsageError(f"{path}: bearers[{i}]: expected id (a bearer of {turnout.name}), side (cess|6ft), "
                               f"stiffness_kn_per_mm ({shown(exc.args[0]) if exc.args else type(exc).__name__})") from None
        if not (np.isfinite(kk) and 0 < kk < 1e11 and np.isfinite(ss) and ss >= 0):
            raise UsageError(f"{path}: bearers[{i}]: stiffness_kn_per_mm / std_kn_per_mm out of range")
        k[b, s], sd[b, s] = kk, max(ss, 1e-3 * kk)
    return k, sd


def _claim(out: str | None) -> Path | None:
    if not out:
        return None
    from turnout_twin.outputs import OutputError, claim_dir
    try:
        claim_dir(out, "plan", what="plan output folder")
    except OutputError as exc:
        raise UsageError(str(exc)) from None
    return Path(out)


def _settings(years: float, samples: int, seed: int, dip_groups: int, start_date: dt.date | None,
              workers: int | None, profile_damage: bool = False, crossing_model: str = "empirical"):
    from turnout_twin.forecast.profile_damage import CROSSING_MODELS

    from .planner import PlanSettings
    if crossing_model not in CROSSING_MODELS:
        raise UsageError(f"crossing model {crossing_model!r}: expected one of {', '.join(CROSSING_MODELS)}")
    return PlanSettings(years=years, samples=samples, seed=seed, dip_groups=dip_groups,
                        start_date=start_date or parse_start_date(None), workers=workers,
                        profile_damage=profile_damage or crossing_model == "profile", crossing_model=crossing_model)


def plan_document(turnout: str, traffic: str, *, years: float = 10.0, regime: str = "condition_based",
                  limits: str = "default", samples: int = 3, seed: int = 0, dip_groups: int = 3,
                  start_date: dt.date | None = None, stiffness: str | None = None, out: str | None = None,
                  workers: int | None = None, profile_forecast: str | None = None,
                  profile_damage: bool = False, crossing_model: str = "empirical") -> dict[str, Any]:
    """The ``plan --json`` document: limits, the time each is reached and the interventions of
    `regime` over `years`.

    Args:
        stiffness: an ``estimate-stiffness --json`` file to start from (else the config's stiffness).
        profile_damage: evolve the crossing's rail profiles on the plan's do-nothing forecast (its
            ``profile_damage`` block: the rail profile interventions), as ``forecast --profile-damage``.
        profile_forecast: a ``forecast --json`` file whose ``profile_damage`` block the rail profile
            interventions are planned on (else the plan's own forecast's block, when it has one).
        crossing_model: "profile": every forecast of the plan runs on the evolved nose (its height loss
            is the crossing change the limits and the loop's crossing repair see; implies
            ``profile_damage``), as ``forecast --crossing-model profile``; slow.
        workers: processes for the samples (default: one per core; a fleet task passes 1, a Dask
            worker being a daemon process of a cluster that already has one per core).

    Raises:
        UsageError: a turnout without a crossing, a bad stiffness file, an output folder in use.
        ConfigError: a bad turnout, traffic, limits or regime config.
    """
    from turnout_twin.persist import atomic_write_json

    from .limits import load_limits
    from .planner import line_speed_kmh, run_plan
    from .regime import load_regime
    t, tr = load_turnout(turnout), load_traffic(traffic)
    if t.crossing is None:
        raise UsageError(f"turnout {t.name} has no crossing: the plan runs on the crossing panel")
    lim = load_limits(limits, speed_kmh=line_speed_kmh(tr))
    reg = load_regime(regime, known_limits=tuple(lim.names()), profile_limits=lim.profile_limit_map())
    k = sd = None
    if stiffness:
        k, sd = _stiffness(stiffness, t)
    settings = _settings(years, samples, seed, dip_groups, start_date, workers, profile_damage, crossing_model)
    if settings.profile_damage:
        from turnout_twin.forecast.profile_damage import check_profile_damage_inputs
        check_profile_damage_inputs(t)
    out_dir = _claim(out)
    print(f"turnout-twin plan: {t.name} under {tr.name}, {settings.years:g} years "
          f"({settings.years * tr.mgt_per_year:.1f} MGT), regime {reg.name}, {settings.samples} samples",
          file=sys.stderr)
    pf = None
    if profile_forecast:
        from turnout_twin.inputs import InputError, read_json
        try:
            pf = read_json(profile_forecast, what="profile forecast file")
        except InputError as exc:
            raise UsageError(str(exc)) from None
        if not isinstance(pf, dict) or not isinstance(pf.get("mgt"), list):
            raise UsageError(f"{profile_forecast}: expected a forecast --json document ('mgt' and 'profile_damage')")
    doc = run_plan(t, tr, limits=lim, regime=reg, settings=settings, state_stiffness=k, stiffness_std=sd,
                   profile_forecast=pf)
    if out_dir is not None:
        from .report import write_plan_report, write_plan_rrd
        atomic_write_json(out_dir / "plan.json", doc, indent=1)
        write_plan_report(out_dir, doc)
        write_plan_rrd(out_dir / "plan.rrd", doc)
        doc["outputs"] = {"json": str(out_dir / "plan.json"), "report": str(out_dir / "report.html"),
                          "rrd": str(out_dir / "plan.rrd")}
    return doc


def _add_lateral_figure(doc: dict[str, Any], turnout: str, traffic: Traffic, scenarios: Sequence[Scenario]) -> None:
    """Each scenario's switch panel mean T-gamma (``switch_panel_t_gamma_mean_n``; None without switch geometry)."""
    from turnout_twin.lateral.whatif import switch_panel_t_gamma_mean_n
    for row, sc in zip(doc["scenarios"], scenarios):
        tr = load_traffic(sc.traffic) if sc.traffic else traffic
        tg = switch_panel_t_gamma_mean_n(sc.turnout or turnout, tr, switch_pad_kn_per_mm=sc.switch_pad_stiffness_kn_per_mm,
                                         speed_limit_kmh=sc.speed_limit_kmh)
        row["switch_panel_t_gamma_mean_n"] = None if tg is None else round(tg, 3)


def compare_document(turnout: str, traffic: str, scenarios: Sequence[str], *, years: float = 10.0,
                     regime: str = "condition_based", limits: str = "default", samples: int = 1, seed: int = 0,
                     dip_groups: int = 3, start_date: dt.date | None = None, out: str | None = None,
                     workers: int | None = None, profile_damage: bool = False,
                     crossing_model: str = "empirical") -> dict[str, Any]:
    """The ``compare --json`` document: the plan of each scenario (bundled names or paths) side by side.

    ``profile_damage``: each scenario's plan evolves the crossing's rail profiles on its own do-nothing
    forecast (``plan --profile-damage``); the rows then carry their rail profile interventions and the
    untreated profiles' worst section per rail at one MGT all reach (``rail_profile_at_common_mgt``).

    Raises:
        UsageError: no scenario, one given twice, a turnout without a crossing, an output folder in use.
        ConfigError: a bad config of any scenario (all are checked before the first run).
    """
    from turnout_twin.persist import atomic_write_json

    from .limits import load_limits
    from .planner import compare
    from .regime import load_regime
    from .scenario import load_scenario
    t, tr = load_turnout(turnout), load_traffic(traffic)
    if t.crossing is None:
        raise UsageError(f"turnout {t.name} has no crossing: the plan runs on the crossing panel")
    if not scenarios:
        raise UsageError("give at least one --scenario NAME (bundled: config/scenarios/) or path")
    loaded = [load_scenario(n) for n in scenarios]
    seen: set[str] = set()
    for sc in loaded:
        if sc.name in seen:
            raise UsageError(f"scenario {sc.name!r} given twice")
        seen.add(sc.name)
    # every scenario's regime and limits are checked before the first (long) run
    lim0 = load_limits(limits, speed_kmh=100.0)
    load_regime(regime, known_limits=tuple(lim0.names()), profile_limits=lim0.profile_limit_map())
    settings = _settings(years, samples, seed, dip_groups, start_date, workers, profile_damage, crossing_model)
    if settings.profile_damage:
        from turnout_twin.forecast.profile_damage import check_profile_damage_inputs

        from .scenario import apply_scenario
        for sc in loaded:
            check_profile_damage_inputs(apply_scenario(sc, t, tr)[0])
    out_dir = _claim(out)
    doc = compare(t, tr, loaded, limits=limits, regime=regime, settings=settings)
    _add_lateral_figure(doc, turnout, tr, loaded)
    if out_dir is not None:
        from .report import write_compare_report
        atomic_write_json(out_dir / "compare.json", doc, indent=1)
        write_compare_report(out_dir, doc)
        doc["outputs"] = {"json": str(out_dir / "compare.json"), "report": str(out_dir / "report.html")}
    return doc
