"""Rail profile decisions: limits on the ``profile_damage`` block and the interventions they call
(docs/physics.md#rail-profile-interventions).

The block (forecast --json ``profile_damage``, docs/interfaces.md#forecast) holds per rail section
and per forecast MGT step the wear area, shape change area, height loss, side wear, FI_surf and
RCF index. ``config/limits/*.yaml`` may carry a ``rail_profile`` part: per rail, per quantity, the
alert / intervention / immediate action values with their sources (:func:`parse_profile_limits`).
A regime may carry a ``rail_profile`` part: which limits start which intervention
(:func:`parse_profile_regime`):

- ``grinding`` of the rails it names: takes ``depth_mm`` off the running surface over
  ``ground_width_mm`` (height loss + depth, wear area + depth x width) and removes the
  cracked and deformed skin: the RCF index and the shape change area start again from zero
  and grow as they did on the new profile;
- ``weld_repair`` of the crossing: builds the nose (and the rails it names) back to the new
  shape: every quantity of those rails starts again;
- ``crossing_replacement``: a new crossing (nose and wing rails) when its limit is reached, or
  instead of a weld repair once ``after_weld_repairs`` repairs have been made;
- ``switch_rail_replacement``: a new switch rail (and the rails it names).

"Starts again" means the damage after the intervention at MGT m0 is the do-nothing block's damage
at MGT m - m0 (a new profile runs in again: the fast plastic shape change first); an added depth is
an offset. So the schedule is read from one forecast of the untreated profile, not a forecast per
treated state: it leaves out how a treated profile changes the dynamics (the crossing's dip) and
so the settlement; the loop's own ``crossing_repair`` stays what resets the vertical geometry.

Bands (5-95 %): the block's MGT axis scaled by a lognormal damage-rate factor of the regime's
``rate_cv`` (a rate r reaches every value at MGT / r), the schedule made again at the factor's 5
and 95 % points.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from turnout_twin.config.schema import Node, mapping, number, sequence, string
from turnout_twin.errors import BadInput
from turnout_twin.interfaces import RAIL_NAMES

__all__ = ["PROFILE_KINDS", "PROFILE_QUANTITIES", "ProfileLimit", "ProfileAction", "ProfileRegime",
           "parse_profile_limits", "parse_profile_regime", "profile_plan", "profile_block_of", "check_block",
           "BlockError"]

PROFILE_KINDS = ("grinding", "weld_repair", "crossing_replacement", "switch_rail_replacement")
#: quantity -> (config unit suffix, block key, display unit); the rcf index is dimensionless
PROFILE_QUANTITIES: dict[str, tuple[str, str, str]] = {
    "height_loss": ("mm", "height_loss_mm", "mm"),
    "side_wear": ("mm", "side_wear_mm", "mm"),
    "wear_area": ("mm2", "wear_area_mm2", "mm^2"),
    "shape_change_area": ("mm2", "shape_change_area_mm2", "mm^2"),
    "rcf_index": ("", "rcf_index", "-"),
}
_RANGE = {"mm": 100.0, "mm2": 5000.0, "": 1000.0}
_CLASS_KEYS = (("al", "alert"), ("il", "intervention"), ("ial", "immediate_action"))
#: the rails each kind renews by default (crossing: nose and wing rails)
_DEFAULT_RAILS = {"grinding": ("crossing_nose", "wing_rail", "switch_rail", "stock_rail"),
                  "weld_repair": ("crossing_nose",), "crossing_replacement": ("crossing_nose", "wing_rail"),
                  "switch_rail_replacement": ("switch_rail",)}
#: on the same MGT the bigger intervention comes first (it makes the smaller one needless)
_PRECEDENCE = ("crossing_replacement", "switch_rail_replacement", "weld_repair", "grinding")
Z95 = 1.6448536269514722


@dataclass(frozen=True)
class ProfileLimit:
    name: str           # <rail>_<quantity>_<class>
    rail: str
    quantity: str
    klass: str
    value: float        # in the block's unit (mm, mm^2, -)
    unit: str
    source: str


@dataclass(frozen=True)
class ProfileAction:
    kind: str
    limits: tuple[str, ...]
    rails: tuple[str, ...]
    source: str
    depth_mm: float = 0.0
    ground_width_mm: float = 0.0
    after_weld_repairs: int | None = None


@dataclass(frozen=True)
class ProfileRegime:
    actions: tuple[ProfileAction, ...]
    rate_cv: float
    min_interval_mgt: float
    source: str

    def get(self, kind: str) -> ProfileAction | None:
        return next((a for a in self.actions if a.kind == kind), None)


# ------------------------------------------------------------------ config

def parse_profile_limits(node: Node) -> tuple[ProfileLimit, ...]:
    """The ``rail_profile`` part of a limits file::

        rail_profile:
          source: "..."
          crossing_nose:
            height_loss: {alert_mm: 3.0, intervention_mm: 6.0, immediate_action_mm: 10.0, source: "..."}
            rcf_index: {alert: 0.5, intervention: 1.0, source: "..."}
          switch_rail: ...

    Raises:
        ConfigError: an unknown rail or quantity, a value not a number or out of range, classes
            not increasing, no class, a missing source (the file and key named).
    """
    top = mapping(node, ("source",), RAIL_NAMES)
    string(top["source"])
    out: list[ProfileLimit] = []
    for rail in RAIL_NAMES:
        if rail not in top:
            continue
        quantities = mapping(top[rail], (), tuple(PROFILE_QUANTITIES))
        if not quantities:
            raise top[rail].error(f"expected at least one of {', '.join(PROFILE_QUANTITIES)}")
        for q, qn in quantities.items():
            unit, _, disp = PROFILE_QUANTITIES[q]
            keys = {c: (f"{k}_{unit}" if unit else k) for c, k in _CLASS_KEYS}
            kids = mapping(qn, ("source",), tuple(keys.values()))
            src = string(kids["source"])
            vals = [(c, number(kids[keys[c]], gt=0.0, le=_RANGE[unit])) for c, _ in _CLASS_KEYS if keys[c] in kids]
            if not vals:
                raise qn.error(f"expected at least one of {', '.join(keys.values())}")
            if any(b[1] <= a[1] for a, b in zip(vals, vals[1:])):
                raise qn.error("expected alert < intervention < immediate_action, got "
                               + ", ".join(f"{v:g}" for _, v in vals))
            out += [ProfileLimit(f"{rail}_{q}_{c}", rail, q, c, v, disp, src) for c, v in vals]
    return tuple(out)


def parse_profile_regime(node: Node, known_limits: Mapping[str, ProfileLimit] | None) -> ProfileRegime:
    """The ``rail_profile`` part of a regime::

        rail_profile:
          source: "..."
          rate_cv: 0.3                 # damage-rate spread behind the bands
          min_interval_mgt: 0.5        # the same intervention not again within this
          interventions:
            grinding: {trigger: {limits: [crossing_nose_rcf_index_al]}, depth_mm: 0.3, ground_width_mm: 40, source: ...}
            weld_repair: {trigger: {limits: [crossing_nose_height_loss_al]}, source: ...}
            crossing_replacement: {trigger: {limits: [...]}, after_weld_repairs: 3, source: ...}
            switch_rail_replacement: {trigger: {limits: [...]}, source: ...}

    Raises:
        ConfigError: an unknown kind or key, a limit the limits file lacks (its names listed), a
            trigger the intervention cannot clear (a limit of a rail it does not renew; grinding on
            anything but the RCF index or the shape change: it would be due again at once), a value
            out of range (the file and key named).
    """
    top = mapping(node, ("source", "interventions"), ("rate_cv", "min_interval_mgt"))
    src = string(top["source"])
    ivs = mapping(top["interventions"], (), PROFILE_KINDS)
    if not ivs:
        raise top["interventions"].error(f"expected at least one of {', '.join(PROFILE_KINDS)}")
    actions = []
    for kind, n in ivs.items():
        extra: tuple[str, ...] = ("rails",)
        if kind == "grinding":
            extra += ("depth_mm", "ground_width_mm")
        if kind == "crossing_replacement":
            extra += ("after_weld_repairs",)
        required = ("source", "depth_mm", "ground_width_mm") if kind == "grinding" else ("source",)
        kids = mapping(n, required, ("trigger",) + tuple(k for k in extra if k not in required))
        rails = _DEFAULT_RAILS[kind]
        if "rails" in kids:
            rails = tuple(string(r, RAIL_NAMES) for r in sequence(kids["rails"], min_len=1))
        names: list[str] = []
        if "trigger" in kids:
            trig = mapping(kids["trigger"], ("limits",))
            for item in sequence(trig["limits"], min_len=1):
                name = string(item)
                if known_limits is not None:
                    lim = known_limits.get(name)
                    if lim is None:
                        raise item.error(f"unknown rail profile limit {name!r}; the limits file has "
                                         f"{', '.join(known_limits) or 'no rail_profile limits'}")
                    if lim.rail not in rails:
                        raise item.error(f"{kind} renews {', '.join(rails)}: it cannot clear {name} (a limit of "
                                         f"the {lim.rail})")
                    if kind == "grinding" and lim.quantity not in ("rcf_index", "shape_change_area"):
                        raise item.error(f"grinding resets the RCF index and the shape change, not the "
                                         f"{lim.quantity}: {name} would call it again at once")
                names.append(name)
        after = None
        if "after_weld_repairs" in kids:
            after = int(number(kids["after_weld_repairs"], ge=1, le=100, integer=True))
        if not names and after is None:
            raise n.error("expected a trigger: {limits: [...]}" + (" or after_weld_repairs"
                                                                    if kind == "crossing_replacement" else ""))
        actions.append(ProfileAction(
            kind=kind, limits=tuple(names), rails=rails, source=string(kids["source"]),
            depth_mm=number(kids["depth_mm"], gt=0.0, le=10.0) if "depth_mm" in kids else 0.0,
            ground_width_mm=number(kids["ground_width_mm"], gt=0.0, le=200.0) if "ground_width_mm" in kids else 0.0,
            after_weld_repairs=after))
    return ProfileRegime(actions=tuple(actions),
                         rate_cv=number(top["rate_cv"], ge=0.0, le=2.0) if "rate_cv" in top else 0.0,
                         min_interval_mgt=number(top["min_interval_mgt"], gt=0.0, le=100.0)
                         if "min_interval_mgt" in top else 0.1, source=src)


# ------------------------------------------------------------------ the block

class BlockError(BadInput, ValueError):
    """A profile_damage block that does not have the shape of docs/interfaces.md#forecast."""


