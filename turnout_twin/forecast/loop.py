"""The iterative damage forecast (docs/physics.md#forecast-loop; [Six 2023] and [Civil-Comp 2024]).

Per step, for the current state (bearer settlement, voids, trackbed stiffness,
crossing change):

1. VTI passages on the crossing panel (``crossing_panel_x_range``, 22 m, [Civil-Comp 2024])
   for every distinct (vehicle, speed, dip) of the traffic mix, with the
   settlement as track irregularity (``settlement_m``) and the crossing change as
   the change of the wheel trajectory on top of each wheel profile's dip
   (:mod:`turnout_twin.damage.crossing`);
2. damage rates per axle pass, weighted by each passage's share of the axle
   passes: settlement per bearer end (Hettler from the bearer's max force, or Sato
   from its max ballast pressure; the bogie's max is taken for both of its axles)
   and the crossing load factor g(N, Q) of [Civil-Comp 2024, eq. 3] per axle (the 250 Hz
   peak of that axle's wheel on the crossing rail);
3. the step dN (axle passes): the largest that keeps the largest settlement
   increment <= 0.1 mm [Civil-Comp 2024], the crossing increment <= its cap, the step
   <= ``max_step_mgt``, and lands on the horizon and the ``checkpoints_mgt``;
4. explicit update (rates from the start of the step, as [Civil-Comp 2024]), N += dN.

Only the bearers the wheels roll over (the panel less the run-in margins) get
settlement and are reported; the feedback extends their settlement to the panel
ends (constant), so the rail ends do not see an artificial step.

Bands: ``samples`` runs; sample 0 is the nominal one, the others draw the trackbed
stiffness per bearer end (lognormal with the state's std, or the config's CV) and
the damage parameters (lognormal with the config's CVs) from
``numpy.random.default_rng(seed)``. Each sample has its own adaptive steps; the
median / 5 % / 95 % are taken across samples on the nominal run's MGT grid.
With ``samples=1`` the bands equal the line (the Forecast message's "no bands").

Speed: ``dt=2e-4`` s (validated in tests/test_forecast.py against the time-step
rule: 250 Hz peak Q and bearer forces within 0.5 %), one TrackModel per sample,
one BogieModel per vehicle, the mean speed of each train (``speed_points=3`` adds
+-sqrt(3) std at weights 1/6, Gauss-Hermite), ``dip_groups`` can merge the dip
spread into fewer equal-weight groups.
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from turnout_twin.config import ConfigError
from turnout_twin.damage import DamageParams, damage_params, dip_map, settlement_rate
from turnout_twin.damage.crossing import axles_for_increment, load_factor, reference_change
from turnout_twin.vti import BogieModel, Dip, TrackModel, crossing_panel_x_range, simulate_passage
from turnout_twin.vti.parallel import MAX_THREADS, default_threads

from .progress import ForecastProgress
from .state import ForecastState, initial_state

if TYPE_CHECKING:
    from turnout_twin.config import Traffic, Turnout

__all__ = ["forecast", "ForecastCancelled", "ForecastResult", "StepLoads", "passage_mix", "DAYS_PER_YEAR"]

DAYS_PER_YEAR = 365.25        # calendar days per year (traffic: days_per_year operating days in it)
MARGIN_M = 3.0                # run-in margin of simulate_passage (wheels never reach the first/last 3 m)
DT_FORECAST_S = 2e-4          # vti/README.md: 250 Hz peak within 0.05 % (ER20); checked in tests
# rail elements per bay of the panel the passages run on: against 4, the 250 Hz peak and the loaded
# bearers' forces move by at most 0.16 % in the tests' cases (test_forecast_mesh_is_accurate), and a
# passage costs 1.5-2x less; the structural loads keep the finer panel (moments along the rail)
ELEMENTS_PER_BAY = 2
DIP_SIDE = "6ft"              # the crossing rail of the bundled turnouts (vti/README.md caveat)
_DIP_SIDE_WHEELS = {"6ft": (1, 3), "cess": (0, 2), "both": (0, 1, 2, 3)}
_GH3 = ((-np.sqrt(3.0), 1 / 6), (0.0, 2 / 3), (np.sqrt(3.0), 1 / 6))   # Gauss-Hermite, 3 points
_DIP_MAPS: dict = {}


class ForecastCancelled(RuntimeError):
    """The caller's ``cancel`` event was set: the forecast ended early and has no result."""


@dataclass(frozen=True)
class MixPassage:
    """One distinct passage of the mix and its share of the axle passes."""

    vehicle: str
    speed_kmh: float
    dip_depth_m: float
    dip_length_m: float
    weight: float
    label: str = ""


