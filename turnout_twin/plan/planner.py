"""The maintenance plan: limits, time to each, and a regime's interventions inside the forecast loop.

``run_plan(turnout, traffic, ...)`` runs

1. the **do-nothing forecast** (``samples`` Monte-Carlo runs, [Six 2023] / [Civil-Comp 2024] loop) until the
   horizon or until the models leave their validity range (limits file,
   ``model_validity``: said in the output, not extrapolated), and reads from its samples
   the MGT and date at which every limit is reached (median, 5-95 %);
2. the **regime** for every sample (the same draws of stiffness and damage parameters):
   the forecast loop with a stop check after every step; when a trigger limit is reached
   (or an interval is due) the loop stops there, the intervention changes the state
   (tamping, crossing repair, pad renewal; turnout_twin/plan/regime.py) and the loop goes
   on from it. Tamped ballast settles faster (``rate_factor`` of the loop, Sato's
   consolidation term) until it has consolidated. The nominal sample gives the timeline
   (which, where, when, the state before and after), the others the 5-95 % band of the
   date of each intervention (the k-th of its kind).

``compare(...)`` runs the plan of each scenario on the same turnout.
"""
from __future__ import annotations

import dataclasses
import datetime as _dt
import os
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from turnout_twin.config import ConfigError
from turnout_twin.damage import damage_params
from turnout_twin.forecast.loop import DAYS_PER_YEAR, MARGIN_M, _lognormal, _sample_params, forecast
from turnout_twin.forecast.state import initial_state
from turnout_twin.inputs import UsageError
from turnout_twin.vti import TrackModel, crossing_panel_x_range

from .limits import LimitSet, load_limits, percentiles, state_measures, time_to_limits
from .profile import PROFILE_KINDS, BlockError, profile_block_of, profile_plan, worst_at
from .regime import Regime, load_regime

if TYPE_CHECKING:
    from turnout_twin.config import Traffic, Turnout

__all__ = ["PlanSettings", "run_plan", "compare", "line_speed_kmh", "reported_bearers", "plan_message_fields"]

GEOMETRY = ("longitudinal_level", "twist", "crossing_geometry_change")


@dataclass(frozen=True)
class PlanSettings:
    years: float = 10.0
    samples: int = 3
    seed: int = 0
    dip_groups: int | None = 3
    start_date: _dt.date = _dt.date(2027, 1, 1)
    structural: bool = True
    workers: int | None = None   # processes for the samples (None: 2 when there are several samples and cores)
    threads: int | None = None   # threads of each forecast (forecast(threads=...)); 1 inside a process pool
    profile_damage: bool = False  # evolve the crossing's rail profiles on the do-nothing forecast (its block)
    # the loop's crossing change in every forecast of the plan: "empirical" (the [Civil-Comp 2024] law) or
    # "profile" (the evolved nose, fed back to the VTI; forecast/profile_damage.ProfileCoupling); with
    # "profile" the do-nothing forecast's block is its own coupled one
    crossing_model: str = "empirical"


def line_speed_kmh(traffic: Traffic) -> float:
    """The line speed the limits' speed band is chosen by: the fastest train type's mean speed."""
    return max(t.speed_mean_kmh for t in traffic.trains)


def reported_bearers(turnout: Turnout) -> np.ndarray:
    """Indices (into the turnout) of the bearers the forecast reports (the loaded part of its panel)."""
    xr = crossing_panel_x_range(turnout)
    if xr is None:
        x = np.asarray(turnout.bearer_x_m)
        xr = (float(x[0]), float(x[-1]))
    tm = TrackModel.from_turnout(turnout, x_range=xr)
    x = tm.bearer_x
    loaded = (x >= x[0] + MARGIN_M - 1e-9) & (x <= x[-1] - MARGIN_M + 1e-9)
    return np.array([turnout.bearer_index(b) for b, keep in zip(tm.bearer_ids, loaded) if keep])


class _Dates:
    def __init__(self, traffic: Traffic, start: _dt.date, start_mgt: float = 0.0):
        self.days_per_mgt = DAYS_PER_YEAR / traffic.mgt_per_year
        self.start, self.start_mgt = start, float(start_mgt)

    def __call__(self, mgt: float) -> str:
        return (self.start + _dt.timedelta(days=(float(mgt) - self.start_mgt) * self.days_per_mgt)).isoformat()


