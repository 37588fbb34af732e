"""Recalibration of the profile-damage model to a measured CALIPRI series (docs/physics.md#profile-recalibration).

Fitted: two multipliers of the crossing steel's data, in log space - ``f_k`` on Archard's wear
coefficient k and ``f_C`` on the ratchet rate C (:mod:`turnout_twin.wear.plasticity`) - applied to
every rail material of the evolution. The other plasticity numbers (shear yield, hardening,
shakedown limit, layer depth) stay at their bundled values: over one crossing's series they trade
off against C.

What is fitted: the measured profile heights themselves, not the derived areas. Per crossing
section (rail and position) and later survey, at each point of the reference survey's running
band (within the gauge height of its top), the measured change z_i(y) - z_0(y) (survey i
interpolated onto the reference's y) against the model's change at y. Why heights: a height
difference carries the scan noise unbiased, while the worn and raised areas of
:mod:`turnout_twin.wear.surveys` integrate |noise| (a bias of about 0.8 sigma x the band width);
and the shape of the change separates the two parameters: wear lowers the band and keeps no
area, the ratchet lowers it and raises lips beside it (volume kept), and its strain hardens so
its growth slows while wear grows on. Every later survey's difference shares the reference
survey's noise: the residuals of one point are whitened for that (covariance sigma^2 (I + 1 1^T)
over the later surveys).

The model: :class:`turnout_twin.wear.evolution.CrossingEvolution` of the same sections (x after the
intersection point = the scan's position from the nose tip + ``tip_offset_m``), marched to each
survey's MGT with the load cases given once (built once by the caller: for the CLI from the VTI,
:func:`turnout_twin.forecast.profile_damage.crossing_load_cases`) and the same adaptive steps as
the forecast. Nothing is frozen between evaluations but the load cases: each evaluation is one
evolution run with its own contact tables (recomputed as its profile moves, ``recompute_mm``).

Method: Gauss-Newton with Levenberg damping on (ln f_k, ln f_C) from the bundled values (0, 0),
forward finite differences (``fd_step`` in log space) for the Jacobian: three evolution runs per
iteration. Standard deviations: per parameter the larger of s^2 (J^T J)^-1 at the optimum (s^2 =
SSR / (m - 2) of the whitened residuals, or the stated scan noise squared) and the cluster-robust
sandwich over the scanned sections (:func:`_covariance`); the 2-sigma band is exp(ln f +- 2 sigma)
times the bundled value. The forecast band runs the evolution at the fit and at +-2 sigma along
the covariance's principal axes (five runs) and reports the low and high of height loss and shape
change area per section at the forecast's MGT.
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from turnout_twin.contact.crossing import NOSE_TIP_WIDTH_M, PARTS
from turnout_twin.contact.profiles import Profile
from turnout_twin.ingest.calipri import ProfileSection, format_time
from turnout_twin.inputs import UsageError

from .evolution import CrossingEvolution, EvolutionSettings, LoadCase
from .materials import Material
from .profile_damage import GAUGE_HEIGHT_MM
from .surveys import SERIES_GAP_S, by_section, split_surveys

__all__ = ["ProfileModel", "ProfileFit", "scaled_materials", "fit_profile_parameters", "forecast_band",
           "nose_tip_offset_m"]

#: the parameters as the recalibration JSON names them, with their units
PARAMETERS = (("wear_coefficient", "-"), ("ratchet_rate", "1/cycle"))
#: a section of the scans matches a modelled one within this distance (m)
POSITION_TOLERANCE_M = 1e-3
#: log multipliers are kept within +-this (a factor of about 20 either way)
MAX_LOG_FACTOR = 3.0
#: the recompute threshold of a frozen-table model: the largest the profile-damage config allows
FROZEN_RECOMPUTE_MM = 5.0
#: the finite-difference steps (log space) of the fit's Jacobian, with frozen and with following tables
FD_STEP_FROZEN = 0.03
FD_STEP_FOLLOWING = 0.3


def nose_tip_offset_m(crossing_ratio: float, blunt_width_m: float = NOSE_TIP_WIDTH_M) -> float:
    """The nose tip's distance after the intersection point: where the nose is ``blunt_width_m`` wide
    (its width grows by 1 / N per metre from the intersection point, :class:`CrossingLayout`)."""
    return float(blunt_width_m * crossing_ratio)


def scaled_materials(materials: dict[str, Material], f_k: float, f_c: float) -> dict[str, Material]:
    """Each rail's material with its wear coefficient times ``f_k`` and ratchet rate times ``f_c``."""
    out = {}
    for part, m in materials.items():
        prm = m.plasticity
        out[part] = replace(m, wear_coefficient=m.wear_coefficient * f_k,
                            plasticity=None if prm is None else replace(prm, ratchet_rate=prm.ratchet_rate * f_c))
    return out


