"""Profile evolution of a crossing's sections over traffic: Archard wear and ratchetting superposed.

Per section (nose and wing rail side by side, :func:`turnout_twin.contact.crossing.crossing_section`
shaped for the turnout's crossing angle), per load case (wheel profile, lateral position, wheel
load at that section): the contact layer's patches are the *contact table* of the section's
current profile state. They are computed once per profile state and reused by every passage
until the profile has moved ``recompute_mm`` since (adaptive: the tables follow the profile, not
the passages). Each update of ``d_axles`` axle passes takes, per patch and in proportion to its
load case's share of them, Archard's worn depth (:mod:`turnout_twin.wear.archard`, gathered by
:mod:`turnout_twin.wear.section`) and the ratchet's volume-kept surface change
(:mod:`turnout_twin.wear.plasticity`) onto the section's lateral grid, smooths both
conservatively within each rail and updates the profile. ROS-free and VTI-free: the wheel loads
along the crossing come from the caller (the forecast: :mod:`turnout_twin.forecast.profile_damage`).
docs/physics.md#profile-evolution.
"""
from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from turnout_twin.config.errors import ConfigError
from turnout_twin.config.paths import config_path, display_name
from turnout_twin.config.schema import load_yaml, mapping, number, sequence, string
from turnout_twin.contact import search
from turnout_twin.contact.api import Patch, contact
from turnout_twin.contact.crossing import PARTS, CrossingLayout
from turnout_twin.contact.errors import ContactError
from turnout_twin.contact.profiles import Profile
from turnout_twin.contact.settings import ContactSettings, load_settings
from turnout_twin.ingest.crossing import NominalCrossing
from turnout_twin.inputs import UsageError

from .archard import patch_wear
from .materials import Material, load_material
from .plasticity import PlasticLoad, plastic_load, plastic_step, rcf_ratchet_index
from .profile_damage import GAUGE_HEIGHT_MM, profile_damage
from .section import worn_depth_on_grid

__all__ = ["EvolutionSettings", "LoadCase", "CrossingEvolution", "load_evolution_settings", "crossing_sections",
           "MAX_SECTION_M"]

_KIND = "profile_damage"
#: the shortest update (axle passes) the adaptive march takes
MIN_STEP_AXLES = 10.0
#: sections lie at most this far after the intersection point (m): the crossing's damage zone and beyond
MAX_SECTION_M = 5.0


@dataclass(frozen=True)
class EvolutionSettings:
    """``config/profile_damage/NAME.yaml``: where the sections are and how the evolution steps."""

    sections_m: tuple[float, ...]
    wheels: str
    lateral_mm: tuple[float, ...]
    lateral_weights: tuple[float, ...]
    cell_mm: float
    smoothing_mm: float
    recompute_mm: float
    step_mm: float
    first_step_axles: float
    materials: dict[str, str]
    source: str


def load_evolution_settings(name_or_path: str | os.PathLike[str] = "default") -> EvolutionSettings:
    """A profile-damage config by name (``default``) or path, validated.

    Raises:
        ConfigError: no such file, a missing or unknown key, a value out of range (file and key named).
    """
    path = config_path(_KIND, name_or_path)
    root = load_yaml(path, display_name(path))
    top = mapping(root, ("source", "sections", "wheels", "lateral_mm", "lateral_weights", "cell_mm",
                         "smoothing_mm", "recompute_mm", "step_mm", "first_step_axles", "materials"))
    sec = mapping(top["sections"], ("from_m", "to_m", "step_m"))
    lo = number(sec["from_m"], gt=0.0, le=MAX_SECTION_M)
    hi = number(sec["to_m"], ge=lo, le=MAX_SECTION_M)
    step = number(sec["step_m"], gt=0.0, le=MAX_SECTION_M)
    xs = tuple(round(float(x), 6) for x in np.arange(lo, hi + step / 2, step))
    if len(xs) > 200:
        raise sec["step_m"].fail("a step that gives at most 200 sections", step)
    lat = tuple(number(n, ge=-20.0, le=20.0) for n in sequence(top["lateral_mm"], min_len=1, max_len=50))
    wts_node = top["lateral_weights"]
    wts = tuple(number(n, ge=0.0, le=1e6) for n in sequence(wts_node, min_len=1, max_len=50))
    if len(wts) != len(lat):
        raise wts_node.error(f"{len(wts)} weights for {len(lat)} lateral positions: expected one weight each")
    if not sum(wts) > 0:
        raise wts_node.error("the lateral weights add up to zero: expected at least one positive weight")
    mats = mapping(top["materials"], PARTS)
    return EvolutionSettings(
        sections_m=xs, wheels=string(top["wheels"]), lateral_mm=lat,
        lateral_weights=tuple(w / sum(wts) for w in wts),
        cell_mm=number(top["cell_mm"], ge=0.05, le=2.0),
        smoothing_mm=number(top["smoothing_mm"], ge=0.0, le=5.0),
        recompute_mm=number(top["recompute_mm"], gt=0.0, le=5.0),
        step_mm=number(top["step_mm"], gt=0.0, le=1.0),
        first_step_axles=number(top["first_step_axles"], ge=1.0, le=1e7),
        materials={p: string(mats[p]) for p in PARTS}, source=string(top["source"]))