def _validity(limits: LimitSet, rep: np.ndarray):
    def check(st, q_max_n: float) -> str:
        if q_max_n > limits.validity_peak_contact_force_n:
            return (f"peak contact force {q_max_n / 1e3:.0f} kN beyond the models' range "
                    f"({limits.validity_peak_contact_force_n / 1e3:.0f} kN, {limits.file}: model_validity)")
        if st.crossing_change_m > limits.validity_crossing_change_m:
            return (f"crossing geometry change {st.crossing_change_m * 1e3:.2f} mm beyond the models' range "
                    f"({limits.validity_crossing_change_m * 1e3:.1f} mm)")
        s = float(st.settlement_m[rep].max())
        if s > limits.validity_settlement_m:
            return f"settlement {s * 1e3:.1f} mm beyond the models' range ({limits.validity_settlement_m * 1e3:.0f} mm)"
        return ""
    return check


def _summary(st, rep: np.ndarray, x: np.ndarray, limits: LimitSet, q_max_n: float | None = None) -> dict[str, Any]:
    m = state_measures(st.settlement_m[rep], x, st.crossing_change_m, q_max_n or 0.0, None, limits)
    out = {"mgt": round(float(st.mgt), 4), "max_settlement_mm": round(float(st.settlement_m[rep].max()) * 1e3, 4),
           "max_longitudinal_level_mm": round(float(m["longitudinal_level"].max()) * 1e3, 4),
           "max_twist_mm_per_m": round(float(m["twist"].max()) * 1e3, 4),
           "crossing_change_mm": round(float(st.crossing_change_m) * 1e3, 4)}
    return out


@dataclass
class _RegimeRun:
    events: list            # dicts (nominal detail)
    segments: list          # ForecastResult per segment
    validity: tuple | None  # (mgt, reason)
    stops: int


