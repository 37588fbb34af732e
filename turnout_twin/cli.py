"""`turnout-twin`: the command line (docs/interfaces.md#command-line).

The outermost layer: it parses arguments, loads configs, calls the functional core and
prints. With --json exactly one JSON document goes to stdout; logs and progress go to
stderr; failures exit non-zero with a one-line error on stderr.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from typing import Any

from turnout_twin.errors import (
    EXIT_BROKEN_PIPE,
    EXIT_ERROR,
    EXIT_INTERNAL,
    EXIT_OK,
    internal_error_line,
    is_user_error,
    one_line,
    write_crash_report,
)
from turnout_twin.inputs import UsageError
from turnout_twin.runtime import limit_blas_threads

# the console script is an entry point: set before anything imports numpy (the modules above do not)
limit_blas_threads()

__all__ = ["main", "build_parser", "EXIT_ERROR"]

Handler = Callable[[argparse.Namespace], Any]


class Interrupted(KeyboardInterrupt):
    """SIGTERM or SIGHUP: unwinds like Ctrl-C, so every `finally` (stopping the graph) runs."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


#: the signals received (first one first): an extension (rclpy's pybind11 bindings) can turn the
#: KeyboardInterrupt raised inside it into another error ("Unable to convert call argument")
_RECEIVED: list[int] = []


def _raise_interrupted(signum: int, _frame: Any) -> None:
    _RECEIVED.append(int(signum))
    raise Interrupted(signum)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block): `turnout-twin CMD: error: ...`, exit 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message.splitlines()[0] if message else 'bad arguments'}\n")


def bounded(lo: float, hi: float, unit: str, *, integer: bool = False, lo_open: bool = False) -> Callable[[str], Any]:
    """An argparse type: a finite number in [lo, hi] (or (lo, hi] with lo_open), checked before anything
    runs: every numeric argument has a physical range, so no value can make the twin allocate or
    loop without bound (a speed of 0.001 km/h is a passage of days; NaN compares false everywhere)."""
    def parse(text: str) -> Any:
        try:
            v = int(text, 10) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {'an integer' if integer else 'a number'}, got "
                                             f"{text[:40]!r}") from None
        low_ok = v > lo if lo_open else v >= lo
        if not (math.isfinite(v) and low_ok and v <= hi):
            raise argparse.ArgumentTypeError(
                f"expected {'an integer' if integer else 'a number'} in {'(' if lo_open else '['}{lo:g}, {hi:g}] "
                f"{unit}, got {text[:40]}")
        return v
    parse.__name__ = "number" if not integer else "integer"
    # the range, for tests and docs
    parse.bounds = (lo, hi)  # type: ignore[attr-defined]
    return parse


#: the physical range of each numeric argument (value, unit); see `bounded`
SPEED_KMH = bounded(10.0, 400.0, "km/h (below 10 km/h a VTI passage takes minutes and gigabytes)")
DIP_MM = bounded(0.0, 20.0, "mm")
DIP_LENGTH_M = bounded(0.05, 20.0, "m (a shorter dip is below the rail model's resolution)")
MGT = bounded(0.0, 500.0, "MGT (a crossing's life is 100-300 MGT)", lo_open=True)
SAMPLES = bounded(1, 100, "samples", integer=True)
SEED = bounded(0, 2**32 - 1, "", integer=True)
GROUPS = bounded(1, 100, "groups", integer=True)
SPEED_POINTS = bounded(1, 20, "speeds", integer=True)
HOURS = bounded(0.0, 168.0, "h (a week)", lo_open=True)
TRAINS = bounded(1, 2000, "trains", integer=True)
SAMPLE_RATE_HZ = bounded(100.0, 10_000.0, "Hz ([Grossoni 2019]: 500 Hz geophones, 2 kHz accelerometers)")
RATE = bounded(0.01, 100_000.0, "x real time")
PASSAGES = bounded(1, 10_000, "passages", integer=True)
YEARS = bounded(0.0, 50.0, "years (a turnout's life)", lo_open=True)


def _mgt_list(text: str) -> list[float]:
    """An argparse type: MGT values separated by commas, each as ``MGT``, increasing (at most 20)."""
    parts = [t for t in text.split(",") if t.strip()]
    if not 1 <= len(parts) <= 20:
        raise argparse.ArgumentTypeError(f"expected 1 to 20 MGT values separated by commas, got {text[:40]!r}")
    vals = [MGT(t.strip()) for t in parts]
    if any(b <= a for a, b in zip(vals[:-1], vals[1:], strict=True)):
        raise argparse.ArgumentTypeError(f"expected MGT values increasing, got {text[:40]}")
    return vals