def crossing_sections(xs_m: Sequence[float], crossing_ratio: float, wheel: Profile) -> list[Profile]:
    """The new crossing's sections at ``xs_m`` (m after the intersection point), shaped for a new wheel.

    The nose widens by 1/N per metre from zero at x = 0 (its width extrapolates to zero at the
    intersection point of the running edges), blunt at 10 mm (:class:`CrossingLayout`).
    """
    from turnout_twin.contact.crossing import crossing_section
    lay = CrossingLayout(geometry=replace(NominalCrossing(), crossing_angle_ratio=float(crossing_ratio)),
                         reference_wheel=wheel)
    return [crossing_section(float(x), lay) for x in xs_m]


@dataclass(frozen=True)
class LoadCase:
    """One kind of wheel passage over the crossing rail: its share of the axle passes, the wheel
    profile, its lateral position, its load at each section (N) and speed (m/s)."""

    weight: float
    wheel: Profile
    lateral_mm: float
    load_n: np.ndarray
    speed_mps: float
    label: str = ""


@dataclass
class _Section:
    x_m: float
    reference: Profile
    edges_m: np.ndarray
    cell_part: np.ndarray          # part index per cell, -1 where the section has no surface
    wear_m: np.ndarray             # accumulated vertical wear per cell (down positive)
    plastic_m: np.ndarray          # accumulated plastic surface change per cell (up positive)
    gamma: np.ndarray              # accumulated ratchet strain per cell
    tables: list[list[Patch]] = field(default_factory=list)   # per load case, at the last profile state
    table_change_m: np.ndarray | None = None                   # the change the tables were computed at
    derived: _TableTerms | None = None                         # what every update takes from the tables
    smoother: np.ndarray | None = None                         # the smoothing's matrix (linear: made once)
    next_axles: float = 1.0                                    # the next update's axle passes (adaptive)

    def change_m(self) -> np.ndarray:
        return self.plastic_m - self.wear_m

    def profile(self) -> Profile:
        r = self.reference
        cell = np.clip(np.searchsorted(self.edges_m * 1e3, r.y_mm, side="right") - 1, 0, self.wear_m.size - 1)
        return Profile(r.y_mm, r.z_mm + self.change_m()[cell] * 1e3, name=r.name, part=r.part,
                       part_names=r.part_names)


@dataclass(frozen=True)
class _TableTerms:
    """What an update takes from a section's contact tables, computed once per table state: the worn
    depth per axle pass at the tables' loads, smoothed (wear is linear in the passes, and so is the
    smoothing), the ratchet's loads per rail with their share of the passes, and the patches off the grid."""

    wear_per_axle_m: np.ndarray
    plastic: dict[str, tuple[list[PlasticLoad], list[float]]]
    rejected: int


def _smooth(f: np.ndarray, part: np.ndarray, passes: int) -> np.ndarray:
    """[1, 2, 1] / 4 passes in flux form with no flux between cells of different parts: the sum is kept.
    ``f`` of shape (n,) or (n, m) (each column smoothed)."""
    out = np.array(f, dtype=float)
    same = (part[1:] == part[:-1]) & (part[1:] >= 0)
    if out.ndim == 2:
        same = same[:, None]
    for _ in range(passes):
        flux = np.where(same, 0.25 * (out[1:] - out[:-1]), 0.0)
        out[:-1] += flux
        out[1:] -= flux
    return out


def _smoothing_matrix(part: np.ndarray, passes: int) -> np.ndarray:
    """The matrix of :func:`_smooth`'s ``passes`` (the same to round-off): block-diagonal, one block per run of
    cells of one part (no flux between parts), each the ``passes``-th power of one pass's tridiagonal matrix."""
    n = part.size
    out = np.eye(n)
    same = (part[1:] == part[:-1]) & (part[1:] >= 0)
    i = 0
    while i < n - 1:
        if not same[i]:
            i += 1
            continue
        j = i
        while j < n - 1 and same[j]:
            j += 1
        m = j - i + 1                      # cells i..j are linked
        one = np.eye(m)
        k = np.arange(m - 1)
        one[k, k] -= 0.25
        one[k + 1, k + 1] -= 0.25
        one[k, k + 1] += 0.25
        one[k + 1, k] += 0.25
        out[i:j + 1, i:j + 1] = np.linalg.matrix_power(one, passes)
        i = j + 1
    return out