def passage_mix(traffic: Traffic, turnout: Turnout, *, speed_points: int = 1, dip_groups: int | None = None
                ) -> list[MixPassage]:
    """The distinct (vehicle, speed, dip) passages of a traffic mix with their axle shares.

    A train type's vehicle gets the share of axles it contributes (4 per vehicle);
    each dip its weight (the turnout's own crossing dip if the traffic has none).

    Raises:
        ConfigError: speed_points not 1 or 3, or dip_groups < 1.
    """
    if speed_points not in (1, 3):
        raise ConfigError(f"speed_points must be 1 or 3, got {speed_points}")
    dips = [(d.depth_m, d.length_m, d.weight, d.label) for d in traffic.dips]
    if not dips:
        c = turnout.crossing
        dips = [(c.dip_depth_m, c.dip_length_m, 1.0, "turnout")] if c is not None else [(0.0, 1.0, 1.0, "none")]
    if dip_groups is not None:
        if dip_groups < 1:
            raise ConfigError(f"dip_groups must be >= 1, got {dip_groups}")
        dips = _group_dips(dips, dip_groups)
    axles: dict[tuple[str, float], float] = {}
    for t in traffic.trains:
        for vname, count in t.consist:
            pts = ((0.0, 1.0),) if speed_points == 1 or t.speed_std_kmh == 0 else _GH3
            for z, w in pts:
                v = max(1.0, t.speed_mean_kmh + z * t.speed_std_kmh)
                key = (vname, round(v, 6))
                axles[key] = axles.get(key, 0.0) + t.trains_per_day * count * 4 * w
    total = sum(axles.values())
    return [MixPassage(vname, v, dd, dl, a / total * w, lab)
            for (vname, v), a in sorted(axles.items()) for dd, dl, w, lab in dips]


def _group_dips(dips: list, k: int) -> list:
    order = sorted(dips, key=lambda d: d[0])
    w = np.array([d[2] for d in order])
    cum = np.cumsum(w) / w.sum()
    out = []
    lo = 0
    for g in range(1, k + 1):
        hi = int(np.searchsorted(cum, g / k - 1e-9)) + 1
        hi = max(hi, lo + 1) if lo < len(order) else hi
        grp = order[lo:hi]
        lo = hi
        if not grp:
            continue
        ww = np.array([d[2] for d in grp])
        out.append((float(np.average([d[0] for d in grp], weights=ww)), float(np.average([d[1] for d in grp], weights=ww)),
                    float(ww.sum()), "+".join(d[3] for d in grp)))
    return out


@dataclass
class StepLoads:
    """The loads of one step (nominal sample): what the recalibration re-weights."""

    mgt: float
    n_axles: float            # crossing N at the start of the step
    d_axles: float            # axle passes of the step
    weights: np.ndarray       # (K,) axle shares of the passages
    force_n: np.ndarray       # (K, B, 2) bearer max force of the reported bearers
    pressure_pa: np.ndarray   # (K, B, 2)
    q_axle_n: np.ndarray      # (K, 2) 250 Hz peak per axle on the crossing rail


