"""The ROS shell: rclpy nodes that adapt messages to the functional core.

Importing this package configures the DDS environment (turnout_twin.rosenv) before
rclpy is imported, so no node, tool or test can start a participant that talks to
the network. Everything under turnout_twin/ that needs rclpy lives here.
"""
from __future__ import annotations

from turnout_twin import rosenv as _rosenv

_rosenv.configure()
