"""The plan's outputs besides the JSON: ``report.html`` (a plan section with its PNG), the compare
table and plot, and ``plan.rrd`` (the regime's timeline in rerun on a ``plan_date`` timeline).

The plan section is :func:`plan_section_html` (self-contained HTML, images inline), so any
report can embed it; :func:`write_plan_report` writes it as a page of its own.
"""
from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from turnout_twin.viz.figures import figure, png

__all__ = ["plan_section_html", "write_plan_report", "write_compare_report", "write_plan_rrd", "plan_figure_png"]

DPI = 110
_KIND_COLOURS = {"tamping": "#1f77b4", "crossing_repair": "#d62728", "pad_renewal": "#2ca02c",
                 "grinding": "#9467bd", "weld_repair": "#ff7f0e", "crossing_replacement": "#8c564b",
                 "switch_rail_replacement": "#e377c2"}


def _png(fig) -> bytes:
    return png(fig, DPI)


def _limit(doc: dict[str, Any], name: str) -> float | None:
    return next((r["limit"] for r in doc["limits"] if r["name"] == name), None)


def plan_figure_png(doc: dict[str, Any]) -> bytes:
    """Longitudinal level, twist, crossing change and Q of the regime's timeline vs MGT, limits as lines,
    interventions as vertical marks."""
    tl = doc["timeline"]
    m = np.asarray(tl["mgt"], float)
    fig, ax = figure(9.0, 7.0, 4, 1, sharex=True)
    panels = (("max_longitudinal_level_mm", "longitudinal level, mm", "longitudinal_level"),
              ("max_twist_mm_per_m", "twist, mm/m", "twist"),
              ("crossing_change_mm", "crossing change, mm", "crossing_geometry_change"),
              ("peak_contact_force_kn", "peak Q (250 Hz), kN", "peak_contact_force"))
    for a, (key, label, q) in zip(ax[:, 0], panels):
        a.plot(m, tl[key], color="k", lw=1.2)
        for cls, style in (("al", ":"), ("il", "--"), ("ial", "-.")):
            v = _limit(doc, f"{q}_{cls}")
            if v is not None:
                a.axhline(v, color="0.4", ls=style, lw=0.9, label=f"{cls.upper()} {v:g}")
        for ev in doc["interventions"]:
            a.axvline(ev["mgt"], color=_KIND_COLOURS.get(ev["kind"], "0.5"), lw=0.8, alpha=0.7)
        a.set_ylabel(label)
        a.legend(loc="upper left", fontsize=7)
    bv = doc.get("beyond_validity")
    if bv:
        for a in ax[:, 0]:
            a.axvspan(bv["mgt"], max(m.max(), bv["mgt"]) + 1e-6, color="0.85")
    ax[-1, 0].set_xlabel(f"traffic, MGT ({doc['mgt_per_year']:.2f} MGT a year from {doc['start_date']}); "
                         "blue: tamping, red: crossing repair, green: pad renewal"
                         + ("; purple: grinding, orange: weld repair, brown/pink: crossing/switch rail replaced"
                            if doc.get("profile_limits") else ""))
    return _png(fig)


def _table(rows: Sequence[tuple[str, ...]], head: tuple[str, ...]) -> str:
    h = "".join(f"<th>{html.escape(c)}</th>" for c in head)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><tr>{h}</tr>{body}</table>"


def _band(d: dict[str, Any]) -> str:
    if d.get("p50") is None:
        return "not reached"
    return f"{d['p50']} [{d['p05'] if d['p05'] is not None else '?'}, {d['p95'] if d['p95'] is not None else 'later'}]"