def _lazy(module: str, func: str) -> Handler:
    """A handler imported on use, so `--help` stays fast and light."""
    def run(args: argparse.Namespace) -> Any:
        import importlib
        return getattr(importlib.import_module(module), func)(args)
    return run


def _bag_info(args: argparse.Namespace) -> Any:
    from turnout_twin.bags import bag_summary
    return bag_summary(args.bag)


def _simulate_passage(args: argparse.Namespace) -> Any:
    from turnout_twin.config import load_turnout, load_vehicle
    from turnout_twin.vti import ModelError, simulate_passage

    if (args.dip_mm is None) != (args.dip_length_m is None):
        raise UsageError("--dip-mm and --dip-length-m go together")
    turnout, vehicle = load_turnout(args.turnout), load_vehicle(args.vehicle)
    dip = None if args.dip_mm is None else (args.dip_mm / 1e3, args.dip_length_m)
    try:
        res = simulate_passage(turnout, vehicle, args.speed_kmh, dip=dip)
    except ModelError as exc:
        raise UsageError(str(exc)) from exc
    out = res.to_json_dict()
    out.update(turnout=turnout.name, vehicle=vehicle.name)
    if not args.json:
        print(f"{vehicle.name} over {turnout.name} at {args.speed_kmh:g} km/h: peak Q "
              f"{out['peak_contact_force_kn']:.1f} kN raw, {out['peak_contact_force_lp250_kn']:.1f} kN at 250 Hz "
              f"(static {out['static_wheel_load_kn']:.1f} kN); {out['steps']} steps in {out['wall_time_s']:.2f} s",
              file=sys.stderr)
    return out


def _make_campaign(args: argparse.Namespace) -> Any:
    from turnout_twin.config import load_traffic, load_turnout
    from turnout_twin.sim.campaign import CampaignSettings, StiffnessChange, make_campaign

    turnout, traffic = load_turnout(args.turnout), load_traffic(args.traffic)
    try:
        change = StiffnessChange.parse(args.change) if args.change else None
        if change is not None:
            turnout.bearer_index(change.bearer_id)
        settings = CampaignSettings(hours=args.hours, seed=args.seed, trains=args.trains, change=change,
                                    dead_channels=tuple(args.dead_channel or ()), storage=args.storage,
                                    sample_rate_hz=args.sample_rate_hz)
        c = make_campaign(turnout, traffic, args.out, settings, overwrite=args.overwrite)
    except ValueError as exc:
        raise UsageError(str(exc)) from exc
    size = sum(p.stat().st_size for p in c.bag.rglob("*") if p.is_file())
    return {"bag": str(c.bag), "truth": str(c.bag / "truth.json"), "turnout": turnout.name, "traffic": traffic.name,
            "passages": len(c.truth["passages"]), "messages": c.messages, "vti_runs": c.vti_runs,
            "size_mb": round(size / 1e6, 2), "wall_time_s": round(c.wall_time_s, 2)}


def _validate_config(args: argparse.Namespace) -> Any:
    from turnout_twin.config import load_traffic, load_turnout, load_vehicle
    summary: dict[str, Any] = {"kind": args.kind}
    if args.kind == "turnout":
        t = load_turnout(args.config)
        summary.update(name=t.name, valid=True, bearers=len(t.bearer_ids), channels=len(t.channels),
                       crossing_nose_x_m=None if t.crossing is None else t.crossing.nose_x_m)
    elif args.kind == "vehicle":
        v = load_vehicle(args.config)
        summary.update(name=v.name, valid=True, static_axle_load_kn=v.static_axle_load_n / 1e3, total_mass_kg=v.total_mass_kg)
    else:
        tr = load_traffic(args.config)
        summary.update(name=tr.name, valid=True, trains=len(tr.trains), mgt_per_year=tr.mgt_per_year)
    return summary


def _add_turnout(p: argparse.ArgumentParser, required: bool = False) -> None:
    p.add_argument("--turnout", metavar="CFG", required=required,
                   help="turnout config: a path or a bundled name (config/turnouts/NAME.yaml)")


