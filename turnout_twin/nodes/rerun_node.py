"""rerun bridge node: the twin's state topics -> a rerun recording (.rrd and/or a viewer).

A thin adapter over turnout_twin.viz.recording.TwinRecording: every message is turned
into arrays and logged at its header stamp (sim time in a replay). State topics are
transient local, so a bridge started late still gets the newest state. The recording
is flushed and closed when the node stops (SIGINT/SIGTERM).
"""
from __future__ import annotations

import functools
import sys
import uuid
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from turnout_twin_msgs.msg import CrossingGeometry, Forecast, Plan, ProfileScan, RailProfileDamage, StiffnessEstimate
from turnout_twin_msgs.msg import Passage as PassageMsg

from turnout_twin.bags.messages import stamp_ns
from turnout_twin.config import load_turnout
from turnout_twin.ingest.crossing import CrossingTracker, survey_progress
from turnout_twin.interfaces import (
    CROSSING_GEOMETRY,
    FORECAST,
    PASSAGES,
    PLAN,
    PROFILE_SCAN,
    RAIL_PROFILE_DAMAGE,
    STIFFNESS,
)
from turnout_twin.nodes.common import QOS_PASSAGES, QOS_SCANS, QOS_STATE, TwinNode, run_node
from turnout_twin.nodes.convert import passage_arrays, profile_section, rail_profile_damage_json
from turnout_twin.outputs import marker_kind
from turnout_twin.viz.recording import TwinRecording


def _free_name(path: Path) -> Path:
    n = 1
    while (dest := path.with_name(f"{path.stem}-{n}{path.suffix}")).exists() or dest.is_symlink():
        n += 1
    return dest


def keep_previous(path: Path) -> tuple[Path, Path | None]:
    """Where to write a recording meant for `path` and where an earlier one there went.

    In an output folder of the twin (its marker, turnout_twin.outputs) the earlier recording is
    its own (a restart): moved to `<stem>-<n><suffix>` (the first free n) and `path` reused.
    Anywhere else nothing existing is renamed or overwritten: the recording goes to the first
    free `<stem>-<n><suffix>` instead. Returns (path to write, where the earlier one went).
    """
    if not (path.exists() or path.is_symlink()):
        return path, None
    if marker_kind(path.parent) is not None and path.is_file() and not path.is_symlink():
        dest = _free_name(path)
        path.rename(dest)
        return path, dest
    return _free_name(path), None


def recording_id_of(turnout: str, rrd_path: str) -> str:
    """A stable recording id: the viewer merges files with the same id into one recording."""
    where = str(Path(rrd_path).resolve()) if rrd_path else ""
    return str(uuid.uuid5(uuid.NAMESPACE_URL, f"turnout-twin:{turnout}:{where}"))


def limit_lines(limits) -> dict[str, list[tuple[str, float]]]:
    """The lines of a limit set (turnout_twin.plan.LimitSet) that the forecast plots can take: crossing
    geometry change and peak contact force, per class (SI). The geometry limits (level, twist) are
    of quantities derived from the settlement profile, not of the settlement plotted: not drawn."""
    out: dict[str, list[tuple[str, float]]] = {"crossing_change": [], "peak_contact_force": []}
    plots = {"crossing_geometry_change": "crossing_change", "peak_contact_force": "peak_contact_force"}
    for lim in limits.limits:
        if lim.quantity in plots:
            out[plots[lim.quantity]].append((lim.klass.upper(), lim.value))
    return out


