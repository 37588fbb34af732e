"""Plastic deformation of a rail section under repeated contact: ratchetting above the shakedown limit.

A reduced, cyclic model of what the FE models of the sources compute (docs/physics.md#plastic-deformation):

- **Shakedown.** A contact of peak pressure p0 and traction coefficient mu_t = |T| / N shakes down
  (after the first cycles the response is elastic) while p0 / k <= L(mu_t), with k the shear yield
  of the steel and L Johnson's shakedown limit for kinematic hardening: the subsurface limit
  ``subsurface_limit`` (4 for line contact) at low traction, the surface limit 1 / mu_t above
  [Johnson 1985, chapter 9]. It is the same surface limit FI_surf measures [Ekberg 2002].
- **Ratchet.** Above the limit, each cycle adds a shear strain increment that grows with the
  excess: d_gamma = C (p / (k L) - 1)^m, evaluated per lateral cell with the strip's pressure
  p(y) (the cell ratchets where its own pressure is above the limit).
- **Hardening.** k rises with the accumulated strain toward a saturated value,
  k(gamma) = k0 (1 + (r - 1)(1 - exp(-gamma / gamma_s))): the excess, and the increment with it,
  falls as the steel hardens, so the shape change rises fast and then slows.
- **Flow, volume kept.** The ratchetting layer (depth t = ``layer_depth_factor`` x the patch's
  smaller semi-axis) shears away from the patch centre: a lateral flux of material
  q = d_gamma t s(y) across each cell face, s = (y - y_c) / b clipped to +-1. The surface moves
  by dz = -dq/dy: down under the running band, up (lips) where the flux stops. The flux is zero
  at the grid's ends, so the area of the section is kept to round-off.

SI throughout: pressures in Pa, lengths in m.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from turnout_twin.config.schema import Node, mapping, number, string
from turnout_twin.inputs import UsageError

#: at most this relative rise of the shear yield per sub-step of :func:`plastic_step`
MAX_HARDENING_PER_SUBSTEP = 0.02
#: and at most this fraction of the time constant of the ratchet rate's decay with hardening
RATE_DECAY_FRACTION = 0.2
_MAX_SUBSTEPS = 20000


@dataclass(frozen=True)
class PlasticityParams:
    """The ratchetting model's data for one steel (SI; every number's source in ``sources``)."""

    shear_yield_pa: float            # k0, initial shear yield
    hardening_ratio: float           # r = k_saturated / k0
    hardening_strain: float          # gamma_s, the accumulated shear strain of the hardening
    subsurface_limit: float          # L at low traction (p0 / k)
    ratchet_rate: float              # C, shear strain per cycle at unit excess
    ratchet_exponent: float          # m
    layer_depth_factor: float        # t / min(a, b)
    critical_strain: float           # gamma_c: ductility exhausted, a crack starts (RCF index 1)
    sources: tuple[tuple[str, str], ...] = ()

    def shear_yield_at(self, gamma: np.ndarray | float) -> np.ndarray:
        """k (Pa) after the accumulated shear strain ``gamma``."""
        g = np.asarray(gamma, dtype=float)
        return self.shear_yield_pa * (1.0 + (self.hardening_ratio - 1.0) * (1.0 - np.exp(-g / self.hardening_strain)))


_KEYS = ("shear_yield_mpa", "hardening_ratio", "hardening_strain", "subsurface_limit", "ratchet_rate",
         "ratchet_exponent", "layer_depth_factor", "critical_strain")
_BOUNDS = {"shear_yield_mpa": (10.0, 3000.0), "hardening_ratio": (1.0, 10.0), "hardening_strain": (1e-4, 100.0),
           "subsurface_limit": (1.0, 10.0), "ratchet_rate": (0.0, 1.0), "ratchet_exponent": (0.2, 5.0),
           "layer_depth_factor": (1e-3, 5.0), "critical_strain": (0.1, 1000.0)}


def parse_plasticity(node: Node) -> PlasticityParams:
    """Validate a material file's ``plasticity`` block: each key ``{value, source}``.

    Raises:
        ConfigError: a missing or unknown key, a number out of range or without its source.
    """
    kids = mapping(node, _KEYS)
    vals: dict[str, float] = {}
    srcs: list[tuple[str, str]] = []
    for key in _KEYS:
        item = mapping(kids[key], ("value", "source"))
        lo, hi = _BOUNDS[key]
        vals[key] = number(item["value"], ge=lo, le=hi)
        srcs.append((key, string(item["source"])))
    return PlasticityParams(shear_yield_pa=vals["shear_yield_mpa"] * 1e6, hardening_ratio=vals["hardening_ratio"],
                            hardening_strain=vals["hardening_strain"], subsurface_limit=vals["subsurface_limit"],
                            ratchet_rate=vals["ratchet_rate"], ratchet_exponent=vals["ratchet_exponent"],
                            layer_depth_factor=vals["layer_depth_factor"], critical_strain=vals["critical_strain"],
                            sources=tuple(srcs))


def shakedown_limit(traction: float | np.ndarray, subsurface_limit: float) -> np.ndarray:
    """Johnson's shakedown limit p0 / k for a traction coefficient: min(L_sub, 1 / mu_t) [Johnson 1985, ch. 9]."""
    mu = np.abs(np.asarray(traction, dtype=float))
    with np.errstate(divide="ignore"):
        surface = np.where(mu > 0, 1.0 / np.where(mu > 0, mu, 1.0), np.inf)
    return np.minimum(subsurface_limit, surface)


