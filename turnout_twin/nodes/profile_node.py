"""profile node: ProfileScan -> CrossingGeometry (docs/physics.md#crossing-geometry-from-profile-scans) and
RailProfileDamage (measured, on rail/profile_damage: docs/physics.md#measured-rail-profile-damage).

A thin adapter over turnout_twin.ingest.crossing.CrossingTracker: every accepted scan goes to
the survey in progress; the crossing state is published (reliable, transient local) only when a
survey is complete, never from part of one. A survey in progress is reported in the log and
/diagnostics ("survey in progress, N of M sections").
"""
from __future__ import annotations

import sys

from diagnostic_msgs.msg import DiagnosticStatus
from turnout_twin_msgs.msg import CrossingGeometry, ProfileScan, RailProfileDamage

from turnout_twin.bags.messages import stamp_ns
from turnout_twin.ingest.crossing import CrossingTracker, survey_progress
from turnout_twin.inputs import UsageError
from turnout_twin.interfaces import CROSSING_GEOMETRY, PROFILE_SCAN, RAIL_PROFILE_DAMAGE
from turnout_twin.nodes.common import QOS_SCANS, QOS_STATE, TwinNode, run_node
from turnout_twin.nodes.convert import crossing_geometry, profile_section, rail_profile_damage_fields, to_time
from turnout_twin.wear.surveys import surveys_profile_damage


class ProfileNode(TwinNode):
    def __init__(self, **kwargs) -> None:
        super().__init__("profile", **kwargs)
        self.turnout_id = self.param("turnout_id", "", "turnout id stamped on outputs (frame_id); empty: taken from the scans")
        gap_h = self.param("series_gap_h", 6.0, "a survey is complete this long after its last scan (node clock), h",
                           min_value=0.0, max_value=24.0 * 365)
        sections = self.param("survey_sections", 0, "distinct sections (rail and position) of a complete survey; "
                              "0: a survey is complete only after series_gap_h", min_value=0, max_value=100_000)
        self.tracker = CrossingTracker(series_gap_s=gap_h * 3600.0, survey_sections=int(sections))
        # the gap can end a survey with no later scan (a live turnout scanned twice a year)
        self.create_timer(60.0, self.on_tick)
        self._last_turnout = ""
        self.pub = self.create_publisher(CrossingGeometry, CROSSING_GEOMETRY, QOS_STATE)
        self.damage_pub = self.create_publisher(RailProfileDamage, RAIL_PROFILE_DAMAGE, QOS_STATE)
        self.flow_input(PROFILE_SCAN, CROSSING_GEOMETRY)
        self.create_subscription(ProfileScan, PROFILE_SCAN, self.on_scan, QOS_SCANS)

    def on_scan(self, msg: ProfileScan) -> None:
        self.flow_received(PROFILE_SCAN)
        try:
            self._on_scan(msg)
        finally:
            self.flow_done(PROFILE_SCAN, stamp_ns(msg.header.stamp))

    def _on_scan(self, msg: ProfileScan) -> None:
        try:
            section = profile_section(msg)
        except ValueError as exc:
            self.report_bad_input("profile_scan", exc)
            return
        self.count("scans_received")
        done = self.tracker.surveys_completed
        if not self.tracker.add(section):
            self.count("scans_ignored")
            return
        if self.tracker.surveys_completed == done:
            n, m = self.tracker.progress()
            if n == 1 or n % 10 == 0:
                self.get_logger().info(survey_progress(n, m))
            self.set_status(DiagnosticStatus.OK, survey_progress(n, m))
            return
        self._publish(section.turnout_id)

    def on_tick(self) -> None:
        if self.tracker.tick(self.get_clock().now().nanoseconds):
            self._publish("")

    def _publish(self, scan_turnout_id: str) -> None:
        self.count("surveys_completed")
        state = self.tracker.state()
        if state is None:
            self.set_status(DiagnosticStatus.WARN, "a complete survey without both wing rail and nose sections")
            return
        turnout = self.turnout_id or scan_turnout_id or self._last_turnout
        self._last_turnout = turnout
        self.pub.publish(crossing_geometry(state, turnout_id=turnout, traffic_mgt=0.0))
        self.count("geometry_published")
        self.flow_published(CROSSING_GEOMETRY, state.newest_time_ns)
        self._publish_damage(turnout, state.newest_time_ns)
        msg = (f"survey {self.tracker.surveys_completed} complete ({state.scans_used} sections): dip "
               f"{state.dip_depth_m * 1e3:.2f} mm, max change {state.max_vertical_change_m * 1e3:.2f} mm")
        self.get_logger().info(msg)
        self.set_status(DiagnosticStatus.OK, msg)


    def _publish_damage(self, turnout: str, stamp_ns_: int) -> None:
        """Measured rail profile damage of every complete survey against the first (docs/physics.md#measured-rail-profile-damage)."""
        surveys = [list(sv.values()) for sv in self.tracker.surveys]
        try:
            block = surveys_profile_damage(surveys)
        except UsageError as exc:   # a section that cannot be compared with its reference: said, not fatal
            self.report_bad_input("profile_damage", exc)
            return
        msg = RailProfileDamage()
        ref_ns = min(s.time_ns for s in surveys[0])
        for key, value in rail_profile_damage_fields(block, source="measured", turnout_id=turnout,
                                                     reference_time_ns=ref_ns).items():
            setattr(msg, key, value)
        msg.header.stamp = to_time(stamp_ns_)
        msg.header.frame_id = turnout
        self.damage_pub.publish(msg)
        self.count("profile_damage_published")


def main(args: list[str] | None = None) -> int:
    return run_node(ProfileNode, args)


if __name__ == "__main__":
    sys.exit(main())
