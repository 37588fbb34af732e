"""Calibration of per-bearer-end trackbed stiffness (and void gaps) to measured passages.

Seed 004 (section 4) tuned a VTI model by hand: each bearer's stiffness scaled by the
relative displacement error until the mean error was below 7 %. Here the same idea is a
proper least-squares problem (MODELS.md section 5):

    minimise  sum_i ((ln d_i - ln d_model_i(theta)) / s_i)^2                 measured groups
            + sum_j ((theta_j - theta_j+1) / s_along)^2                        along each rail
            + sum_b ((theta_b,cess - theta_b,6ft) / s_across)^2                across a bearer
            + sum_j ((theta_j - theta0_j) / s_prior)^2                         first estimate

over theta = ln k per bearer end (and a void gap g >= 0 for the ends the data single out),
by scipy's trust-region least squares with the model's analytic Jacobian (Gauss-Newton /
Levenberg-Marquardt family). The model is the quasi-static track (vti.observed_response)
with the measured loads at the measured train positions; "dynamic where it matters":
the calibrated track is then run through the VTI passage at the measured speed, the ratio
of dynamic to quasi-static peak-to-trough per group corrects the measurements, and the fit
is repeated (near the crossing the impact adds deflection that a static model would
otherwise read as softness).

Void detection: an end whose fitted stiffness falls below `void_ratio` times its observed
neighbours' median is a candidate; the fit then frees its gap. Two axle loads (locomotive
and coach) separate free play (d = g + F/k) from softness (d = F/k').
"""
from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from turnout_twin.config import SIDES, Turnout, Vehicle
from turnout_twin.stiffness.boef import boef_trackbed_stiffness
from turnout_twin.stiffness.measurements import (
    Measurements,
    PassageData,
    build_measurements,
    group_by_consist,
    predict,
)
from turnout_twin.stiffness.tracker import soft_end_flags


@dataclass(frozen=True)
class CalibrationSettings:
    along_log_std: float = 0.3      # ln units: an unmeasured end's departure from its neighbours' line
    across_log_std: float = 0.5     # ln units between the two ends of a bearer with an unmeasured end
    prior_log_std: float = 1.5      # ln units around the BOEF first estimate (weak)
    void_ratio: float = 0.45        # candidate void: below this fraction of the observed neighbours' median
    void_neighbours: int = 4
    min_void_gap_m: float = 1e-5    # bound of a candidate's gap (the model switches preload off for g > 0)
    max_void_gap_m: float = 5e-3
    dynamic: bool = True            # dynamic correction at the measured speed
    dynamic_iterations: int = 1
    fit_void_gaps: bool = True      # estimate a gap for flagged ends
    void_model: str = "equivalent"  # "equivalent": stiffness from the gap-free fit; "joint": with the gaps
    vti_dt_s: float = 2e-4
    approach_m: float = 25.0        # approach track modelled before the first bearer (as the campaign)
    max_nfev: int = 60
    tolerance: float = 1e-4         # relative change of cost / ln k at which the fit stops (1e-5: same result, +30 % time)
    loss: str = "soft_l1"
    f_scale: float = 2.0


@dataclass
class CalibrationResult:
    """Calibrated state: flat arrays over the track model's bearer ends (b * 2 + side)."""

    bearer_ids: tuple[str, ...]
    x_m: np.ndarray
    log_k: np.ndarray                      # (n, 2)
    log_k_std: np.ndarray                  # (n, 2)
    gap_m: np.ndarray                      # (n, 2)
    gap_std_m: np.ndarray                  # (n, 2)
    void_candidates: np.ndarray            # (n, 2) bool
    observed: np.ndarray                   # (n, 2) bool
    boef_log_k: np.ndarray                 # (n, 2) first estimate
    composite_n_per_m: np.ndarray          # (n, 2) stiffness seen at the rail
    mean_abs_error_pct: float
    mean_abs_error_pct_first: float        # of the first (BOEF) estimate, same model
    measurements: list[Measurements] = field(default_factory=list)
    dynamic_log_ratio: list[np.ndarray] = field(default_factory=list)
    residual_log: np.ndarray | None = None
    passages_used: int = 0
    wall_time_s: float = 0.0
    nfev: int = 0

    @property
    def stiffness_n_per_m(self) -> np.ndarray:
        return np.exp(self.log_k)


