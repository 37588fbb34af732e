"""Quasi-static synthetic passages for ingest tests: BOEF basins under a moving train.

Not the twin's campaign generator (that runs the VTI model); a closed-form stand-in
whose truth is exact, so the signal chain can be tested on its own.
"""
from __future__ import annotations

import numpy as np

from turnout_twin.ingest import sensors
from turnout_twin.ingest.trains import TrainLayout


def boef_passage(layout: TrainLayout, channels, x_of, *, speed=23.4, fs=500.0, lead_s=2.0, tail_s=2.0,
                 kind="geophone", noise=2e-5, seed=0):
    """(raw (C,N), true deflection (C,N), axle sample index per channel (C,A))."""
    rng = np.random.default_rng(seed)
    xs = np.array([x_of[c.id] for c in channels])
    x0 = xs.min() if speed > 0 else xs.max()
    dur = lead_s + (layout.length_m + np.ptp(xs)) / abs(speed) + tail_s
    n = int(dur * fs)
    t = np.arange(n) / fs
    raw, true, idx = [], [], []
    for c, ch in enumerate(channels):
        beta = rng.uniform(0.9, 1.3)                   # 1/m
        flex = rng.uniform(0.5e-3, 2e-3) / 1.1e5        # m/N at the bearer
        delay = lead_s + abs(xs[c] - x0) / abs(speed)
        s = abs(speed) * (t - delay)[None, :] - layout.axle_offsets_m[:, None]
        w = (layout.axle_loads_n[:, None] * flex * np.exp(-beta * np.abs(s))
             * (np.cos(beta * s) + np.sin(beta * np.abs(s)))).sum(0)
        up = -w
        if kind == "geophone":
            r = sensors.velocity_to_geophone(np.gradient(up, 1 / fs), fs, natural_frequency_hz=ch.natural_frequency_hz,
                                             damping_ratio=ch.damping_ratio)
        else:
            r = np.gradient(np.gradient(up, 1 / fs), 1 / fs)
        raw.append(r + rng.normal(0, noise, n))
        true.append(w)
        idx.append(np.round((delay + layout.axle_offsets_m / abs(speed)) * fs).astype(int))
    return np.array(raw), np.array(true), np.array(idx)
