"""The twin's rerun recording: turnout plan, stiffness, passages, profiles, crossing, forecast.

A :class:`TwinRecording` owns its own :class:`rerun.RecordingStream` (never the
global one) and takes plain numbers, numpy arrays and strings, so the ROS bridge,
a notebook and the tests call it the same way. Times are integer nanoseconds since
the epoch (the message stamp) on the timestamp timeline ``sim_time``; passage-driven
state also carries the sequence timeline ``passage`` and forecasts the sequence
``forecast`` (the forecast run index). SI inside; what is displayed is in mm,
kN/mm, kN and km/h, with the unit in the entity or label name.

Entity paths (``<end>`` is a channel id such as ``B047-cess``):

- ``plan/...`` (static layout, then ``plan/stiffness``, ``plan/voids``, ``plan/changes`` per estimate)
- ``stiffness/<end>`` kN/mm and ``stiffness_fit/displacement_error_pct`` over time
- ``stiffness_profile/<side>/...`` kN/mm against x, with +-2 sigma bars
- ``displacement/<end>`` mm (mean over the axles of a passage), ``trains/speed_kmh``
- ``passage/displacement/...`` the last passage's displacement against x
- ``profiles/<rail>/<position>`` CALIPRI sections (lateral y, vertical z, mm)
- ``crossing/change/...``, ``crossing/trajectory/...``, ``crossing_state/...`` scalars
- ``forecast/settlement/...``, ``forecast/crossing/{change,contact_force}/...``,
  ``forecast_horizon/{max_settlement_mm,crossing_change_mm,peak_contact_force_kn}``
- ``log`` the text log

x-y plots are drawn in rerun 2D views in plot frames with their own axes (see
:mod:`turnout_twin.viz.plot2d`); the values to read back are the scalars and labels.
"""
from __future__ import annotations

import math
import re
import threading
from collections import defaultdict
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from turnout_twin.config import SIDES, Turnout

from .errors import VizError
from .plot2d import (AXIS_COLOR, GRID_COLOR, PLOT_AXIS_RADIUS, PLOT_GAP, PLOT_HEIGHT, PLOT_LINE_RADIUS,
                     PLOT_POINT_RADIUS, Frame, colormap, nice_range)

__all__ = ["TwinRecording", "read_rrd", "APPLICATION_ID", "SIM_TIME", "PASSAGE", "FORECAST", "LOOPBACK"]

APPLICATION_ID = "turnout_twin"
SIM_TIME = "sim_time"          # timestamp timeline: the message stamps (ns since the epoch)
PASSAGE = "passage"            # sequence: passages fused so far / passage number
FORECAST = "forecast"          # sequence: forecast run index
LOOPBACK = "127.0.0.1"         # the only address serve() binds to

KN_PER_MM = 1e6   # N/m
MM = 1e3          # m -> mm
KN = 1e-3         # N -> kN
KMH = 3.6         # m/s -> km/h

# Plan view, metres. Drawing sizes only, not model inputs.
RAIL_RADIUS_M = 0.035          # half a rail head (~70 mm) so the rails read as rails at full zoom-out
OUTLINE_RADIUS_M = 0.01        # bearer outlines
CHANNEL_INSET_M = 0.3          # sensors are drawn this far in from the bearer end (geophones sit near the end)
LEGEND_GAP_M = 1.0             # colour bar below the longest bearer
LEGEND_LENGTH_M = 12.0
LEGEND_STEPS = 24
DEGENERATE_RANGE = 0.5         # uniform config stiffness: colour range +-50 % around it
UNOBSERVED_ALPHA = 90          # bearer ends without a usable channel keep the prior: drawn faded
NEAR_CROSSING_BEARERS = 3      # settlement curves drawn for the bearers nearest the crossing nose

VOID_COLOR = (230, 40, 40, 255)
CHANGE_COLOR = (255, 150, 0, 255)
RAIL_COLOR = (190, 190, 200, 255)
BEARER_COLOR = (120, 120, 120, 255)
MUTED_COLOR = (110, 110, 110, 160)
# matplotlib tab:blue / tab:orange, as in the HTML report
SIDE_COLORS = {"cess": (31, 119, 180, 255), "6ft": (255, 127, 14, 255)}
# matplotlib tab10, for profiles (one colour per scanned section, in order of first appearance)
PALETTE = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
           (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207)]

_PATH_PART = re.compile(r"[^A-Za-z0-9_\-]")


def _part(text: str) -> str:
    """An entity path part from free text (rail names...): letters, digits, '_' and '-'."""
    return _PATH_PART.sub("_", str(text)) or "_"


def _pos_part(position_m: float) -> str:
    """Entity path part of a longitudinal position: ``0150mm``, ``m0100mm`` for -100 mm."""
    mm = float(position_m) * MM
    return f"{'m' if mm < 0 else ''}{abs(mm):04.0f}mm"