@dataclass
class ForecastResult:
    """A forecast: S recorded states (S - 1 steps) for B reported bearers."""

    turnout_id: str
    traffic_id: str
    settlement_model: str
    mgt: np.ndarray                      # (S,)
    days: np.ndarray                     # (S,) calendar days from the start
    axles: np.ndarray                    # (S,) axle passes from the start
    bearer_ids: tuple[str, ...]
    bearer_x_m: np.ndarray               # (B,)
    settlement_m: np.ndarray             # (S, B) median of the mean of both ends
    settlement_p05_m: np.ndarray
    settlement_p95_m: np.ndarray
    settlement_side_m: np.ndarray        # (S, B, 2) median per side [cess, 6ft]
    crossing_change_m: np.ndarray        # (S,) median
    crossing_change_p05_m: np.ndarray
    crossing_change_p95_m: np.ndarray
    crossing_dip_depth_increase_m: np.ndarray   # (S,) nominal run
    peak_contact_force_n: np.ndarray     # (S,) nominal run: axle-share-weighted mean of the passages' 250 Hz peaks
    peak_contact_force_max_n: np.ndarray # (S,) nominal run: largest 250 Hz peak of the mix
    peak_contact_force_p05_n: np.ndarray
    peak_contact_force_p95_n: np.ndarray
    steps: int
    samples: int
    passages: int                        # VTI passages simulated (all samples)
    passages_per_step: int
    wall_time_s: float
    start_mgt: float
    final_state: ForecastState
    params: DamageParams
    loads: list[StepLoads] = field(default_factory=list)
    sample_settlement_max_m: np.ndarray | None = None   # (samples, S) max over bearers, for diagnostics
    # every Monte-Carlo sample on the nominal grid: what the time to each limit is read from
    sample_settlement_side_m: np.ndarray | None = None  # (samples, S, B, 2)
    sample_crossing_change_m: np.ndarray | None = None  # (samples, S)
    sample_peak_contact_force_max_n: np.ndarray | None = None   # (samples, S)
    sample_ballast_pressure_max_pa: np.ndarray | None = None    # (samples, S, B): max over ends and the mix
    structural: Any = None                # forecast.structural.StructuralLoads of the nominal run (S states)
    stopped: str = ""                     # why the run ended before to_mgt ("" = it reached to_mgt)
    void_gap_m: np.ndarray | None = None  # (S, B, 2) nominal run: the void gaps of the reported bearer ends
    profile_damage: dict[str, Any] | None = None   # the evolved rail profiles (forecast/profile_damage.py), when asked
    crossing_model: str = "empirical"     # what the loop's crossing change is (profile_damage.CROSSING_MODELS)

    def to_message_fields(self, *, stiffness_source: str = "config", plan_follows: bool = False) -> dict[str, Any]:
        """The fields of ``turnout_twin_msgs/Forecast`` (SI; bearer-major ``b * steps + s``), header excluded.
        ``plan_follows``: a Plan made from this forecast will follow on ``plan`` (the forecast node)."""
        s_count = self.mgt.size
        flat = lambda a: np.asarray(a, np.float32).T.reshape(-1)  # noqa: E731  (S, B) -> bearer-major
        return {
            "turnout_id": self.turnout_id, "traffic_id": self.traffic_id, "settlement_model": self.settlement_model,
            "stiffness_source": stiffness_source, "start_mgt": float(self.start_mgt), "steps": int(s_count),
            "plan_follows": bool(plan_follows),
            "mgt": self.mgt.astype(float), "days": self.days.astype(float),
            "peak_contact_force_n": self.peak_contact_force_n.astype(float),
            "crossing_change_m": self.crossing_change_m.astype(float),
            "crossing_change_p05_m": self.crossing_change_p05_m.astype(float),
            "crossing_change_p95_m": self.crossing_change_p95_m.astype(float),
            "bearer_ids": list(self.bearer_ids), "bearer_x_m": self.bearer_x_m.astype(float),
            "settlement_m": flat(self.settlement_m), "settlement_p05_m": flat(self.settlement_p05_m),
            "settlement_p95_m": flat(self.settlement_p95_m),
            "samples": int(self.samples), "wall_time_s": float(self.wall_time_s),
            **self._structural_fields(flat),
        }

    def _structural_fields(self, flat) -> dict[str, Any]:
        st = self.structural
        if st is None:   # the fields exist, empty (Forecast.msg: "empty when not computed")
            return {"max_rail_moment_nm": np.zeros(0), "crossing_moment_nm": np.zeros(0),
                    "bearer_moment_nm": np.zeros(0, np.float32), "ballast_pressure_pa": np.zeros(0, np.float32)}
        return {"max_rail_moment_nm": st.rail_moment_nm.max(axis=(1, 2)).astype(float),
                "crossing_moment_nm": st.crossing_moment_nm.astype(float),
                "bearer_moment_nm": flat(st.bearer_moment_rail_seat_nm), "ballast_pressure_pa": flat(st.ballast_pressure_pa)}

    def to_json_dict(self) -> dict[str, Any]:
        """docs/interfaces.md#forecast keys plus bands and extras (mm, kN)."""
        mm, kn = 1e3, 1e-3
        bearers = []
        for j, bid in enumerate(self.bearer_ids):
            bearers.append({
                "id": bid, "x_m": float(self.bearer_x_m[j]),
                "settlement_mm": (self.settlement_m[:, j] * mm).round(5).tolist(),
                "settlement_p05_mm": (self.settlement_p05_m[:, j] * mm).round(5).tolist(),
                "settlement_p95_mm": (self.settlement_p95_m[:, j] * mm).round(5).tolist(),
                "settlement_cess_mm": (self.settlement_side_m[:, j, 0] * mm).round(5).tolist(),
                "settlement_6ft_mm": (self.settlement_side_m[:, j, 1] * mm).round(5).tolist(),
            })
        return {
            "turnout": self.turnout_id, "traffic": self.traffic_id, "settlement_model": self.settlement_model,
            "start_mgt": self.start_mgt, "crossing_model": self.crossing_model,
            "mgt": self.mgt.round(6).tolist(), "days": self.days.round(3).tolist(),
            "bearers": bearers,
            "crossing_geometry_change_mm": (self.crossing_change_m * mm).round(5).tolist(),
            "crossing_geometry_change_p05_mm": (self.crossing_change_p05_m * mm).round(5).tolist(),
            "crossing_geometry_change_p95_mm": (self.crossing_change_p95_m * mm).round(5).tolist(),
            "crossing_dip_depth_increase_mm": (self.crossing_dip_depth_increase_m * mm).round(5).tolist(),
            "peak_contact_force_kn": (self.peak_contact_force_n * kn).round(4).tolist(),
            "peak_contact_force_max_kn": (self.peak_contact_force_max_n * kn).round(4).tolist(),
            "peak_contact_force_p05_kn": (self.peak_contact_force_p05_n * kn).round(4).tolist(),
            "peak_contact_force_p95_kn": (self.peak_contact_force_p95_n * kn).round(4).tolist(),
            "max_settlement_mm": float(self.settlement_m[-1].max() * mm),
            "steps": int(self.steps), "samples": int(self.samples), "passages": int(self.passages),
            "passages_per_step": int(self.passages_per_step), "wall_time_s": float(self.wall_time_s),
            "parameters_source": self.params.source,
            **self._structural_json(),
            **({"max_void_gap_mm": (self.void_gap_m.max(axis=(1, 2)) * 1e3).round(5).tolist()}
               if self.void_gap_m is not None and self.void_gap_m.size else {}),
            **({"stopped": self.stopped} if self.stopped else {}),
            **({"profile_damage": self.profile_damage} if self.profile_damage is not None else {}),
        }

    def _structural_json(self) -> dict[str, Any]:
        st = self.structural
        if st is None:
            return {}
        kn = 1e-3
        return {"structural": {
            "bearer_ids": list(self.bearer_ids),
            "rail_moment_knm": (st.rail_moment_nm.max(axis=2) * kn).round(3).tolist(),
            "crossing_moment_knm": (st.crossing_moment_nm * kn).round(3).tolist(),
            "bearer_moment_rail_seat_knm": (st.bearer_moment_rail_seat_nm * kn).round(3).tolist(),
            "bearer_moment_centre_knm": (st.bearer_moment_centre_nm * kn).round(3).tolist(),
            "ballast_pressure_kpa": (st.ballast_pressure_pa * kn).round(2).tolist(),
            "max_rail_moment_knm": float(st.rail_moment_nm.max() * kn),
            "max_bearer_moment_knm": float(st.bearer_moment_rail_seat_nm.max() * kn),
            "max_ballast_pressure_kpa": float(st.ballast_pressure_pa.max() * kn),
            "method": "rail: static FE of the panel under the bogies + the peak Q at the crossing; bearer: rigid, "
                      "uniform pressure per half; pressure: VTI (forecast/structural.py)"}}