def check_block(block: Any, mgt: Sequence[float]) -> list[dict[str, Any]]:
    """The block's sections, checked: a list of {rail, x_m, <quantity lists of len(mgt)>}.

    Raises:
        BlockError: what is wrong and where (section index, key).
    """
    if not isinstance(block, dict) or not isinstance(block.get("sections"), list):
        raise BlockError("profile_damage: expected {'sections': [...]} (docs/interfaces.md#forecast)")
    n = len(mgt)
    out = []
    for i, s in enumerate(block["sections"]):
        if not isinstance(s, dict) or s.get("rail") not in RAIL_NAMES:
            raise BlockError(f"profile_damage.sections[{i}]: expected a rail of {', '.join(RAIL_NAMES)}")
        for _, key, _ in PROFILE_QUANTITIES.values():
            v = s.get(key)
            if v is not None and (not isinstance(v, list) or len(v) != n):
                raise BlockError(f"profile_damage.sections[{i}].{key}: expected {n} values (one per mgt step)")
        out.append(s)
    return out


def profile_block_of(forecast_doc: dict[str, Any] | None) -> tuple[dict[str, Any], list[float]] | None:
    """(block, mgt) from a forecast document that has a ``profile_damage`` block, else None."""
    if not forecast_doc or not isinstance(forecast_doc.get("profile_damage"), dict):
        return None
    return forecast_doc["profile_damage"], [float(m) for m in forecast_doc["mgt"]]


