"""Benchmark of the maintenance plan (run on demand, not a test).

1. a 10-year plan with interventions for one turnout: the [Six 2023] benchmark turnout
   (se_60e1_760_1in15, variable stiffness) under manchester_15_profiles (3.9 MGT a year,
   39 MGT), the condition_based regime, the CLI's defaults (3 samples, 3 dip groups);
   target: at most 60 s on the 2-core machine;
2. the same plan with rail profile damage (the crossing's profiles evolved on the do-nothing
   forecast): target at most 2x the plan without it, measured in the same run [issue 30];
3. a compare of 4 scenarios (baseline, usp_retrofit, speed_restriction, traffic_growth)
   on the same turnout, 10 years, 1 sample each.

Reports wall time, forecast steps, VTI passages and the plan's numbers.

    PYTHONPATH=. python bench/bench_plan.py [--samples 3] [--dip-groups 3] [--skip-compare] [--skip-profile]
"""
from __future__ import annotations

import argparse
import datetime as dt
import os
import time

from record import figure, write_record

from turnout_twin.config import load_traffic, load_turnout
from turnout_twin.plan import PlanSettings, load_scenario, planner, run_plan
from turnout_twin.plan.planner import compare
from turnout_twin.plan.report import format_table


def _timed(name: str, *args):
    """A plan job run by name in its worker, with its own wall time."""
    t0 = time.perf_counter()
    out = getattr(planner, name)(*args)
    return out, name, time.perf_counter() - t0


def _timing_jobs(report: list):
    """planner._run_jobs that also records each job's wall time (the work the processes share)."""
    run = planner._run_jobs

    def jobs_timed(jobs, workers):
        res = run([(_timed, (fn.__name__, *args)) for fn, args in jobs], workers)
        report.extend((name, wall) for _, name, wall in res)
        return [out for out, _, _ in res]
    return jobs_timed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--turnout", default="se_60e1_760_1in15")
    ap.add_argument("--traffic", default="manchester_15_profiles")
    ap.add_argument("--samples", type=int, default=3)
    ap.add_argument("--years", type=float, default=10.0)
    ap.add_argument("--dip-groups", type=int, default=3, help="dip groups (the CLI's default 3)")
    ap.add_argument("--skip-compare", action="store_true")
    ap.add_argument("--skip-profile", action="store_true", help="leave out the plan with rail profile damage")
    a = ap.parse_args()
    t, tr = load_turnout(a.turnout), load_traffic(a.traffic)
    print(f"cores: {os.cpu_count()}, load {os.getloadavg()[0]:.2f}")
    jobs: list = []
    planner._run_jobs = _timing_jobs(jobs)
    t0 = time.perf_counter()
    doc = run_plan(t, tr, settings=PlanSettings(years=a.years, samples=a.samples, dip_groups=a.dip_groups,
                                                     start_date=dt.date(2027, 1, 1)))
    wall = time.perf_counter() - t0
    work = sum(w for _, w in jobs)
    print("jobs: " + ", ".join(f"{name.strip('_')} {w:.1f} s" for name, w in jobs)
          + f"; {work:.1f} s of work, {work / wall:.2f} processes busy on average")
    print(f"plan: {t.name} / {tr.name}, {a.years:g} years = {doc['horizon_mgt']:.1f} MGT, {a.samples} samples, "
          f"{a.dip_groups} dip groups: "
          f"{wall:.1f} s (target <= 60 s), {doc['steps']} nominal regime steps, {doc['passages']} VTI passages")
    print(f"  counts {doc['counts']}, first {doc['first_intervention']}")
    print(f"  do nothing until {doc['do_nothing']['until_mgt']} MGT ({doc['do_nothing']['stopped']})")
    print(f"  beyond validity: {doc['beyond_validity']}")
    print(f"  peak Q {doc['peak_contact_force_kn']} kN, max ballast pressure {doc['max_ballast_pressure_kpa']} kPa, "
          f"max level {max(doc['timeline']['max_longitudinal_level_mm']):.2f} mm, max twist "
          f"{max(doc['timeline']['max_twist_mm_per_m']):.2f} mm/m")
    for r in doc["limits"]:
        print(f"  {r['name']:<30} {r['location'] or '-':<9} {r['limit']:>7g} {r['unit']:<5} MGT {r['reached_mgt']}")
    first = doc["first_intervention"] or {}
    figs = [
        figure(f"10-year plan of {t.name} under {tr.name} ({doc['horizon_mgt']:.1f} MGT), {a.samples} samples",
               round(wall, 1), "s", target="<= 60 s", met=wall <= 60),
        figure("VTI passages of the plan", doc["passages"], ""),
        figure("interventions in 10 years", ", ".join(f"{v} {k}" for k, v in sorted(doc["counts"].items())) or "none",
               "", data="model"),
        figure("first intervention", f"{first.get('kind', '-')} at {first.get('mgt', '-')} MGT", "", data="model"),
    ]
    if not a.skip_profile:
        t0 = time.perf_counter()
        pdoc = run_plan(t, tr, settings=PlanSettings(years=a.years, samples=a.samples, dip_groups=a.dip_groups,
                                                          start_date=dt.date(2027, 1, 1), profile_damage=True))
        t_prof = time.perf_counter() - t0
        first_p = pdoc["first_profile_intervention"] or {}
        print(f"plan with rail profile damage: {t_prof:.1f} s = {t_prof / wall:.2f} x the plan without it "
              f"(target <= 2x); first rail profile intervention: {first_p.get('kind', 'none')} "
              f"{first_p.get('date', '')}")
        figs.append(figure("10-year plan with rail profile damage, against the plan without it",
                           round(t_prof / wall, 2), "x", target="<= 2 x", met=t_prof <= 2.0 * wall))
    if not a.skip_compare:
        t0 = time.perf_counter()
        scen = [load_scenario(n) for n in ("baseline", "usp_retrofit", "speed_restriction", "traffic_growth")]
        cmp = compare(t, tr, scen, settings=PlanSettings(years=a.years, samples=1, dip_groups=a.dip_groups,
                                                              start_date=dt.date(2027, 1, 1)))
        t_cmp = time.perf_counter() - t0
        print(f"compare of {len(scen)} scenarios, {a.years:g} years, 1 sample: {t_cmp:.1f} s")
        print(format_table(cmp))
        figs.append(figure(f"compare of {len(scen)} scenarios, 10 years, 1 sample", round(t_cmp, 1), "s"))
    write_record("bench_plan", "Maintenance plan", figs, baseline="none (absolute wall time on this machine; "
                 "the work its processes share is printed by the bench)")


if __name__ == "__main__":
    main()
