"""The forecast's rail profile damage: the crossing's sections evolved over the forecast's MGT steps.

The wheel loads along the crossing come from the VTI (one passage per distinct vehicle and speed
of the mix, on the new turnout with its own dip, the 250 Hz low-passed wheel force of the
crossing rail's wheels read at each section); the forecast's own per-step growth of the mix's
mean 250 Hz peak scales them step by step (settlement raises the dynamic loads). The sections
evolve with :class:`turnout_twin.wear.evolution.CrossingEvolution`; the block is the
``profile_damage`` of docs/interfaces.md (one value per ``mgt`` entry). docs/physics.md#profile-evolution.

Two ways to run it:

- after the forecast (:func:`profile_damage_block`, ``forecast --profile-damage``): the loop's
  crossing change is the empirical law of [Civil-Comp 2024]; the block reports both vertical
  changes and their ratio as a check;
- inside the loop (:class:`ProfileCoupling`, ``forecast --crossing-model profile``): each sample's
  sections advance with the loop's steps, and the nose's running-band height loss is the loop's
  crossing change, so the evolved profile moves the VTI's wheel trajectory and dip (the dip map
  of forecast/state.py) and the dynamic loads that settle the ballast. The empirical law then
  runs alongside as the check only. The load cases stay those of the new crossing, scaled by the
  loop's 250 Hz peak (the wheel's path over the changed profile is not re-solved per section).
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from turnout_twin.inputs import UsageError

if TYPE_CHECKING:
    from turnout_twin.config import Traffic, Turnout

    from .loop import ForecastResult

__all__ = ["crossing_load_cases", "profile_damage_block", "check_profile_damage_inputs", "ProfileCoupling",
           "CROSSING_MODELS"]

#: the loop's crossing change: the empirical law of [Civil-Comp 2024], or the evolved nose's height loss
CROSSING_MODELS = ("empirical", "profile")

_CROSSING_WHEELS = (1, 3)   # the 6ft wheels of both axles (loop.DIP_SIDE): the crossing rail's


def crossing_load_cases(turnout: Turnout, traffic: Traffic, xs_m: tuple[float, ...], settings: Any) -> list[Any]:
    """Load cases over the crossing: per vehicle and speed of the mix, per axle and lateral position.

    Raises:
        UsageError: a turnout without a crossing.
    """
    from turnout_twin.lateral.passage import wheel_set
    from turnout_twin.vti import BogieModel, Dip, crossing_panel_x_range, simulate_passage
    from turnout_twin.wear.evolution import LoadCase

    from .loop import DT_FORECAST_S, passage_mix
    c = turnout.crossing
    if c is None:
        raise UsageError(f"turnout {turnout.name} has no crossing: no crossing profiles to evolve")
    mix = passage_mix(traffic, turnout, dip_groups=1)
    wheels = wheel_set(settings.wheels)
    xr = crossing_panel_x_range(turnout)
    x_abs = c.nose_x_m + np.asarray(xs_m, dtype=float)
    cases = []
    bogies: dict[str, Any] = {}
    for m in mix:
        if m.vehicle not in bogies:
            bogies[m.vehicle] = BogieModel.from_vehicle(traffic.vehicles[m.vehicle])
        res = simulate_passage(turnout, bogies[m.vehicle], m.speed_kmh, dip=Dip(m.dip_depth_m, m.dip_length_m),
                               dt=DT_FORECAST_S, x_range=xr, dip_side="6ft")
        for w in _CROSSING_WHEELS:
            order = np.argsort(res.wheel_x_m[:, w])
            q = np.interp(x_abs, res.wheel_x_m[order, w], res.contact_force_lp250_n[order, w])
            for label, prof in wheels:
                for lat, lw in zip(settings.lateral_mm, settings.lateral_weights, strict=True):
                    cases.append(LoadCase(m.weight / len(_CROSSING_WHEELS) / len(wheels) * lw, prof, float(lat), q,
                                          m.speed_kmh / 3.6, f"{m.vehicle}@{m.speed_kmh:g}/axle{w // 2 + 1}/{label}/"
                                                             f"{lat:+g}mm"))
    total = sum(cs.weight for cs in cases)
    return [LoadCase(cs.weight / total, cs.wheel, cs.lateral_mm, cs.load_n, cs.speed_mps, cs.label) for cs in cases]


def check_profile_damage_inputs(turnout: Turnout, settings_name: str = "default") -> None:
    """Before a forecast runs: the turnout has the switch geometry the sections are shaped from and the
    profile-damage config loads (so a bad input fails at once, not after the forecast).

    Raises:
        UsageError: a turnout without a crossing.
        ConfigError: no ``switch`` block in the turnout, a bad profile-damage or material config.
    """
    from turnout_twin.lateral.params import load_switch_layout
    from turnout_twin.wear.evolution import load_evolution_settings
    from turnout_twin.wear.materials import load_material
    if turnout.crossing is None:
        raise UsageError(f"turnout {turnout.name} has no crossing: no crossing profiles to evolve")
    load_switch_layout(turnout.name)
    st = load_evolution_settings(settings_name)
    for m in st.materials.values():
        load_material(m)


def _evolution(turnout: Turnout, traffic: Traffic, settings_name: str):
    from turnout_twin.lateral.params import load_switch_layout
    from turnout_twin.lateral.passage import wheel_set
    from turnout_twin.wear.evolution import CrossingEvolution, crossing_sections, load_evolution_settings
    st = load_evolution_settings(settings_name)
    _t, lay = load_switch_layout(turnout.name)
    xs = st.sections_m
    sections = crossing_sections(xs, lay.crossing_ratio, wheel_set("S1002")[0][1])
    cases = crossing_load_cases(turnout, traffic, xs, st)
    return lambda: CrossingEvolution(sections, xs, cases, st), len(cases)


def nose_height_loss_mm(record: list[dict[str, Any]]) -> float:
    """The largest running-band height loss of the nose's sections in one :meth:`CrossingEvolution.record`."""
    return max((r["height_loss_mm"] for r in record if r["rail"] == "crossing_nose"), default=0.0)