def calibration_track(turnout: Turnout, approach_m: float):
    """The turnout with approach track, as a vti.TrackModel, and channel id -> flat end index."""
    from turnout_twin.vti import TrackModel

    ext = turnout.with_approach_track(approach_m, 0.0)
    tm = TrackModel.from_turnout(ext.with_trackbed(void_gap_m=np.zeros((ext.n_bearers, 2))))
    ends = {c.id: tm.bearer_ids.index(c.bearer_id) * 2 + c.side_index for c in turnout.channels}
    return ext, tm, ends


def first_estimate(turnout_ext: Turnout, tm, sets: Sequence[Measurements]) -> tuple[np.ndarray, np.ndarray]:
    """BOEF first estimate per observed end (stiffness.boef), interpolated along each rail.

    Returns (ln k (n, 2), observed (n, 2) bool).
    """
    n = tm.n_bearers
    per_end: dict[int, list[float]] = {}
    for m in sets:
        for i, end in enumerate(m.ends):
            if m.groups[i].role != "clean":
                continue
            b, s = divmod(int(end), 2)
            bay = min(b, n - 2)
            ei = float(turnout_ext.bay_bending_stiffness_n_m2[bay, s])
            spacing = float(np.diff(tm.bearer_x)[bay])
            k = boef_trackbed_stiffness(np.exp(m.log_value[i]), wheel_load_n=m.axle_load_n[i] / 2.0,
                                        pad_stiffness_n_per_m=float(tm.pad_k[b, s]), spacing_m=spacing,
                                        bending_stiffness_n_m2=ei)
            if np.isfinite(k):
                per_end.setdefault(int(end), []).append(np.log(k))
    observed = np.zeros((n, 2), bool)
    log_k = np.full((n, 2), np.nan)
    for end, vals in per_end.items():
        b, s = divmod(end, 2)
        observed[b, s] = True
        log_k[b, s] = float(np.median(vals))
    if not observed.any():
        raise ValueError("no bearer end has a usable measurement")
    for s in (0, 1):
        src = observed[:, s] if observed[:, s].any() else observed[:, 1 - s]
        vals = log_k[:, s] if observed[:, s].any() else log_k[:, 1 - s]
        idx = np.flatnonzero(src)
        miss = ~observed[:, s]
        log_k[miss, s] = np.interp(np.flatnonzero(miss), idx, vals[idx])
    return log_k, observed


def _regularisation(observed: np.ndarray, s: CalibrationSettings, skip: np.ndarray | None = None) -> np.ndarray:
    """Prior rows: an unmeasured end follows its neighbours, a measured one answers to its data.

    Along each rail, the second difference at every unmeasured end (a run of them becomes a
    straight line in ln k between the measured ends around it, the way the seed 004 site's
    untabulated bearers were filled in); across a bearer, the two ends are tied where at
    least one is unmeasured. Measured ends get no smoothing: a real jump (seed 004: 3.6
    next to 20 kN/mm at bearer 3) is not pulled towards its neighbours. Ends in `skip`
    (suspected voids: a hanging bearer is a defect of one bearer, not of the trackbed
    around it) are left out of their neighbours' line.
    """
    n = observed.shape[0]
    skip = np.zeros_like(observed) if skip is None else skip
    rows = []
    for side in (0, 1):
        chain = [b for b in range(n) if not skip[b, side]]
        for i, b in enumerate(chain):
            if observed[b, side]:
                continue
            r = np.zeros(2 * n)
            if 0 < i < len(chain) - 1:
                r[2 * chain[i - 1] + side], r[2 * b + side], r[2 * chain[i + 1] + side] = 1.0, -2.0, 1.0
                r /= 2.0 * s.along_log_std
            elif len(chain) > 1:
                nb = chain[1] if i == 0 else chain[i - 1]
                r[2 * b + side], r[2 * nb + side] = 1.0 / s.along_log_std, -1.0 / s.along_log_std
            rows.append(r)
    for b in range(n):
        if observed[b].all():
            continue
        r = np.zeros(2 * n)
        r[2 * b], r[2 * b + 1] = 1.0 / s.across_log_std, -1.0 / s.across_log_std
        rows.append(r)
    rows.append(np.zeros(2 * n))
    return np.array(rows)