@dataclass
class ProfileModel:
    """The evolution the fit runs: the new sections, their positions (m after the intersection point),
    the load cases (built once) and settings, and how many axle passes make one MGT."""

    sections: Sequence[Profile]
    xs_m: Sequence[float]
    cases: Sequence[LoadCase]
    settings: EvolutionSettings
    axles_per_mgt: float
    # False: the forecast's own evolution (tables recomputed as the profile moves); True: the new
    # sections' tables for every run (a smooth model, but one that never shakes down)
    freeze_tables: bool = False
    runs: int = 0
    wall_time_s: float = 0.0
    _tables: list[Any] | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.axles_per_mgt) and self.axles_per_mgt > 0):
            raise UsageError(f"axle passes per MGT {self.axles_per_mgt!r}: expected a positive number")
        if self.freeze_tables:
            # the contact tables of the new sections, never recomputed (recompute_mm at its largest)
            self.settings = replace(self.settings, recompute_mm=FROZEN_RECOMPUTE_MM)

    def run(self, log_f: Sequence[float] | np.ndarray, mgts: Sequence[float]) -> list[Any]:
        """One evolution at the multipliers exp(log_f), marched to each of ``mgts`` (increasing, from 0);
        per MGT the sections' change (m, per cell) and the :meth:`CrossingEvolution.record`."""
        t0 = time.perf_counter()
        ev = CrossingEvolution(self.sections, self.xs_m, self.cases, self.settings)
        ev.materials = scaled_materials(ev.materials, math.exp(log_f[0]), math.exp(log_f[1]))
        if self.freeze_tables and self._tables is not None:
            # the tables depend on the profiles and loads only, not on the materials: shared by every run
            for s, tab in zip(ev.sections, self._tables, strict=True):
                s.tables, s.table_change_m = tab, np.zeros(s.wear_m.size)
        out: list[Any] = []
        done = 0.0
        for m in mgts:
            if m > done:
                ev.advance((m - done) * self.axles_per_mgt)
                done = m
            out.append(([s.change_m().copy() for s in ev.sections], ev.record()))
        if self.freeze_tables and self._tables is None and all(s.table_change_m is not None for s in ev.sections):
            self._tables = [s.tables for s in ev.sections]
        self.runs += 1
        self.wall_time_s += time.perf_counter() - t0
        return out


@dataclass
class _Obs:
    """The measured change of one scanned rail section at the reference survey's band points."""

    rail: str
    position_m: float
    section: int
    y_mm: np.ndarray                 # the reference survey's band points
    cells: np.ndarray                # the model cell of each point
    diff_mm: np.ndarray              # (later surveys, points): z_i - z_0, nan where not measured


@dataclass
class ProfileFit:
    """The fitted multipliers, their covariance (log space) and what the fit saw."""

    log_f: np.ndarray
    cov_log: np.ndarray
    bundled: dict[str, float]
    rmse_mm: float
    s_mm: float
    residuals: int
    iterations: int
    runs: int
    survey_mgt: list[float]
    survey_dates: list[str]
    sections: list[dict[str, Any]]
    wall_time_s: float
    ignored: list[dict[str, Any]] = field(default_factory=list)
    history: list[dict[str, float]] = field(default_factory=list)

    @property
    def std_log(self) -> np.ndarray:
        return np.sqrt(np.diag(self.cov_log))

    def parameters(self) -> dict[str, dict[str, Any]]:
        """The ``parameters`` entries of docs/interfaces.md#recalibrate ({value, std, unit}) plus the
        multiplier on the bundled value and the 2-sigma band (log space)."""
        out = {}
        for i, (name, unit) in enumerate(PARAMETERS):
            base = self.bundled[name]
            f = math.exp(float(self.log_f[i]))
            sd = float(self.std_log[i])
            out[name] = {"value": base * f, "std": base * f * sd, "unit": unit, "factor": f, "bundled": base,
                         "band_2sigma": [base * math.exp(float(self.log_f[i]) - 2 * sd),
                                         base * math.exp(float(self.log_f[i]) + 2 * sd)]}
        return out

    def to_json_dict(self) -> dict[str, Any]:
        c = self.cov_log
        corr = float(c[0, 1] / math.sqrt(c[0, 0] * c[1, 1])) if c[0, 0] > 0 and c[1, 1] > 0 else None
        return {"parameters": self.parameters(), "fit": {"rmse": round(self.rmse_mm, 5), "unit": "mm",
                                                         "s_mm": round(self.s_mm, 5)},
                "observations": self.residuals, "iterations": self.iterations, "evolution_runs": self.runs,
                "correlation": None if corr is None else round(corr, 4),
                "covariance_log": np.round(self.cov_log, 8).tolist(),
                "surveys": [{"date": d, "mgt": round(m, 5)} for d, m in zip(self.survey_dates, self.survey_mgt,
                                                                                strict=True)],
                "sections": self.sections, "sections_ignored": self.ignored,
                "history": self.history, "wall_time_s": round(self.wall_time_s, 3)}