@dataclass
class _Run:
    mgt: list
    axles: list
    settlement: list          # (B, 2) per record
    crossing: list
    dip_inc: list
    q_mean: list
    q_max: list
    loads: list
    state: ForecastState
    passages: int = 0
    pressure_max: list = field(default_factory=list)   # (B,) per record
    gaps: list = field(default_factory=list)           # (B, 2) void gaps the passages saw, per record
    structural: list = field(default_factory=list)     # tuples of PanelStructure.evaluate per record
    stopped: str = ""
    bearer_ids: tuple = ()
    bearer_x: np.ndarray = field(default_factory=lambda: np.zeros(0))
    coupling: Any = None          # forecast.profile_damage.ProfileCoupling of a coupled run
    first_record: int = 0         # the coupling's record at this run's start


def _lognormal(rng: np.random.Generator, cv: float, size=None) -> np.ndarray:
    s = np.sqrt(np.log1p(cv * cv))
    return np.exp(s * rng.standard_normal(size))


def _sample_params(p: DamageParams, rng: np.random.Generator) -> DamageParams:
    u = p.uncertainty
    return p.replace(
        hettler={"r_m": p.hettler.r_m * float(_lognormal(rng, u.hettler_r_cv)),
                 "alpha": p.hettler.alpha * float(_lognormal(rng, u.hettler_alpha_cv))},
        sato={"beta_m_per_pa": p.sato.beta_m_per_pa * float(_lognormal(rng, u.sato_beta_cv)),
              "threshold_pa": p.sato.threshold_pa * float(_lognormal(rng, u.sato_threshold_cv))},
        crossing={"c": p.crossing.c * float(_lognormal(rng, u.crossing_c_cv))})


class _Context:
    """What does not change within a forecast: configs, mix, bogies, panel, dip map."""

    def __init__(self, turnout, traffic, params, x_range, dt, speed_points, dip_groups, state):
        self.turnout, self.traffic, self.params = turnout, traffic, params
        self.x_range = crossing_panel_x_range(turnout) if x_range is None else x_range
        self.dt = dt
        self.mix = passage_mix(traffic, turnout, speed_points=speed_points, dip_groups=dip_groups)
        self.weights = np.array([m.weight for m in self.mix])
        gross_t = traffic.gross_tonnes_per_day
        self.axles_per_mgt = traffic.axles_per_day / (gross_t / 1e6)
        self.calendar_days_per_mgt = DAYS_PER_YEAR / traffic.mgt_per_year
        self.bogies: dict[str, BogieModel] = {}
        self.cancel: Any = None
        if state.crossing_basis_measured:
            self.dmap = dip_map(params.basis, measured=(state.crossing_section_rails, state.crossing_section_position_m,
                                                        state.crossing_basis))
        else:
            # the parametric map depends on the basis parameters only: built once per process (a plan
            # runs the forecast in dozens of segments; 0.3 s each)
            key = dataclasses.astuple(params.basis)
            if key not in _DIP_MAPS:
                _DIP_MAPS[key] = dip_map(params.basis, measured=None)
            self.dmap = _DIP_MAPS[key]
        c = turnout.crossing
        self.traj_shift = (float(c.transition_x_m) - self.dmap.transition_from_tip_m) if c is not None else None
        self.q_wheels = list(_DIP_SIDE_WHEELS[DIP_SIDE])
        self.evolve_crossing, self.structural, self.stop, self.rate_factor = True, False, None, None
        self.evolve_voids = False
        self.elements_per_bay = ELEMENTS_PER_BAY
        self.pool = None   # threads for the passages of the mix (forecast(): one sample at a time)
        self.crossing_profiles: Any = None   # ProfileCoupling factory: the loop's crossing change is the profile's

    def bogie(self, name: str, half_gauge: float) -> BogieModel:
        if name not in self.bogies:
            self.bogies[name] = BogieModel.from_vehicle(self.traffic.vehicles[name], half_gauge_m=half_gauge)
        return self.bogies[name]