class RerunNode(TwinNode):
    def __init__(self, **kwargs) -> None:
        super().__init__("rerun", **kwargs)
        turnout = self.param("turnout", "uk_56e1_1in13_usp", "turnout config (config/turnouts): the plan drawn")
        rrd = rrd_param = self.param("rrd_path", "", "write the recording to this .rrd file (empty: none)")
        serve = self.param("serve", False, "stream to a rerun viewer over gRPC bound to 127.0.0.1")
        port = self.param("serve_port", 9876, "TCP port of the viewer stream (loopback only)", min_value=1024,
                          max_value=65535)
        limits = self.param("limits", "default", "limits drawn on the forecast plots (config/limits; the forecast "
                            "node's `limits`)")
        self.turnout = load_turnout(turnout)
        from turnout_twin.plan import load_limits
        # speed 0: the first band; the lines drawn (crossing change, contact force) have no speed bands
        self.limits = load_limits(limits, speed_kmh=0.0)
        if rrd:
            Path(rrd).parent.mkdir(parents=True, exist_ok=True)
            target, kept = keep_previous(Path(rrd))
            if kept is not None:  # a restart: the earlier recording is kept, not overwritten
                self.get_logger().warning(f"{rrd} exists: kept as {kept}")
            elif str(target) != rrd:
                self.get_logger().warning(f"{rrd} exists and is not the twin's: recording to {target} instead")
            rrd = str(target)
        rec_id = self.param("recording_id", "", "rerun recording id; empty: derived from the turnout and rrd_path, "
                            "so a restarted node continues the same recording (open both files together)")
        self.rec = TwinRecording(self.turnout, recording_id=rec_id or recording_id_of(turnout, rrd_param),
                                 rrd_path=rrd or None, serve_port=port if serve else None)
        self.passages_logged: set[str] = set()
        # the profile node's survey rule, to say in the log which scans are a survey still in progress
        self.surveys = CrossingTracker(
            series_gap_s=self.param("series_gap_h", 6.0, "as the profile node's: a survey is complete this long "
                                    "after its last scan, h", min_value=0.0, max_value=24.0 * 365) * 3600.0,
            survey_sections=int(self.param("survey_sections", 0, "as the profile node's: sections of a complete "
                                           "survey (0: complete only after series_gap_h)", min_value=0,
                                           max_value=100_000)))
        if serve:
            self.get_logger().info(f"rerun viewer: rerun --connect {self.rec.uri}")
        self.rec.log_layout()
        self.rec.set_limits(limit_lines(self.limits))
        subs: list[tuple] = [(PASSAGES, PassageMsg, self.on_passage, QOS_PASSAGES),
                            (STIFFNESS, StiffnessEstimate, self.on_stiffness, QOS_STATE),
                            (CROSSING_GEOMETRY, CrossingGeometry, self.on_crossing, QOS_STATE),
                            (FORECAST, Forecast, self.on_forecast, QOS_STATE),
                            (PLAN, Plan, self.on_plan, QOS_STATE),
                            (PROFILE_SCAN, ProfileScan, self.on_scan, QOS_SCANS),
                            (RAIL_PROFILE_DAMAGE, RailProfileDamage, self.on_damage, QOS_STATE)]
        for topic, typ, cb, qos in subs:
            self.flow_input(topic)
            self.create_subscription(typ, topic, functools.partial(self._handle, topic, cb), qos)
        self.set_status(DiagnosticStatus.OK, f"recording to {rrd or '(no file)'}{' and a viewer' if serve else ''}")

    def _handle(self, topic: str, callback, msg) -> None:
        self.flow_received(topic)
        try:
            callback(msg)
            self.count(f"logged_{topic.replace('/', '_')}")
        except (ValueError, KeyError) as exc:
            self.report_bad_input(topic.replace("/", "_"), exc)
        finally:
            self.flow_done(topic, stamp_ns(msg.header.stamp))

    def on_passage(self, msg: PassageMsg) -> None:
        if msg.passage_id in self.passages_logged:  # idempotent by id: a restarted ingest sends it again
            self.count("passages_duplicate")
            return
        a = passage_arrays(msg)
        self.rec.log_passage(stamp_ns(msg.header.stamp), msg.passage_id, float(msg.speed_m_per_s),
                             list(msg.channel_ids), a["channel_x_m"], list(msg.channel_status), a["displacement_m"],
                             a["axle_loads_n"])
        self.passages_logged.add(msg.passage_id)

    def on_stiffness(self, msg: StiffnessEstimate) -> None:
        f = lambda name, dt=float: np.asarray(getattr(msg, name), dtype=dt)  # noqa: E731
        self.rec.log_stiffness(stamp_ns(msg.header.stamp), list(msg.bearer_ids), list(msg.sides), f("x_m"),
                               f("trackbed_stiffness_n_per_m"), f("trackbed_stiffness_std_n_per_m"),
                               f("observed", bool), f("void_suspected", bool), f("change_flagged", bool),
                               int(msg.passages_used), float(msg.mean_abs_displacement_error_pct))

    def on_crossing(self, msg: CrossingGeometry) -> None:
        f = lambda name: np.asarray(getattr(msg, name), dtype=float)  # noqa: E731
        self.rec.log_crossing(stamp_ns(msg.header.stamp), f("section_position_m"), f("vertical_change_m"),
                              float(msg.dip_depth_m), float(msg.dip_length_m), f("trajectory_x_m"),
                              f("trajectory_z_m"))

    def on_forecast(self, msg: Forecast) -> None:
        steps, ids = int(msg.steps), list(msg.bearer_ids)

        def sb(name: str) -> np.ndarray:  # bearer-major in the message -> (steps, bearers)
            a = np.asarray(getattr(msg, name), float)
            if a.size != steps * len(ids):
                raise ValueError(f"Forecast {name}: {a.size} values, expected {steps} x {len(ids)}")
            return a.reshape(len(ids), steps).T

        f = lambda name: np.asarray(getattr(msg, name), dtype=float)  # noqa: E731
        self.rec.log_forecast(stamp_ns(msg.header.stamp), f("mgt"), ids, f("bearer_x_m"), sb("settlement_m"),
                              sb("settlement_p05_m"), sb("settlement_p95_m"), f("crossing_change_m"),
                              f("crossing_change_p05_m"), f("crossing_change_p95_m"), f("peak_contact_force_n"),
                              days=f("days"))

    def on_plan(self, msg: Plan) -> None:
        self.rec.log_plan(stamp_ns(msg.header.stamp), str(msg.next_kind), list(msg.next_where), float(msg.next_mgt),
                          float(msg.next_mgt_p05), float(msg.next_mgt_p95), str(msg.next_date),
                          interventions=len(msg.intervention_kinds))

    def on_scan(self, msg: ProfileScan) -> None:
        s = profile_section(msg)
        self.rec.log_profile(s.time_ns, s.rail, s.position_m, s.y_m, s.z_m)
        done = self.surveys.surveys_completed
        if self.surveys.add(s) and self.surveys.surveys_completed == done:
            n, m = self.surveys.progress()
            if n == 1 or n % 10 == 0:
                self.rec.log_note(s.time_ns, survey_progress(n, m) + " (the crossing state waits for all of them)")

    def on_damage(self, msg) -> None:
        block = rail_profile_damage_json(msg)
        source = "forecast" if msg.source == "forecast" else "measured"
        self.rec.log_profile_damage(stamp_ns(msg.header.stamp), block, source=source,
                                    sections=self._worst_sections(block) if source == "measured" else ())

    def _worst_sections(self, block: dict) -> list:
        """The most changed crossing-rail section of a measured block, as scanned at every survey seen."""
        best, key = -1.0, None
        for row in block.get("sections", []):
            w = [v for v in row.get("wear_area_mm2", []) if v is not None]
            c = [v for v in row.get("shape_change_area_mm2", []) if v is not None]
            if w and c and w[-1] + c[-1] > best:
                best, key = w[-1] + c[-1], (row["rail"], round(float(row["x_m"]), 6))
        if key is None:
            return []
        seen = list(self.surveys.surveys) + ([self.surveys.pending] if self.surveys.pending else [])
        out = []
        for i, sv in enumerate(seen):
            sec = sv.get(key)
            if sec is not None:
                out.append((f"{key[0]} at {key[1]:g} m", f"survey {i}", sec.y_m, sec.z_m))
        return out

    def close_outputs(self) -> None:
        self.rec.close()  # flushes first; idempotent


def main(args: list[str] | None = None) -> int:
    return run_node(RerunNode, args)


if __name__ == "__main__":
    sys.exit(main())
