"""A whole train from bogie passages: superposition of bogie responses (quasi-linear track).

A bogie passage (simulate_passage) gives every bearer end's displacement as the bogie's
leading axle moves along the track. A train is its bogies one behind the other; on a
linear track its response is the sum of the bogies' responses shifted by their positions
in the train. The trackbed is linear except where a void closes, and a void only couples
bogies that stand within a few metres of each other (adjacent coaches' bogies, ~5 m):
there superposition is an approximation. Used by the campaign generator and by the
stiffness calibration's dynamic correction.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import signal as _signal


@dataclass(frozen=True)
class BogieResponse:
    """Bearer-end displacement (down +) against the bogie's leading-axle position."""

    lead_x_m: np.ndarray            # (n_rec,) increasing
    displacement_m: np.ndarray      # (n_rec, n, 2)
    bearer_ids: tuple[str, ...]
    speed_m_per_s: float
    peak_contact_force_lp250_n: float = float("nan")

    @classmethod
    def from_passage(cls, result) -> BogieResponse:
        lead = np.interp(result.bearer_t, result.t, result.wheel_x_m[:, 0])
        return cls(lead, result.bearer_displacement_m, tuple(result.bearer_ids), float(result.speed_kmh) / 3.6,
                   float(result.peak_contact_force_lp250_n))

    def band_limited(self, cutoff_hz: float | None, max_order: int = 2) -> tuple[np.ndarray, ...]:
        """(D, dD/dx, d2D/dx2) up to ``max_order``, zero-phase low-passed at cutoff_hz (time at
        this bogie's speed).

        Derivatives are taken on the fine record grid: a logger's rates come from the
        continuous motion, not from differences of its own samples.
        """
        disp = self.displacement_m
        fs_rec = self.speed_m_per_s / float(np.median(np.diff(self.lead_x_m)))
        if cutoff_hz is not None and cutoff_hz < 0.45 * fs_rec:
            sos = _signal.butter(4, cutoff_hz, fs=fs_rec, output="sos")
            disp = _signal.sosfiltfilt(sos, disp, axis=0)
        out = [disp]
        for _ in range(max_order):
            out.append(np.gradient(out[-1], self.lead_x_m, axis=0))
        return tuple(out)


def train_motion(responses: Mapping[str, BogieResponse], vehicle_names: Sequence[str],
                 vehicle_first_axle: Sequence[int] | np.ndarray, axle_offsets_m: np.ndarray, front_x_m: np.ndarray,
                 ends: Sequence[tuple[int, int]], speed_m_per_s: float, *, cutoff_hz: float | None = None,
                 orders: Sequence[int] = (0,)) -> np.ndarray:
    """Displacement (order 0, m), rate (1, m/s), acceleration (2, m/s^2) of bearer ends.

    Args:
        responses: bogie response per vehicle name (both bogies of a vehicle alike).
        front_x_m: (N,) position of the train's first axle at each sample.
        ends: (bearer index in the responses, side) per output row.
        cutoff_hz: logger anti-alias filter applied before sampling.

    Returns:
        (len(orders), len(ends), N).
    """
    out = np.zeros((len(orders), len(ends), np.size(front_x_m)))
    bands = {name: r.band_limited(cutoff_hz, max(orders)) for name, r in responses.items()}
    for v_idx, name in enumerate(vehicle_names):
        r = responses[name]
        d = bands[name]
        first = int(vehicle_first_axle[v_idx])
        for bogie_first in (first, first + 2):
            x_lead = front_x_m - axle_offsets_m[bogie_first]
            for k, (b, side) in enumerate(ends):
                for o, order in enumerate(orders):
                    out[o, k] += np.interp(x_lead, r.lead_x_m, d[order][:, b, side], left=0.0, right=0.0) \
                        * speed_m_per_s ** order
    return out
