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


def one_train_stream(turnout, *, traffic="uk_mixed", speed=23.4, seed=3, noise_seed=0, quiet_before_s=10.0,
                     quiet_after_s=8.0, fs=500.0, noise=2e-5):
    """The first train of `traffic` over every channel of `turnout`, between stretches of noise.

    Returns (stream (C,N) at `fs`, BOEF true deflection (C,M), axle sample index per channel
    (C,A), the train's samples in `stream` as a slice). The node, pipeline and recording tests
    share it, so their trains are one and the same.
    """
    from turnout_twin.config import load_traffic
    from turnout_twin.ingest.trains import train_layout

    tr = load_traffic(traffic)
    chans = list(turnout.channels)
    x_of = {c.id: float(turnout.bearer_x_m[c.bearer_index]) for c in chans}
    raw, true, idx = boef_passage(train_layout(tr.trains[0].consist, tr.vehicles), chans, x_of, speed=speed,
                                  fs=fs, noise=noise, seed=seed)
    rng = np.random.default_rng(noise_seed)
    before = rng.normal(0, noise, (len(chans), int(quiet_before_s * fs)))
    after = rng.normal(0, noise, (len(chans), int(quiet_after_s * fs)))
    train = slice(before.shape[1], before.shape[1] + raw.shape[1])
    return np.hstack([before, raw, after]), true, idx, train