def _regime_run(turnout, traffic, params, k, limits: LimitSet, regime: Regime, horizon: float, rep, x_rep,
                settings: PlanSettings, nominal: bool, start: Any = None) -> _RegimeRun:
    n = turnout.n_bearers
    state = initial_state(turnout, trackbed_stiffness_n_per_m=k)
    if start is not None:
        state.crossing_change_m, state.crossing_axles = start.crossing_change_m, start.crossing_axles
        state.crossing_profiles = start.crossing_profiles
        state.mgt, state.axles, state.days = start.mgt, start.axles, start.days
        state.settlement_m = start.settlement_m.copy()
    k0 = np.array(k, float)
    mgt_per_year = traffic.mgt_per_year
    axles_per_mgt = traffic.axles_per_day / (traffic.gross_tonnes_per_day / 1e6)
    tamping = regime.get("tamping")
    law = tamping.post_tamping if tamping is not None else None
    decay_axles = law.decay_mgt * axles_per_mgt if law is not None else 1.0
    tamped_at = np.full((n, 2), -np.inf)
    last = {iv.kind: -np.inf for iv in regime.interventions}
    due = {iv.kind: state.mgt + iv.interval_years * mgt_per_year for iv in regime.interventions if iv.interval_years}
    ageing = regime.pad_stiffening_per_mgt > 0
    next_age = state.mgt + regime.ageing_step_mgt if ageing else np.inf
    valid = _validity(limits, rep)
    limit_objs = {name: limits.get(name) for iv in regime.interventions for name in iv.limits}
    events: list = []
    segments: list = []
    reason_holder: dict = {}

    def rate_factor(st):
        if law is None or not np.isfinite(tamped_at).any():
            return None, None
        since = st.axles - tamped_at
        f = np.where(np.isfinite(since), 1.0 + (law.initial_rate_factor - 1.0) * np.exp(-np.clip(since, 0, None)
                                                                                       / decay_axles), 1.0)
        young = np.isfinite(since) & (since < 4.0 * decay_axles)
        return f, (decay_axles / 4.0 if young.any() else None)

    def triggered(st, q_max_n) -> list[tuple[str, str]]:
        """(kind, limit name) of every limit-triggered intervention whose trigger is met."""
        out, meas = [], None
        for iv in regime.interventions:
            if not iv.limits or st.mgt - last[iv.kind] < regime.min_interval_mgt:
                continue
            if meas is None:
                meas = state_measures(st.settlement_m[rep], x_rep, st.crossing_change_m, q_max_n, None, limits)
                reason_holder["meas"] = meas
            for name in iv.limits:
                lim = limit_objs[name]
                if np.max(meas[lim.quantity]) >= lim.value:
                    out.append((iv.kind, name))
                    break
        return out

    def stop(st, q_max_n, run):
        why = valid(st, q_max_n)
        if why:
            return "validity: " + why
        hits = triggered(st, q_max_n)
        if hits:
            return f"limit:{hits[0][0]}:{hits[0][1]}"
        # fixed intervals and the ageing update after the limits: a limit reached on the same step wins
        for kind, m in due.items():
            if st.mgt >= m - 1e-9:
                return f"due:{kind}"
        if st.mgt >= next_age - 1e-9:
            return "ageing"
        return ""

    validity = None
    stops = 0
    box: dict[str, Any] = {"state": state, "renewed": state.mgt}

    def apply(kind: str, trigger: str, q_max_n: float) -> None:
        st = box["state"]
        iv = regime.get(kind)
        assert iv is not None, f"the regime triggered {kind}, which it does not define"
        before = _summary(st, rep, x_rep, limits, q_max_n)
        where: list[str] = []
        treated = None
        if kind == "tamping":
            if trigger == "interval":
                idx = rep
            else:
                meas = state_measures(st.settlement_m[rep], x_rep, st.crossing_change_m, 0.0, None, limits)
                over = np.zeros(rep.size, bool)
                for name in iv.limits:
                    lim = limits.get(name)
                    if lim.quantity in ("longitudinal_level", "twist"):
                        over |= meas[lim.quantity] >= lim.value * 0.999
                if not over.any():
                    over[:] = True
                xo = x_rep[over]
                idx = rep[(x_rep >= xo.min() - iv.extent_m - 1e-9) & (x_rep <= xo.max() + iv.extent_m + 1e-9)]
            st.settlement_m[idx] *= (1.0 - iv.restored_fraction)
            tamped_at[idx] = st.axles
            ids = [turnout.bearer_ids[i] for i in idx]
            where = [ids[0], ids[-1]] if len(ids) > 1 else ids
            treated = len(ids)
        elif kind == "crossing_repair":
            st.crossing_change_m = 0.0
            st.crossing_axles = 0.0
            st.crossing_dip_increase_m = 0.0
            st.crossing_profiles = None     # a coupled forecast starts the repaired crossing's sections new
            where = ["crossing"]
        elif kind == "pad_renewal":
            st.trackbed_stiffness_n_per_m = k0.copy()
            box["renewed"] = st.mgt
            where = ["all bearers"]
        last[kind] = st.mgt
        ev = {"kind": kind, "where": where, "mgt": round(float(st.mgt), 4), "trigger": trigger}
        if nominal:
            ev["bearers_treated"] = treated
            ev["state_before"] = before
            ev["state_after"] = _summary(st, rep, x_rep, limits)
        events.append(ev)

    coupling = _coupling(turnout, traffic, settings)
    while box["state"].mgt < horizon - 1e-9 and stops < 10_000:
        state = box["state"]
        marks = tuple(sorted(m for m in list(due.values()) + [next_age] if state.mgt + 1e-9 < m < horizon))
        res = forecast(turnout, traffic, horizon, state=state, params=params, samples=1, progress=False,
                       dip_groups=settings.dip_groups, checkpoints_mgt=marks, stop=stop, rate_factor=rate_factor,
                       structural=settings.structural and nominal, threads=settings.threads,
                       crossing_profiles=coupling)
        segments.append(res)
        state = box["state"] = res.final_state.copy()
        why = res.stopped
        if not why:
            break
        stops += 1
        if why.startswith("validity"):
            validity = (float(state.mgt), why[len("validity: "):])
            break
        if why == "ageing":
            factor = min(regime.pad_max_factor, 1.0 + regime.pad_stiffening_per_mgt * (state.mgt - box["renewed"]))
            state.trackbed_stiffness_n_per_m = k0 * factor
            next_age = state.mgt + regime.ageing_step_mgt
            continue
        q = float(res.peak_contact_force_max_n[-1])
        if why.startswith("due:"):
            kind = why[4:]
            iv = regime.get(kind)
            assert iv is not None and iv.interval_years is not None, f"{kind} fell due without an interval"
            due[kind] = state.mgt + iv.interval_years * mgt_per_year
            todo = [(kind, "interval")]
        else:
            # every intervention whose limit is reached at this state, not only the first
            todo = triggered(state, q)
        for kind, trigger in todo:
            apply(kind, trigger, q)
    return _RegimeRun(events, segments, validity, stops)