@dataclass
class _Series:
    rail: str
    x_m: float
    values: dict[str, np.ndarray]      # quantity -> values on the grid (nan where none)
    origin: dict[str, float | None]    # quantity -> MGT at which its curve last started again (None: never)
    offset: dict[str, float]           # quantity -> added (a ground depth)


def _series(sections: list[dict[str, Any]]) -> list[_Series]:
    out = []
    for s in sections:
        vals = {}
        for q, (_, key, _) in PROFILE_QUANTITIES.items():
            v = s.get(key)
            if v is None:
                continue
            a = np.array([np.nan if e is None else float(e) for e in v], float)
            if np.isfinite(a).sum() >= 2:
                vals[q] = a
        out.append(_Series(str(s["rail"]), float(s.get("x_m", 0.0)), vals, {q: None for q in vals},
                           {q: 0.0 for q in vals}))
    return out


def _value(s: _Series, q: str, grid: np.ndarray, m: np.ndarray) -> np.ndarray:
    """The quantity at MGT m (array), nan beyond the block's end. A curve started again at m0
    is the block's change since its first step, at grid[0] + (m - m0)."""
    a = s.values[q]
    ok = np.isfinite(a)
    g, v = grid[ok], a[ok]
    m0 = s.origin[q]
    t = m if m0 is None else grid[0] + (m - m0)
    out = np.interp(t, g, v) - (0.0 if m0 is None else v[0]) + s.offset[q]
    return np.where(t <= g[-1] + 1e-12, out, np.nan)


