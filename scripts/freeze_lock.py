"""Print exact pins of every distribution in this interpreter (for requirements.lock).

Only real distributions (.dist-info) are listed: the ROS wheels also carry .egg-info
metadata of their inner packages (rclpy, std_msgs ...) that are not on PyPI under
those names, so `pip freeze` would write pins that cannot be installed.
"""
from __future__ import annotations

import importlib.metadata as md

SKIP = {"pip", "setuptools", "turnout_twin", "turnout-twin"}
pins = {
    f"{d.metadata['Name']}=={d.version}"
    for d in md.distributions()
    if str(getattr(d, "_path", "")).endswith(".dist-info") and d.metadata["Name"] not in SKIP
}
print("\n".join(sorted(pins, key=str.lower)))
