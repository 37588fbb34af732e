"""The forecast state: what the iterative scheme carries from step to step (SI units).

Saveable and restorable (``to_dict`` / ``from_dict``, JSON-able) so a forecast can
resume from the state of a previous one or from the twin's live estimates.

``ForecastInputs`` is the forecast node's state file: the newest inputs it forecasts from
(stiffness with its std and source, traffic carried, crossing change), saved atomically on
every change (turnout_twin.persist) so a restarted node starts from them, not the config.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from turnout_twin.config import SIDES, ConfigError
from turnout_twin.persist import STATE_VERSION as FILE_VERSION
from turnout_twin.persist import StateError, atomic_write_json, read_state

if TYPE_CHECKING:
    from turnout_twin.config import Turnout

__all__ = ["ForecastInputs", "ForecastState", "initial_state"]

STATE_VERSION = 1


def _arr(a: Any, shape: tuple[int, ...] | None = None, what: str = "") -> np.ndarray:
    out = np.array(a, dtype=float)
    if shape is not None and out.shape != shape:
        raise ConfigError(f"forecast state: {what}: expected shape {shape}, got {out.shape}")
    if not np.isfinite(out).all():
        raise ConfigError(f"forecast state: {what}: expected finite values")
    return out


@dataclass
class ForecastState:
    """Damage state of one turnout (arrays over all its bearers, columns [cess, 6ft]).

    - ``settlement_m`` (n, 2): ballast settlement per bearer end since the start of
      the record, down positive (fed to the VTI as track irregularity);
    - ``void_gap_m`` (n, 2): hanging-bearer gaps (VTI bilinear trackbed); not evolved
      by the damage models (the settlement enters as rail irregularity);
    - ``trackbed_stiffness_n_per_m`` (n, 2) and optional ``..._std_n_per_m``;
    - crossing: ``crossing_change_m`` (d of [Civil-Comp 2024, eq. 4], lowering positive),
      ``crossing_axles`` (N since the crossing was new: eqs. 1-3 need it), and the
      geometry it implies (``crossing_lowering_m`` per section = d x basis,
      ``crossing_dip_increase_m``; sections and basis in ``crossing_section_*``);
    - traffic carried: ``mgt``, ``axles``, ``days`` (calendar days since the start);
    - ``crossing_profiles``: the evolved crossing sections of a forecast run with the profile
      crossing model (forecast/profile_damage.ProfileCoupling), so the next forecast from this
      state (a plan's next segment) continues them. In memory only: :meth:`to_dict` leaves it
      out, and a state read back has none.
    """

    turnout_id: str
    bearer_ids: tuple[str, ...]
    bearer_x_m: np.ndarray
    settlement_m: np.ndarray
    void_gap_m: np.ndarray
    trackbed_stiffness_n_per_m: np.ndarray
    trackbed_stiffness_std_n_per_m: np.ndarray | None = None
    crossing_change_m: float = 0.0
    crossing_axles: float = 0.0
    crossing_section_rails: tuple[str, ...] = ()
    crossing_section_position_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    crossing_basis: np.ndarray = field(default_factory=lambda: np.zeros(0))
    crossing_basis_measured: bool = False
    crossing_dip_increase_m: float = 0.0
    mgt: float = 0.0
    axles: float = 0.0
    days: float = 0.0
    crossing_profiles: Any = field(default=None, compare=False, repr=False)

    @property
    def crossing_lowering_m(self) -> np.ndarray:
        return self.crossing_change_m * np.asarray(self.crossing_basis, float)

    def copy(self) -> ForecastState:
        return replace(self, settlement_m=self.settlement_m.copy(), void_gap_m=self.void_gap_m.copy(),
                       trackbed_stiffness_n_per_m=self.trackbed_stiffness_n_per_m.copy(),
                       trackbed_stiffness_std_n_per_m=None if self.trackbed_stiffness_std_n_per_m is None
                       else self.trackbed_stiffness_std_n_per_m.copy(),
                       crossing_profiles=None if self.crossing_profiles is None
                       else copy.deepcopy(self.crossing_profiles))

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict (SI; arrays as nested lists)."""
        std = self.trackbed_stiffness_std_n_per_m
        return {
            "version": STATE_VERSION, "turnout_id": self.turnout_id, "sides": list(SIDES),
            "bearer_ids": list(self.bearer_ids), "bearer_x_m": self.bearer_x_m.tolist(),
            "settlement_m": self.settlement_m.tolist(), "void_gap_m": self.void_gap_m.tolist(),
            "trackbed_stiffness_n_per_m": self.trackbed_stiffness_n_per_m.tolist(),
            "trackbed_stiffness_std_n_per_m": None if std is None else std.tolist(),
            "crossing": {"change_m": self.crossing_change_m, "axles": self.crossing_axles,
                         "section_rails": list(self.crossing_section_rails),
                         "section_position_m": np.asarray(self.crossing_section_position_m).tolist(),
                         "basis": np.asarray(self.crossing_basis).tolist(),
                         "basis_measured": self.crossing_basis_measured,
                         "lowering_m": self.crossing_lowering_m.tolist(),
                         "dip_increase_m": self.crossing_dip_increase_m},
            "traffic": {"mgt": self.mgt, "axles": self.axles, "days": self.days},
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ForecastState:
        """Inverse of :meth:`to_dict`.

        Raises:
            ConfigError: missing keys or inconsistent shapes.
        """
        try:
            ids = tuple(str(b) for b in d["bearer_ids"])
            n = len(ids)
            c, t = d["crossing"], d["traffic"]
            std = d.get("trackbed_stiffness_std_n_per_m")
            return cls(
                turnout_id=str(d["turnout_id"]), bearer_ids=ids,
                bearer_x_m=_arr(d["bearer_x_m"], (n,), "bearer_x_m"),
                settlement_m=_arr(d["settlement_m"], (n, 2), "settlement_m"),
                void_gap_m=_arr(d["void_gap_m"], (n, 2), "void_gap_m"),
                trackbed_stiffness_n_per_m=_arr(d["trackbed_stiffness_n_per_m"], (n, 2), "trackbed_stiffness_n_per_m"),
                trackbed_stiffness_std_n_per_m=None if std is None else _arr(std, (n, 2), "trackbed_stiffness_std"),
                crossing_change_m=float(c["change_m"]), crossing_axles=float(c["axles"]),
                crossing_section_rails=tuple(c.get("section_rails", ())),
                crossing_section_position_m=_arr(c.get("section_position_m", []), None, "crossing.section_position_m"),
                crossing_basis=_arr(c.get("basis", []), None, "crossing.basis"),
                crossing_basis_measured=bool(c.get("basis_measured", False)),
                crossing_dip_increase_m=float(c.get("dip_increase_m", 0.0)),
                mgt=float(t["mgt"]), axles=float(t["axles"]), days=float(t["days"]))
        except (KeyError, TypeError) as exc:
            raise ConfigError(f"forecast state: missing or malformed key {exc}") from None


def initial_state(turnout: Turnout, *, trackbed_stiffness_n_per_m: np.ndarray | None = None,
                  trackbed_stiffness_std_n_per_m: np.ndarray | None = None,
                  settlement_m: np.ndarray | None = None, crossing_change_m: float = 0.0,
                  crossing_axles: float = 0.0, crossing: Any = None, mgt: float = 0.0) -> ForecastState:
    """A state from the turnout config, optionally with the twin's estimates.

    Args:
        trackbed_stiffness_n_per_m, trackbed_stiffness_std_n_per_m: (n, 2) estimates
            (StiffnessEstimate); default the config's stiffness and no std.
        crossing: a ``turnout_twin.ingest.crossing.CrossingState`` from scans: its
            measured change sets ``crossing_change_m`` (if not given) and its basis
            replaces the config's parametric one.
        crossing_axles: axle passes the crossing has already carried ([Civil-Comp 2024, eq. 1]'s N).
    """
    n = turnout.n_bearers
    k = np.array(turnout.trackbed_stiffness_n_per_m if trackbed_stiffness_n_per_m is None
                 else trackbed_stiffness_n_per_m, float)
    st = ForecastState(
        turnout_id=turnout.name, bearer_ids=tuple(turnout.bearer_ids), bearer_x_m=np.array(turnout.bearer_x_m, float),
        settlement_m=np.zeros((n, 2)) if settlement_m is None else _arr(settlement_m, (n, 2), "settlement_m"),
        void_gap_m=np.array(turnout.void_gap_m, float),
        trackbed_stiffness_n_per_m=_arr(k, (n, 2), "trackbed_stiffness_n_per_m"),
        trackbed_stiffness_std_n_per_m=None if trackbed_stiffness_std_n_per_m is None
        else _arr(trackbed_stiffness_std_n_per_m, (n, 2), "trackbed_stiffness_std_n_per_m"),
        crossing_change_m=float(crossing_change_m), crossing_axles=float(crossing_axles), mgt=float(mgt))
    if crossing is not None:
        st.crossing_section_rails = tuple(crossing.section_rails)
        st.crossing_section_position_m = np.asarray(crossing.section_position_m, float)
        st.crossing_basis = np.asarray(crossing.basis, float)
        st.crossing_basis_measured = bool(np.any(st.crossing_basis > 0))
        if crossing_change_m == 0.0:
            st.crossing_change_m = max(0.0, -float(crossing.max_vertical_change_m))
    return st


@dataclass
class ForecastInputs:
    """The forecast node's newest inputs, as its state file holds them (see the module docstring).

    ``stiffness_n_per_m`` (n, 2) over the turnout's bearers, ``stiffness_std_n_per_m`` the same
    shape or None; ``source`` the passage id of the estimate (``"config"`` before the first).
    """

    turnout: str
    stiffness_n_per_m: np.ndarray
    stiffness_std_n_per_m: np.ndarray | None = None
    source: str = "config"
    traffic_mgt: float = 0.0
    crossing_change_m: float = 0.0

    #: the ``kind`` of the state file (turnout_twin.persist.read_state)
    KIND = "forecast"

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.KIND, "version": FILE_VERSION, "turnout": self.turnout,
                "stiffness_n_per_m": np.asarray(self.stiffness_n_per_m).tolist(),
                "stiffness_std_n_per_m": None if self.stiffness_std_n_per_m is None
                else np.asarray(self.stiffness_std_n_per_m).tolist(),
                "source": self.source, "traffic_mgt": self.traffic_mgt, "crossing_change_m": self.crossing_change_m}

    def save(self, path: str | Path) -> Path:
        """Write the state file atomically."""
        return atomic_write_json(path, self.to_dict())

    @classmethod
    def load(cls, path: str | Path, *, turnout: str, shape: tuple[int, ...]) -> ForecastInputs | None:
        """The inputs saved at ``path`` for ``turnout`` (stiffness of ``shape``); None if there is none.

        Raises:
            StateError: not a forecast state of this version, of another turnout, or damaged (names
                the file and the key).
        """
        doc = read_state(path, cls.KIND)
        if doc is None:
            return None
        if doc.get("turnout") != turnout:
            raise StateError(f"{path}: saved for turnout {doc.get('turnout')!r}")

        def get(key: str) -> Any:
            if key not in doc:
                raise StateError(f"{path}: missing key {key!r}")
            return doc[key]

        def number(key: str) -> float:
            v = get(key)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise StateError(f"{path}: {key}: expected a finite number, got {v!r}")
            return float(v)

        try:
            k = np.asarray(get("stiffness_n_per_m"), float)
        except (TypeError, ValueError):
            k = np.zeros(0)
        if k.shape != shape or not np.all(np.isfinite(k) & (k > 0)):
            raise StateError(f"{path}: stiffness_n_per_m: expected {shape} positive values")
        raw_sd = get("stiffness_std_n_per_m")
        sd = None
        if raw_sd is not None:
            try:
                sd = np.asarray(raw_sd, float)
            except (TypeError, ValueError):
                sd = np.zeros(0)
            if sd.shape != k.shape:
                raise StateError(f"{path}: stiffness_std_n_per_m: expected shape {k.shape}")
        return cls(turnout, k, sd, str(get("source")), number("traffic_mgt"), number("crossing_change_m"))