class TwinRecording:
    """A rerun recording of one twin run.

    Parameters
    ----------
    turnout:
        The turnout config: layout, channels, crossing, and the colour range of the
        stiffness (min/max of its trackbed stiffness).
    recording_id:
        rerun recording id; pass one for a deterministic id (default: random).
    rrd_path, serve_port:
        Shorthands for :meth:`save` / :meth:`serve` before anything else is sent.
    send_blueprint:
        Send :meth:`blueprint` as the active and default layout.

    Sinks are set before logging: until the first sink is attached rerun buffers what
    is logged and hands it to that sink, so ``save()`` right after construction keeps
    everything. Changing sinks after logging would lose data and raises VizError.
    Without any sink the data stays in memory (rerun's buffer) until one is attached.
    Every method is thread-safe (one lock; rerun's time context is per thread and is
    set at the start of each call).
    """

    def __init__(self, turnout: Turnout, *, recording_id: str | None = None, rrd_path: str | Path | None = None,
                 serve_port: int | None = None, send_blueprint: bool = True) -> None:
        self.turnout = turnout
        self._rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
        # wall-clock log_time would be a second, meaningless timeline in a replay
        self._rec.set_log_time_enabled(False)
        self._lock = threading.RLock()
        self._sinks: list[Any] = []
        self._send_blueprint = send_blueprint
        self._logged = False
        self._closed = False
        self._uri: str | None = None
        self._passages: dict[str, int] = {}
        self._forecasts = 0
        self._styled: set[str] = set()
        self._flags: dict[str, set[str]] = {"void": set(), "change": set()}
        self._profile_keys: dict[str, int] = {}
        self._profile_box: list[float] | None = None
        k = np.asarray(turnout.trackbed_stiffness_n_per_m, dtype=float) / KN_PER_MM
        lo, hi = float(k.min()), float(k.max())
        if hi <= lo * (1 + 1e-9):
            lo, hi = lo * (1 - DEGENERATE_RANGE), hi * (1 + DEGENERATE_RANGE)
        self.stiffness_range_kn_per_mm = (lo, hi)
        # plan geometry: y across the track, towards the 6ft (diverging) side; the shortest
        # bearer is centred on the track, longer ones reach further towards the 6ft side
        self._y_cess_end = -0.5 * float(np.min(turnout.bearer_length_m))
        if rrd_path is not None:
            self._sinks.append(rr.FileSink(str(rrd_path)))
        if serve_port is not None:
            self._sinks.append(rr.GrpcServerSink(LOOPBACK, int(serve_port)))
            self._uri = self._sinks[-1].uri
        if self._sinks:
            self._rec.set_sinks(*self._sinks)
        if send_blueprint:
            self._rec.send_blueprint(self.blueprint())

    # ------------------------------------------------------------------ sinks

    @property
    def recording_id(self) -> str:
        return self._rec.get_recording_id()

    @property
    def stream(self) -> rr.RecordingStream:
        """The underlying rerun stream (for anything this class does not cover)."""
        return self._rec

    @property
    def uri(self) -> str | None:
        """The gRPC URI a viewer connects to after :meth:`serve` (``rerun+http://127.0.0.1:PORT/proxy``)."""
        return self._uri

    def _add_sink(self, sink: Any) -> None:
        with self._lock:
            if self._closed:
                raise VizError("the recording is closed")
            if self._logged and self._sinks:
                raise VizError("save()/serve() after logging started would lose data: attach every sink before "
                               "the first log_* call (or pass rrd_path=/serve_port= to TwinRecording)")
            self._sinks.append(sink)
            self._rec.set_sinks(*self._sinks)
            if self._send_blueprint and len(self._sinks) > 1:
                # set_sinks replaced the earlier sinks: the new set gets the layout again
                self._rec.send_blueprint(self.blueprint())

    def save(self, path: str | Path) -> Path:
        """Write the recording to an .rrd file (a rerun FileSink; the buffered data goes in first)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        self._add_sink(rr.FileSink(str(path)))
        return path

    def serve(self, port: int = 9876) -> str:
        """Serve the recording over gRPC on 127.0.0.1 only; return the URI for ``rerun URI``.

        Uses ``rr.GrpcServerSink(bind_ip="127.0.0.1", port=port)``: the server buffers the
        data for late viewers. ``RecordingStream.serve_grpc`` is not used because it takes
        no bind address.
        """
        sink = rr.GrpcServerSink(LOOPBACK, int(port))
        self._add_sink(sink)
        self._uri = sink.uri
        return self._uri

    def flush(self, timeout_s: float = 10.0) -> None:
        """Push everything logged so far to the sinks."""
        with self._lock:
            if not self._closed:
                self._rec.flush(timeout_sec=timeout_s)

    def close(self) -> None:
        """Flush and close every sink (an .rrd gets its footer; a gRPC server stops). Idempotent."""
        with self._lock:
            if self._closed:
                return
            self._rec.flush(timeout_sec=30.0)
            self._rec.disconnect()
            self._closed = True

    def __enter__(self) -> "TwinRecording":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --------------------------------------------------------------- helpers

    def _begin(self, time_ns: int | None, **sequences: int) -> None:
        """Set this thread's times for the next log calls (the rerun time context is per thread)."""
        if self._closed:
            raise VizError("the recording is closed")
        self._logged = True
        self._rec.reset_time()
        if time_ns is not None:
            self._rec.set_time(SIM_TIME, timestamp=np.datetime64(int(time_ns), "ns"))
        for name, value in sequences.items():
            self._rec.set_time(name, sequence=int(value))

    def _log(self, path: str, *archetypes: Any, static: bool = False) -> None:
        self._rec.log(path, *archetypes, static=static)

    def _clear(self, path: str) -> None:
        self._rec.log(path, rr.Clear(recursive=False))

    def _text(self, text: str, level: str = "INFO") -> None:
        self._log("log", rr.TextLog(text, level=level))

    def _frame(self, path: str, frame: Frame, title: str, x_label: str) -> None:
        """Axes, grid, tick labels, title and x label of one plot frame under ``path``."""
        strips, pos, labels = frame.axes()
        s = frame.scale
        self._log(f"{path}/axes/frame", rr.LineStrips2D(strips, radii=PLOT_AXIS_RADIUS * s, colors=AXIS_COLOR,
                                                        draw_order=1.0))
        self._log(f"{path}/axes/grid", rr.LineStrips2D(frame.grid(), radii=0.5 * PLOT_AXIS_RADIUS * s,
                                                       colors=GRID_COLOR, draw_order=0.5))
        self._log(f"{path}/axes/ticks", rr.Points2D(pos, radii=0.01 * s, colors=AXIS_COLOR, labels=labels,
                                                    show_labels=True))
        self._log(f"{path}/axes/title", rr.Points2D([frame.title_pos(), frame.x_label_pos()], radii=0.01 * s,
                                                    colors=(230, 230, 230, 255), labels=[title, x_label],
                                                    show_labels=True))

    def _x_range(self, *extra: np.ndarray) -> tuple[float, float]:
        xs = [np.asarray(self.turnout.bearer_x_m, dtype=float)] + [np.asarray(e, dtype=float).ravel() for e in extra]
        x = np.concatenate(xs)
        x = x[np.isfinite(x)]
        return nice_range(float(x.min()), float(x.max()), 8)

    def _half(self, b: int, side_index: int) -> tuple[float, float]:
        """y extent of one bearer end's half of the bearer (cess: end to track centre)."""
        y0, y1 = self._y_cess_end, self._y_cess_end + float(self.turnout.bearer_length_m[b])
        return (y0, 0.0) if side_index == 0 else (0.0, y1)

    def _half_boxes(self, ends: list[tuple[int, int]], pad: float) -> tuple[np.ndarray, np.ndarray]:
        centers, sizes = [], []
        for b, s in ends:
            y0, y1 = self._half(b, s)
            centers.append([float(self.turnout.bearer_x_m[b]), 0.5 * (y0 + y1)])
            sizes.append([float(self.turnout.bearer_width_m[b]) + 2 * pad, (y1 - y0) + 2 * pad])
        return np.array(centers, float).reshape(-1, 2), np.array(sizes, float).reshape(-1, 2)

    # ---------------------------------------------------------------- layout

    def log_layout(self) -> None:
        """The turnout in plan (static): bearers, rails, crossing nose, sensor channels, colour bar."""
        t = self.turnout
        with self._lock:
            self._begin(None)
            x = np.asarray(t.bearer_x_m, dtype=float)
            length = np.asarray(t.bearer_length_m, dtype=float)
            centers = np.stack([x, self._y_cess_end + 0.5 * length], axis=1)
            sizes = np.stack([np.asarray(t.bearer_width_m, dtype=float), length], axis=1)
            self._log("plan/bearers", rr.Boxes2D(centers=centers, sizes=sizes, labels=list(t.bearer_ids),
                                                 show_labels=False, colors=BEARER_COLOR, radii=OUTLINE_RADIUS_M,
                                                 draw_order=3.0), static=True)
            x0 = float(x[0] - t.bearer_width_m[0])
            x1 = float(x[-1] + t.bearer_width_m[-1])
            g = 0.5 * t.rail_gauge_m
            self._log("plan/rails", rr.LineStrips2D([[[x0, -g], [x1, -g]], [[x0, g], [x1, g]]],
                                                    labels=["cess rail", "6ft rail"], show_labels=True,
                                                    colors=RAIL_COLOR, radii=RAIL_RADIUS_M, draw_order=4.0),
                      static=True)
            if t.crossing is not None:
                c = t.crossing
                self._log("plan/crossing", rr.Points2D(
                    [[c.nose_x_m, g], [c.transition_x_m, g]], radii=[0.12, 0.06], colors=[VOID_COLOR, RAIL_COLOR],
                    labels=[f"crossing nose ({c.nose_bearer})", "transition"], show_labels=True, draw_order=6.0),
                    static=True)
            if t.channels:
                pos, labels = [], []
                for ch in t.channels:
                    y0, y1 = self._half(ch.bearer_index, ch.side_index)
                    pos.append([float(x[ch.bearer_index]), y0 + CHANNEL_INSET_M if ch.side_index == 0
                                else y1 - CHANNEL_INSET_M])
                    labels.append(ch.id)
                self._log("plan/channels", rr.Points2D(pos, radii=0.07, colors=(255, 255, 255, 255), labels=labels,
                                                       show_labels=True, draw_order=5.0), static=True)
            self._log_legend()
            for ch in t.channels:
                self._scalar_style(f"stiffness/{ch.id}", f"{ch.id}, kN/mm", SIDE_COLORS.get(ch.side))
                self._scalar_style(f"displacement/{ch.id}", f"{ch.id}, mm", SIDE_COLORS.get(ch.side))
            self._log("log", rr.TextLog(f"turnout {t.name}: {t.n_bearers} bearers, {len(t.channels)} channels, "
                                        f"stiffness colour range {self.stiffness_range_kn_per_mm[0]:.1f}-"
                                        f"{self.stiffness_range_kn_per_mm[1]:.1f} kN/mm", level="INFO"), static=True)

    def _scalar_style(self, path: str, name: str, color: tuple | None) -> None:
        if path in self._styled:
            return
        self._styled.add(path)
        kw = {"colors": [color]} if color else {}
        self._log(path, rr.SeriesLines(names=name, **kw), static=True)
        self._log(path, rr.SeriesPoints(names=name, marker_sizes=2.0, **kw), static=True)

    def _log_legend(self) -> None:
        lo, hi = self.stiffness_range_kn_per_mm
        x0 = float(self.turnout.bearer_x_m[0])
        y = self._y_cess_end + float(np.max(self.turnout.bearer_length_m)) + LEGEND_GAP_M
        edges = np.linspace(x0, x0 + LEGEND_LENGTH_M, LEGEND_STEPS + 1)
        values = np.linspace(lo, hi, LEGEND_STEPS)
        strips = [[[edges[i], y], [edges[i + 1], y]] for i in range(LEGEND_STEPS)]
        colors = colormap(values, lo, hi)
        self._log("plan/legend/colour_bar", rr.LineStrips2D(strips, colors=colors, radii=0.15), static=True)
        self._log("plan/legend/labels", rr.Points2D(
            [[edges[0], y + 0.45], [edges[-1], y + 0.45], [edges[-1] + 6.0, y], [edges[-1] + 14.0, y]],
            radii=[0.01, 0.01, 0.15, 0.15], colors=[AXIS_COLOR, AXIS_COLOR, VOID_COLOR, CHANGE_COLOR],
            labels=[f"{lo:.1f} kN/mm", f"{hi:.1f} kN/mm trackbed stiffness", "void suspected", "change flagged"],
            show_labels=True), static=True)

    # ------------------------------------------------------------- stiffness

    def log_stiffness(self, time_ns: int, bearer_ids: Sequence[str], sides: Sequence[str], x_m, stiffness_n_per_m,
                      std_n_per_m, observed, void_suspected, change_flagged, passages_used: int,
                      error_pct: float) -> None:
        """One stiffness estimate (one entry per bearer end, as in StiffnessEstimate.msg).

        Colours the plan's bearer ends, marks voids and flagged changes, redraws the
        stiffness profile (kN/mm vs x, +-2 sigma) and adds the scalars
        ``stiffness/<end>`` of every instrumented or observed end.

        Raises
        ------
        VizError
            Arrays of different lengths or an unknown side.
        """
        n = len(bearer_ids)
        ids = [str(b) for b in bearer_ids]
        sides = [str(s) for s in sides]
        x = _vec("x_m", x_m, n)
        k = _vec("stiffness_n_per_m", stiffness_n_per_m, n) / KN_PER_MM
        sd = _vec("std_n_per_m", std_n_per_m, n) / KN_PER_MM
        obs = _vec("observed", observed, n, bool)
        void = _vec("void_suspected", void_suspected, n, bool)
        change = _vec("change_flagged", change_flagged, n, bool)
        if len(sides) != n:
            raise VizError(f"sides: expected {n} entries (one per bearer end), got {len(sides)}")
        bad = sorted(set(sides) - set(SIDES))
        if bad:
            raise VizError(f"sides: expected 'cess' or '6ft', got {bad[0]!r}")
        side_idx = np.array([SIDES.index(s) for s in sides], dtype=int)
        ends = [f"{b}-{s}" for b, s in zip(ids, sides)]
        index = {bid: i for i, bid in enumerate(self.turnout.bearer_ids)}
        with self._lock:
            self._begin(time_ns, **{PASSAGE: int(passages_used)})
            # plan: each bearer end as a thick bar of its half, coloured by stiffness
            lo, hi = self.stiffness_range_kn_per_mm
            rgb = colormap(k, lo, hi)
            strips, colors, radii, labels, plan_ends, voids, changes = [], [], [], [], [], [], []
            for i in range(n):
                b = index.get(ids[i])
                if b is None:
                    continue   # not a bearer of this layout (approach track): profile only
                w = 0.5 * float(self.turnout.bearer_width_m[b])
                y0, y1 = self._half(b, side_idx[i])
                xb = float(self.turnout.bearer_x_m[b])
                # the bar's round caps add its radius at both ends: shorten by it
                strips.append([[xb, y0 + w], [xb, max(y0 + w, y1 - w)]])
                colors.append((*rgb[i], 255 if obs[i] else UNOBSERVED_ALPHA))
                radii.append(w)
                labels.append(f"{ends[i]} {k[i]:.1f} kN/mm")
                plan_ends.append((b, side_idx[i]))
                if void[i]:
                    voids.append((i, (b, side_idx[i])))
                if change[i]:
                    changes.append((i, (b, side_idx[i])))
            self._log("plan/stiffness", rr.LineStrips2D(strips, colors=colors, radii=radii, labels=labels,
                                                        show_labels=False, draw_order=2.0))
            for name, marked, color, pad, text in (("voids", voids, VOID_COLOR, 0.06, "void?"),
                                                   ("changes", changes, CHANGE_COLOR, 0.12, "changed")):
                if marked:
                    c, s = self._half_boxes([e for _, e in marked], pad)
                    self._log(f"plan/{name}", rr.Boxes2D(centers=c, sizes=s, colors=color, radii=0.03,
                                                         labels=[f"{ends[i]} {text}" for i, _ in marked],
                                                         show_labels=True, draw_order=7.0))
                else:
                    self._clear(f"plan/{name}")
            self._log_stiffness_profile(x, k, sd, obs, void, side_idx, ends)
            for i in range(n):
                if obs[i] or ends[i] in self._channel_ids():
                    self._scalar_style(f"stiffness/{ends[i]}", f"{ends[i]}, kN/mm", SIDE_COLORS[sides[i]])
                    self._log(f"stiffness/{ends[i]}", rr.Scalars(float(k[i])))
            if math.isfinite(float(error_pct)):
                self._scalar_style("stiffness_fit/displacement_error_pct", "displacement error, %", None)
                self._log("stiffness_fit/displacement_error_pct", rr.Scalars(float(error_pct)))
            self._log_flags(ends, void, change, passages_used, error_pct)

    def _channel_ids(self) -> set[str]:
        return {c.id for c in self.turnout.channels}

    def _log_flags(self, ends: list[str], void: np.ndarray, change: np.ndarray, passages_used: int,
                   error_pct: float) -> None:
        v = {e for e, f in zip(ends, void) if f}
        c = {e for e, f in zip(ends, change) if f}
        new_v, new_c = v - self._flags["void"], c - self._flags["change"]
        self._flags = {"void": v, "change": c}
        text = (f"stiffness estimate: {passages_used} passages, displacement error {float(error_pct):.2f} %, "
                f"voids suspected: {', '.join(sorted(v)) or 'none'}; change flagged: {', '.join(sorted(c)) or 'none'}")
        self._text(text, "WARN" if new_v or new_c else "INFO")

    def _log_stiffness_profile(self, x, k, sd, obs, void, side_idx, ends) -> None:
        cfg_k = np.asarray(self.turnout.trackbed_stiffness_n_per_m, dtype=float) / KN_PER_MM
        top = np.nanmax(np.concatenate([cfg_k.ravel(), k + 2 * sd])) if k.size else float(cfg_k.max())
        yr = nice_range(0.0, float(top))
        xr = self._x_range(x)
        for s, side in enumerate(SIDES):
            root = f"stiffness_profile/{side}"
            f = Frame(xr, yr, top=s * (PLOT_HEIGHT + PLOT_GAP))
            self._frame(root, f, f"trackbed stiffness, kN/mm: {side}", "x along the turnout, m")
            self._log(f"{root}/config", rr.LineStrips2D([f.to_view(self.turnout.bearer_x_m, cfg_k[:, s])],
                                                        colors=MUTED_COLOR, radii=PLOT_AXIS_RADIUS,
                                                        labels=["config"], show_labels=False, draw_order=2.0))
            m = side_idx == s
            if not m.any():
                for part in ("estimate", "two_sigma", "voids"):
                    self._clear(f"{root}/{part}")
                continue
            xs, ks, sds, os_, vs = x[m], k[m], sd[m], obs[m], void[m]
            names = [e for e, keep in zip(ends, m) if keep]
            color = SIDE_COLORS[side]
            pts = f.to_view(xs, ks)
            self._log(f"{root}/estimate", rr.Points2D(
                pts, colors=[color if o else MUTED_COLOR for o in os_],
                radii=[PLOT_POINT_RADIUS if o else 0.5 * PLOT_POINT_RADIUS for o in os_],
                labels=[f"{e} {kk:.1f} +- {2 * ss:.1f} kN/mm" for e, kk, ss in zip(names, ks, sds)],
                show_labels=False, draw_order=5.0))
            bars = [f.to_view([xx, xx], [max(kk - 2 * ss, yr[0]), min(kk + 2 * ss, yr[1])])
                    for xx, kk, ss in zip(xs, ks, sds)]
            self._log(f"{root}/two_sigma", rr.LineStrips2D(bars, colors=[color if o else MUTED_COLOR for o in os_],
                                                           radii=PLOT_LINE_RADIUS, draw_order=4.0))
            if vs.any():
                self._log(f"{root}/voids", rr.Points2D(pts[vs], radii=2.2 * PLOT_POINT_RADIUS, colors=VOID_COLOR,
                                                       labels=[f"{e} void?" for e, v in zip(names, vs) if v],
                                                       show_labels=True, draw_order=3.0))
            else:
                self._clear(f"{root}/voids")

    # -------------------------------------------------------------- passages

    def log_passage(self, time_ns: int, passage_id: str, speed_m_per_s: float, channel_ids: Sequence[str],
                    channel_x_m, channel_status: Sequence[str], displacement_m, axle_loads_n) -> int:
        """One train passage: mean displacement per channel (mm), displacement vs x, speed, a log line.

        ``displacement_m`` is the per-axle peak-to-trough (C, A); a flat channel-major array
        of C * A values (Passage.msg) is accepted. A passage id seen before keeps its
        number on the ``passage`` timeline. Returns that number (1 for the first passage).

        Raises
        ------
        VizError
            Inconsistent array lengths.
        """
        c = len(channel_ids)
        ids = [str(i) for i in channel_ids]
        status = [str(s) for s in channel_status]
        loads = np.asarray(axle_loads_n, dtype=float).ravel()
        a = loads.size
        d = np.asarray(displacement_m, dtype=float)
        if d.ndim == 1 and d.size == c * a:
            d = d.reshape(c, a)
        if d.shape != (c, a):
            raise VizError(f"displacement_m: expected shape ({c}, {a}) (channels x axles) or {c * a} "
                           f"channel-major values, got {d.shape}")
        xs = _vec("channel_x_m", channel_x_m, c)
        if len(status) != c:
            raise VizError(f"channel_status: expected {c} entries, got {len(status)}")
        with self._lock:
            number = self._passages.setdefault(str(passage_id), len(self._passages) + 1)
            self._begin(time_ns, **{PASSAGE: number})
            ok = np.array([s == "ok" for s in status], dtype=bool)
            d_mm = np.where(ok[:, None], d * MM, np.nan)
            fin = np.isfinite(d_mm)
            count = fin.sum(axis=1)
            mean = np.where(count > 0, np.where(fin, d_mm, 0.0).sum(axis=1) / np.maximum(count, 1), np.nan)
            for i, ch in enumerate(ids):
                if math.isfinite(mean[i]):
                    side = ch.rsplit("-", 1)[-1]
                    self._scalar_style(f"displacement/{ch}", f"{ch}, mm", SIDE_COLORS.get(side))
                    self._log(f"displacement/{ch}", rr.Scalars(float(mean[i])))
            kmh = float(speed_m_per_s) * KMH
            if math.isfinite(kmh):
                self._scalar_style("trains/speed_kmh", "speed, km/h", None)
                self._log("trains/speed_kmh", rr.Scalars(kmh))
            self._log_passage_plot(passage_id, kmh, ids, xs, ok, status, d_mm, mean, a)
            bad = [f"{ch} ({s})" for ch, s in zip(ids, status) if s != "ok"]
            load = f", mean axle load {np.mean(loads) * KN:.0f} kN" if a else ""
            self._text(f"passage {passage_id}: {kmh:.1f} km/h, {a} axles{load}, {int(ok.sum())}/{c} channels ok"
                       + (f"; not used: {', '.join(bad)}" if bad else ""), "WARN" if bad else "INFO")
            return number

    def _log_passage_plot(self, passage_id, kmh, ids, xs, ok, status, d_mm, mean, a) -> None:
        root = "passage/displacement"
        top = float(np.nanmax(d_mm)) if np.isfinite(d_mm).any() else 1.0
        f = Frame(self._x_range(xs), nice_range(0.0, top))
        self._frame(root, f, f"bearer displacement, mm (peak-to-trough): passage {passage_id}, {kmh:.1f} km/h",
                    "x along the turnout, m")
        fin = np.isfinite(d_mm)
        if fin.any():
            ci, ai = np.nonzero(fin)
            self._log(f"{root}/axles", rr.Points2D(f.to_view(xs[ci], d_mm[ci, ai]), radii=0.35 * PLOT_POINT_RADIUS,
                                                   colors=MUTED_COLOR, draw_order=3.0))
        else:
            self._clear(f"{root}/axles")
        good = np.isfinite(mean)
        colors = [SIDE_COLORS.get(ch.rsplit("-", 1)[-1], AXIS_COLOR) for ch in ids]
        if good.any():
            self._log(f"{root}/mean", rr.Points2D(
                f.to_view(xs[good], mean[good]), radii=PLOT_POINT_RADIUS,
                colors=[c for c, g in zip(colors, good) if g],
                labels=[f"{ch} {m:.3f} mm" for ch, m, g in zip(ids, mean, good) if g], show_labels=False,
                draw_order=5.0))
        else:
            self._clear(f"{root}/mean")
        if (~ok).any():
            self._log(f"{root}/not_used", rr.Points2D(
                f.to_view(xs[~ok], np.zeros(int((~ok).sum()))), radii=PLOT_POINT_RADIUS, colors=VOID_COLOR,
                labels=[f"{ch}: {s}" for ch, s, o in zip(ids, status, ok) if not o], show_labels=True,
                draw_order=6.0))
        else:
            self._clear(f"{root}/not_used")

    # ------------------------------------------------------ profiles, crossing

    def log_profile(self, time_ns: int, rail: str, position_m: float, y_m, z_m) -> str:
        """One CALIPRI section as a line strip (lateral y, vertical z, mm, z up); returns its entity path.

        Each rail and position has its own entity (``profiles/<rail>/<position>``), so a
        new scan of a section replaces the previous one at later times.
        """
        y = np.asarray(y_m, dtype=float).ravel() * MM
        z = np.asarray(z_m, dtype=float).ravel() * MM
        if y.shape != z.shape:
            raise VizError(f"y_m and z_m: expected the same length, got {y.size} and {z.size}")
        path = f"profiles/{_part(rail)}/{_pos_part(position_m)}"
        with self._lock:
            self._begin(time_ns)
            fin = np.isfinite(y) & np.isfinite(z)
            key = self._profile_keys.setdefault(path, len(self._profile_keys))
            if fin.any():
                box = [float(y[fin].min()), float(y[fin].max()), float(z[fin].min()), float(z[fin].max())]
                b = self._profile_box
                self._profile_box = box if b is None else [min(b[0], box[0]), max(b[1], box[1]),
                                                           min(b[2], box[2]), max(b[3], box[3])]
            label = f"{rail} at {float(position_m) * MM:.0f} mm"
            # 1 view unit = 1 mm, z flipped: the drawing keeps the rail's shape and never moves
            f0 = Frame.equal((0.0, 1.0), (0.0, 1.0))
            self._log(path, rr.LineStrips2D([f0.to_view(y[fin], z[fin])], labels=[label], show_labels=False,
                                            colors=PALETTE[key % len(PALETTE)], radii=0.12, draw_order=5.0))
            if self._profile_box is not None:
                y0, y1, z0, z1 = self._profile_box
                frame = Frame.equal(nice_range(y0, y1), nice_range(z0, z1))
                self._frame("profiles/frame", frame, "rail profiles (CALIPRI), z, mm", "lateral y, mm")
            return path

    def log_crossing(self, time_ns: int, section_position_m, vertical_change_m, dip_depth_m: float,
                     dip_length_m: float, trajectory_x_m, trajectory_z_m) -> None:
        """Crossing geometry state: vertical change per section, wheel trajectory, equivalent dip."""
        pos = np.asarray(section_position_m, dtype=float).ravel()
        dz = _vec("vertical_change_m", vertical_change_m, pos.size) * MM
        tx = np.asarray(trajectory_x_m, dtype=float).ravel()
        tz = _vec("trajectory_z_m", trajectory_z_m, tx.size) * MM
        with self._lock:
            self._begin(time_ns)
            order = np.argsort(pos, kind="stable")
            p, v = pos[order], dz[order]
            fin = np.isfinite(v)
            lo = float(np.nanmin(v)) if fin.any() else -1.0
            hi = float(np.nanmax(v)) if fin.any() else 0.0
            f = Frame(nice_range(float(p.min()) if p.size else 0.0, float(p.max()) if p.size else 1.0),
                      nice_range(lo, hi, include_zero=True))
            self._frame("crossing/change", f, "vertical change vs reference scan, mm (negative: lowered)",
                        "position from the crossing nose tip, m")
            if fin.any():
                self._log("crossing/change/sections", rr.Points2D(
                    f.to_view(p[fin], v[fin]), radii=PLOT_POINT_RADIUS, colors=SIDE_COLORS["6ft"],
                    labels=[f"{pp:.3f} m: {vv:+.3f} mm" for pp, vv in zip(p[fin], v[fin])], show_labels=False,
                    draw_order=5.0))
                self._log("crossing/change/line", rr.LineStrips2D([f.to_view(p[fin], v[fin])], radii=PLOT_LINE_RADIUS,
                                                                  colors=SIDE_COLORS["6ft"], draw_order=4.0))
            tf = np.isfinite(tx) & np.isfinite(tz)
            g = Frame(nice_range(float(tx[tf].min()) if tf.any() else 0.0, float(tx[tf].max()) if tf.any() else 1.0),
                      nice_range(float(tz[tf].min()) if tf.any() else -1.0, float(tz[tf].max()) if tf.any() else 0.0),
                      top=PLOT_HEIGHT + PLOT_GAP)
            title = (f"wheel trajectory over wing rail and nose, z, mm: equivalent dip {float(dip_depth_m) * MM:.2f} mm"
                     f" over {float(dip_length_m):.2f} m")
            self._frame("crossing/trajectory", g, title, "position from the crossing nose tip, m")
            if tf.any():
                self._log("crossing/trajectory/wheel", rr.LineStrips2D([g.to_view(tx[tf], tz[tf])],
                                                                       radii=PLOT_LINE_RADIUS, colors=(44, 160, 44),
                                                                       draw_order=4.0))
            if math.isfinite(float(dip_depth_m)):
                self._scalar_style("crossing_state/dip_depth_mm", "equivalent dip depth, mm", None)
                self._log("crossing_state/dip_depth_mm", rr.Scalars(float(dip_depth_m) * MM))
            if fin.any():
                worst = float(v[np.nanargmax(np.abs(v))])
                self._scalar_style("crossing_state/max_vertical_change_mm", "largest vertical change, mm", None)
                self._log("crossing_state/max_vertical_change_mm", rr.Scalars(worst))
            else:
                worst = float("nan")
            self._text(f"crossing: {int(fin.sum())} sections, largest vertical change {worst:+.3f} mm, "
                       f"equivalent dip {float(dip_depth_m) * MM:.2f} mm over {float(dip_length_m):.2f} m")

    # -------------------------------------------------------------- forecast

    def log_forecast(self, time_ns: int, mgt, bearer_ids: Sequence[str], bearer_x_m, settlement_m,
                     settlement_p05_m, settlement_p95_m, crossing_change_m, crossing_change_p05_m,
                     crossing_change_p95_m, peak_contact_force_n) -> int:
        """One forecast: settlement and crossing curves with bands vs MGT, Q vs MGT, horizon scalars.

        Settlement arrays are (S, B) (steps x bearers); the flat bearer-major layout of
        Forecast.msg (index ``b * S + s``) is accepted. Each call replaces the curves
        drawn by the previous one and increments the ``forecast`` timeline; returns the run index.

        Raises
        ------
        VizError
            Inconsistent array lengths.
        """
        m = np.asarray(mgt, dtype=float).ravel()
        s_n, ids = m.size, [str(b) for b in bearer_ids]
        b_n = len(ids)
        bx = _vec("bearer_x_m", bearer_x_m, b_n)
        st, lo, hi = (_steps_by_bearers(name, a, s_n, b_n) * MM for name, a in (
            ("settlement_m", settlement_m), ("settlement_p05_m", settlement_p05_m),
            ("settlement_p95_m", settlement_p95_m)))
        cc, cl, ch = (_vec(name, a, s_n) * MM for name, a in (
            ("crossing_change_m", crossing_change_m), ("crossing_change_p05_m", crossing_change_p05_m),
            ("crossing_change_p95_m", crossing_change_p95_m)))
        q = _vec("peak_contact_force_n", peak_contact_force_n, s_n) * KN
        with self._lock:
            self._forecasts += 1
            run = self._forecasts
            self._begin(time_ns, **{FORECAST: run})
            if s_n == 0:
                self._text("forecast: no steps", "WARN")
                return run
            xr = nice_range(float(m.min()), float(m.max()))
            j_max = self._log_settlement(m, xr, ids, bx, st, lo, hi)
            self._log_band("forecast/crossing/change", Frame(xr, nice_range(0.0, _top(ch, cc), include_zero=True)),
                           m, cc, cl, ch, "crossing geometry change, mm (median, 5-95 %)", (214, 39, 40))
            self._log_band("forecast/crossing/contact_force",
                           Frame(xr, nice_range(0.0, _top(q)), top=PLOT_HEIGHT + PLOT_GAP),
                           m, q, None, None, "peak wheel-rail force Q (250 Hz), kN", (148, 103, 189))
            final = st[-1]
            if b_n and np.isfinite(final).any():
                self._scalar_style("forecast_horizon/max_settlement_mm", "max settlement at horizon, mm", None)
                self._log("forecast_horizon/max_settlement_mm", rr.Scalars(float(np.nanmax(final))))
            if math.isfinite(cc[-1]):
                self._scalar_style("forecast_horizon/crossing_change_mm", "crossing change at horizon, mm", None)
                self._log("forecast_horizon/crossing_change_mm", rr.Scalars(float(cc[-1])))
            if math.isfinite(q[-1]):
                self._scalar_style("forecast_horizon/peak_contact_force_kn", "Q at horizon, kN", None)
                self._log("forecast_horizon/peak_contact_force_kn", rr.Scalars(float(q[-1])))
            worst = (f"max settlement {float(final[j_max]):.2f} mm at {ids[j_max]}" if j_max is not None
                     else "no settlement")
            self._text(f"forecast {run}: {m[0]:.2f}-{m[-1]:.2f} MGT in {s_n} steps, {worst}, crossing change "
                       f"{cc[-1]:.2f} mm ({cl[-1]:.2f}-{ch[-1]:.2f}), Q {q[0]:.0f} -> {q[-1]:.0f} kN")
            return run

    def _log_settlement(self, m, xr, ids, bx, st, lo, hi) -> int | None:
        root = "forecast/settlement"
        f = Frame(xr, nice_range(0.0, _top(hi, st), include_zero=True))
        self._frame(root, f, "bearer settlement, mm (grey: every bearer; median and 5-95 % band)",
                    "traffic, MGT")
        final = st[-1]
        if not ids or not np.isfinite(final).any():
            for part in ("bearers", "max", "max_band", "near_crossing"):
                self._clear(f"{root}/{part}")
            return None
        self._log(f"{root}/bearers", rr.LineStrips2D([f.to_view(m, st[:, j]) for j in range(len(ids))],
                                                     labels=ids, show_labels=False, colors=MUTED_COLOR,
                                                     radii=0.5 * PLOT_AXIS_RADIUS, draw_order=2.0))
        j = int(np.nanargmax(final))
        self._log(f"{root}/max", rr.LineStrips2D([f.to_view(m, st[:, j])], labels=[f"{ids[j]} (max)"],
                                                 show_labels=True, colors=VOID_COLOR, radii=PLOT_LINE_RADIUS,
                                                 draw_order=5.0))
        self._log(f"{root}/max_band", rr.LineStrips2D(_band_strips(f, m, lo[:, j], hi[:, j]),
                                                      colors=(230, 40, 40, 110), radii=0.5 * PLOT_AXIS_RADIUS,
                                                      draw_order=4.0))
        near = self._near_crossing(bx)
        if near:
            self._log(f"{root}/near_crossing", rr.LineStrips2D(
                [f.to_view(m, st[:, i]) for i in near], labels=[f"{ids[i]} (crossing)" for i in near],
                show_labels=True, colors=[PALETTE[(2 + n) % len(PALETTE)] for n in range(len(near))],
                radii=0.6 * PLOT_LINE_RADIUS, draw_order=3.0))
        else:
            self._clear(f"{root}/near_crossing")
        return j

    def _near_crossing(self, bx: np.ndarray) -> list[int]:
        c = self.turnout.crossing
        if c is None or bx.size == 0:
            return []
        return sorted(np.argsort(np.abs(bx - c.nose_x_m), kind="stable")[:NEAR_CROSSING_BEARERS].tolist())

    def _log_band(self, root: str, f: Frame, m, med, lo, hi, title: str, color: tuple) -> None:
        self._frame(root, f, title, "traffic, MGT")
        fin = np.isfinite(med)
        self._log(f"{root}/median", rr.LineStrips2D([f.to_view(m[fin], med[fin])], colors=color,
                                                    radii=PLOT_LINE_RADIUS, draw_order=5.0))
        if lo is not None and hi is not None:
            self._log(f"{root}/band", rr.LineStrips2D(_band_strips(f, m, lo, hi), colors=(*color, 110),
                                                      radii=0.5 * PLOT_AXIS_RADIUS, draw_order=4.0))

    # ------------------------------------------------------------- blueprint

    def blueprint(self) -> rrb.Blueprint:
        """The layout an engineer opens: trackbed, forecast and crossing tabs above the text log."""
        trackbed = rrb.Vertical(
            rrb.Horizontal(
                rrb.Spatial2DView(origin="plan", name="Turnout plan: trackbed stiffness per bearer end"),
                rrb.Spatial2DView(origin="stiffness_profile", name="Stiffness profile, kN/mm (+-2 sigma)"),
                column_shares=[3, 2]),
            rrb.Horizontal(
                rrb.TimeSeriesView(origin="stiffness", name="Stiffness per instrumented bearer end, kN/mm"),
                rrb.TimeSeriesView(origin="displacement", name="Bearer displacement per passage, mm"),
                rrb.Vertical(
                    rrb.Spatial2DView(origin="passage", name="Last passage: displacement vs x, mm"),
                    rrb.TimeSeriesView(origin="trains", name="Train speed, km/h"),
                    rrb.TimeSeriesView(origin="stiffness_fit", name="Calibrated model vs measured displacement, %"),
                    row_shares=[2, 1, 1]),
            ),
            row_shares=[1, 1], name="Trackbed")
        forecast = rrb.Horizontal(
            rrb.Spatial2DView(origin="forecast/settlement", name="Settlement forecast, mm vs MGT"),
            rrb.Spatial2DView(origin="forecast/crossing", name="Crossing change, mm, and peak Q, kN, vs MGT"),
            rrb.Vertical(
                rrb.TimeSeriesView(origin="forecast_horizon", contents=["$origin/max_settlement_mm",
                                                                        "$origin/crossing_change_mm"],
                                   name="At the forecast horizon, mm"),
                rrb.TimeSeriesView(origin="forecast_horizon", contents=["$origin/peak_contact_force_kn"],
                                   name="Q at the forecast horizon, kN")),
            column_shares=[2, 2, 1], name="Forecast")
        crossing = rrb.Horizontal(
            rrb.Spatial2DView(origin="profiles", name="Rail profiles (CALIPRI), mm"),
            rrb.Spatial2DView(origin="crossing", name="Crossing geometry"),
            rrb.TimeSeriesView(origin="crossing_state", name="Crossing state, mm"),
            column_shares=[2, 2, 1], name="Crossing")
        return rrb.Blueprint(
            rrb.Vertical(rrb.Tabs(trackbed, forecast, crossing, active_tab=0),
                         rrb.TextLogView(origin="log", name="Log"), row_shares=[5, 1]),
            rrb.TimePanel(timeline=SIM_TIME),
            collapse_panels=False)