def ratchet_increment(pressure_pa: np.ndarray | float, traction: float, shear_yield_pa: np.ndarray | float,
                      params: PlasticityParams) -> np.ndarray:
    """Shear strain per cycle: C (p / (k L) - 1)^m above the shakedown limit, 0 at or below it."""
    lim = shakedown_limit(traction, params.subsurface_limit)
    excess = np.asarray(pressure_pa, dtype=float) / (np.asarray(shear_yield_pa, dtype=float) * lim) - 1.0
    return params.ratchet_rate * np.clip(excess, 0.0, None) ** params.ratchet_exponent


@dataclass(frozen=True)
class PlasticLoad:
    """One patch's cycle as the section grid sees it: the strip pressure per cell, where it is centred.

    ``pressure_pa``: the peak pressure along the rolling direction of the strip over each cell (0 off
    the patch); ``traction``: |T| / N of the patch; ``y_centre_m``, ``half_width_m``: the patch's
    centre and lateral semi-axis on the rail; ``depth_m``: the ratchetting layer's depth.
    """

    pressure_pa: np.ndarray
    traction: float
    y_centre_m: float
    half_width_m: float
    depth_m: float


def plastic_load(edges_m: np.ndarray, y_strips_m: np.ndarray, p_strips_pa: np.ndarray, *, traction: float,
                 a_m: float, b_m: float, params: PlasticityParams) -> PlasticLoad:
    """A :class:`PlasticLoad` from a patch's strips (lateral positions on the rail and peak pressure each).

    The strip pressure is interpolated at the cells' centres (0 outside the strips).

    Raises:
        UsageError: edges that do not increase, strips not increasing, a bad semi-axis.
    """
    e = np.asarray(edges_m, dtype=float)
    if e.ndim != 1 or e.size < 3 or np.any(np.diff(e) <= 0):
        raise UsageError("grid edges: expected at least three lateral positions, increasing")
    ys = np.asarray(y_strips_m, dtype=float)
    ps = np.asarray(p_strips_pa, dtype=float)
    if ys.shape != ps.shape or ys.size < 2 or np.any(np.diff(ys) <= 0):
        raise UsageError("patch strips: expected positions increasing and one pressure per strip")
    if not (a_m > 0 and b_m > 0):
        raise UsageError(f"patch semi-axes {a_m!r}, {b_m!r} m: expected positive numbers")
    c = 0.5 * (e[1:] + e[:-1])
    h = 0.5 * float(ys[1] - ys[0])
    p = np.interp(c, ys, ps, left=0.0, right=0.0)
    p[(c < ys[0] - h) | (c > ys[-1] + h)] = 0.0
    return PlasticLoad(p, float(traction), float(0.5 * (ys[0] + ys[-1])), float(0.5 * (ys[-1] - ys[0]) + h),
                       params.layer_depth_factor * min(a_m, b_m))


@dataclass(frozen=True)
class _Stacked:
    """The loads of a step as arrays (one row per load): what every evaluation of the rates reads."""

    pressure_pa: np.ndarray      # (loads, cells)
    limit: np.ndarray            # (loads, 1): the shakedown limit p0 / k of each load's traction
    weight: np.ndarray           # (loads, 1)
    flux_shape_m: np.ndarray     # (loads, faces): the layer depth x the flux's direction s(y) at each face


def _stack(edges: np.ndarray, loads: Sequence[PlasticLoad], weights: np.ndarray, params: PlasticityParams) -> _Stacked:
    faces = edges[1:-1]
    yc = np.array([ld.y_centre_m for ld in loads])[:, None]
    hw = np.array([ld.half_width_m for ld in loads])[:, None]
    depth = np.array([ld.depth_m for ld in loads])[:, None]
    lim = shakedown_limit(np.array([ld.traction for ld in loads]), params.subsurface_limit)[:, None]
    return _Stacked(np.vstack([ld.pressure_pa for ld in loads]), lim, np.asarray(weights, dtype=float)[:, None],
                    depth * np.clip((faces[None, :] - yc) / hw, -1.0, 1.0))


