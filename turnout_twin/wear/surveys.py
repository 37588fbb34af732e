"""Measured rail profile damage of a CALIPRI series (docs/physics.md#measured-rail-profile-damage).

A series is the scans of several surveys of the same sections (rail and position). Sections
closer than ``gap_s`` in time form one survey (as :class:`turnout_twin.ingest.crossing.CrossingTracker`);
the first survey is the reference. For every later survey and every section measured in both,
:func:`turnout_twin.wear.profile_damage.profile_damage` gives the worn area (material missing
below the reference), the raised area (material above it), the height loss and the side wear.

A profile gauge cannot tell wear from plastic flow: both lower the running band. Plastic
deformation keeps the volume (the lips beside the band hold what the band lost), wear removes
it. So the measured change is split as

- ``wear_area_mm2`` = max(0, worn - raised): the net area lost, what wear alone removes;
- ``shape_change_area_mm2`` = worn + raised - wear_area: the rest of the area between the two
  profiles, the depression and its lips that plastic flow moved (twice the raised area when
  material was lost; for a profile that only rose, the whole area between them).

So wear + shape change = the whole area between the profiles. The split is exact for a pure
lowering (all wear) and for pure volume-kept flow (all shape change); a mix where wear took off
a lip is counted as less shape change than there was. FI_surf and the RCF index cannot be
measured from a profile: their lists hold null.

The result has the shape of the forecast's ``profile_damage`` block (docs/interfaces.md#forecast)
with one value per survey instead of per MGT step, plus the surveys' dates (and MGT when a traffic
rate is given).
"""
from __future__ import annotations

import datetime as _dt
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from turnout_twin.ingest.calipri import CalipriError, ProfileSection, format_time, read_calipri_csv, section_key
from turnout_twin.inputs import UsageError
from turnout_twin.wear.profile_damage import GAUGE_HEIGHT_MM, profile_damage

__all__ = ["SERIES_GAP_S", "split_surveys", "by_section", "measured_profile_damage", "surveys_profile_damage", "read_profile_series",
           "profile_damage_document"]

#: one survey takes minutes to hours: scans further apart than this are another survey
SERIES_GAP_S = 6 * 3600.0
DAYS_PER_YEAR = 365.25
#: the rails in the order the block lists them
RAIL_ORDER = ("crossing_nose", "wing_rail", "switch_rail", "stock_rail")


def by_section(survey: Sequence[ProfileSection]) -> dict[tuple[str, float], ProfileSection]:
    """A survey's scans by section (rail, position in m to 1e-6); of a section scanned twice within the
    survey, the later scan in the survey's order counts (a repeated scan)."""
    return {(s.rail, round(float(s.position_m), 6)): s for s in survey}


def split_surveys(sections: Sequence[ProfileSection], gap_s: float = SERIES_GAP_S) -> list[list[ProfileSection]]:
    """Scans grouped into surveys in time order: a new survey starts after a gap longer than ``gap_s``."""
    out: list[list[ProfileSection]] = []
    for s in sorted(sections, key=lambda s: s.time_ns):
        if out and s.time_ns - out[-1][-1].time_ns <= gap_s * 1e9:
            out[-1].append(s)
        else:
            out.append([s])
    return out


def _r(v: float | None, nd: int = 4) -> float | None:
    return None if v is None else round(float(v), nd)


def measured_profile_damage(sections: Sequence[ProfileSection], *, gap_s: float = SERIES_GAP_S,
                            mgt_of: Callable[[int], float] | None = None,
                            gauge_height_mm: float = GAUGE_HEIGHT_MM) -> dict[str, Any]:
    """The ``profile_damage`` block of a measured series (module doc): one entry per survey.

    Args:
        mgt_of: time (ns) -> MGT carried at that time (e.g. from a traffic's rate); without it
            the surveys' ``mgt`` are null and only their dates and days are given.

    A section missing from a survey has null in that survey's place; a section not in the
    reference survey is not compared (no reference to compare with) and is listed in
    ``sections_without_reference``.

    Raises:
        UsageError: no scans, or a section whose profiles cannot be compared (named).
    """
    if not sections:
        raise UsageError("no profile scans in the series")
    return surveys_profile_damage(split_surveys(sections, gap_s), mgt_of=mgt_of, gauge_height_mm=gauge_height_mm)


