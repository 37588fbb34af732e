"""The environment bootstrap: the one place that keeps DDS on loopback.

Every process of turnout-twin that starts rclpy goes through `configure()` before
its first DDS participant exists: `turnout_twin.nodes` calls it on import (so any
node, the graph runner, the replayer and the tests get it), and child processes
inherit it through `child_environ()`. What it sets (ROS_SETUP.md, measured on these
machines):

- ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``: the default range sends SPDP discovery
  multicast off the machine; LOCALHOST sends nothing. Always forced, whatever the
  caller's environment says.
- ``FASTDDS_DEFAULT_PROFILES_FILE``: our profile binding every Fast DDS socket to
  127.0.0.1 (belt and braces on top of the discovery range).
- ``RMW_IMPLEMENTATION=rmw_fastrtps_cpp``: the RMW the wheels ship and the profile is for.
- ``ROS_DOMAIN_ID``: the project's own domain (PROJECT_DOMAIN_ID) unless the caller set
  one; field deployments choose theirs (README, "Live deployment").

Nothing here imports rclpy.
"""
from __future__ import annotations

import os
import sys
from collections.abc import MutableMapping
from pathlib import Path

#: turnout-twin's default DDS domain: chosen away from ROS's default 0 and the
#: recipe's 42 so a twin does not meet other graphs on a shared machine.
PROJECT_DOMAIN_ID = 57
#: Linux: domain ids above 101 collide with ephemeral ports (ROS 2 docs).
MAX_DOMAIN_ID = 101
FASTDDS_PROFILE = Path(__file__).with_name("fastdds_loopback.xml")

__all__ = ["PROJECT_DOMAIN_ID", "FASTDDS_PROFILE", "RosEnvError", "configure", "child_environ", "is_configured"]


class RosEnvError(RuntimeError):
    """The ROS environment cannot be made safe (bad domain id, rclpy already running)."""


def configure(environ: MutableMapping[str, str] | None = None, *, domain_id: int | None = None) -> dict[str, str]:
    """Set the loopback-only DDS environment in `environ` (default: os.environ).

    Args:
        environ: mapping to modify in place.
        domain_id: force this ROS_DOMAIN_ID; default keeps the caller's, else PROJECT_DOMAIN_ID.

    Returns:
        The variables that were set.

    Raises:
        RosEnvError: if ROS_DOMAIN_ID is not an integer in 0..101, or if called on
            os.environ after an rclpy context is already running in this process (too
            late: its participant was created with whatever was set before).
    """
    env = os.environ if environ is None else environ
    if env is os.environ and _rclpy_running():
        if not is_configured(env):
            raise RosEnvError(
                "rclpy was initialised before turnout_twin.rosenv.configure(): its DDS "
                "participant may use the network; import turnout_twin.nodes before rclpy.init()"
            )
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(domain_id)
    raw = env.get("ROS_DOMAIN_ID", "").strip() or str(PROJECT_DOMAIN_ID)
    try:
        dom = int(raw)
    except ValueError:
        raise RosEnvError(f"ROS_DOMAIN_ID must be an integer 0..{MAX_DOMAIN_ID}, got {raw!r}") from None
    if not 0 <= dom <= MAX_DOMAIN_ID:
        raise RosEnvError(f"ROS_DOMAIN_ID must be an integer 0..{MAX_DOMAIN_ID}, got {dom}")
    values = {
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "ROS_DOMAIN_ID": str(dom),
        "RMW_IMPLEMENTATION": "rmw_fastrtps_cpp",
        "FASTDDS_DEFAULT_PROFILES_FILE": str(FASTDDS_PROFILE),
    }
    env.update(values)
    # Deprecated in Jazzy and overridden by the discovery range; drop it so rmw does not warn.
    env.pop("ROS_LOCALHOST_ONLY", None)
    return values


def is_configured(environ: MutableMapping[str, str] | None = None) -> bool:
    """True if `environ` (default os.environ) carries the loopback-only settings."""
    env = os.environ if environ is None else environ
    return (
        env.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST"
        and env.get("FASTDDS_DEFAULT_PROFILES_FILE") == str(FASTDDS_PROFILE)
        and env.get("ROS_DOMAIN_ID", "").isdigit()
    )


def child_environ(extra: dict[str, str] | None = None) -> dict[str, str]:
    """A copy of os.environ, configured, for subprocesses that will start rclpy."""
    env = dict(os.environ)
    if extra:
        env.update(extra)
    configure(env)
    return env


def _rclpy_running() -> bool:
    rclpy = sys.modules.get("rclpy")
    if rclpy is None:
        return False
    try:
        return bool(rclpy.ok())
    except Exception:  # noqa: BLE001 - a half-imported rclpy is "not running"
        return False