def plan_section_html(doc: dict[str, Any]) -> str:
    img = base64.b64encode(plan_figure_png(doc)).decode("ascii")
    fi = doc["first_intervention"]
    bv = doc.get("beyond_validity")
    parts = [f"<h2>Maintenance plan: {html.escape(doc['regime'])}, {doc['horizon_years']:g} years "
             f"({doc['horizon_mgt']:.1f} MGT)</h2>",
             f"<p>{html.escape(doc['turnout'])} under {html.escape(doc['traffic'])} from {doc['start_date']}, line speed "
             f"{doc['line_speed_kmh']:g} km/h, {doc['samples']} Monte-Carlo samples (bands 5-95 %). First intervention: "
             + (f"<b>{html.escape(fi['kind'])}</b> on {fi['date']} [{fi['date_p05']}, {fi['date_p95']}]" if fi else "none")
             + f"; counts {html.escape(str(doc['counts']))}.</p>"]
    if bv:
        parts.append(f"<p><b>Beyond the models' range</b> from {bv['date']} ({bv['mgt']:.2f} MGT): "
                     f"{html.escape(bv['reason'])}. The plan stops there.</p>")
    dn = doc["do_nothing"]
    if dn.get("stopped"):
        parts.append(f"<p>Without maintenance the forecast leaves the models' range on {dn['until_date']}: "
                     f"{html.escape(dn['stopped'])}.</p>")
    parts.append(f'<img alt="plan timeline" src="data:image/png;base64,{img}">')
    if not doc["interventions"]:  # a sentence, not an empty table
        parts.append("<h3>Interventions</h3><p>None within the horizon: no limit of the regime is reached and "
                     "no interval falls due.</p>")
    else:
        parts.append("<h3>Interventions</h3>" + _table(
            [(e["kind"], " - ".join(e["where"]), f"{e['mgt']:.2f}", e["date"], f"{e['date_p05']} .. {e['date_p95']}",
              e["trigger"], e.get("state_before", {}).get("max_longitudinal_level_mm", ""),
              e.get("state_before", {}).get("crossing_change_mm", "")) for e in doc["interventions"]],
            ("kind", "where", "MGT", "date", "5-95 %", "trigger", "level before, mm", "crossing before, mm")))
    parts.append("<h3>Time to each limit without maintenance</h3>" + _table(
        [(r["name"], r["location"] or "-", f"{r['limit']:g} {r['unit']}", _band(r["reached_mgt"]),
          _band(r["reached_date"]), r["source"]) for r in doc["limits"]],
        ("limit", "where first", "value", "MGT", "date", "source")))
    if doc.get("profile_limits"):
        fp = doc.get("first_profile_intervention")
        parts.append("<h3>Rail profiles: time to each limit without maintenance</h3><p>From the forecast's rail "
                     "profile damage (" + html.escape(str(doc.get("rail_profile_source"))) + "). First rail profile "
                     "intervention: " + (f"<b>{html.escape(fp['kind'])}</b> of {html.escape(', '.join(fp['where']))} "
                                         f"on {fp['date']} [{fp['date_p05']}, {fp['date_p95']}], "
                                         f"{html.escape(fp['trigger'])}" if fp else "none") + ".</p>" + _table(
            [(r["name"], r["location"] or "-", f"{r['limit']:g} {r['unit']}", _band(r["reached_mgt"]),
              _band(r["reached_date"]), r["source"]) for r in doc["profile_limits"]],
            ("limit", "where first", "value", "MGT", "date", "source")))
    st = doc.get("structural_do_nothing_start")
    if st:
        i = int(np.argmax(st["bearer_moment_rail_seat_knm"]))
        parts.append(f"<h3>Structural loads at the start</h3><p>max rail moment {max(st['rail_moment_knm']):.1f} kNm, "
                     f"crossing rail moment {st['crossing_moment_knm']:.1f} kNm, bearer rail-seat moment "
                     f"{st['bearer_moment_rail_seat_knm'][i]:.1f} kNm at {html.escape(st['bearer_ids'][i])}, max "
                     f"sleeper-ballast pressure {max(st['ballast_pressure_kpa']):.0f} kPa; over the plan: peak Q "
                     f"{doc['peak_contact_force_kn']:.0f} kN, max pressure {doc['max_ballast_pressure_kpa']:.0f} kPa.</p>")
    return "\n".join(parts)


_STYLE = ("<style>body{font-family:sans-serif;max-width:1000px;margin:auto}table{border-collapse:collapse;"
          "font-size:13px}td,th{border:1px solid #ccc;padding:2px 6px}img{max-width:100%}</style>")