def _add_json(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print exactly one JSON document to stdout")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="turnout-twin",
        description="Digital twin of an instrumented railway turnout: ingest geophone/accelerometer "
                    "streams and CALIPRI scans, back-calculate trackbed stiffness, forecast ballast "
                    "settlement and crossing degradation, publish to rerun.")
    from turnout_twin import __version__
    parser.add_argument("--version", action="version", version=f"turnout-twin {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    def add(name: str, help_: str, handler: Handler) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help_, description=help_)
        p.set_defaults(handler=handler)
        return p

    p = add("demo", "replay the bundled demo campaign through the live node graph; writes twin.rrd, "
            "forecast.json, report.html", _lazy("turnout_twin.nodes.cli", "cli_demo"))
    p.add_argument("--out", metavar="DIR", default="out/demo", help="output directory (default out/demo)")
    p.add_argument("--view", action="store_true", help="also stream to a rerun viewer (gRPC on 127.0.0.1)")
    _add_json(p)

    p = add("replay", "replay a field campaign bag through the live node graph (sim time from /clock); "
            "writes twin.rrd, forecast.json, stiffness.json, report.html", _lazy("turnout_twin.nodes.cli", "cli_replay"))
    p.add_argument("bag", metavar="BAG", help="rosbag2 directory (MCAP or sqlite3)")
    _add_turnout(p)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--rate", type=RATE, metavar="R", help="replay at R x real time (bag time; the default is --max-speed)")
    g.add_argument("--max-speed", action="store_true",
                   help="as fast as the graph keeps up, flow-controlled: nothing is lost (the default)")
    p.add_argument("--out", metavar="DIR", default="out/replay", help="output directory (default out/replay)")
    p.add_argument("--params", metavar="FILE", default="default",
                   help="graph parameter file: a path or a bundled name (config/graph/NAME.yaml)")
    p.add_argument("--composed", action="store_true", help="all nodes in one process instead of one per node")
    p.add_argument("--view", action="store_true", help="also stream to a rerun viewer (gRPC on 127.0.0.1)")
    _add_json(p)

    p = add("run", "run the live graph beside the sensor drivers until SIGINT/SIGTERM",
            _lazy("turnout_twin.nodes.cli", "cli_run"))
    _add_turnout(p)
    p.add_argument("--composed", action="store_true", help="all nodes in one process")
    p.add_argument("--params", metavar="FILE", default="default",
                   help="graph parameter file: a path or a bundled name (config/graph/NAME.yaml)")
    p.add_argument("--namespace", default="/turnout", help="ROS namespace of the graph (default /turnout)")
    p.add_argument("--rrd", metavar="FILE", help="also record the twin's state to this .rrd file")
    p.add_argument("--record", metavar="DIR", help="also record the raw topics to rotating MCAP bags in DIR; a "
                   "restarted ingest reads what it missed from there")
    p.add_argument("--view", action="store_true", help="stream to a rerun viewer (gRPC on 127.0.0.1)")

    p = add("simulate-passage", "one vehicle-track interaction (VTI) passage of a bogie over the turnout",
            _simulate_passage)
    _add_turnout(p, required=True)
    p.add_argument("--vehicle", metavar="CFG", required=True, help="vehicle config: path or bundled name")
    p.add_argument("--speed-kmh", type=SPEED_KMH, metavar="V", required=True, help="running speed, km/h")
    p.add_argument("--dip-mm", type=DIP_MM, metavar="D", help="V-shaped dip depth at the crossing transition, mm")
    p.add_argument("--dip-length-m", type=DIP_LENGTH_M, metavar="L", help="dip length, m (total angle 4D/L)")
    _add_json(p)

    p = add("estimate-stiffness", "back-calculate per-bearer trackbed stiffness from the passages in a bag "
            "(calibration + Kalman tracking)", _lazy("turnout_twin.stiffness.cli", "run_estimate_stiffness"))
    p.add_argument("bag", metavar="BAG")
    _add_turnout(p)
    p.add_argument("--static", action="store_true", help="quasi-static model only (no dynamic correction; faster)")
    p.add_argument("--calibrate-on", type=PASSAGES, metavar="N", help="calibrate on the first N passages (default all)")
    _add_json(p)

    p = add("forecast", "iterative ballast settlement and crossing degradation forecast",
            _lazy("turnout_twin.forecast.cli", "run_forecast"))
    _add_turnout(p, required=True)
    p.add_argument("--traffic", metavar="CFG", required=True, help="traffic config: path or bundled name")
    p.add_argument("--to-mgt", type=MGT, metavar="X", required=True, help="forecast horizon, MGT")
    p.add_argument("--samples", type=SAMPLES, metavar="N", help="Monte-Carlo samples behind the bands (default 5; 1: no bands)")
    p.add_argument("--seed", type=SEED, default=0, metavar="S", help="random seed of the sampling")
    p.add_argument("--dip-groups", type=GROUPS, metavar="G", help="merge the traffic's dips into G groups (speed)")
    p.add_argument("--speed-points", type=SPEED_POINTS, default=1, metavar="P", help="speeds per train type (default 1: the mean)")
    p.add_argument("--profile-damage", action="store_true",
                   help="also evolve the crossing's rail profiles (wear, plastic deformation, RCF): the profile_damage block")
    p.add_argument("--crossing-model", choices=("empirical", "profile"), default="empirical",
                   help="the loop's crossing change: the empirical law (default) or the evolved nose profile, fed "
                        "back to the VTI (implies the profile_damage block; slow)")
    _add_json(p)

    # plan / compare: handlers in turnout_twin/plan/cli.py
    def plan_common(p: argparse.ArgumentParser, samples_help: str) -> None:
        _add_turnout(p, required=True)
        p.add_argument("--traffic", metavar="CFG", required=True, help="traffic config: path or bundled name")
        p.add_argument("--years", type=YEARS, default=10.0, metavar="Y", help="horizon, years (default 10)")
        p.add_argument("--regime", metavar="CFG", help="maintenance regime: path or bundled name "
                       "(config/regimes/NAME.yaml; default condition_based)")
        p.add_argument("--limits", metavar="CFG", help="limits: path or bundled name (config/limits; default default)")
        p.add_argument("--samples", type=SAMPLES, metavar="N", help=samples_help)
        p.add_argument("--seed", type=SEED, default=0, metavar="S", help="random seed of the sampling")
        p.add_argument("--crossing-model", choices=("empirical", "profile"), default="empirical",
                       help="the crossing change of every forecast: the empirical law (default) or the evolved "
                            "nose profile fed back to the VTI (implies --profile-damage; slow)")
        p.add_argument("--dip-groups", type=GROUPS, metavar="G", help="merge the traffic's dips into G groups (default 3)")
        p.add_argument("--start-date", metavar="YYYY-MM-DD", help="date of the start (default today, UTC)")
        p.add_argument("--out", metavar="DIR", help="also write the JSON and report.html (plan: and plan.rrd) into DIR")
        _add_json(p)

    p = add("plan", "the maintenance plan: limits, the time each is reached, the interventions of a regime over Y "
            "years", _lazy("turnout_twin.plan.cli", "run_plan_cli"))
    plan_common(p, "Monte-Carlo samples behind the bands (default 3)")
    p.add_argument("--stiffness", metavar="FILE", help="start from estimated trackbed stiffness (estimate-stiffness "
                   "--json output)")
    p.add_argument("--profile-forecast", metavar="FILE", help="plan grinding, weld repair and rail replacements on the "
                   "profile_damage block of this forecast --json file (default: the plan's own forecast's, when it has one)")
    p.add_argument("--profile-damage", action="store_true",
                   help="evolve the crossing's rail profiles on the plan's own forecast (slow): its profile_damage block")
    p = add("compare", "scenarios side by side on one turnout: first intervention, interventions per 10 years, "
            "peak Q, max ballast pressure", _lazy("turnout_twin.plan.cli", "run_compare_cli"))
    plan_common(p, "Monte-Carlo samples per scenario (default 1: nominal)")
    p.add_argument("--scenario", metavar="NAME", action="append", required=True,
                   help="a scenario: bundled name (config/scenarios/NAME.yaml) or path; repeat for more")
    p.add_argument("--profile-damage", action="store_true",
                   help="evolve the crossing's rail profiles on each scenario's forecast (slow): rail profile "
                        "interventions and the worst section per rail side by side")

    p = add("recalibrate", "fit the damage model parameters to measured history",
            _lazy("turnout_twin.forecast.cli", "run_recalibrate"))
    p.add_argument("history", metavar="HISTORY", help="a history folder (history.yaml, settlement.csv, scans/bags)")
    _add_turnout(p)
    p.add_argument("--dip-groups", type=GROUPS, metavar="G", help="merge the traffic's dips into G groups (speed)")
    _add_json(p)

    # profile-damage: handler in turnout_twin/forecast/cli.py (docs/interfaces.md#profile-damage)
    p = add("profile-damage", "measured rail profile damage of a CALIPRI series: per section and survey, worn and "
            "shape change area, height loss, side wear against the first survey",
            _lazy("turnout_twin.forecast.cli", "run_profile_damage_cli"))
    p.add_argument("scans", metavar="SCANS", help="a CALIPRI export, a folder of exports and bags, or a bag")
    p.add_argument("--traffic", metavar="CFG", help="traffic config: the surveys' MGT at its rate (path or bundled name)")
    p.add_argument("--start-mgt", type=bounded(0.0, 500.0, "MGT"), default=0.0, metavar="M",
                   help="MGT carried at --start-date (default 0)")
    p.add_argument("--start-date", metavar="YYYY-MM-DD", help="date at which the turnout had carried --start-mgt "
                   "(default: the first survey)")
    p.add_argument("--survey-gap-h", type=bounded(0.0, 24.0 * 365, "h", lo_open=True), default=6.0, metavar="H",
                   help="scans further apart than H hours belong to different surveys (default 6)")
    p.add_argument("--recalibrate", action="store_true",
                   help="fit the crossing steel's wear coefficient and ratchet rate to the series (needs --traffic "
                   "and --turnout) and forecast the profile change with its band: the recalibration block")
    _add_turnout(p)
    p.add_argument("--forecast-mgt", type=_mgt_list, metavar="M[,M...]",
                   help="with --recalibrate: MGT after the first survey to forecast the profile change at "
                   "(default 2 and 4 times the series' span)")
    _add_json(p)

    # fleet: handler in turnout_twin/fleet/cli.py
    p = add("fleet", "every site of a fleet manifest through estimate-stiffness, recalibrate, forecast and plan on "
            "Dask (a local cluster on 127.0.0.1 by default); writes DIR/fleet.json, fleet.parquet, fleet.csv, "
            "fleet.html and DIR/sites/ID/; exit 4 when some sites failed", _lazy("turnout_twin.fleet.cli", "run_fleet_cli"))
    p.add_argument("manifest", metavar="MANIFEST", help="fleet manifest: a path or a bundled name (config/fleet/NAME.yaml)")
    p.add_argument("--out", metavar="DIR", required=True, help="output folder (a re-run into it redoes only what changed)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler (tcp://host:8786) instead of the "
                   "local cluster")
    p.add_argument("--workers", type=bounded(1, 512, "worker processes", integer=True), metavar="N",
                   help="worker processes of the local cluster (default: one per core)")
    p.add_argument("--memory-limit", metavar="SIZE", help="memory limit per local worker, e.g. 2GiB (default "
                   "min(4 GiB, RAM / workers)); a worker above it is restarted and its site run again")
    _add_json(p)

    p = add("make-campaign", "write a synthetic field campaign bag (VTI-simulated trains, sensor models, "
            "CALIPRI scans) with its ground truth in BAG/truth.json", _make_campaign)
    _add_turnout(p, required=True)
    p.add_argument("--out", metavar="BAG", required=True, help="bag directory to write")
    p.add_argument("--hours", type=HOURS, default=1.0, metavar="H", help="campaign duration, hours")
    p.add_argument("--seed", type=SEED, default=0, metavar="S", help="random seed")
    p.add_argument("--traffic", metavar="CFG", default="uk_mixed", help="traffic mix (default uk_mixed)")
    p.add_argument("--trains", type=TRAINS, metavar="N", help="exactly N trains (default: the traffic's rate x hours)")
    p.add_argument("--change", metavar="BEARER:SIDE:FACTOR[:AT]",
                   help="a bearer end's trackbed stiffness x FACTOR from fraction AT of the campaign (e.g. B045:6ft:0.5:0.5)")
    p.add_argument("--dead-channel", action="append", metavar="ID", help="a channel that records a flat line (repeatable)")
    p.add_argument("--sample-rate-hz", type=SAMPLE_RATE_HZ, default=500.0, help="logger sample rate, Hz ([Grossoni 2019]: 500)")
    p.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    p.add_argument("--overwrite", action="store_true", help="replace an existing BAG")
    _add_json(p)

    # lateral-passage: handler in turnout_twin/lateral/cli.py (docs/interfaces.md#lateral-passage)
    p = add("lateral-passage", "the lateral path of a bogie's wheelsets through the switch and crossing panels: "
            "lateral position, yaw, patches, T-gamma and FI_surf along x", _lazy("turnout_twin.lateral.cli",
                                                                                 "run_lateral_cli"))
    p.add_argument("--turnout", metavar="CFG", required=True, help="turnout config with a switch block (name or path)")
    p.add_argument("--vehicle", metavar="CFG", required=True, help="vehicle config with a lateral block (name or path)")
    p.add_argument("--route", choices=("through", "diverging"), required=True)
    p.add_argument("--speed-kmh", type=bounded(5.0, 250.0, "km/h"), metavar="V", required=True)
    p.add_argument("--wheels", metavar="SET", help="S1002, synthetic, synthetic_15 or a wheel profile file "
                   "(default: the vehicle's wheel_set)")
    p.add_argument("--lateral-mm", type=bounded(-10.0, 10.0, "mm"), metavar="Y", default=0.0,
                   help="initial lateral position of the wheelsets (positive to the left)")
    p.add_argument("--friction", type=bounded(0.0, 1.0, ""), metavar="MU", help="friction coefficient (default: config)")
    p.add_argument("--gauge-widening-mm", type=bounded(0.0, 40.0, "mm"), metavar="D",
                   help="dynamic gauge widening amplitude at the switch entry (default: the turnout's)")
    p.add_argument("--summary", action="store_true", help="leave out the per-x traces and patches")
    p.add_argument("--vti-loads", action="store_true", help="wheel loads over the crossing and switch panels from the "
                   "vertical VTI (simulate-passage) instead of the static load")
    p.add_argument("--switch-pad-kn-per-mm", type=bounded(5.0, 5000.0, "kN/mm"), metavar="K",
                   help="what-if: rail pad / baseplate stiffness of every bearer of the switch panel (the VTI's "
                   "wheel loads over the switch panel)")
    p.add_argument("--rrd", metavar="FILE", help="also write a rerun recording: the contact band on the rail heads "
                   "along x coloured by p0, T-gamma and FI_surf")
    p.add_argument("--report", metavar="HTML", help="also write the same view as a self-contained HTML page")
    _add_json(p)

    # contact: handler in turnout_twin/contact/cli.py (docs/interfaces.md#contact)
    p = add("contact", "wheel-rail contact of one wheel on its rail: every patch (Hertz or strips), FASTSIM creep "
            "forces, T-gamma, FI_surf", _lazy("turnout_twin.contact.cli", "run_contact_cli"))
    p.add_argument("--wheel", metavar="FILE", required=True, help="wheel profile (.prw, CALIPRI .csv, plain y z text)")
    p.add_argument("--rail", metavar="FILE", required=True, help="rail profile (.prr, .csv, .slcs with --at-m, text)")
    p.add_argument("--lateral-mm", type=bounded(-30.0, 30.0, "mm"), metavar="Y", required=True,
                   help="wheelset shift toward this wheel's flange side (positive: flange toward the gauge face)")
    p.add_argument("--yaw-mrad", type=bounded(-100.0, 100.0, "mrad"), metavar="PSI", required=True,
                   help="angle of attack (positive: rolling carries the wheel toward its field side)")
    p.add_argument("--load-kn", type=bounded(0.0, 1000.0, "kN", lo_open=True), metavar="FZ", required=True,
                   help="the wheel's vertical load")
    p.add_argument("--rail-inclination", metavar="R", default="1/40", help="1/20, 1/40 (default) or 0 (a canted profile)")
    p.add_argument("--gauge-mm", type=bounded(900.0, 2000.0, "mm"), metavar="G", default=1435.0)
    p.add_argument("--flange-back-mm", type=bounded(850.0, 1950.0, "mm"), metavar="B", default=1360.0)
    p.add_argument("--wheel-radius-mm", type=bounded(150.0, 800.0, "mm"), metavar="R0", default=460.0)
    p.add_argument("--friction", type=bounded(0.0, 2.0, ""), metavar="MU", help="friction coefficient (default: config)")
    p.add_argument("--speed-kmh", type=bounded(0.0, 400.0, "km/h", lo_open=True), metavar="V",
                   help="rolling speed: scales the slip velocities only (default: config)")
    p.add_argument("--at-m", type=bounded(-100.0, 100.0, "m"), metavar="X", help="position along a .slcs rail slice file")
    p.add_argument("--rail-position-mm", type=bounded(0.0, 2000.0, "mm"), metavar="Y0",
                   help="rail profile origin's distance from the track centre (instead of placing it by the gauge)")
    _add_json(p)

    p = add("validate-config", "load and validate a config file; one line naming file, key and problem if bad",
            _validate_config)
    p.add_argument("kind", choices=("turnout", "vehicle", "traffic"))
    p.add_argument("config", metavar="CFG", help="a path or a bundled name")
    _add_json(p)

    p = add("bag-info", "topics, types, counts and time span of a bag", _bag_info)
    p.add_argument("bag", metavar="BAG")
    _add_json(p)
    return parser


def main(argv: list[str] | None = None) -> int:
    """The console script: parse, run the command, print its document; the exit code of
    turnout_twin.errors.EXIT_CODES. No traceback reaches the user: an error of theirs is one
    line, a defect of the twin one line and a crash report."""
    parser = build_parser()
    args = parser.parse_args(argv)
    import signal
    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, _raise_interrupted)
    # Ctrl-C / kill -INT stops cleanly even when the shell that started us ignored SIGINT (a
    # background job of a non-interactive shell inherits SIG_IGN, and Python then installs no
    # KeyboardInterrupt handler): as the nodes do (nodes/common.py)
    signal.signal(signal.SIGINT, _raise_interrupted)

    def interrupted(signum: int) -> int:
        # Ctrl-C, SIGTERM (timeout, systemd) or SIGHUP: what was started has been stopped by now
        # (every `finally` ran); a second signal during the last clean-up must not print a traceback
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            signal.signal(sig, signal.SIG_IGN)
        _say(f"turnout-twin {args.command}: interrupted ({signal.Signals(signum).name}); stopped, "
             "no result written")
        return 128 + int(signum)

    try:
        result = args.handler(args)
        if result is not None:
            if getattr(args, "json", False):
                json.dump(result, sys.stdout, allow_nan=False)
                sys.stdout.write("\n")
            else:
                print(json.dumps(result, indent=2, allow_nan=False))
            sys.stdout.flush()
    except KeyboardInterrupt as exc:
        return interrupted(getattr(exc, "signum", signal.SIGINT))
    except BrokenPipeError as exc:
        if _stdout_gone():
            return _broken_pipe()
        return _user_error(args.command, exc)
    except SystemExit:
        raise
    except Exception as exc:  # noqa: BLE001 - the edge: every failure becomes one line and an exit code
        if _RECEIVED:   # the interrupt came back as another error from inside an extension
            return interrupted(_RECEIVED[0])
        if is_user_error(exc):
            return _user_error(args.command, exc)
        report = write_crash_report(exc, f"turnout-twin {args.command}", _out_dir(args))
        _say(f"turnout-twin {args.command}: {internal_error_line(exc, report)}")
        return EXIT_INTERNAL
    return EXIT_OK