def surveys_profile_damage(surveys: Sequence[Sequence[ProfileSection]], *,
                           mgt_of: Callable[[int], float] | None = None,
                           gauge_height_mm: float = GAUGE_HEIGHT_MM) -> dict[str, Any]:
    """:func:`measured_profile_damage` of scans already grouped into surveys (the first the
    reference), e.g. by :class:`turnout_twin.ingest.crossing.CrossingTracker`.

    Raises:
        UsageError: no survey, an empty one, or a section whose profiles cannot be compared.
    """
    if not surveys or not all(surveys):
        raise UsageError("no profile scans in the series (or an empty survey)")
    keyed = [by_section(sv) for sv in surveys]
    ref = keyed[0]
    order = {r: i for i, r in enumerate(RAIL_ORDER)}
    keys = sorted(ref, key=lambda k: (order.get(k[0], len(order)), k[1]))
    n = len(surveys)
    rows: list[dict[str, Any]] = []
    for key in keys:
        r0 = ref[key]
        cols: dict[str, list[float | None]] = {k: [] for k in (
            "wear_area_mm2", "shape_change_area_mm2", "height_loss_mm", "side_wear_mm", "worn_area_mm2",
            "raised_area_mm2", "max_depth_mm")}
        for by_key in keyed:
            cur = by_key.get(key)
            if cur is None:
                for c in cols.values():
                    c.append(None)
                continue
            try:
                dmg = profile_damage(r0.y_m * 1e3, r0.z_m * 1e3, cur.y_m * 1e3, cur.z_m * 1e3,
                                     gauge_height_mm=gauge_height_mm)
            except UsageError as exc:
                raise UsageError(f"{cur.source or key[0]} ({key[0]} at {key[1]:g} m, {format_time(cur.time_ns)}): "
                                 f"{exc}") from None
            wear = max(0.0, dmg.worn_area_mm2 - dmg.raised_area_mm2)
            cols["wear_area_mm2"].append(_r(wear))
            cols["shape_change_area_mm2"].append(_r(dmg.worn_area_mm2 + dmg.raised_area_mm2 - wear))
            cols["height_loss_mm"].append(_r(dmg.height_loss_mm))
            cols["side_wear_mm"].append(_r(dmg.side_wear_mm))
            cols["worn_area_mm2"].append(_r(dmg.worn_area_mm2))
            cols["raised_area_mm2"].append(_r(dmg.raised_area_mm2))
            cols["max_depth_mm"].append(_r(dmg.max_depth_mm))
        rows.append({"rail": key[0], "x_m": key[1], **cols, "fi_surf_max": [None] * n, "rcf_index": [None] * n,
                     "surveys_measured": sum(1 for sv in keyed if key in sv)})
    # where the profile changed most in the newest survey that measured it (crossing rails)
    best, best_x = -1.0, None
    for row in rows:
        if row["rail"] not in ("crossing_nose", "wing_rail"):
            continue
        for w, s in zip(reversed(row["wear_area_mm2"]), reversed(row["shape_change_area_mm2"]), strict=True):
            if w is not None and s is not None:
                if w + s > best:
                    best, best_x = w + s, row["x_m"]
                break
    t0 = min(s.time_ns for s in surveys[0])
    info = []
    for sv in surveys:
        t = max(s.time_ns for s in sv)
        info.append({"date": format_time(t), "days": round((t - t0) / 86400e9, 4),
                     "mgt": None if mgt_of is None else round(float(mgt_of(t)), 4), "sections": len({
                         (s.rail, round(float(s.position_m), 6)) for s in sv})})
    later = sorted({k for sv in keyed[1:] for k in sv} - set(ref))
    return {"source": "measured", "sections": rows, "max_location_m": best_x if best > 0 else None,
            # the nose tip's distance from the intersection point is not in the scans
            "max_location_m_after_intersection": None,
            "surveys": info, "mgt": [s["mgt"] for s in info], "dates": [s["date"] for s in info],
            "reference_date": info[0]["date"], "gauge_height_mm": gauge_height_mm,
            "sections_without_reference": [{"rail": k[0], "x_m": k[1]} for k in later]}