# ------------------------------------------------------------------ helpers

def _vec(name: str, value: Any, n: int, dtype: type = float) -> np.ndarray:
    a = np.asarray(value, dtype=dtype).ravel()
    if a.size != n:
        raise VizError(f"{name}: expected {n} values, got {a.size}")
    return a


def _steps_by_bearers(name: str, value: Any, s_n: int, b_n: int) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim == 1 and a.size == s_n * b_n:
        a = a.reshape(b_n, s_n).T     # Forecast.msg: bearer-major b * steps + s
    if a.shape != (s_n, b_n):
        raise VizError(f"{name}: expected shape ({s_n}, {b_n}) (steps x bearers) or {s_n * b_n} bearer-major "
                       f"values, got {a.shape}")
    return a


def _top(*arrays: np.ndarray) -> float:
    """Largest finite value of the arrays, at least a small positive number (an all-zero plot keeps a range)."""
    vals = [float(np.nanmax(a)) for a in arrays if np.size(a) and np.isfinite(a).any()]
    top = max(vals) if vals else 0.0
    return top if top > 0 else 1.0


def _band_strips(f: Frame, m: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> list[np.ndarray]:
    """A band as its two edges plus a vertical hatch at every step (rerun 2D has no filled polygons)."""
    fin = np.isfinite(lo) & np.isfinite(hi)
    strips = [f.to_view(m[fin], lo[fin]), f.to_view(m[fin], hi[fin])]
    strips += [f.to_view([mm, mm], [a, b]) for mm, a, b in zip(m[fin], lo[fin], hi[fin])]
    return strips


# ---------------------------------------------------------------- read back

def read_rrd(path: str | Path) -> dict[str, Any]:
    """Read an .rrd written by :class:`TwinRecording` back with the rerun SDK (``rerun.chunk.RrdReader``).

    Returns
    -------
    dict
        ``application_id``, ``recording_id``;
        ``entity_paths``: sorted paths without the leading ``/`` (rerun's own ``__properties`` left out);
        ``latest``: ``{path: {component: value}}`` the newest value of each component
        (static data first, as the viewer does; otherwise the largest ``sim_time``, then
        the last logged; an ``rr.Clear`` empties the entity), components named ``Archetype:field`` (``Scalars:scalars``,
        ``Boxes2D:centers``), values as Python lists (one entry per instance);
        ``scalars``: ``{path: {"values": float array, "sim_time_ns": int array, "passage"/"forecast": ...}}``
        in time order; ``text_log``: ``[(sim_time_ns or None, level, text)]`` in time order;
        ``blueprint``: whether the file holds a blueprint.

    Raises
    ------
    VizError
        Unreadable file or no recording in it.
    """
    import pyarrow as pa
    from rerun.chunk import RrdReader

    try:
        reader = RrdReader(str(path))
        recordings = reader.recordings()
    except Exception as exc:  # the bindings raise plain ValueError/OSError/RuntimeError: name the file
        raise VizError(f"{path}: cannot read as an .rrd file: {exc}") from exc
    if not recordings:
        raise VizError(f"{path}: no recording in this .rrd file")
    store = recordings[0]
    rows: dict[str, list[tuple[tuple, dict[str, Any], dict[str, int]]]] = defaultdict(list)
    for chunk in reader.stream(store=store):
        entity = chunk.entity_path.lstrip("/")
        if entity.startswith("__"):
            continue
        rb = chunk.to_record_batch()
        names = rb.schema.names
        timelines = [t for t in chunk.timeline_names if t in names]
        times = {t: rb.column(t).cast(pa.int64()).to_pylist() for t in timelines}
        row_ids = rb.column("rerun.controls.RowId").to_pylist() if "rerun.controls.RowId" in names else \
            [b""] * rb.num_rows
        comps = {n: rb.column(n).to_pylist() for n in names if n not in timelines and n != "rerun.controls.RowId"}
        for r in range(rb.num_rows):
            t_row = {t: times[t][r] for t in timelines if times[t][r] is not None}
            # order: static (always wins), then sim_time, then the order of logging (row ids increase)
            key = (1 if chunk.is_static else 0, t_row.get(SIM_TIME, -1), row_ids[r])
            rows[entity].append((key, {n: v[r] for n, v in comps.items()}, t_row))
    latest: dict[str, dict[str, Any]] = {}
    scalars: dict[str, dict[str, np.ndarray]] = {}
    text_log: list[tuple[int | None, str | None, str]] = []
    for entity, items in rows.items():
        items.sort(key=lambda it: it[0])   # the newest last: later rows overwrite earlier ones
        comp: dict[str, Any] = {}
        for key, values, _ in items:
            if not key[0] and values.get("Clear:is_recursive") is not None:
                comp.clear()                # rr.Clear: what was logged before is gone (static data comes later)
            comp.update({n: v for n, v in values.items() if v is not None and not n.startswith("Clear:")})
        latest[entity] = comp
        temporal = [(values, t) for key, values, t in items if not key[0]]
        series = [(values["Scalars:scalars"], t) for values, t in temporal if values.get("Scalars:scalars")]
        if series:
            out = {"values": np.array([float(v[0]) for v, _ in series])}
            for tl in sorted({k for _, t in series for k in t}):
                out["sim_time_ns" if tl == SIM_TIME else tl] = np.array([t.get(tl, -1) for _, t in series],
                                                                        dtype=np.int64)
            scalars[entity] = out
        for key, values, t in items:
            text = values.get("TextLog:text")
            if text:
                level = values.get("TextLog:level")
                text_log.append((t.get(SIM_TIME), level[0] if level else None, text[0]))
    text_log.sort(key=lambda e: -1 if e[0] is None else e[0])
    return {"application_id": store.application_id, "recording_id": store.recording_id,
            "entity_paths": sorted(rows), "latest": latest, "scalars": scalars, "text_log": text_log,
            "blueprint": bool(reader.blueprints())}
