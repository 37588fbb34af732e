"""CLI adapters of ``turnout-twin forecast``, ``recalibrate`` and ``profile-damage``: the parsed
arguments (already range-checked by the parser) become a call of
``turnout_twin.forecast.commands``; without ``--json`` a summary line goes to stderr."""
from __future__ import annotations

import argparse
import sys
from typing import Any

from .commands import DEFAULT_SAMPLES, forecast_document, recalibrate_document

__all__ = ["run_forecast", "run_recalibrate", "run_profile_damage_cli"]


def run_forecast(args: argparse.Namespace) -> dict[str, Any]:
    """``forecast --turnout CFG --traffic CFG --to-mgt X [--json]``."""
    out = forecast_document(args.turnout, args.traffic, args.to_mgt, samples=args.samples or DEFAULT_SAMPLES,
                            seed=args.seed, dip_groups=args.dip_groups, speed_points=args.speed_points,
                            profile_damage=bool(getattr(args, "profile_damage", False)),
                            crossing_model=getattr(args, "crossing_model", None) or "empirical")
    if not args.json:
        worst = max(out["bearers"], key=lambda b: b["settlement_mm"][-1])["id"] if out["bearers"] else "-"
        print(f"{out['traffic']} over {out['turnout']} to {args.to_mgt:g} MGT: max settlement "
              f"{out['max_settlement_mm']:.2f} mm at {worst}, crossing change {out['crossing_geometry_change_mm'][-1]:.2f} "
              f"mm, peak Q {out['peak_contact_force_kn'][0]:.0f} -> {out['peak_contact_force_kn'][-1]:.0f} kN; "
              f"{out['steps']} steps, {out['samples']} samples, {out['wall_time_s']:.1f} s", file=sys.stderr)
        pd = out.get("profile_damage")
        if pd:
            worst = max(pd["sections"], key=lambda s: s["shape_change_area_mm2"][-1] + s["wear_area_mm2"][-1])
            print(f"profile damage: largest change on the {worst['rail']} {worst['x_m']:g} m after the intersection "
                  f"point: shape change {worst['shape_change_area_mm2'][-1]:.2f} mm^2, wear "
                  f"{worst['wear_area_mm2'][-1]:.3f} mm^2", file=sys.stderr)
    return out


def run_recalibrate(args: argparse.Namespace) -> dict[str, Any]:
    """``recalibrate HISTORY [--turnout CFG] [--json]``."""
    out = recalibrate_document(args.history, turnout=args.turnout, dip_groups=args.dip_groups)
    if not args.json:
        pars = ", ".join(f"{k} {v['value']:.4g} +- {v['std']:.2g} {v['unit']}" for k, v in out["parameters"].items())
        print(f"{pars}; rmse {out['fit']['rmse']:.3f} mm", file=sys.stderr)
    return out


def run_profile_damage_cli(args: Any) -> dict[str, Any]:
    """``profile-damage SCANS [--traffic CFG] [--start-mgt M] [--start-date D] [--json]``."""
    from turnout_twin.wear.surveys import profile_damage_document
    if getattr(args, "recalibrate", False):
        from .profile_recalibration import recalibration_document
        rec = recalibration_document(args.scans, turnout=args.turnout, traffic=args.traffic,
                                     start_mgt=args.start_mgt or 0.0, start_date=args.start_date,
                                     gap_h=args.survey_gap_h, forecast_mgt=args.forecast_mgt)
    doc = profile_damage_document(args.scans, traffic=args.traffic, start_mgt=args.start_mgt or 0.0,
                                  start_date=args.start_date, gap_h=args.survey_gap_h)
    if getattr(args, "recalibrate", False):
        doc["recalibration"] = rec
    if not args.json:
        b = doc["profile_damage"]
        print(f"{len(b['surveys'])} surveys from {b['reference_date']}, {len(b['sections'])} sections", file=sys.stderr)
        for row in b["sections"]:
            h, w, s = row["height_loss_mm"][-1], row["wear_area_mm2"][-1], row["shape_change_area_mm2"][-1]
            print(f"  {row['rail']:<14} x {row['x_m']:7.3f} m: height loss "
                  + ("-" if h is None else f"{h:.2f} mm") + ", wear " + ("-" if w is None else f"{w:.2f} mm2")
                  + ", shape change " + ("-" if s is None else f"{s:.2f} mm2"), file=sys.stderr)
        if "recalibration" in doc:
            for name, v in doc["recalibration"]["parameters"].items():
                lo, hi = v["band_2sigma"]
                print(f"  {name}: {v['value']:.4g} +- {v['std']:.2g} {v['unit']} (x{v['factor']:.3f} the bundled "
                      f"value; 2-sigma {lo:.4g}..{hi:.4g})", file=sys.stderr)
    return doc