def write_plan_report(out_dir: str | Path, doc: dict[str, Any]) -> Path:
    out = Path(out_dir)
    (out / "plan.png").write_bytes(plan_figure_png(doc))
    page = (f"<!doctype html><html><head><meta charset='utf-8'><title>turnout-twin plan: {html.escape(doc['turnout'])}"
            f"</title>{_STYLE}</head><body>{plan_section_html(doc)}</body></html>")
    path = out / "report.html"
    path.write_text(page, encoding="utf-8")
    return path


def compare_figure_png(doc: dict[str, Any]) -> bytes:
    rows = doc["scenarios"]
    names = [r["name"] for r in rows]
    fig, ax = figure(9.0, 5.5, 2, 2)
    y = np.arange(len(rows))
    first = [r["first_intervention_mgt"] if r["first_intervention_mgt"] is not None else np.nan for r in rows]
    vals = ((first, "first intervention, MGT"), ([r["interventions_per_10_years"] for r in rows],
                                                   "interventions per 10 years"),
            ([r["peak_contact_force_kn"] for r in rows], "peak Q, kN"),
            ([r["max_ballast_pressure_kpa"] for r in rows], "max ballast pressure, kPa"))
    for a, (v, label) in zip(ax.ravel(), vals):
        a.barh(y, v, color="#4c72b0")
        a.set_yticks(y, names, fontsize=8)
        a.set_xlabel(label)
        a.invert_yaxis()
    return _png(fig)


def write_compare_report(out_dir: str | Path, doc: dict[str, Any]) -> Path:
    out = Path(out_dir)
    png = compare_figure_png(doc)
    (out / "compare.png").write_bytes(png)
    img = base64.b64encode(png).decode("ascii")
    head: tuple[str, ...] = ("scenario", "what", "first intervention", "per 10 years", "peak Q, kN",
                             "max pressure, kPa", "crossing alert limit")
    at = next((r["rail_profile_at_common_mgt"] for r in doc["scenarios"] if r.get("rail_profile_at_common_mgt")), None)
    if at is not None:
        head += (f"nose height loss, mm at {at['mgt']:g} MGT", "nose shape change, mm^2", "nose RCF index",
                 "first rail profile intervention")
    rows = []
    for r in doc["scenarios"]:
        row: tuple[str, ...] = (
            str(r["name"]), str(r["description"]), f"{r['first_intervention_kind'] or '-'} {r['first_intervention_date'] or ''}",
            f"{r['interventions_per_10_years']:g}", f"{r['peak_contact_force_kn']:.0f}",
            f"{r['max_ballast_pressure_kpa']:.0f}", str(r["crossing_limit_date"] or "not reached"))
        if at is not None:
            nose = (r.get("rail_profile_at_common_mgt") or {}).get("crossing_nose") or {}
            row += tuple("-" if nose.get(k) is None else f"{nose[k]:.3f}"
                         for k in ("height_loss_mm", "shape_change_area_mm2", "rcf_index"))
            kind = r.get("first_profile_intervention_kind")
            row += (f"{kind} {r.get('first_profile_intervention_date')}" if kind else "none in the horizon",)
        rows.append(row)
    page = (f"<!doctype html><html><head><meta charset='utf-8'><title>turnout-twin compare</title>{_STYLE}</head><body>"
            f"<h2>Scenarios on {html.escape(doc['turnout'])} ({html.escape(doc['traffic'])}, regime "
            f"{html.escape(doc['regime'])}, {doc['horizon_years']:g} years)</h2>"
            + _table(rows, head)
            + f'<img alt="compare" src="data:image/png;base64,{img}"><pre>{html.escape(format_table(doc))}</pre>'
            "</body></html>")
    path = out / "report.html"
    path.write_text(page, encoding="utf-8")
    return path


PLAN_DATE = "plan_date"