class CrossingEvolution:
    """The evolving sections of one crossing under one traffic mix (see the module's docstring).

    Raises (constructor):
        UsageError: no load cases, a load array not one per section, weights not adding to 1.
        ConfigError: a material a rail names that is not bundled or has no plasticity data.
    """

    def __init__(self, sections: Sequence[Profile], xs_m: Sequence[float], cases: Sequence[LoadCase],
                 settings: EvolutionSettings, *, contact_settings: ContactSettings | None = None) -> None:
        if not cases:
            raise UsageError("profile evolution: no load cases")
        if len(sections) != len(xs_m):
            raise UsageError(f"{len(sections)} sections for {len(xs_m)} positions: expected one each")
        for c in cases:
            if np.asarray(c.load_n).shape != (len(sections),):
                raise UsageError(f"load case {c.label}: {np.asarray(c.load_n).shape} loads for {len(sections)} "
                                 "sections: expected one per section")
        if not math.isclose(sum(c.weight for c in cases), 1.0, rel_tol=1e-9):
            raise UsageError("profile evolution: the load cases' weights must add up to 1")
        self.settings = settings
        self.cases = list(cases)
        self.st = contact_settings or load_settings()
        self.materials: dict[str, Material] = {p: load_material(settings.materials[p]) for p in PARTS}
        for p, m in self.materials.items():
            if m.plasticity is None:
                raise ConfigError(f"material {m.name} of the {p}: no plasticity block (config/materials/)")
        self.sections = [self._section(p, float(x)) for p, x in zip(sections, xs_m, strict=True)]
        self.contact_tables = 0          # how many times a section's tables were (re)computed
        self.load_scale = 1.0
        # patches the strip model spread beyond the section (a near-conformal gap): not applied, counted
        self.rejected_patches = 0
        self.rejected_steps = 0          # updates made again shorter (they moved a section too far)
        self.updates = 0
        # [1, 2, 1] / 4 passes spread like a Gaussian of variance passes / 2 cells^2
        self._passes = int(round(2.0 * (settings.smoothing_mm / settings.cell_mm) ** 2))

    def _section(self, prof: Profile, x: float) -> _Section:
        h = self.settings.cell_mm
        lo, hi = float(prof.y_mm[0]) - 2 * h, float(prof.y_mm[-1]) + 2 * h
        n = int(math.ceil((hi - lo) / h))
        edges = (lo + h * np.arange(n + 1)) * 1e-3
        c = 0.5 * (edges[1:] + edges[:-1]) * 1e3
        nearest = np.clip(np.searchsorted(prof.y_mm, c), 1, prof.y_mm.size - 1)
        left, right = prof.y_mm[nearest - 1], prof.y_mm[nearest]
        pick = np.where(c - left < right - c, nearest - 1, nearest)
        part = prof.part[pick].astype(np.int64)
        # no surface where a cell is farther than a few cells from any point (the flangeway)
        gap = np.minimum(np.abs(c - left), np.abs(right - c)) > 2 * h
        part[gap | (c < prof.y_mm[0]) | (c > prof.y_mm[-1])] = -1
        z = np.zeros(n)
        return _Section(x, prof, edges, part, z.copy(), z.copy(), z.copy(),
                        next_axles=float(self.settings.first_step_axles))

    # -- contact tables ------------------------------------------------------------------------------
    def _tables(self, s: _Section, j: int) -> list[list[Patch]]:
        ch = s.change_m()
        if s.table_change_m is not None and float(np.max(np.abs(ch - s.table_change_m))) * 1e3 < self.settings.recompute_mm:
            return s.tables
        prof = s.profile()
        from turnout_twin.lateral.sections import GAUGE_LINE_MM
        out: list[list[Patch]] = []
        sampled: dict[int, search.Sampled] = {}
        for c in self.cases:
            key = id(c.wheel)
            if key not in sampled:
                sampled[key] = search.sample(c.wheel, prof, 0.0)
            try:
                res = contact(c.wheel, prof, lateral_mm=c.lateral_mm, yaw_mrad=0.0, load_kn=float(c.load_n[j]) / 1e3,
                              rail_inclination=0.0, rail_position_mm=GAUGE_LINE_MM, speed_kmh=c.speed_mps * 3.6,
                              settings=self.st, sampled=sampled[key])
                out.append(list(res.patches))
            except ContactError:
                out.append([])
        s.tables = out
        s.table_change_m = ch.copy()
        s.derived = None
        self.contact_tables += 1
        return out

    def _terms(self, s: _Section, j: int) -> _TableTerms:
        tables = self._tables(s, j)
        if s.derived is not None:
            return s.derived
        wears, counts = [], []
        groups: dict[str, tuple[list[PlasticLoad], list[float]]] = {}
        rejected = 0
        for c, patches in zip(self.cases, tables, strict=True):
            for p in patches:
                if not _on_grid(s.edges_m, p):
                    rejected += 1
                    continue
                mat = self.materials.get(p.part, self.materials[PARTS[0]])
                wears.append(patch_wear(p.tangential, mat, speed_mps=max(p.speed_mps, 1e-3),
                                        y_centre_m=p.y_rail_mm * 1e-3, contact_angle_rad=p.contact_angle_rad))
                counts.append(c.weight)
                pl = _patch_plastic_load(s.edges_m, p, mat)
                if pl is None:
                    continue
                g = groups.setdefault(p.part, ([], []))
                g[0].append(pl)
                g[1].append(c.weight)
        wear = worn_depth_on_grid(s.edges_m, wears, counts) if wears else np.zeros(s.wear_m.size)
        s.derived = _TableTerms(self._smoothed(s, wear), groups, rejected)
        return s.derived

    def _smoothed(self, s: _Section, f: np.ndarray) -> np.ndarray:
        """:func:`_smooth` of ``f`` on the section's cells, as the matrix of its passes (the same to round-off:
        the passes are linear; the matrix is made once per section instead of the passes every update)."""
        if s.smoother is None:
            s.smoother = _smoothing_matrix(s.cell_part, self._passes)
        return s.smoother @ f

    # -- one update ----------------------------------------------------------------------------------
    def advance(self, d_axles: float, *, load_scale: float = 1.0) -> int:
        """``d_axles`` axle passes at the wheel loads times ``load_scale`` (the dynamic growth the
        forecast sees); the tables' patches are scaled as Hertz scales them (pressure by the cube
        root, the worn area in proportion). Adaptive: sub-updates of at most about ``step_mm`` of
        change each (the next one sized from the last), the tables recomputed as the profile moves.
        Returns the number of sub-updates."""
        if not (math.isfinite(d_axles) and d_axles >= 0):
            raise UsageError(f"axle passes {d_axles!r}: expected a finite number, not negative")
        if not (math.isfinite(load_scale) and load_scale > 0):
            raise UsageError(f"load scale {load_scale!r}: expected a positive number")
        self.load_scale = load_scale
        subs = 0
        # the sections are independent (each its own tables and strain): each marches at its own pace
        for j, s in enumerate(self.sections):
            done = 0.0
            while done < d_axles * (1 - 1e-12):
                dn = min(s.next_axles, d_axles - done)
                saved = (s.wear_m.copy(), s.plastic_m.copy(), s.gamma.copy(), self.rejected_patches)
                moved = self._update(j, s, dn, load_scale)
                # a step that moved the section by more than twice the aim is made again, shorter: the
                # tables' pressures are those of the profile at the step's start, so a long step overshoots
                while moved > 2.0 * self.settings.step_mm and dn > MIN_STEP_AXLES:
                    s.wear_m, s.plastic_m, s.gamma = saved[0].copy(), saved[1].copy(), saved[2].copy()
                    self.rejected_patches = saved[3]
                    self.rejected_steps += 1
                    dn = max(MIN_STEP_AXLES, dn * 0.8 * self.settings.step_mm / moved)
                    moved = self._update(j, s, dn, load_scale)
                done += dn
                subs += 1
                ratio = self.settings.step_mm / moved if moved > 0 else 2.0
                if dn >= s.next_axles * 0.999 or ratio < 1.0:
                    s.next_axles = max(MIN_STEP_AXLES, dn * min(2.0, max(0.5, ratio)))
        self.updates += subs
        return subs

    def _update(self, j: int, s: _Section, d_axles: float, load_scale: float) -> float:
        """One explicit update of section ``j``; returns its largest change (mm)."""
        p_scale = load_scale ** (1.0 / 3.0)
        terms = self._terms(s, j)
        self.rejected_patches += terms.rejected
        # the wear of the passes at the loads times load_scale: the worn area in proportion (Hertz)
        d_wear = terms.wear_per_axle_m * (d_axles * load_scale)
        d_plastic = np.zeros(s.wear_m.size)
        for part, (loads, weights) in terms.plastic.items():
            prm = self.materials.get(part, self.materials[PARTS[0]]).plasticity
            assert prm is not None
            scaled = [replace(pl, pressure_pa=pl.pressure_pa * p_scale) for pl in loads] if p_scale != 1.0 else loads
            dz, s.gamma = plastic_step(s.edges_m, s.gamma, scaled, [w * d_axles for w in weights], prm)
            d_plastic += dz
        # the increments are smoothed once each (the accumulated state is not re-smoothed)
        d_plastic = self._smoothed(s, d_plastic)
        s.wear_m += d_wear
        s.plastic_m += d_plastic
        return float(np.max(np.abs(d_plastic - d_wear))) * 1e3

    # -- what is reported ----------------------------------------------------------------------------
    def record(self) -> list[dict[str, Any]]:
        """Per section and rail: wear area, shape change area (mm^2), height loss, side wear (mm), the
        largest FI_surf of its patches, the ratchet RCF index, the vertical change at the top."""
        out = []
        for s in self.sections:
            dy = np.diff(s.edges_m)
            cur = s.profile()
            for pi, name in enumerate(s.reference.part_names):
                cells = s.cell_part == pi
                pts = s.reference.part == pi
                if not cells.any() or int(pts.sum()) < 3:
                    continue
                yr, zr = s.reference.y_mm[pts], s.reference.z_mm[pts]
                depth = float(zr.max() - zr.min())
                dmg = profile_damage(yr, zr, yr, cur.z_mm[pts], gauge_height_mm=min(GAUGE_HEIGHT_MM, 0.8 * depth))
                fi = [p.fi_surf for patches in s.tables for p in patches if p.part == name]
                prm = self.materials[name].plasticity if name in self.materials else None
                out.append({
                    "rail": name, "x_m": s.x_m,
                    "wear_area_mm2": float(np.sum(s.wear_m[cells] * dy[cells]) * 1e6),
                    # half the integral of |dz|: the area the ratchet moved material from (plasticity.py)
                    "shape_change_area_mm2": 0.5 * float(np.sum(np.abs(s.plastic_m[cells]) * dy[cells]) * 1e6),
                    # the running band's largest lowering (lips beside it may rise above the old top)
                    "height_loss_mm": float(dmg.max_depth_mm),
                    "top_height_loss_mm": float(dmg.height_loss_mm),
                    "side_wear_mm": 0.0 if dmg.side_wear_mm is None else float(dmg.side_wear_mm),
                    "fi_surf_max": float(max(fi)) if fi else 0.0,
                    "rcf_index": rcf_ratchet_index(s.gamma[cells], prm) if prm is not None else 0.0,
                    "max_depth_mm": float(dmg.max_depth_mm),
                })
        return out