def _panel(ctx: _Context, stiffness: np.ndarray, voids: np.ndarray):
    t = ctx.turnout.with_trackbed(stiffness_n_per_m=stiffness, void_gap_m=voids)
    tm = TrackModel.from_turnout(t, x_range=ctx.x_range, elements_per_bay=ctx.elements_per_bay)
    idx = np.array([ctx.turnout.bearer_index(b) for b in tm.bearer_ids])
    x = tm.bearer_x
    loaded = (x >= x[0] + MARGIN_M - 1e-9) & (x <= x[-1] - MARGIN_M + 1e-9)
    return t, tm, idx, loaded


def _evaluate(ctx, t, tm, idx, loaded, state, params, model):
    """One pass over the mix at the current state -> rates and loads."""
    s_panel = state.settlement_m[idx].copy()
    li = np.flatnonzero(loaded)
    s_panel[: li[0]] = s_panel[li[0]]
    s_panel[li[-1] + 1:] = s_panel[li[-1]]
    track = tm
    gap = tm.gap
    if ctx.evolve_voids and np.any(s_panel > 0):
        # the rail rests on the settled ballast (it bridges short hollows: voids) - forecast/voids.py
        from .voids import rest_geometry
        s_panel, gap = rest_geometry(tm, s_panel)
        track = tm.with_gap(gap)
    traj = None
    if state.crossing_change_m > 0 and ctx.traj_shift is not None:
        x_tip, dz = ctx.dmap.trajectory_change(state.crossing_change_m)
        traj = (x_tip + ctx.traj_shift, dz)
    k = len(ctx.mix)
    force = np.zeros((k, li.size, 2))
    press = np.zeros((k, li.size, 2))
    q_axle = np.zeros((k, 2))
    q_peak = np.zeros(k)
    def passage(m: MixPassage):
        v = m.speed_kmh / 3.6
        dt = ctx.dt if ctx.dt is None else min(ctx.dt, m.dip_length_m / (40 * v)) if m.dip_depth_m > 0 else ctx.dt
        return simulate_passage(t, ctx.bogie(m.vehicle, tm.half_gauge), m.speed_kmh,
                                dip=Dip(m.dip_depth_m, m.dip_length_m), wheel_trajectory=traj,
                                settlement_m=s_panel, track=track, dt=dt, dip_side=DIP_SIDE)

    # the passages of the mix are independent: side by side when the samples are not (ctx.pool)
    results = list(ctx.pool.map(passage, ctx.mix)) if ctx.pool is not None else [passage(m) for m in ctx.mix]
    for j, res in enumerate(results):
        force[j] = res.bearer_max_force_n[li]
        press[j] = res.bearer_max_pressure_pa[li]
        qw = res.contact_force_lp250_n[:, ctx.q_wheels].max(axis=0)
        q_axle[j] = qw.reshape(2, -1).max(axis=1) if qw.size == 4 else qw
        q_peak[j] = res.peak_contact_force_lp250_n
    w = ctx.weights
    rates = np.stack([settlement_rate(model, force[j], press[j], params) for j in range(k)])
    rate = np.einsum("k,kbs->bs", w, rates)
    g = float(np.einsum("k,ka->", w, load_factor(state.crossing_axles, q_axle, params.crossing)) / 2.0)
    return rate, g, float(w @ q_peak), float(q_peak.max()), (force, press, q_axle), k, gap[li]


