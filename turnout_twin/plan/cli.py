"""CLI adapters of ``turnout-twin plan`` and ``turnout-twin compare``: the parsed arguments
(already range-checked by the parser) become a call of ``turnout_twin.plan.commands``; the
plan's summary (without ``--json``) and the compare table go to stderr."""
from __future__ import annotations

import argparse
import sys
from typing import Any

from .commands import compare_document, parse_start_date, plan_document

__all__ = ["run_plan_cli", "run_compare_cli"]


def run_plan_cli(args: argparse.Namespace) -> dict[str, Any]:
    """``plan --turnout CFG --traffic CFG [--years Y] [--regime CFG] [--stiffness FILE] [--json]``."""
    doc = plan_document(args.turnout, args.traffic, years=args.years, regime=args.regime or "condition_based",
                        limits=args.limits or "default", samples=args.samples or 3, seed=args.seed,
                        dip_groups=args.dip_groups or 3, start_date=parse_start_date(args.start_date),
                        stiffness=args.stiffness, out=args.out,
                        profile_forecast=getattr(args, "profile_forecast", None),
                        profile_damage=bool(getattr(args, "profile_damage", False)),
                        crossing_model=getattr(args, "crossing_model", None) or "empirical")
    if not args.json:
        fi = doc["first_intervention"]
        print(f"{doc['counts']} over {args.years:g} years; first: "
              + (f"{fi['kind']} {fi['date']} [{fi['date_p05']}, {fi['date_p95']}]" if fi else "none")
              + (f"; beyond the models' range from {doc['beyond_validity']['date']}: {doc['beyond_validity']['reason']}"
                 if doc["beyond_validity"] else "") + f"; {doc['wall_time_s']:.1f} s", file=sys.stderr)
        fp = doc.get("first_profile_intervention")
        if fp:
            print(f"first rail profile intervention: {fp['kind']} ({', '.join(fp['where'])}) {fp['date']} "
                  f"[{fp['date_p05']}, {fp['date_p95']}] on {fp['trigger']}", file=sys.stderr)
    return doc


def run_compare_cli(args: argparse.Namespace) -> dict[str, Any]:
    """``compare --turnout CFG --traffic CFG --scenario NAME [--scenario NAME ...] [--json]``."""
    from .report import format_table
    doc = compare_document(args.turnout, args.traffic, list(args.scenario), years=args.years,
                           regime=args.regime or "condition_based", limits=args.limits or "default",
                           samples=args.samples or 1, seed=args.seed, dip_groups=args.dip_groups or 3,
                           start_date=parse_start_date(args.start_date), out=args.out,
                           profile_damage=bool(getattr(args, "profile_damage", False)),
                           crossing_model=getattr(args, "crossing_model", None) or "empirical")
    print(format_table(doc), file=sys.stderr)
    return doc