def _observations(surveys: list[list[ProfileSection]], model: ProfileModel, tip_offset_m: float,
                  gauge_height_mm: float) -> tuple[list[_Obs], list[dict[str, Any]]]:
    keyed = [by_section(sv) for sv in surveys]
    xs = np.asarray(model.xs_m, dtype=float)
    obs: list[_Obs] = []
    ignored: list[dict[str, Any]] = []
    probe = CrossingEvolution(model.sections, model.xs_m, model.cases, model.settings)
    for (rail, pos), ref in sorted(keyed[0].items()):
        if rail not in PARTS:
            ignored.append({"rail": rail, "x_m": pos, "why": "the evolution models the crossing nose and wing rail"})
            continue
        x_ip = pos + tip_offset_m
        j = int(np.argmin(np.abs(xs - x_ip)))
        if abs(xs[j] - x_ip) > POSITION_TOLERANCE_M:
            raise UsageError(f"{ref.source or rail}: {rail} at {pos:g} m from the nose tip ({x_ip:g} m after the "
                             f"intersection point): not a modelled section (sections at "
                             f"{', '.join(f'{x:g}' for x in xs)} m after the intersection point)")
        sec = probe.sections[j]
        part = PARTS.index(rail)
        y0, z0 = ref.y_m * 1e3, ref.z_m * 1e3
        band = z0 >= float(np.max(z0)) - gauge_height_mm
        # the model's change at a scan point is that of the nearest point of the section's reference profile, in
        # the cell that point lies in (as the evolution's own profile is built: the change is per cell)
        r = sec.reference
        r_cells = np.clip(np.searchsorted(sec.edges_m * 1e3, r.y_mm, side="right") - 1, 0, sec.cell_part.size - 1)
        nearest = np.clip(np.searchsorted(r.y_mm, y0), 1, r.y_mm.size - 1)
        nearest = np.where(np.abs(y0 - r.y_mm[nearest - 1]) <= np.abs(r.y_mm[nearest] - y0), nearest - 1, nearest)
        cells = r_cells[nearest]
        band &= (r.part[nearest] == part) & (np.abs(r.y_mm[nearest] - y0) <= 2.0 * model.settings.cell_mm)
        if int(band.sum()) < 3:
            raise UsageError(f"{ref.source or rail}: {rail} at {pos:g} m: its points do not lie on the modelled "
                             f"{rail} of the section (y {y0.min():.1f}..{y0.max():.1f} mm): scans must be in the "
                             "twin's section axes")
        diff = np.full((len(surveys) - 1, int(band.sum())), np.nan)
        for i, by_key in enumerate(keyed[1:]):
            cur = by_key.get((rail, pos))
            if cur is None:
                continue
            yc, zc = cur.y_m * 1e3, cur.z_m * 1e3
            inside = (y0[band] >= yc[0]) & (y0[band] <= yc[-1])
            diff[i, inside] = np.interp(y0[band][inside], yc, zc) - z0[band][inside]
        obs.append(_Obs(rail, pos, j, y0[band], cells[band], diff))
    if not obs:
        raise UsageError("the series has no crossing nose or wing rail section in its first survey: nothing to "
                         "recalibrate the crossing's profile damage to")
    return obs, ignored


def _residuals(obs: list[_Obs], run: list[Any]) -> np.ndarray:
    """Whitened residuals (mm) of all observations: per point, the later surveys' differences share
    the reference survey's noise (covariance sigma^2 (I + 1 1^T)); nan (not measured) dropped."""
    out = []
    for o in obs:
        model = np.stack([run[i + 1][0][o.section][o.cells] * 1e3 for i in range(o.diff_mm.shape[0])])
        r = o.diff_mm - model                                  # (surveys - 1, points)
        for col in r.T:
            col = col[np.isfinite(col)]
            m = col.size
            if m == 0:
                continue
            out.append(col + (1.0 / math.sqrt(1.0 + m) - 1.0) * col.mean())
    return np.concatenate(out)