class ProfileCoupling:
    """The crossing's sections evolved step by step inside the forecast loop (one per sample).

    ``advance(d_axles, q_n)`` moves them by ``d_axles`` axle passes at the loads of the new crossing
    scaled by ``q_n / q_first`` (the loop's mean 250 Hz peak at the step's start over the first one
    any coupling of the same factory saw: a crossing renewed in a plan's later segment carries the
    track's grown dynamic load from the start); ``change_m`` is then the loop's crossing change (the
    nose's height loss, lowering positive). Build with :meth:`factory`: the VTI passages behind the
    load cases run once per factory.
    """

    def __init__(self, make_evolution: Any, n_cases: int, settings_name: str, reference: dict[str, float]) -> None:
        self.evolution = make_evolution()
        self.n_cases, self.settings_name = n_cases, settings_name
        self.records = [self.evolution.record()]
        self.reference = reference      # shared by the factory's couplings: {"q_first": N}
        # the empirical law's crossing change on the same loads since these sections were new (the check)
        self.empirical_m = 0.0
        self.rate_m_per_axle = 0.0      # the last step's growth of the height loss, for the loop's step cap
        self.wall_s = 0.0               # time spent evolving the sections (the rest is the loop's VTI)

    @classmethod
    def factory(cls, turnout: Turnout, traffic: Traffic, settings_name: str = "default") -> Any:
        """A callable that makes a fresh coupling (new profiles) sharing the sections and load cases.

        Raises:
            UsageError: a turnout without a crossing.
            ConfigError: a bad profile-damage, material or lateral config.
        """
        check_profile_damage_inputs(turnout, settings_name)
        make, n = _evolution(turnout, traffic, settings_name)
        reference: dict[str, float] = {}
        return lambda: cls(make, n, settings_name, reference)

    @property
    def change_m(self) -> float:
        return nose_height_loss_mm(self.records[-1]) * 1e-3

    def advance(self, d_axles: float, q_n: float) -> None:
        import time
        t0 = time.perf_counter()
        q_first = self.reference.setdefault("q_first", float(q_n))
        before = self.change_m
        scale = float(q_n / q_first) if q_first > 0 else 1.0
        self.evolution.advance(float(d_axles), load_scale=scale)
        self.records.append(self.evolution.record())
        self.rate_m_per_axle = max(0.0, self.change_m - before) / d_axles if d_axles > 0 else 0.0
        self.wall_s += time.perf_counter() - t0

    def block(self, *, first: int = 0) -> dict[str, Any]:
        """The ``profile_damage`` block of a forecast whose loop ran on this coupling (its nominal sample),
        from record ``first`` (the forecast's start: a continued coupling holds earlier ones)."""
        return _block(self.records[first:], self.evolution, self.n_cases, self.settings_name,
                      self.empirical_m * 1e3, self.wall_s, fed_back=True)