def _breakpoints(s: _Series, q: str, grid: np.ndarray) -> np.ndarray:
    m0 = s.origin[q]
    return grid if m0 is None else grid - grid[0] + m0


def _first_crossing(series: list[_Series], lim: Any, grid: np.ndarray, after: float, end: float) -> tuple[float, float]:
    """(MGT, x_m) at which the limit is first reached at or after ``after``, exact for curves
    linear between the block's steps; (inf, nan) if not by ``end``."""
    best, where = math.inf, math.nan
    for s in series:
        if s.rail != lim.rail or lim.quantity not in s.values:
            continue
        pts = np.unique(np.concatenate([_breakpoints(s, lim.quantity, grid), [after, end]]))
        pts = pts[(pts >= after - 1e-12) & (pts <= end + 1e-12)]
        if pts.size < 1:
            continue
        v = _value(s, lim.quantity, grid, pts)
        hit = np.isfinite(v) & (v >= lim.value - 1e-12)
        if not hit.any():
            continue
        j = int(np.argmax(hit))
        if j == 0:
            m = float(pts[0])
        else:
            v0, v1 = v[j - 1], v[j]
            m = float(pts[j - 1] + (lim.value - v0) / (v1 - v0) * (pts[j] - pts[j - 1])) if v1 > v0 else float(pts[j])
        if m < best:
            best, where = m, s.x_m
    return best, where


def _schedule(sections: list[dict[str, Any]], grid: np.ndarray, limits: dict[str, ProfileLimit],
              regime: ProfileRegime, horizon: float) -> list[dict[str, Any]]:
    series = _series(sections)
    end = float(horizon)   # a curve itself stops at the block's end (nan beyond)
    events: list[dict[str, Any]] = []
    last = {a.kind: -math.inf for a in regime.actions}
    repairs = 0
    t = 0.0
    replace = regime.get("crossing_replacement")
    for _ in range(1000):
        cands = []
        for a in regime.actions:
            start = max(t, last[a.kind] + regime.min_interval_mgt)
            for name in a.limits:
                m, x = _first_crossing(series, limits[name], grid, start, end)
                if math.isfinite(m):
                    cands.append((m, _PRECEDENCE.index(a.kind), a, name, x))
        if not cands:
            break
        m, _, a, name, x = min(cands, key=lambda c: (c[0], c[1]))
        if a.kind == "weld_repair" and replace is not None and replace.after_weld_repairs is not None \
                and repairs >= replace.after_weld_repairs:
            a, name = replace, f"{name} after {repairs} weld repairs"
        before = {lim_name: _max_of(series, limits[lim_name], grid, m) for lim_name in a.limits if lim_name in limits}
        _apply(series, a, m)
        if a.kind == "weld_repair":
            repairs += 1
        elif a.kind == "crossing_replacement":
            repairs = 0
        last[a.kind] = m
        t = m
        events.append({"kind": a.kind, "where": list(a.rails), "mgt": round(m, 4), "trigger": name,
                       "x_m": None if math.isnan(x) else round(x, 4),
                       "state_before": {k: (None if v is None else round(v, 4)) for k, v in before.items()}})
    return events


def _max_of(series: list[_Series], lim: ProfileLimit, grid: np.ndarray, m: float) -> float | None:
    vals = [float(_value(s, lim.quantity, grid, np.array([m]))[0]) for s in series
            if s.rail == lim.rail and lim.quantity in s.values]
    vals = [v for v in vals if np.isfinite(v)]
    return max(vals) if vals else None


def _apply(series: list[_Series], a: ProfileAction, m: float) -> None:
    for s in series:
        if s.rail not in a.rails:
            continue
        if a.kind == "grinding":
            for q in ("rcf_index", "shape_change_area"):
                if q in s.values:
                    s.origin[q], s.offset[q] = m, 0.0
            # the ground depth and area come on top of what the untreated curve reaches by then
            for q, add in (("height_loss", a.depth_mm), ("wear_area", a.depth_mm * a.ground_width_mm)):
                if q in s.values:
                    s.offset[q] += add
        else:
            for q in s.values:
                s.origin[q], s.offset[q] = m, 0.0


def _rate_factors(cv: float) -> tuple[float, float]:
    """(fast, slow): the 95 % and 5 % points of a lognormal rate factor of median 1 and cv."""
    if cv <= 0:
        return 1.0, 1.0
    sig = math.sqrt(math.log1p(cv * cv))
    return math.exp(Z95 * sig), math.exp(-Z95 * sig)


