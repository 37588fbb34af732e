"""Messages <-> functional-core objects. The only place that knows both."""
from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from turnout_twin_msgs.msg import CrossingGeometry, ProfileScan

from turnout_twin.bags.messages import check_profile_fields, stamp_ns
from turnout_twin.ingest.calipri import ProfileSection
from turnout_twin.ingest.crossing import CrossingState


def to_time(ns: int) -> Time:
    sec, nsec = divmod(int(ns), 1_000_000_000)
    return Time(sec=sec, nanosec=nsec)


def profile_section(msg: ProfileScan) -> ProfileSection:
    """ProfileScan -> ProfileSection. Raises MessageError/ValueError naming the bad field."""
    y = np.frombuffer(msg.y_m, dtype=np.float32).astype(float) if not isinstance(msg.y_m, np.ndarray) else msg.y_m.astype(float)
    z = np.frombuffer(msg.z_m, dtype=np.float32).astype(float) if not isinstance(msg.z_m, np.ndarray) else msg.z_m.astype(float)
    check_profile_fields(msg.rail, float(msg.position_m), y, z)
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(z))):
        raise ValueError(f"ProfileScan {msg.rail}@{msg.position_m} m: NaN/inf in y_m or z_m")
    order = np.argsort(y, kind="stable")
    y, z = y[order], z[order]
    if np.any(np.diff(y) <= 0):
        raise ValueError(f"ProfileScan {msg.rail}@{msg.position_m} m: repeated y values")
    return ProfileSection(rail=msg.rail, position_m=float(msg.position_m), time_ns=stamp_ns(msg.header.stamp),
                          y_m=y, z_m=z, turnout_id=msg.header.frame_id)


def crossing_geometry(state: CrossingState, *, turnout_id: str, traffic_mgt: float) -> CrossingGeometry:
    msg = CrossingGeometry()
    msg.header.stamp = to_time(state.newest_time_ns)
    msg.header.frame_id = turnout_id
    msg.turnout_id = turnout_id
    msg.reference_time = to_time(state.reference_time_ns)
    msg.scans_used = int(state.scans_used)
    msg.traffic_mgt = float(traffic_mgt)
    msg.section_rails = list(state.section_rails)
    msg.section_position_m = state.section_position_m.astype(float).tolist()
    msg.vertical_change_m = state.vertical_change_m.astype(float).tolist()
    msg.vertical_change_std_m = [0.0] * len(state.section_rails)
    msg.basis = state.basis.astype(float).tolist()
    msg.max_vertical_change_m = float(state.max_vertical_change_m)
    msg.trajectory_x_m = state.trajectory_x_m.astype(float).tolist()
    msg.trajectory_z_m = state.trajectory_z_m.astype(float).tolist()
    msg.dip_depth_m = float(state.dip_depth_m)
    msg.dip_length_m = float(state.dip_length_m)
    msg.transition_position_m = float(state.transition_position_m)
    return msg