def _block(records: list[list[dict[str, Any]]], ev: Any, n_cases: int, settings_name: str, empirical_mm: float,
           wall_s: float, fed_back: bool) -> dict[str, Any]:
    keys = ("wear_area_mm2", "shape_change_area_mm2", "height_loss_mm", "side_wear_mm", "fi_surf_max", "rcf_index")
    out_sections = []
    for j, first in enumerate(records[0]):
        entry: dict[str, Any] = {"rail": first["rail"], "x_m": round(float(first["x_m"]), 4)}
        for k in keys:
            entry[k] = [round(float(r[j][k]), 5) for r in records]
        entry["x_from"] = "intersection point"
        out_sections.append(entry)
    final = records[-1]
    change = np.array([r["shape_change_area_mm2"] + r["wear_area_mm2"] for r in final])
    best = int(np.argmax(change))
    model_mm = nose_height_loss_mm(final)
    what = ("crossing lowering of the empirical law [Civil-Comp 2024] against the largest running-band height loss "
            "of the evolved nose sections, at the forecast's last step")
    if fed_back:
        what += ("; the loop ran on the profile model, the empirical law alongside on the same loads (not fed "
                 "back)")
    return {
        "sections": out_sections,
        "max_location_m_after_intersection": round(float(final[best]["x_m"]), 4),
        "max_location_rail": final[best]["rail"],
        "vertical_change_check": {
            "empirical_mm": round(empirical_mm, 5), "profile_model_mm": round(float(model_mm), 5),
            "ratio_model_to_empirical": round(float(model_mm / empirical_mm), 4) if empirical_mm > 0 else None,
            "what": what},
        "load_cases": n_cases, "contact_tables": ev.contact_tables, "updates": ev.updates,
        "rejected_patches": ev.rejected_patches, "settings": settings_name,
        "wall_time_s": round(wall_s, 3),
        "fed_back_to_vti": fed_back,
    }


def profile_damage_block(turnout: Turnout, traffic: Traffic, res: ForecastResult, *,
                         settings_name: str = "default") -> dict[str, Any]:
    """The forecast JSON's ``profile_damage`` block for a finished forecast ``res``.

    Raises:
        UsageError: a turnout without a crossing or the lateral path's ``switch`` block.
        ConfigError: a bad profile-damage, material or lateral config.
    """
    import time
    t0 = time.perf_counter()
    make, n_cases = _evolution(turnout, traffic, settings_name)
    ev = make()
    q = np.asarray(res.peak_contact_force_n, dtype=float)
    axles = np.asarray(res.axles, dtype=float)
    records = [ev.record()]
    for i in range(1, axles.size):
        scale = float(q[i - 1] / q[0]) if q[0] > 0 else 1.0
        ev.advance(float(axles[i] - axles[i - 1]), load_scale=scale)
        records.append(ev.record())
    return _block(records, ev, n_cases, settings_name, float(res.crossing_change_m[-1] * 1e3),
                  time.perf_counter() - t0, fed_back=False)