def _run(ctx: _Context, state: ForecastState, params: DamageParams, stiffness: np.ndarray, to_mgt: float,
         checkpoints: list[float], progress: ForecastProgress, sample: int) -> _Run:
    model = params.settlement_model
    t, tm, idx, loaded = _panel(ctx, stiffness, state.void_gap_m)
    rep = idx[loaded]
    ps = None
    if ctx.structural and sample == 0:
        from .structural import PanelStructure
        for m in ctx.mix:
            ctx.bogie(m.vehicle, tm.half_gauge)
        c = ctx.turnout.crossing
        ps = PanelStructure(TrackModel.from_turnout(t, x_range=ctx.x_range),
                            {m.vehicle: ctx.bogies[m.vehicle] for m in ctx.mix}, loaded,
                            None if c is None else float(c.transition_x_m), dip_side=1 if DIP_SIDE == "6ft" else 0)
        wheel_static = max(ctx.bogies[m.vehicle].nominal_wheel_load_n for m in ctx.mix)
    st = state.copy()
    coupling = None
    if ctx.crossing_profiles is not None:
        # the state's own sections when it comes from a coupled forecast (a plan's segments), else new ones
        coupling = st.crossing_profiles if st.crossing_profiles is not None else ctx.crossing_profiles()
    st.crossing_profiles = coupling
    first_record = len(coupling.records) - 1 if coupling is not None else 0
    run = _Run([st.mgt], [st.axles], [st.settlement_m[rep].copy()], [st.crossing_change_m],
               [ctx.dmap.apply(st.crossing_change_m)[0]], [], [], [], st)
    caps = params.steps
    marks = sorted(c for c in checkpoints if state.mgt < c < to_mgt) + [to_mgt]
    step = 0
    while True:
        rate, g, qm, qx, loads, k, gaps = _evaluate(ctx, t, tm, idx, loaded, st, params, model)
        run.passages += k
        run.q_mean.append(qm)
        run.q_max.append(qx)
        run.pressure_max.append(loads[1].max(axis=(0, 2)))
        run.gaps.append(gaps)
        if ps is not None:
            run.structural.append(ps.evaluate(qx, wheel_static, loads[0].max(axis=0), loads[1].max(axis=0)))
        if st.mgt >= to_mgt - 1e-12:
            break
        if ctx.cancel is not None and ctx.cancel.is_set():
            raise ForecastCancelled("forecast cancelled")
        if ctx.stop is not None and step > 0:
            why = ctx.stop(st, qx, run)
            if why:
                run.stopped = str(why)
                break
        factor, max_dn = (None, None) if ctx.rate_factor is None else ctx.rate_factor(st)
        if factor is not None:
            rate = rate * np.asarray(factor, float)[rep]
        target = next(m for m in marks if m > st.mgt + 1e-12)
        dn = (target - st.mgt) * ctx.axles_per_mgt
        dn = min(dn, caps.max_step_mgt * ctx.axles_per_mgt)
        rmax = float(rate.max())
        if rmax > 0:
            dn = min(dn, caps.max_settlement_increment_m / rmax)
        if not ctx.evolve_crossing:
            g = 0.0
        dn = min(dn, axles_for_increment(st.crossing_axles, g, caps.max_crossing_increment_m, params.crossing))
        if coupling is not None and coupling.rate_m_per_axle > 0:
            # the same cap on the profile's lowering, sized from the last step's rate (the empirical
            # law's cap above sizes the first: its rate is largest on the new crossing, as the ratchet's)
            dn = min(dn, caps.max_crossing_increment_m / coupling.rate_m_per_axle)
        if max_dn is not None:
            dn = min(dn, float(max_dn))
        dn = max(dn, 1.0)
        land = abs((st.mgt + dn / ctx.axles_per_mgt) - target) * ctx.axles_per_mgt < 1e-6 * max(dn, 1.0)
        run.loads.append(StepLoads(st.mgt, st.crossing_axles, dn, ctx.weights.copy(), *loads))
        st.settlement_m[rep] += rate * dn
        d_empirical = g * float(reference_change(st.crossing_axles + dn, params.crossing)
                                - reference_change(st.crossing_axles, params.crossing))
        if coupling is None:
            st.crossing_change_m += d_empirical
        else:
            coupling.empirical_m += d_empirical
            if ctx.evolve_crossing:
                coupling.advance(dn, qm)
            st.crossing_change_m = coupling.change_m
        st.crossing_axles += dn
        st.axles += dn
        st.mgt = target if land else st.mgt + dn / ctx.axles_per_mgt
        st.days = (st.mgt - state.mgt) * ctx.calendar_days_per_mgt + state.days
        st.crossing_dip_increase_m = ctx.dmap.apply(st.crossing_change_m)[0]
        step += 1
        run.mgt.append(st.mgt)
        run.axles.append(st.axles)
        run.settlement.append(st.settlement_m[rep].copy())
        run.crossing.append(st.crossing_change_m)
        run.dip_inc.append(st.crossing_dip_increase_m)
        progress.sample_done(sample, st.mgt - state.mgt, step)
    st.crossing_basis = ctx.dmap.basis.copy()
    st.crossing_section_rails = ctx.dmap.section_rails
    st.crossing_section_position_m = ctx.dmap.section_position_m.copy()
    run.state = st
    run.coupling, run.first_record = coupling, first_record
    run.bearer_ids = tuple(tm.bearer_ids[i] for i in np.flatnonzero(loaded))
    run.bearer_x = tm.bearer_x[loaded]
    return run


def _structural(run: _Run):
    if not run.structural:
        return None
    from .structural import StructuralLoads
    cols = list(zip(*run.structural))
    return StructuralLoads(rail_moment_nm=np.stack(cols[0]), crossing_moment_nm=np.array(cols[1]),
                           bearer_moment_rail_seat_nm=np.stack(cols[2]), bearer_moment_centre_nm=np.stack(cols[3]),
                           ballast_pressure_pa=np.stack(cols[4]))