def _covariance(bread: np.ndarray, s2: float, jac: np.ndarray, r: np.ndarray, sizes: list[int]) -> np.ndarray:
    """The fit's covariance (log space): per parameter the larger of the two standard deviations, the
    i.i.d. s^2 (J^T J)^-1 and the cluster-robust one with the scanned sections as clusters, with the
    latter's correlation.

    Why the clusters: the misfit of the forecast's evolution is correlated within a section (a table
    recomputation shifts a whole section's change), so the residuals are not independent and the i.i.d.
    band holds the scan noise only (docs/physics.md#profile-recalibration). The sandwich
    G / (G - 1) B (sum_g J_g^T r_g r_g^T J_g) B over G clusters [Liang 1986] carries it; with few clusters
    it is itself noisy, hence the larger of the two."""
    iid = s2 * bread
    g = len(sizes)
    if g < 3 or sum(sizes) != r.size:
        return iid
    meat = np.zeros((jac.shape[1], jac.shape[1]))
    start = 0
    for n in sizes:
        u = jac[start:start + n].T @ r[start:start + n]
        meat += np.outer(u, u)
        start += n
    cl = g / (g - 1) * bread @ meat @ bread
    sd_cl = np.sqrt(np.clip(np.diag(cl), 0.0, None))
    sd = np.maximum(np.sqrt(np.diag(iid)), sd_cl)
    corr = cl / np.outer(sd_cl, sd_cl) if np.all(sd_cl > 0) else np.eye(sd.size)
    return corr * np.outer(sd, sd)


def fit_profile_parameters(scans: Sequence[ProfileSection], model: ProfileModel, *, tip_offset_m: float,
                           survey_mgt: Sequence[float] | None = None, mgt_of: Callable[[int], float] | None = None,
                           gap_s: float = SERIES_GAP_S, noise_mm: float | None = None,
                           gauge_height_mm: float = GAUGE_HEIGHT_MM, max_iterations: int = 8,
                           fd_step: float | None = None, tolerance: float = 2e-3) -> ProfileFit:
    """Fit (ln f_k, ln f_C) to a CALIPRI series (module doc). Survey MGT from ``survey_mgt`` (one per
    survey, the first the reference) or ``mgt_of`` (time in ns -> MGT, e.g. a traffic's rate).

    Raises:
        UsageError: fewer than two surveys, no MGT for the surveys (or not increasing), a scanned crossing
            section the model does not have, no crossing section.
    """
    t0 = time.perf_counter()
    runs0 = model.runs
    if fd_step is None:
        # the tables' recomputations make the forecast's evolution jagged on a small scale in the
        # parameters: a difference over 30 % in the multiplier sees the trend through it
        fd_step = FD_STEP_FROZEN if model.freeze_tables else FD_STEP_FOLLOWING
    if not scans:
        raise UsageError("no profile scans in the series")
    surveys = split_surveys(scans, gap_s)
    if len(surveys) < 2:
        raise UsageError(f"the series has one survey ({format_time(surveys[0][0].time_ns)}): a recalibration needs "
                         "at least two (the reference and a later one)")
    if survey_mgt is not None:
        mgts = [float(m) for m in survey_mgt]
        if len(mgts) != len(surveys):
            raise UsageError(f"{len(mgts)} survey MGT for {len(surveys)} surveys: expected one each")
    elif mgt_of is not None:
        mgts = [float(mgt_of(max(s.time_ns for s in sv))) for sv in surveys]
    else:
        raise UsageError("the surveys' MGT are not known: give a traffic (its rate counts the MGT between the "
                         "surveys) or the MGT of each survey")
    rel = [m - mgts[0] for m in mgts]
    if any(not math.isfinite(b) or b <= a for a, b in zip(rel[:-1], rel[1:], strict=True)):
        raise UsageError(f"survey MGT {[round(m, 4) for m in mgts]}: expected them increasing")
    obs, ignored = _observations(surveys, model, tip_offset_m, gauge_height_mm)
    theta = np.zeros(2)

    def resid(th: np.ndarray) -> np.ndarray:
        return _residuals(obs, model.run(th, rel))

    r = resid(theta)
    ssr = float(r @ r)
    lam = 1e-3
    history = [{"ln_f_k": 0.0, "ln_f_c": 0.0, "ssr": ssr}]
    it = 0

    def jacobian(th: np.ndarray, r0: np.ndarray) -> np.ndarray:
        cols = []
        for i in range(2):
            e = np.zeros(2)
            e[i] = fd_step
            cols.append((resid(th + e) - r0) / fd_step)
        return np.column_stack(cols)

    for it in range(1, max_iterations + 1):  # noqa: B007 (the count is reported)
        jac = jacobian(theta, r)
        jtj, g = jac.T @ jac, jac.T @ r
        accepted = False
        for _ in range(4):
            step = -np.linalg.solve(jtj + lam * np.diag(np.diag(jtj) + 1e-12), g)
            new = np.clip(theta + step, -MAX_LOG_FACTOR, MAX_LOG_FACTOR)
            r_new = resid(new)
            ssr_new = float(r_new @ r_new)
            if ssr_new < ssr:
                theta, r, ssr, accepted = new, r_new, ssr_new, True
                lam = max(lam / 10.0, 1e-6)
                break
            lam *= 10.0
        history.append({"ln_f_k": float(theta[0]), "ln_f_c": float(theta[1]), "ssr": ssr})
        if not accepted or float(np.max(np.abs(step))) < tolerance:
            break
    jac = jacobian(theta, r)
    m = r.size
    s2 = ssr / max(m - 2, 1) if noise_mm is None else float(noise_mm) ** 2
    try:
        bread = np.linalg.inv(jac.T @ jac)
    except np.linalg.LinAlgError:
        raise UsageError("the series does not identify both parameters (the model's change does not depend on "
                         "one of them at the scanned sections): scan where the wheels run, over more MGT") from None
    # the residuals of an observation: one per measured later-survey value of its points (_residuals)
    cov = _covariance(bread, s2, jac, r, [int(np.isfinite(o.diff_mm).sum()) for o in obs])
    mat = CrossingEvolution(model.sections, model.xs_m, model.cases, model.settings).materials[PARTS[0]]
    assert mat.plasticity is not None
    return ProfileFit(log_f=theta, cov_log=cov,
                      bundled={"wear_coefficient": mat.wear_coefficient, "ratchet_rate": mat.plasticity.ratchet_rate},
                      rmse_mm=math.sqrt(ssr / m), s_mm=math.sqrt(s2), residuals=m, iterations=it,
                      runs=model.runs - runs0, survey_mgt=mgts,
                      survey_dates=[format_time(max(s.time_ns for s in sv)) for sv in surveys],
                      sections=[{"rail": o.rail, "position_m": o.position_m,
                                 "x_m_after_intersection": float(model.xs_m[o.section]), "points": int(o.y_mm.size)}
                                for o in obs],
                      wall_time_s=time.perf_counter() - t0, ignored=ignored, history=history)