def _say(line: str) -> None:
    """One line on stderr, even when stderr is closed (nothing else can be done then)."""
    try:
        print(line, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


def _user_error(command: str, exc: BaseException) -> int:
    _say(f"turnout-twin {command}: error: {one_line(exc, 1000)}")
    return EXIT_ERROR


def _stdout_gone() -> bool:
    """Whether stdout's reader has gone (a pipe's write end polls POLLERR once its reader closed),
    as opposed to a broken socket of the command's own."""
    import select
    try:
        poller = select.poll()
        poller.register(sys.stdout.fileno(), select.POLLERR | select.POLLHUP)
        return any(ev & (select.POLLERR | select.POLLHUP) for _, ev in poller.poll(0))
    except (OSError, ValueError):
        return True


def _broken_pipe() -> int:
    """Stdout's reader went away (`| head`): stop quietly, as a shell tool does, with 128 + SIGPIPE.
    stdout is pointed at /dev/null first, so the interpreter's final flush does not complain."""
    import os
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass
    return EXIT_BROKEN_PIPE


def _out_dir(args: argparse.Namespace) -> str | None:
    """Where a crash report goes: the command's output folder if it has one."""
    out = getattr(args, "out", None)
    if not out or getattr(args, "command", "") == "make-campaign":
        return None   # make-campaign's --out is a bag: nothing else belongs inside it
    return str(out)


if __name__ == "__main__":
    sys.exit(main())