def forecast(turnout: Turnout, traffic: Traffic, to_mgt: float, *, state: ForecastState | None = None,
             params: DamageParams | None = None, samples: int = 1, seed: int = 0,
             progress: bool | None = None, x_range: tuple[float, float] | None = None,
             dt: float | None = DT_FORECAST_S, speed_points: int = 1, dip_groups: int | None = None,
             checkpoints_mgt: tuple[float, ...] = (), evolve_crossing: bool = True, structural: bool = False,
             stop: Any = None, rate_factor: Any = None, evolve_voids: bool = False,
             threads: int | None = None, cancel: Any = None,
             elements_per_bay: int = ELEMENTS_PER_BAY, crossing_profiles: Any = None) -> ForecastResult:
    """Forecast settlement and crossing change from ``state`` (default: new) to ``to_mgt``.

    Args:
        turnout, traffic: config objects (``load_turnout``, ``load_traffic``).
        to_mgt: traffic carried at the end, MGT (the state's ``mgt`` at the start).
        params: damage parameters; default :func:`damage_params` of the turnout.
        samples: Monte-Carlo runs behind the bands (1 = nominal only).
        seed: seed of ``numpy.random.default_rng`` for the samples.
        progress: progress lines on stderr (None: only if the run lasts > 2 s).
        x_range: modelled x range; default the 22 m crossing panel.
        dt: VTI time step (None: the VTI's time-step rule).
        checkpoints_mgt: MGT values the steps must land on (reporting points).
        evolve_crossing: False freezes the crossing geometry at the state's (the [Six 2023]
            long-term runs: rail profiles updated at 2 MGT, then settlement only).
        structural: also compute the structural loads of every state (nominal run:
            rail / crossing / bearer moments, ballast pressure; forecast/structural.py).
        stop: ``stop(state, q_max_n, run) -> str`` checked after every step; a non-empty
            answer ends that sample's run there (``ForecastResult.stopped``: the plan's
            limits and the models' validity range).
        evolve_voids: the rail rests on the settled ballast (forecast/voids.py): a bearer end that
            settled more than the rail can follow hangs in a void. Default False: the settlement
            is the running-surface irregularity itself and no void forms (the scheme the [Six 2023]
            trends were reproduced with; with voids the growth is self-limiting instead, README).
        rate_factor: ``rate_factor(state) -> (factor (n, 2) or None, max_step_axles or None)``:
            a multiplier of the settlement rate per bearer end (disturbed ballast after
            tamping) and a cap on the step while it changes.
        threads: samples run side by side in this many threads (default: :func:`default_threads`,
            at most MAX_THREADS), or with one sample the passages of the mix at each step; the result
            is the same whatever the number. ``stop`` and ``rate_factor`` are then called from
            the sample threads.
        elements_per_bay: rail elements per bay of the VTI panel (the structural loads use 4).
        cancel: a ``threading.Event``; once set, every sample ends after its current step and
            samples not yet started do not start (a node that stops does not wait for a pool
            of samples to drain).
        crossing_profiles: a :meth:`ProfileCoupling.factory <turnout_twin.forecast.profile_damage.
            ProfileCoupling.factory>`: every sample evolves the crossing's sections with its steps and
            its crossing change is the nose's height loss (the profile fed back to the VTI); the
            result's ``profile_damage`` block is the nominal sample's, ``crossing_model`` "profile".
            The sections start new, or continue the state's ``crossing_profiles`` (a coupled
            forecast's final state); a state whose crossing changed without them is refused.

    Raises:
        ConfigError: bad arguments (names them), bad damage config.
        ForecastCancelled: ``cancel`` was set.
    """
    t0 = time.perf_counter()
    if params is None:
        params = damage_params(turnout)
    if state is None:
        state = initial_state(turnout)
    if state.turnout_id != turnout.name or len(state.bearer_ids) != turnout.n_bearers:
        raise ConfigError(f"forecast state is for turnout {state.turnout_id!r} ({len(state.bearer_ids)} bearers), "
                          f"not {turnout.name!r} ({turnout.n_bearers})")
    if not np.isfinite(to_mgt) or to_mgt <= state.mgt:
        raise ConfigError(f"to_mgt must be greater than the state's traffic ({state.mgt:g} MGT), got {to_mgt!r}")
    if int(samples) < 1:
        raise ConfigError(f"samples must be >= 1, got {samples!r}")
    samples = int(samples)
    if turnout.crossing is None and x_range is None:
        x = np.asarray(turnout.bearer_x_m)
        x_range = (float(x[0]), float(x[-1]))
    ctx = _Context(turnout, traffic, params, x_range, dt, speed_points, dip_groups, state)
    ctx.evolve_crossing = bool(evolve_crossing)
    ctx.structural, ctx.stop, ctx.rate_factor = bool(structural), stop, rate_factor
    ctx.evolve_voids = bool(evolve_voids)
    ctx.cancel = cancel
    if crossing_profiles is not None and state.crossing_change_m > 0 and state.crossing_profiles is None:
        raise ConfigError(f"the coupled crossing profiles start from a new crossing, but the state's crossing has "
                          f"changed by {state.crossing_change_m * 1e3:.3g} mm: forecast from it with the empirical "
                          "crossing model")
    ctx.crossing_profiles = crossing_profiles
    if int(elements_per_bay) < 1:
        raise ConfigError(f"elements_per_bay must be >= 1, got {elements_per_bay!r}")
    ctx.elements_per_bay = int(elements_per_bay)
    prog = ForecastProgress(turnout.name, to_mgt - state.mgt, samples, enabled=progress)
    rng = np.random.default_rng(seed)
    draws = []
    for s in range(samples):
        k = state.trackbed_stiffness_n_per_m
        p = params
        if s > 0:
            if state.trackbed_stiffness_std_n_per_m is not None:
                cv = state.trackbed_stiffness_std_n_per_m / k
                k = k * np.exp(np.sqrt(np.log1p(cv * cv)) * rng.standard_normal(k.shape))
            else:
                k = k * _lognormal(rng, params.uncertainty.trackbed_stiffness_cv, k.shape)
            p = _sample_params(params, rng)
        draws.append((p, k))

    def one(s: int) -> _Run:
        if cancel is not None and cancel.is_set():  # queued behind the running ones: nothing to do
            raise ForecastCancelled("forecast cancelled")
        return _run(ctx, state, draws[s][0], draws[s][1], to_mgt, list(checkpoints_mgt), prog, s)

    # the samples are independent and the VTI's time loop runs without the GIL: side by side in
    # threads (no process start-up, shared caches); each sample's result does not depend on it
    from concurrent.futures import ThreadPoolExecutor
    n_threads = min(threads if threads is not None else default_threads(), MAX_THREADS)
    if n_threads > 1 and samples > 1:
        with ThreadPoolExecutor(max_workers=min(n_threads, samples), thread_name_prefix="forecast-sample") as pool:
            runs = list(pool.map(one, range(samples)))
    elif n_threads > 1 and len(ctx.mix) > 1:
        # one sample: the passages of each step side by side instead
        with ThreadPoolExecutor(max_workers=min(n_threads, len(ctx.mix)), thread_name_prefix="forecast-mix") as pool:
            ctx.pool = pool
            try:
                runs = [one(0)]
            finally:
                ctx.pool = None
    else:
        runs = [one(s) for s in range(samples)]
    nom = runs[0]
    grid = np.array(nom.mgt)

    def on_grid(r: _Run, values: list) -> np.ndarray:
        a = np.asarray(values, float)
        x = np.asarray(r.mgt, float)
        flat = a.reshape(a.shape[0], -1)
        return np.stack([np.interp(grid, x, flat[:, i]) for i in range(flat.shape[1])], axis=1).reshape(
            (grid.size,) + a.shape[1:])

    sett = np.stack([on_grid(r, r.settlement) for r in runs])          # (R, S, B, 2)
    mean_ends = sett.mean(axis=3)
    cross = np.stack([on_grid(r, r.crossing) for r in runs])           # (R, S)
    qm = np.stack([on_grid(r, r.q_mean) for r in runs])
    pct = lambda a, q: np.percentile(a, q, axis=0)  # noqa: E731
    res = ForecastResult(
        turnout_id=turnout.name, traffic_id=traffic.name, settlement_model=params.settlement_model,
        mgt=grid, days=(grid - state.mgt) * ctx.calendar_days_per_mgt + state.days,
        axles=np.array(nom.axles), bearer_ids=nom.bearer_ids, bearer_x_m=np.array(nom.bearer_x),
        settlement_m=np.median(mean_ends, axis=0), settlement_p05_m=pct(mean_ends, 5), settlement_p95_m=pct(mean_ends, 95),
        settlement_side_m=np.median(sett, axis=0),
        crossing_change_m=np.median(cross, axis=0), crossing_change_p05_m=pct(cross, 5),
        crossing_change_p95_m=pct(cross, 95), crossing_dip_depth_increase_m=np.array(nom.dip_inc),
        peak_contact_force_n=np.array(nom.q_mean), peak_contact_force_max_n=np.array(nom.q_max),
        peak_contact_force_p05_n=pct(qm, 5), peak_contact_force_p95_n=pct(qm, 95),
        steps=len(nom.mgt) - 1, samples=samples, passages=sum(r.passages for r in runs),
        passages_per_step=len(ctx.mix), wall_time_s=0.0, start_mgt=state.mgt, final_state=nom.state,
        params=params, loads=nom.loads, sample_settlement_max_m=mean_ends.max(axis=2),
        sample_settlement_side_m=sett, sample_crossing_change_m=cross,
        sample_peak_contact_force_max_n=np.stack([on_grid(r, r.q_max) for r in runs]),
        sample_ballast_pressure_max_pa=np.stack([on_grid(r, r.pressure_max) for r in runs]),
        structural=_structural(nom), stopped=nom.stopped, void_gap_m=np.array(nom.gaps))
    prog.finished(res.steps)
    res.wall_time_s = time.perf_counter() - t0
    if nom.coupling is not None:
        res.crossing_model = "profile"
        res.profile_damage = nom.coupling.block(first=nom.first_record)
    return res