def _fit(tm, sets: Sequence[Measurements], corr: Sequence[np.ndarray], theta0: np.ndarray, prior: np.ndarray,
         gap_ends: np.ndarray, s: CalibrationSettings, x_init: np.ndarray | None = None,
         observed: np.ndarray | None = None, skip: np.ndarray | None = None):
    """One least-squares solve. Unknowns: ln k for all ends, then g for gap_ends."""
    n2 = theta0.size
    obs = np.zeros((n2 // 2, 2), bool) if observed is None else observed
    reg = _regularisation(obs, s, skip)
    n_g = gap_ends.size
    y = [m.log_value - c for m, c in zip(sets, corr)]
    w = [1.0 / m.log_std for m in sets]

    def split(x):
        g = np.zeros(n2)
        g[gap_ends] = x[n2:]
        return x[:n2], g.reshape(-1, 2)

    def evaluate(x, with_jac):
        lk, g = split(x)
        res, jac = [], []
        for m, yi, wi in zip(sets, y, w):
            ln_d, jk, jg = predict(m, tm, lk, g if n_g else None, with_jacobian=with_jac)
            res.append((yi - ln_d) * wi)
            if with_jac:
                jj = -jk * wi[:, None]
                if n_g:
                    jj = np.hstack([jj, -jg[:, gap_ends] * wi[:, None]])
                jac.append(jj)
        res.append(reg @ lk)
        res.append((lk - prior) / s.prior_log_std)
        if not with_jac:
            return np.concatenate(res), None
        z = np.zeros((reg.shape[0], n_g))
        jac.append(np.hstack([reg, z]) if n_g else reg)
        p = np.eye(n2) / s.prior_log_std
        jac.append(np.hstack([p, np.zeros((n2, n_g))]) if n_g else p)
        return np.concatenate(res), np.vstack(jac)

    def fun(x):
        return evaluate(x, False)[0]

    def jac(x):
        return evaluate(x, True)[1]

    x0 = np.concatenate([theta0, np.full(n_g, 5e-4)]) if x_init is None else x_init
    lo = np.concatenate([np.full(n2, -np.inf), np.full(n_g, s.min_void_gap_m)])
    hi = np.concatenate([np.full(n2, np.inf), np.full(n_g, s.max_void_gap_m)])
    x0 = np.clip(x0, lo + 1e-12, hi - 1e-12)
    # soft_l1 beyond f_scale: a real jump of stiffness between neighbouring bearers (seed 004:
    # 3.6 next to 20 kN/mm at bearer 3) costs linearly, not quadratically, so the smoothing
    # does not pull a soft end up and make a void out of it; well-fitted data (|r| ~ 1) stay quadratic
    sol = least_squares(fun, x0, jac=jac, bounds=(lo, hi), method="trf", x_scale="jac", max_nfev=s.max_nfev,
                        loss=s.loss, f_scale=s.f_scale, ftol=s.tolerance, xtol=s.tolerance, gtol=s.tolerance)
    J = sol.jac
    try:
        cov = np.linalg.inv(J.T @ J)
    except np.linalg.LinAlgError:
        cov = np.linalg.pinv(J.T @ J)
    lk, g = split(sol.x)
    sd = np.sqrt(np.clip(np.diag(cov), 0, None))
    g_sd = np.zeros(n2)
    g_sd[gap_ends] = sd[n2:]
    return sol, lk, g, sd[:n2].reshape(-1, 2), g_sd.reshape(-1, 2)


def dynamic_log_ratio(turnout_ext: Turnout, tm, m: Measurements, log_k: np.ndarray, gap: np.ndarray,
                      vehicles: dict[str, Vehicle], s: CalibrationSettings) -> np.ndarray:
    """ln(dynamic / quasi-static) peak-to-trough per group of `m`, at its mean speed."""
    from turnout_twin.ingest.passage import peak_to_trough
    from turnout_twin.vti import simulate_passage
    from turnout_twin.vti.train import BogieResponse, train_motion

    state = turnout_ext.with_trackbed(stiffness_n_per_m=np.exp(log_k), void_gap_m=gap)
    v = m.speed_m_per_s
    responses = {}
    for name in set(m.vehicle_types):
        r = simulate_passage(state, vehicles[name], v * 3.6, dt=s.vti_dt_s)
        responses[name] = BogieResponse.from_passage(r)
    ends = sorted(set(int(e) for e in m.ends))
    fs = 1000.0
    off = m.layout_offsets_m
    span = np.ptp(tm.bearer_x)
    x0 = tm.bearer_x[0] - 10.0
    n = int((span + off[-1] + 40.0) / v * fs)
    t = np.arange(n) / fs
    front = x0 + v * t
    motion = train_motion(responses, m.vehicle_types, m.vehicle_first_axle, off, front, [divmod(e, 2) for e in ends], v)[0]
    first = m.vehicle_first_axle
    groups = []
    for a0 in first:
        groups += [(int(a0), int(a0) + 1), (int(a0) + 2, int(a0) + 3)]
    dyn = {}
    for k, e in enumerate(ends):
        xb = tm.bearer_x[e // 2]
        idx = np.round(((xb - x0) + off) / v * fs).astype(int)
        dyn[e], _ = peak_to_trough(motion[k], idx, groups, fs, v, 0.0)
    ln_qs, _, _ = predict(m, tm, log_k.ravel(), gap, with_jacobian=False)
    out = np.zeros(len(m.ends))
    for i, (e, g) in enumerate(zip(m.ends, m.groups)):
        axles = [int(first[vv]) + g.axle_in_vehicle for vv in g.vehicles]
        d = dyn[int(e)][axles]
        out[i] = np.log(np.mean(d)) - ln_qs[i] if np.all(d > 0) else 0.0
    return out


def calibrate(turnout: Turnout, passages: Sequence[PassageData], vehicles: dict[str, Vehicle], *,
              settings: CalibrationSettings | None = None,
              progress: Callable[[str], None] | None = None) -> CalibrationResult:
    """Calibrate trackbed stiffness (and void gaps) to passages.

    Raises:
        ValueError: no passage yields a usable measurement.
    """
    s = settings or CalibrationSettings()
    say = progress or (lambda msg: None)
    t0 = time.perf_counter()
    ext, tm, channel_end = calibration_track(turnout, s.approach_m)
    sets = []
    for group in group_by_consist(passages):
        try:
            sets.append(build_measurements(group, tm, channel_end))
        except ValueError as exc:
            say(f"skipped: {exc}")
    if not sets:
        raise ValueError("no passage with a usable measurement")
    boef, observed = first_estimate(ext, tm, sets)
    prior = boef.ravel()
    corr = [np.zeros(len(m.ends)) for m in sets]
    none = np.array([], int)
    say(f"{sum(len(m.ends) for m in sets)} measured groups from {len(passages)} passages; quasi-static fit")
    first_err = _mean_abs_err(tm, sets, corr, prior, None)
    sol, lk, g, sd, gsd = _fit(tm, sets, corr, prior, prior, none, s, observed=observed)
    nfev = sol.nfev
    cand = soft_end_flags(np.exp(lk.reshape(-1, 2)), observed, s.void_ratio, s.void_neighbours)
    for it in range(s.dynamic_iterations if s.dynamic else 0):
        say(f"dynamic correction {it + 1}: VTI passages at the measured speeds")
        corr = [dynamic_log_ratio(ext, tm, m, lk.reshape(-1, 2), g, vehicles, s) for m in sets]
        sol, lk, g, sd, gsd = _fit(tm, sets, corr, lk, prior, none, s, x_init=lk, observed=observed, skip=cand)
        nfev += sol.nfev
        cand = soft_end_flags(np.exp(lk.reshape(-1, 2)), observed, s.void_ratio, s.void_neighbours)
    if not s.dynamic and cand.any():
        sol, lk, g, sd, gsd = _fit(tm, sets, corr, lk, prior, none, s, x_init=lk, observed=observed, skip=cand)
        nfev += sol.nfev
    gap_ends = np.flatnonzero(cand.ravel())
    gap_fit = np.zeros_like(g)
    gap_fit_sd = np.zeros_like(g)
    if gap_ends.size and s.fit_void_gaps:
        # free play and softness trade off (a hanging bearer's motion is set by the rail and
        # its neighbours): the gap is estimated for the flagged ends and reported beside the
        # equivalent stiffness, which stays the gap-free fit's (as seed 004's Table 3 does)
        say(f"void candidates {[f'{tm.bearer_ids[e // 2]}-{SIDES[e % 2]}' for e in gap_ends]}: estimating gaps")
        sol_g, lk_joint, gap_fit, sd_joint, gap_fit_sd = _fit(tm, sets, corr, lk, prior, gap_ends, s, observed=observed, skip=cand)
        nfev += sol_g.nfev
        if s.void_model == "joint":
            lk, sd = lk_joint, sd_joint
    err = _mean_abs_err(tm, sets, corr, lk, None)
    resid = np.concatenate([m.log_value - c - predict(m, tm, lk, None, with_jacobian=False)[0]
                            for m, c in zip(sets, corr)])
    comp = composite_stiffness(tm, np.exp(lk.reshape(-1, 2)), g)
    say(f"calibrated: mean |displacement error| {err:.2f} % (first estimate {first_err:.2f} %), "
        f"{time.perf_counter() - t0:.1f} s")
    return CalibrationResult(bearer_ids=tm.bearer_ids, x_m=tm.bearer_x.copy(), log_k=lk.reshape(-1, 2), log_k_std=sd,
                             gap_m=gap_fit, gap_std_m=gap_fit_sd, void_candidates=cand, observed=observed, boef_log_k=boef,
                             composite_n_per_m=comp, mean_abs_error_pct=err, mean_abs_error_pct_first=first_err,
                             measurements=sets, dynamic_log_ratio=corr, residual_log=resid,
                             passages_used=sum(len(m.passage_ids) for m in sets),
                             wall_time_s=time.perf_counter() - t0, nfev=nfev)


def _mean_abs_err(tm, sets, corr, log_k, gap) -> float:
    errs = []
    for m, c in zip(sets, corr):
        ln_d, _, _ = predict(m, tm, log_k, gap, with_jacobian=False)
        errs.append(np.abs(np.exp(m.log_value - c - ln_d) - 1.0))
    return float(100 * np.mean(np.concatenate(errs)))


def composite_stiffness(tm, k: np.ndarray, gap: np.ndarray, wheel_load_n: float = 50e3) -> np.ndarray:
    """Stiffness seen at the rail: wheel load / rail deflection under it, an axle over each bearer (seed 004 Fig. 10)."""
    from turnout_twin.vti import static_response

    n = tm.n_bearers
    x = np.repeat(tm.bearer_x[:, None], 2, axis=1)
    res = static_response(tm.with_gap(gap) if np.any(gap > 0) else tm, x, np.full((n, 2), wheel_load_n),
                          np.array([0, 1]), trackbed_stiffness_n_per_m=k)
    out = np.zeros((n, 2))
    for b in range(n):
        node = int(np.argmin(np.abs(res.rail_x_m - tm.bearer_x[b])))
        out[b] = wheel_load_n / res.rail_displacement_m[b, :, node]
    return out