def _on_grid(edges_m: np.ndarray, p: Patch) -> bool:
    ys = np.asarray(p.tangential.y_m, dtype=float)
    if ys.ndim != 2 or ys.size == 0:
        return False
    y = p.y_rail_mm * 1e-3 + ys[:, 0] * math.cos(p.contact_angle_rad)
    h = float(ys[1, 0] - ys[0, 0]) if ys.shape[0] > 1 else 0.0
    return bool(y.min() - h >= edges_m[0] and y.max() + h <= edges_m[-1])


def _patch_plastic_load(edges_m: np.ndarray, p: Patch, mat: Material) -> PlasticLoad | None:
    t = p.tangential
    ys = np.asarray(t.y_m, dtype=float)
    if ys.ndim != 2 or ys.shape[0] < 2 or not float(ys[1, 0] - ys[0, 0]) > 0 or p.fn_n <= 0:
        return None
    prm = mat.plasticity
    assert prm is not None
    y_rail = p.y_rail_mm * 1e-3 + ys[:, 0] * math.cos(p.contact_angle_rad)
    # an elastic pressure above the hardness (about 3 times the tensile yield: a fully plastic indentation)
    # is not carried: the contact spreads plastically instead; capping it keeps a jagged patch from running away
    p_strip = np.minimum(np.asarray(t.pn_pa, dtype=float).max(axis=1), mat.hardness_pa)
    return plastic_load(edges_m, y_rail, p_strip, traction=math.hypot(p.fx_n, p.fy_n) / p.fn_n,
                        a_m=p.a_mm * 1e-3, b_m=p.b_mm * 1e-3 * math.cos(p.contact_angle_rad), params=prm)