def profile_plan(block: dict[str, Any], mgt: Sequence[float], limits: Sequence[ProfileLimit],
                 regime: ProfileRegime | None, *, horizon_mgt: float, date_of) -> dict[str, Any]:
    """The profile part of a plan: when each profile limit is reached without intervention
    (``profile_limits``), and the interventions of the regime (``interventions``), each with its
    5-95 % band (module doc). ``date_of(mgt) -> ISO date``.

    Raises:
        BlockError: a block without the interface's shape.
    """
    grid = np.asarray(mgt, float)
    if grid.ndim != 1 or grid.size < 2 or np.any(np.diff(grid) <= 0) or not np.all(np.isfinite(grid)):
        raise BlockError("profile_damage: the forecast's mgt steps must be at least 2, increasing")
    sections = check_block(block, grid.tolist())
    by_name = {lim.name: lim for lim in limits}
    fast, slow = _rate_factors(regime.rate_cv if regime is not None else 0.0)
    rows = []
    for lim in limits:
        found = {}
        for key, r in (("p05", fast), ("p50", 1.0), ("p95", slow)):
            m, x = _first_crossing(_series(sections), lim, grid / r, 0.0, horizon_mgt)
            found[key] = (m, x)
        pct = {k: (round(v[0], 4) if math.isfinite(v[0]) else None) for k, v in found.items()}
        x50 = found["p50"][1]
        rows.append({"name": lim.name, "rail": lim.rail, "quantity": lim.quantity, "class": lim.klass,
                     "limit": lim.value, "unit": lim.unit, "source": lim.source,
                     "location": None if pct["p50"] is None else f"{lim.rail} x={x50:g} m",
                     "x_m": None if pct["p50"] is None else x50,
                     "reached_mgt": pct, "reached_date": {k: None if v is None else date_of(v) for k, v in pct.items()}})
    events: list[dict[str, Any]] = []
    if regime is not None:
        runs = {key: _schedule(sections, grid / r, by_name, regime, horizon_mgt)
                for key, r in (("p50", 1.0), ("p05", fast), ("p95", slow))}
        seen: dict[str, int] = {}
        for ev in runs["p50"]:
            i = seen.get(ev["kind"], 0)
            seen[ev["kind"]] = i + 1
            band = {}
            for key in ("p05", "p95"):
                same = [e for e in runs[key] if e["kind"] == ev["kind"]]
                band[key] = same[i]["mgt"] if i < len(same) else None
            row = dict(ev)
            row.update(date=date_of(ev["mgt"]), mgt_p05=band["p05"], mgt_p50=ev["mgt"], mgt_p95=band["p95"],
                       date_p05=None if band["p05"] is None else date_of(band["p05"]), date_p50=date_of(ev["mgt"]),
                       date_p95=None if band["p95"] is None else date_of(band["p95"]), source="rail_profile")
            events.append(row)
    return {"profile_limits": rows, "interventions": events,
            "max_location_m_after_intersection": block.get("max_location_m_after_intersection"),
            "block_until_mgt": round(float(grid[-1]), 4), "worst": worst_series(sections, grid)}


def worst_series(sections: list[dict[str, Any]], grid: np.ndarray) -> dict[str, Any]:
    """Per rail and quantity the largest value over the rail's sections at each MGT of the untreated
    block: ``{"mgt": [...], RAIL: {block key: [...]}}`` (what ``compare`` sets side by side)."""
    out: dict[str, Any] = {"mgt": [round(float(m), 4) for m in grid]}
    for s in _series(sections):
        rail = out.setdefault(s.rail, {})
        for q, a in s.values.items():
            key = PROFILE_QUANTITIES[q][1]
            prev = rail.get(key)
            cur = np.where(np.isfinite(a), a, -np.inf)
            rail[key] = cur if prev is None else np.maximum(prev, cur)
    for rail, vals in out.items():
        if rail != "mgt":
            for key, a in vals.items():
                vals[key] = [None if not np.isfinite(v) else round(float(v), 5) for v in a]
    return out


def worst_at(worst: dict[str, Any], mgt: float) -> dict[str, Any]:
    """A :func:`worst_series` read at one MGT (linear between its steps; None beyond its end)."""
    grid = np.asarray(worst["mgt"], float)
    out: dict[str, Any] = {"mgt": round(float(mgt), 4)}
    for rail, vals in worst.items():
        if rail == "mgt":
            continue
        out[rail] = {}
        for key, v in vals.items():
            a = np.array([np.nan if e is None else e for e in v], float)
            ok = np.isfinite(a)
            inside = ok.sum() >= 1 and mgt <= grid[ok][-1] + 1e-9
            out[rail][key] = round(float(np.interp(mgt, grid[ok], a[ok])), 5) if inside else None
    return out