def read_profile_series(path: str | Path) -> list[ProfileSection]:
    """Every profile section of a CALIPRI export, a folder of exports and bags, or a bag.

    A folder's CSV files are read when their first lines carry ``# rail:``; a bag directory
    (``metadata.yaml``) or ``.mcap`` file gives its ``profile/scan`` messages. The same section
    (rail, position, time) twice is refused, naming both places.

    Raises:
        UsageError: a path that does not exist, nothing readable, a bad export or a bag that
            cannot be opened (named).
    """
    p = Path(path)
    out: list[ProfileSection] = []
    if not p.exists():
        raise UsageError(f"{p}: no such file or folder (a CALIPRI export, a folder of them, or a bag)")
    try:
        if p.is_file() and p.suffix.lower() == ".csv":
            out = read_calipri_csv(p)
        elif p.is_dir() and not (p / "metadata.yaml").is_file():
            for f in sorted(p.rglob("*.csv")):
                if not f.is_file():
                    continue
                with f.open("rb") as fh:
                    head = fh.read(2000).decode("utf-8", errors="replace")
                if "# rail:" in head:
                    out.extend(read_calipri_csv(f))
            bag_dirs = {m.parent for m in p.rglob("metadata.yaml")}
            loose = {m for m in p.rglob("*.mcap") if m.parent not in bag_dirs}
            for b in sorted(bag_dirs | loose):
                out.extend(_bag_sections(b))
        else:
            out = _bag_sections(p)
    except CalipriError as exc:
        raise UsageError(str(exc)) from None
    except OSError as exc:
        raise UsageError(f"{p}: {exc.strerror or exc}") from None
    if not out:
        raise UsageError(f"{p}: no profile section found (CALIPRI exports with '# rail:' or profile/scan messages)")
    seen: dict[tuple, str] = {}
    for sec in out:
        k = section_key(sec)
        if k in seen:
            raise UsageError(f"{sec.source}: the same section (rail {sec.rail}, position {sec.position_m:g} m, "
                             f"{format_time(sec.time_ns)}) as {seen[k]}: duplicated; each section once")
        seen[k] = sec.source
    return out


def _bag_sections(path: Path) -> list[ProfileSection]:
    from turnout_twin.bags import BagError, profile_scan_arrays, read_bag, stamp_ns
    from turnout_twin.interfaces import PROFILE_SCAN
    out = []
    try:
        for m in read_bag(path, names={PROFILE_SCAN}):
            msg = m.decode()
            y, z = profile_scan_arrays(msg)
            out.append(ProfileSection(rail=str(msg.rail), position_m=float(msg.position_m),
                                      time_ns=stamp_ns(msg.header.stamp), y_m=y, z_m=z,
                                      turnout_id=str(msg.header.frame_id), source=f"{path}: {m.topic} @ {m.stamp_ns} ns"))
    except (BagError, ValueError) as exc:
        raise UsageError(f"{path}: {exc}") from None
    return out


def mgt_from_traffic(mgt_per_year: float, start_time_ns: int, start_mgt: float = 0.0) -> Callable[[int], float]:
    """time (ns) -> MGT at a constant rate from ``start_mgt`` at ``start_time_ns``."""
    def of(t_ns: int) -> float:
        return start_mgt + (t_ns - start_time_ns) / 86400e9 * mgt_per_year / DAYS_PER_YEAR
    return of


def parse_date_ns(text: str) -> int:
    """An ISO date or time (UTC when naive) -> ns since the epoch."""
    try:
        t = _dt.datetime.fromisoformat(text.strip().replace("Z", "+00:00"))
    except ValueError:
        raise UsageError(f"expected an ISO date YYYY-MM-DD or time, got {text[:40]!r}") from None
    if t.tzinfo is None:
        t = t.replace(tzinfo=_dt.UTC)
    return int(round(t.timestamp() * 1e6)) * 1000


def profile_damage_document(scans: str, *, traffic: str | None = None, start_mgt: float = 0.0,
                            start_date: str | None = None, gap_h: float = SERIES_GAP_S / 3600.0) -> dict[str, Any]:
    """The ``profile-damage --json`` document (docs/interfaces.md#profile-damage): the measured
    ``profile_damage`` block of a series. With ``traffic``, survey MGT count at its rate from
    ``start_mgt`` at ``start_date`` (default: the reference survey's time).

    Raises:
        UsageError: bad path, series or date; ConfigError: a bad traffic config.
    """
    import math
    if not (math.isfinite(gap_h) and gap_h > 0):
        raise UsageError(f"survey gap {gap_h!r} h: expected a number > 0")
    secs = read_profile_series(scans)
    mgt_of = None
    if traffic:
        from turnout_twin.config import load_traffic
        tr = load_traffic(traffic)
        t0 = parse_date_ns(start_date) if start_date else min(s.time_ns for s in secs)
        mgt_of = mgt_from_traffic(tr.mgt_per_year, t0, start_mgt)
    block = measured_profile_damage(secs, gap_s=gap_h * 3600.0, mgt_of=mgt_of)
    return {"scans": str(scans), "traffic": traffic, "scans_read": len(secs), "profile_damage": block}