def write_plan_rrd(path: str | Path, doc: dict[str, Any]) -> Path:
    """The regime's timeline as rerun time series on the ``plan_date`` timeline (and ``plan_mgt``,
    a sequence in kilo-tonnes), the limits as static lines' values and each intervention as a
    text entry: ``maintenance/level_mm``, ``maintenance/limits/...``, ``maintenance/interventions``."""
    import rerun as rr
    rec = rr.RecordingStream("turnout_twin_plan")
    rec.set_log_time_enabled(False)
    rec.set_sinks(rr.FileSink(str(path)))
    tl = doc["timeline"]
    start = np.datetime64(doc["start_date"], "ns")
    ns_per_mgt = 365.25 / doc["mgt_per_year"] * 86400e9
    series = {"max_longitudinal_level_mm": "longitudinal_level", "max_twist_mm_per_m": "twist",
              "crossing_change_mm": "crossing_geometry_change", "peak_contact_force_kn": "peak_contact_force",
              "max_ballast_pressure_kpa": "ballast_pressure"}
    times = [start + np.timedelta64(int(m * ns_per_mgt), "ns") for m in tl["mgt"]]
    for key in list(series) + [k for k in ("max_rail_moment_knm", "max_bearer_moment_knm") if k in tl]:
        rec.send_columns(f"maintenance/{key}", indexes=[rr.TimeColumn(PLAN_DATE, timestamp=np.array(times))],
                         columns=rr.Scalars.columns(scalars=np.asarray(tl[key], float)))
        q = series.get(key)
        for r in doc["limits"]:
            if q and r["quantity"] == q:
                rec.send_columns(f"maintenance/{key}_limit_{r['class']}",
                                 indexes=[rr.TimeColumn(PLAN_DATE, timestamp=np.array([times[0], times[-1]]))],
                                 columns=rr.Scalars.columns(scalars=np.array([r["limit"], r["limit"]], float)))
    for ev in doc["interventions"]:
        rec.set_time(PLAN_DATE, timestamp=start + np.timedelta64(int(ev["mgt"] * ns_per_mgt), "ns"))
        rec.log("maintenance/interventions", rr.TextLog(
            f"{ev['kind']} at {' - '.join(ev['where'])}: {ev['date']} (5-95 % {ev['date_p05']} .. {ev['date_p95']}), "
            f"trigger {ev['trigger']}", level="INFO"))
    if doc.get("beyond_validity"):
        bv = doc["beyond_validity"]
        rec.set_time(PLAN_DATE, timestamp=start + np.timedelta64(int(bv["mgt"] * ns_per_mgt), "ns"))
        rec.log("maintenance/interventions", rr.TextLog(f"beyond the models' range: {bv['reason']}", level="WARN"))
    rec.flush(timeout_sec=30.0)
    rec.disconnect()
    return Path(path)


def format_table(doc: dict[str, Any]) -> str:
    """The compare document as a plain-text table (stderr of `compare`, and the report)."""
    profile = any(r.get("rail_profile_source") for r in doc["scenarios"])
    head: tuple[str, ...] = ("scenario", "first intervention", "per 10 y", "first limit", "crossing AL", "peak Q kN",
                             "max p kPa")
    if profile:
        head += ("first rail profile intervention", "shift d")
    at = next((r["rail_profile_at_common_mgt"] for r in doc["scenarios"] if r.get("rail_profile_at_common_mgt")), None)
    if at is not None:
        head += (f"nose dh mm @{at['mgt']:g} MGT", "nose RCF")
    rows = [head]
    for r in doc["scenarios"]:
        fl = r["first_limit"]
        row: tuple[str, ...] = (
            r["name"], f"{r['first_intervention_kind'] or '-'} {r['first_intervention_date'] or ''}".strip(),
            f"{r['interventions_per_10_years']:g}", f"{fl['name']} {fl['reached_date']['p50']}" if fl else "none",
            r["crossing_limit_date"] or "not reached", f"{r['peak_contact_force_kn']:.0f}",
            f"{r['max_ballast_pressure_kpa']:.0f}")
        if profile:
            kind, date = r.get("first_profile_intervention_kind"), r.get("first_profile_intervention_date")
            shift = r.get("first_profile_intervention_shift_days")
            row += (f"{kind} {date}" if kind else "none", "-" if shift is None else f"{shift:+d}")
        if at is not None:
            nose = (r.get("rail_profile_at_common_mgt") or {}).get("crossing_nose") or {}
            row += tuple("-" if nose.get(k) is None else f"{nose[k]:.3f}" for k in ("height_loss_mm", "rcf_index"))
        rows.append(row)
    w = [max(len(str(row[i])) for row in rows) for i in range(len(head))]
    return "\n".join("  ".join(str(c).ljust(w[i]) for i, c in enumerate(row)) for row in rows)