def _worker_init() -> None:
    """A pool worker ends with the plan that started it (even a kill -9 of it: PR_SET_PDEATHSIG on
    Linux) and leaves Ctrl-C to it (the parent stops the workers and says so, one line)."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL, 0, 0, 0)   # 1 = PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _run_jobs(jobs: list, workers: int) -> list:
    """[fn(*args)] of the jobs, in order; in ``workers`` spawned processes when > 1 (spawn, not
    fork: the caller may have threads, e.g. the forecast node). On any exception or interrupt in
    the parent the workers it started are stopped before it propagates."""
    if workers <= 1:
        return [fn(*a) for fn, a in jobs]
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_worker_init)
    try:
        futures = [pool.submit(fn, *a) for fn, a in jobs]
        out = [f.result() for f in futures]
    except BaseException:
        procs = list(getattr(pool, "_processes", {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            if p.is_alive():
                p.kill()
        for p in procs:
            p.join(timeout=5)
        raise
    pool.shutdown(wait=True)
    return out


def _coupling(turnout, traffic, settings: PlanSettings):
    """The ProfileCoupling factory of a plan job with the profile crossing model (made in the job's own
    process: it holds the load cases' VTI results), else None."""
    if settings.crossing_model != "profile":
        return None
    from turnout_twin.forecast.profile_damage import ProfileCoupling
    return ProfileCoupling.factory(turnout, traffic)


def _do_nothing(turnout, traffic, horizon: float, settings: PlanSettings, state0, limits: LimitSet, rep):
    valid = _validity(limits, rep)
    res = forecast(turnout, traffic, horizon, samples=settings.samples, seed=settings.seed, progress=False,
                   dip_groups=settings.dip_groups, stop=lambda st, q, run: valid(st, q), state=state0,
                   structural=settings.structural, threads=settings.threads,
                   crossing_profiles=_coupling(turnout, traffic, settings))
    if settings.profile_damage and res.profile_damage is None:
        from turnout_twin.forecast.profile_damage import profile_damage_block
        res.profile_damage = profile_damage_block(turnout, traffic, res)
    return res


def _timeline(segments: list, limits: LimitSet, dates: _Dates) -> dict[str, Any]:
    cols: dict[str, list] = {k: [] for k in ("mgt", "max_settlement_mm", "max_longitudinal_level_mm",
                                             "max_twist_mm_per_m", "crossing_change_mm", "peak_contact_force_kn",
                                             "max_ballast_pressure_kpa", "max_rail_moment_knm",
                                             "max_bearer_moment_knm", "crossing_moment_knm")}
    per_bearer: list = []
    for res in segments:
        side = res.sample_settlement_side_m[0]
        meas = state_measures(side, res.bearer_x_m, 0.0, 0.0, None, limits)
        cols["mgt"] += res.mgt.round(5).tolist()
        cols["max_settlement_mm"] += (res.settlement_m.max(axis=1) * 1e3).round(4).tolist()
        cols["max_longitudinal_level_mm"] += (meas["longitudinal_level"].max(axis=1) * 1e3).round(4).tolist()
        cols["max_twist_mm_per_m"] += (meas["twist"].max(axis=1) * 1e3).round(4).tolist()
        cols["crossing_change_mm"] += (res.crossing_change_m * 1e3).round(4).tolist()
        cols["peak_contact_force_kn"] += (res.peak_contact_force_max_n / 1e3).round(2).tolist()
        cols["max_ballast_pressure_kpa"] += (res.sample_ballast_pressure_max_pa[0].max(axis=1) / 1e3).round(2).tolist()
        st = res.structural
        if st is not None:
            cols["max_rail_moment_knm"] += (st.rail_moment_nm.max(axis=(1, 2)) / 1e3).round(3).tolist()
            cols["max_bearer_moment_knm"] += (st.bearer_moment_rail_seat_nm.max(axis=1) / 1e3).round(3).tolist()
            cols["crossing_moment_knm"] += (st.crossing_moment_nm / 1e3).round(3).tolist()
        per_bearer.append(res.settlement_m)
    cols["date"] = [dates(m) for m in cols["mgt"]]
    if not cols["max_rail_moment_knm"]:
        for k in ("max_rail_moment_knm", "max_bearer_moment_knm", "crossing_moment_knm"):
            cols.pop(k)
    return cols


def run_plan(turnout: Turnout, traffic: Traffic, *, limits: LimitSet | str = "default", regime: Regime | str = "condition_based",
             settings: PlanSettings = PlanSettings(), state_stiffness: np.ndarray | None = None,
             stiffness_std: np.ndarray | None = None, start_mgt: float = 0.0,
             crossing_change_m: float = 0.0, profile_forecast: dict[str, Any] | None = None) -> dict[str, Any]:
    """The plan of one turnout under one traffic (``plan --json``, docs/interfaces.md#plan).

    ``state_stiffness`` (n, 2): trackbed stiffness estimates to start from (e.g.
    ``estimate-stiffness --json``), with their std for the sampling; ``start_mgt`` the
    traffic already carried (the plan's dates count from it), ``crossing_change_m`` the
    crossing's measured change (the twin's live state: the forecast node).

    Rail profile interventions (plan/profile.py) are planned on the ``profile_damage`` block of
    the do-nothing forecast when it has one, or of ``profile_forecast`` (a forecast document:
    ``mgt`` and ``profile_damage``) when given; with neither the plan has none.

    Raises:
        ConfigError: bad limits / regime file, a regime naming a limit the file lacks.
    """
    t0 = time.perf_counter()
    if isinstance(limits, str):
        limits = load_limits(limits, speed_kmh=line_speed_kmh(traffic))
    if isinstance(regime, str):
        regime = load_regime(regime, known_limits=tuple(limits.names()), profile_limits=limits.profile_limit_map())
    else:
        for iv in regime.interventions:
            for name in iv.limits:
                limits.get(name)
        if regime.rail_profile is not None:
            for act in regime.rail_profile.actions:
                for name in act.limits:
                    if name not in limits.profile_limit_map():
                        raise ConfigError(f"{regime.file}: rail_profile: {act.kind}: no rail profile limit {name!r} "
                                          f"in {limits.file}")
    params = damage_params(turnout)
    horizon = float(start_mgt) + float(settings.years) * traffic.mgt_per_year
    dates = _Dates(traffic, settings.start_date, start_mgt)
    rep = reported_bearers(turnout)
    x_rep = np.asarray(turnout.bearer_x_m, float)[rep]
    k_nom = np.array(turnout.trackbed_stiffness_n_per_m if state_stiffness is None else state_stiffness, float)

    state0 = initial_state(turnout, trackbed_stiffness_n_per_m=k_nom, trackbed_stiffness_std_n_per_m=stiffness_std,
                           crossing_change_m=float(crossing_change_m), mgt=float(start_mgt))
    # the draws of every sample, made here (the same whatever runs them)
    rng = np.random.default_rng(settings.seed)
    draws = []
    for s in range(settings.samples):
        k, p = k_nom, params
        if s > 0:
            if stiffness_std is not None:
                cv = stiffness_std / k_nom
                k = k_nom * np.exp(np.sqrt(np.log1p(cv * cv)) * rng.standard_normal(k_nom.shape))
            else:
                k = k_nom * _lognormal(rng, params.uncertainty.trackbed_stiffness_cv, k_nom.shape)
            p = _sample_params(params, rng)
        draws.append((p, k))
    # 1. do nothing: when is each limit reached (every sample stops where the models end);
    # 2. the regime, sample by sample with the forecast's own draws. Independent: run side by
    # side in processes when there are cores for it (the VTI is single-threaded)
    workers = settings.workers or (min(2, os.cpu_count() or 1) if settings.samples > 1 else 1)
    if workers > 1 and settings.threads is None:
        # the processes already take the cores: threads inside them would only contend
        settings = dataclasses.replace(settings, threads=1)
    jobs = [(_do_nothing, (turnout, traffic, horizon, settings, state0, limits, rep))] + [
        (_regime_run, (turnout, traffic, p, k, limits, regime, horizon, rep, x_rep, settings, s == 0, state0))
        for s, (p, k) in enumerate(draws)]
    results = _run_jobs(jobs, workers)
    base, runs = results[0], results[1:]
    lim_rows = time_to_limits(base, limits, date_of=dates)
    nom = runs[0]
    interventions = []
    seen: dict[str, int] = {}
    for ev in nom.events:
        i = seen.get(ev["kind"], 0)
        seen[ev["kind"]] = i + 1
        mg = []
        for r in runs:
            same = [e for e in r.events if e["kind"] == ev["kind"]]
            mg.append(same[i]["mgt"] if i < len(same) else np.inf)
        pct = percentiles(mg)
        row = dict(ev)
        row.update(date=dates(ev["mgt"]), date_p05=None if pct["p05"] is None else dates(pct["p05"]),
                   date_p95=None if pct["p95"] is None else dates(pct["p95"]),
                   date_p50=None if pct["p50"] is None else dates(pct["p50"]),
                   mgt_p05=pct["p05"], mgt_p50=pct["p50"], mgt_p95=pct["p95"])
        interventions.append(row)
    counts = {kind: sum(1 for e in nom.events if e["kind"] == kind) for kind in ("tamping", "crossing_repair",
                                                                                  "pad_renewal")}
    prof, prof_source = _profile_part(base, profile_forecast, limits, regime, horizon, dates)
    if prof is not None:
        interventions = sorted(interventions + prof["interventions"], key=lambda e: e["mgt"])
        counts.update({kind: sum(1 for e in prof["interventions"] if e["kind"] == kind) for kind in PROFILE_KINDS})
    first = interventions[0] if interventions else None
    first_prof = prof["interventions"][0] if prof and prof["interventions"] else None
    timeline = _timeline(nom.segments, limits, dates)
    reached_geometry = [r for r in lim_rows if r["quantity"] in GEOMETRY and r["reached_mgt"]["p50"] is not None]
    first_limit = min(reached_geometry, key=lambda r: r["reached_mgt"]["p50"], default=None)
    st = base.structural
    out = {
        "turnout": turnout.name, "traffic": traffic.name, "regime": regime.name, "limits_file": limits.file,
        "line_speed_kmh": limits.speed_kmh, "horizon_years": float(settings.years), "horizon_mgt": round(horizon, 4),
        "start_mgt": float(start_mgt),
        "mgt_per_year": round(traffic.mgt_per_year, 4), "start_date": settings.start_date.isoformat(),
        "samples": settings.samples, "crossing_model": settings.crossing_model,
        "limits": lim_rows,
        "first_limit": None if first_limit is None else {k: first_limit[k] for k in ("name", "location", "reached_mgt",
                                                                                     "reached_date")},
        "do_nothing": {"until_mgt": round(float(base.mgt[-1]), 4), "until_date": dates(float(base.mgt[-1])),
                       "stopped": base.stopped or None, "steps": base.steps},
        "interventions": interventions,
        "counts": counts,
        "interventions_per_10_years": round(len(interventions) * 10.0 / float(settings.years), 3),
        "last_mgt": round(float(nom.segments[-1].mgt[-1]), 4),
        "first_intervention": None if first is None else {
            "kind": first["kind"], "date": first["date"], "mgt": first["mgt"], "date_p05": first["date_p05"],
            "date_p95": first["date_p95"], "where": first["where"]},
        "beyond_validity": None if nom.validity is None else {
            "mgt": round(nom.validity[0], 4), "date": dates(nom.validity[0]), "reason": nom.validity[1],
            "note": "the plan stops here: the models are not extrapolated beyond their range"},
        "profile_limits": [] if prof is None else prof["profile_limits"],
        "first_profile_intervention": None if first_prof is None else {
            k: first_prof[k] for k in ("kind", "date", "mgt", "date_p05", "date_p95", "where", "trigger", "x_m")},
        "rail_profile_source": prof_source,
        # the untreated profiles' worst section per rail and quantity over the block's MGT steps
        "rail_profile_worst": None if prof is None else prof["worst"],
        "timeline": timeline,
        "peak_contact_force_kn": round(max(timeline["peak_contact_force_kn"]), 2),
        "max_ballast_pressure_kpa": round(max(timeline["max_ballast_pressure_kpa"]), 2),
        "regime_source": regime.source,
        "steps": int(sum(s.steps for s in nom.segments)),
        "passages": int(base.passages + sum(s.passages for r in runs for s in r.segments)),
    }
    if st is not None:
        out["structural_do_nothing_start"] = {
            "bearer_ids": list(base.bearer_ids),
            "rail_moment_knm": (st.rail_moment_nm[0].max(axis=1) / 1e3).round(3).tolist(),
            "bearer_moment_rail_seat_knm": (st.bearer_moment_rail_seat_nm[0] / 1e3).round(3).tolist(),
            "bearer_moment_centre_knm": (st.bearer_moment_centre_nm[0] / 1e3).round(3).tolist(),
            "ballast_pressure_kpa": (st.ballast_pressure_pa[0] / 1e3).round(2).tolist(),
            "crossing_moment_knm": round(float(st.crossing_moment_nm[0]) / 1e3, 3)}
    out["wall_time_s"] = round(time.perf_counter() - t0, 3)
    return out


def _profile_part(base, given: dict[str, Any] | None, limits: LimitSet, regime: Regime, horizon: float,
                  dates: _Dates) -> tuple[dict[str, Any] | None, str | None]:
    """The rail profile part of the plan (plan/profile.py) and where its block came from: the do-nothing
    forecast's own ``profile_damage`` (``"forecast"``), the one given (``"given"``), or none."""
    got, source = None, None
    if given is not None:
        got, source = profile_block_of(given), "given"
        if got is None:
            raise UsageError("the profile forecast given to the plan has no 'profile_damage' block "
                             "(a forecast --json document with rail profile damage)")
    else:
        got, source = profile_block_of(base.to_json_dict()), "forecast"
    if got is None:
        return None, None
    block, grid = got
    try:
        return profile_plan(block, grid, limits.profile_limits, regime.rail_profile, horizon_mgt=horizon,
                            date_of=dates), source
    except BlockError as exc:
        raise UsageError(str(exc)) from None


def _scenario_plan(sc, turnout, traffic, limits, regime, settings, profile_forecast=None):
    from .scenario import apply_scenario
    t, tr = apply_scenario(sc, turnout, traffic)
    return t, tr, run_plan(t, tr, limits=limits, regime=regime, settings=settings, profile_forecast=profile_forecast)


def compare(turnout: Turnout, traffic: Traffic, scenarios: list, *, limits: str = "default",
            regime: str = "condition_based", settings: PlanSettings = PlanSettings(samples=1),
            profile_forecasts: dict[str, dict[str, Any]] | None = None) -> dict[str, Any]:
    """``compare --json``: the plan of every scenario (``Scenario`` objects) on the same turnout.

    Each scenario's limits are chosen by its own line speed (a speed restriction moves the
    longitudinal level to another EN 13848-5 band). ``profile_forecasts`` (scenario name ->
    forecast document with ``profile_damage``) stands in for the scenarios' own forecasts'
    blocks (run_plan's ``profile_forecast``). Each row's ``first_profile_intervention_shift_days``
    is how much later (positive) or earlier its first rail profile intervention comes than the
    first scenario's.
    """
    t0 = time.perf_counter()
    rows = []
    # the scenarios side by side in processes (each plan then serial)
    workers = settings.workers or (min(2, os.cpu_count() or 1) if len(scenarios) > 1 else 1)
    inner = dataclasses.replace(settings, workers=1, threads=1 if workers > 1 else settings.threads)
    jobs = [(sc, turnout, traffic, limits, regime, inner, (profile_forecasts or {}).get(sc.name))
            for sc in scenarios]
    done = _run_jobs([(_scenario_plan, j) for j in jobs], workers)
    for sc, (t, tr, p) in zip(scenarios, done):
        lim = {r["name"]: r for r in p["limits"]}
        cross = lim.get("crossing_geometry_change_al", {}).get("reached_mgt", {}).get("p50")
        fi = p["first_intervention"]
        rows.append({
            "name": sc.name, "description": sc.description, "source": sc.source,
            "turnout": t.name, "traffic": tr.name, "mgt_per_year": p["mgt_per_year"],
            "line_speed_kmh": p["line_speed_kmh"],
            "first_intervention_date": None if fi is None else fi["date"],
            "first_intervention_kind": None if fi is None else fi["kind"],
            "first_intervention_mgt": None if fi is None else fi["mgt"],
            "interventions_per_10_years": p["interventions_per_10_years"], "counts": p["counts"],
            "peak_contact_force_kn": p["peak_contact_force_kn"],
            "max_ballast_pressure_kpa": p["max_ballast_pressure_kpa"],
            "first_limit": p["first_limit"],
            "crossing_limit_mgt": cross,
            "crossing_limit_date": lim.get("crossing_geometry_change_al", {}).get("reached_date", {}).get("p50"),
            "first_profile_intervention_date": None if p["first_profile_intervention"] is None
            else p["first_profile_intervention"]["date"],
            "first_profile_intervention_kind": None if p["first_profile_intervention"] is None
            else p["first_profile_intervention"]["kind"],
            "first_profile_intervention_mgt": None if p["first_profile_intervention"] is None
            else p["first_profile_intervention"]["mgt"],
            "first_profile_intervention_date_p05": None if p["first_profile_intervention"] is None
            else p["first_profile_intervention"]["date_p05"],
            "first_profile_intervention_date_p95": None if p["first_profile_intervention"] is None
            else p["first_profile_intervention"]["date_p95"],
            "rail_profile_source": p["rail_profile_source"],
            "_worst": p.get("rail_profile_worst"),
            "beyond_validity": p["beyond_validity"],
            "wall_time_s": p["wall_time_s"]})
    d0 = rows[0]["first_profile_intervention_date"] if rows else None
    # the untreated profiles side by side at one MGT every scenario's block reaches (their do-nothing
    # forecasts may stop at different MGT: the models' validity)
    worst = [r.pop("_worst") for r in rows]
    common = min((w["mgt"][-1] for w in worst if w), default=None)
    for row, w in zip(rows, worst, strict=True):
        row["rail_profile_at_common_mgt"] = None if w is None or common is None else worst_at(w, common)
    for row in rows:
        d = row["first_profile_intervention_date"]
        row["first_profile_intervention_shift_days"] = None if d is None or d0 is None else \
            (_dt.date.fromisoformat(d) - _dt.date.fromisoformat(d0)).days
    return {"turnout": turnout.name, "traffic": traffic.name, "regime": regime, "horizon_years": settings.years,
            "samples": settings.samples, "scenarios": rows, "wall_time_s": round(time.perf_counter() - t0, 3)}


def plan_message_fields(doc: dict[str, Any], *, stiffness_source: str = "config") -> dict[str, Any]:
    """The fields of ``turnout_twin_msgs/Plan`` from a ``run_plan`` document (header excluded)."""
    nan = float("nan")
    ivs = doc["interventions"]
    nxt = ivs[0] if ivs else None

    def f(v: Any) -> float:
        return nan if v is None else float(v)

    lims = doc["limits"]
    bv = doc.get("beyond_validity")
    return {
        "turnout_id": doc["turnout"], "traffic_id": doc["traffic"], "regime": doc["regime"],
        "stiffness_source": stiffness_source, "start_mgt": float(doc.get("start_mgt", 0.0)),
        "horizon_mgt": float(doc["horizon_mgt"]), "start_date": doc["start_date"],
        "next_kind": nxt["kind"] if nxt else "", "next_where": list(nxt["where"]) if nxt else [],
        "next_mgt": f(nxt["mgt"]) if nxt else nan, "next_mgt_p05": f(nxt["mgt_p05"]) if nxt else nan,
        "next_mgt_p95": f(nxt["mgt_p95"]) if nxt else nan, "next_date": nxt["date"] if nxt else "",
        "next_date_p05": (nxt["date_p05"] or "") if nxt else "", "next_date_p95": (nxt["date_p95"] or "") if nxt else "",
        "intervention_kinds": [e["kind"] for e in ivs], "intervention_where": ["-".join(e["where"]) for e in ivs],
        "intervention_mgt": [float(e["mgt"]) for e in ivs], "intervention_dates": [e["date"] for e in ivs],
        "limit_names": [r["name"] for r in lims], "limit_locations": [r["location"] or "" for r in lims],
        "limit_values": [float(r["limit"]) for r in lims], "limit_units": [r["unit"] for r in lims],
        "limit_reached_mgt_p05": [f(r["reached_mgt"]["p05"]) for r in lims],
        "limit_reached_mgt_p50": [f(r["reached_mgt"]["p50"]) for r in lims],
        "limit_reached_mgt_p95": [f(r["reached_mgt"]["p95"]) for r in lims],
        "beyond_validity": "" if not bv else f"from {bv['mgt']:.3f} MGT ({bv['date']}): {bv['reason']}",
        "samples": int(doc["samples"]), "wall_time_s": float(doc["wall_time_s"]),
    }
