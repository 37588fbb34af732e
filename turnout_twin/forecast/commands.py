"""The ``forecast`` and ``recalibrate`` commands as Python functions (docs/interfaces.md#forecast).

Each takes typed keyword arguments, validates them, runs the core and returns the command's
JSON document; ``forecast.cli`` only converts the command line into a call, and the fleet
calls these directly. Bad input raises a ``TwinError`` (one line naming it); progress with
ETA goes to stderr.
"""
from __future__ import annotations

import math
import sys
from typing import Any

from turnout_twin.config import load_traffic, load_turnout
from turnout_twin.inputs import UsageError

__all__ = ["forecast_document", "recalibrate_document", "DEFAULT_SAMPLES"]

DEFAULT_SAMPLES = 5      # nominal + 4 draws: bands at a 5x cost (the [Civil-Comp 2024] case: ~15 s)


def forecast_document(turnout: str, traffic: str, to_mgt: float, *, samples: int = DEFAULT_SAMPLES, seed: int = 0,
                      dip_groups: int | None = None, speed_points: int = 1,
                      profile_damage: bool = False, crossing_model: str = "empirical") -> dict[str, Any]:
    """The ``forecast --json`` document: the iterative damage forecast of `turnout` (a config name or
    path) under `traffic` to `to_mgt` MGT, with `samples` Monte-Carlo samples behind the bands;
    `profile_damage` adds the evolved crossing profiles (:mod:`turnout_twin.forecast.profile_damage`)
    after the forecast; `crossing_model` "profile" evolves them inside the loop instead, as the loop's
    crossing change (the block then comes with it).

    Raises:
        UsageError: a horizon or sample count out of range, or a turnout without a crossing.
        ConfigError: a bad turnout or traffic config.
    """
    from turnout_twin.forecast.loop import forecast
    if not (math.isfinite(to_mgt) and to_mgt > 0):
        raise UsageError(f"to_mgt must be a number > 0, got {to_mgt}")
    if samples < 1:
        raise UsageError(f"samples must be >= 1, got {samples}")
    t, tr = load_turnout(turnout), load_traffic(traffic)
    if t.crossing is None:
        raise UsageError(f"turnout {t.name} has no crossing: the forecast runs on the crossing panel")
    from turnout_twin.forecast.profile_damage import CROSSING_MODELS
    if crossing_model not in CROSSING_MODELS:
        raise UsageError(f"crossing model {crossing_model!r}: expected one of {', '.join(CROSSING_MODELS)}")
    coupling = None
    if crossing_model == "profile":
        from turnout_twin.forecast.profile_damage import ProfileCoupling
        coupling = ProfileCoupling.factory(t, tr)
    elif profile_damage:
        from turnout_twin.forecast.profile_damage import check_profile_damage_inputs
        check_profile_damage_inputs(t)
    res = forecast(t, tr, to_mgt, samples=samples, seed=seed, progress=True, dip_groups=dip_groups,
                   speed_points=speed_points, crossing_profiles=coupling)
    if profile_damage and coupling is None:
        from turnout_twin.forecast.profile_damage import profile_damage_block
        res.profile_damage = profile_damage_block(t, tr, res)
    return res.to_json_dict()


def recalibrate_document(history: str, *, turnout: str | None = None, dip_groups: int | None = None) -> dict[str, Any]:
    """The ``recalibrate --json`` document: the damage parameters fitted to a history folder.

    Skipped scans and bag damage are not fatal, but never silent: each is a line on stderr.

    Raises:
        UsageError: no turnout given here or in history.yaml.
        ConfigError: a bad history folder or config.
    """
    from turnout_twin.forecast.history import load_history
    from turnout_twin.forecast.recalibration import recalibrate
    hist = load_history(history)
    for line in hist.rejected:
        print(f"turnout-twin recalibrate: skipped: {line}", file=sys.stderr)
    if hist.rejected:
        print(f"turnout-twin recalibrate: {hist.bad_scans} profile scans refused, {hist.bag_damage} damaged bag "
              f"parts; {hist.scans_used} scans used", file=sys.stderr)
    name = turnout or hist.turnout
    if not name:
        raise UsageError(f"{history}: no turnout: give --turnout or 'turnout:' in history.yaml")
    rec = recalibrate(load_turnout(name), hist, progress=True, dip_groups=dip_groups)
    out = rec.to_json_dict()
    out.update(scans_used=hist.scans_used, bad_scans=hist.bad_scans, bag_damage=hist.bag_damage,
               rejected=list(hist.rejected))
    return out