def forecast_band(model: ProfileModel, fit: ProfileFit, mgts: Sequence[float]) -> dict[str, Any]:
    """The profile change forecast at ``mgts`` (MGT after the reference survey) with its 2-sigma band:
    the evolution at the fit and at +-2 sigma along the covariance's principal axes (five runs); per
    section and rail, value, low and high of the height loss (mm) and shape change area (mm^2).

    Raises:
        UsageError: MGT not positive and increasing.
    """
    ms = [float(m) for m in mgts]
    if not ms or any(not math.isfinite(m) or m <= 0 for m in ms) or any(b <= a for a, b in zip(ms[:-1], ms[1:],
                                                                                               strict=True)):
        raise UsageError(f"forecast MGT {ms}: expected positive numbers, increasing")
    vals, vecs = np.linalg.eigh(fit.cov_log)
    points = [fit.log_f] + [fit.log_f + sgn * 2.0 * math.sqrt(max(float(vals[i]), 0.0)) * vecs[:, i]
                            for i in range(2) for sgn in (1.0, -1.0)]
    runs = [model.run(np.clip(p, -MAX_LOG_FACTOR, MAX_LOG_FACTOR), ms) for p in points]
    keys = ("height_loss_mm", "shape_change_area_mm2", "wear_area_mm2")
    sections = []
    for j, first in enumerate(runs[0][0][1]):
        entry: dict[str, Any] = {"rail": first["rail"], "x_m": round(float(first["x_m"]), 4),
                                 "x_from": "intersection point"}
        for k in keys:
            per = np.array([[run[t][1][j][k] for t in range(len(ms))] for run in runs])   # (5, T)
            entry[k] = {"value": np.round(per[0], 5).tolist(), "low": np.round(per.min(axis=0), 5).tolist(),
                        "high": np.round(per.max(axis=0), 5).tolist()}
        sections.append(entry)
    return {"mgt": ms, "band": "2 sigma: the evolution at the fit and at +-2 sigma along the principal axes of the "
                               "fitted covariance (log multipliers)", "sections": sections,
            "points_log_f": [np.round(p, 6).tolist() for p in points]}