def _rates(edges: np.ndarray, gamma: np.ndarray, st: _Stacked,
           params: PlasticityParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(d_gamma per cycle per cell, flux per cycle per interior face (m^2), and how fast each cell's
    d_gamma falls with its own strain, |d(d_gamma)/d_gamma| per cycle) of the weighted loads."""
    k = params.shear_yield_at(gamma)
    dk = params.shear_yield_pa * (params.hardening_ratio - 1.0) / params.hardening_strain * np.exp(
        -gamma / params.hardening_strain)
    m = params.ratchet_exponent
    excess = st.pressure_pa / (k[None, :] * st.limit) - 1.0
    pos = np.clip(excess, 0.0, None)
    r = params.ratchet_rate * pos ** m                                   # (loads, cells), 0 at or below the limit
    dg = (st.weight * r).sum(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        d_r = np.where(excess > 0, params.ratchet_rate * m * pos ** (m - 1.0), 0.0)
    slope = (st.weight * d_r * st.pressure_pa / st.limit).sum(axis=0) / k ** 2 * dk
    q = np.zeros(edges.size)
    q[1:-1] = (st.weight * 0.5 * (r[:, 1:] + r[:, :-1]) * st.flux_shape_m).sum(axis=0)
    return dg, q, slope


def plastic_step(edges_m: np.ndarray, gamma: np.ndarray, loads: Sequence[PlasticLoad], cycles: Sequence[float],
                 params: PlasticityParams) -> tuple[np.ndarray, np.ndarray]:
    """The surface change (m, per cell, up positive) and the new accumulated strain after ``cycles[i]``
    passes of ``loads[i]`` (the mix interleaved: each sub-step takes its share of every load).

    Sub-steps (midpoint rule) keep the rise of the shear yield below MAX_HARDENING_PER_SUBSTEP; the flux is zero at
    the grid's ends, so sum(dz * cell width) is zero to round-off.

    Raises:
        UsageError: loads and counts of different lengths, a negative count, a strain of the wrong shape.
    """
    e = np.asarray(edges_m, dtype=float)
    g = np.array(gamma, dtype=float)
    if g.shape != (e.size - 1,):
        raise UsageError(f"{g.size} cell strains for {e.size} edges: expected one fewer strain than edges")
    n = np.asarray(cycles, dtype=float)
    if len(loads) != n.size:
        raise UsageError(f"{len(loads)} loads and {n.size} cycle counts: expected one count per load")
    if np.any(~np.isfinite(n)) or np.any(n < 0):
        raise UsageError("cycle counts must be finite and not negative")
    dz = np.zeros(g.size)
    total = float(n.sum())
    if total <= 0 or not loads:
        return dz, g
    st = _stack(e, loads, n / total, params)
    dy = np.diff(e)
    done = 0.0
    k_rel = params.hardening_strain / max(params.hardening_ratio - 1.0, 1e-12)
    for _ in range(_MAX_SUBSTEPS):
        dg, q, slope = _rates(e, g, st, params)
        on = dg > 0
        if not on.any():
            break
        # dk / k <= dk / k0 = (r - 1) / gamma_s exp(-gamma / gamma_s) d_gamma <= the limit, in every cell;
        # and a fraction of the time the ratchet rate takes to decay (near shakedown the rate dies out
        # exponentially: a long explicit step there would stop short of or beyond the shaken-down strain)
        allowed = MAX_HARDENING_PER_SUBSTEP * k_rel * np.exp(g[on] / params.hardening_strain) / dg[on]
        dn = min(total - done, float(allowed.min()))
        if slope.max() > 0:
            dn = min(dn, RATE_DECAY_FRACTION / float(slope.max()))
        if done + dn >= total * (1 - 1e-12) or _ == _MAX_SUBSTEPS - 1:
            dn = total - done
        # the midpoint rule: the rates at half the sub-step (hardening slows them within it)
        dg, q, _slope = _rates(e, g + 0.5 * dn * dg, st, params)
        g += dg * dn
        dz -= np.diff(q) * dn / dy
        done += dn
        if done >= total * (1 - 1e-12):
            break
    return dz, g


def shape_change_area_m2(edges_m: np.ndarray, dz_m: np.ndarray) -> float:
    """Area of a volume-kept surface change: half the integral of |dz| (= the depressed area), m^2."""
    return 0.5 * float(np.sum(np.abs(np.asarray(dz_m, dtype=float)) * np.diff(np.asarray(edges_m, dtype=float))))


def rcf_ratchet_index(gamma: np.ndarray, params: PlasticityParams) -> float:
    """The largest accumulated ratchet strain over the critical strain: 1 = ductility exhausted, a crack."""
    g = np.asarray(gamma, dtype=float)
    return float(g.max() / params.critical_strain) if g.size else 0.0
