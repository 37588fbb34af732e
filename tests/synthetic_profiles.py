"""A synthetic CALIPRI series of a crossing made with hidden wear and plasticity parameters.

Independent of the recalibration it tests: it uses only the forward model
(:class:`turnout_twin.wear.evolution.CrossingEvolution`, the materials scaled here by hand) and the
CALIPRI writer; the noise is Gaussian of a stated sigma with a fixed seed.
"""
from __future__ import annotations

import datetime as dt
from dataclasses import replace
from pathlib import Path

import numpy as np

from turnout_twin.ingest.calipri import ProfileSection, write_calipri_csv

DAYS_PER_YEAR = 365.25


def hidden_evolution(sections, xs_m, cases, settings, f_k: float, f_c: float, mgts, axles_per_mgt: float):
    """The crossing's profiles (per MGT, per section: the current Profile) and records with the wear
    coefficient times f_k and the ratchet rate times f_c."""
    from turnout_twin.wear.evolution import CrossingEvolution
    ev = CrossingEvolution(sections, xs_m, cases, settings)
    mats = {}
    for part, m in ev.materials.items():
        mats[part] = replace(m, wear_coefficient=m.wear_coefficient * f_k,
                             plasticity=replace(m.plasticity, ratchet_rate=m.plasticity.ratchet_rate * f_c))
    ev.materials = mats
    out, done = [], 0.0
    for m in mgts:
        if m > done:
            ev.advance((m - done) * axles_per_mgt)
            done = m
        out.append(([s.profile() for s in ev.sections], ev.record()))
    return out


def write_series(path: Path, profiles_by_survey, xs_m, *, tip_offset_m: float, mgts, mgt_per_year: float,
                 noise_mm: float, seed: int, start: str = "2026-03-02T09:00:00+00:00",
                 turnout_id: str = "synthetic") -> list[ProfileSection]:
    """One CSV of the surveys: each section's nose and wing rail as CALIPRI sections (position from the
    nose tip), z plus Gaussian noise of ``noise_mm``; survey i dated at MGT i over the rate."""
    rng = np.random.default_rng(seed)
    t0 = dt.datetime.fromisoformat(start)
    secs = []
    for m, profs in zip(mgts, profiles_by_survey, strict=True):
        t = t0 + dt.timedelta(days=m / mgt_per_year * DAYS_PER_YEAR)
        for k, (x, prof) in enumerate(zip(xs_m, profs, strict=True)):
            for pi, rail in enumerate(prof.part_names):
                pts = prof.part == pi
                if not pts.any():
                    continue
                z = prof.z_mm[pts] + rng.normal(0.0, noise_mm, int(pts.sum())) if noise_mm > 0 else prof.z_mm[pts]
                ns = int(round((t + dt.timedelta(minutes=5 * k + pi)).timestamp() * 1e6)) * 1000
                secs.append(ProfileSection(rail=rail, position_m=round(float(x) - tip_offset_m, 4), time_ns=ns,
                                           y_m=prof.y_mm[pts] * 1e-3, z_m=z * 1e-3, turnout_id=turnout_id))
    write_calipri_csv(path, secs)
    return secs
