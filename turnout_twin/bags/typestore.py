"""A rosbags type store that knows turnout_twin_msgs, learned from the .msg text.

The .msg files are looked up where an install puts them (<prefix>/share/turnout_twin_msgs/msg,
for every prefix on AMENT_PREFIX_PATH and this interpreter's prefix) and in the source
tree (msg_defs/msg), so bags can be written without the compiled package and read
anywhere: rosbags embeds the definitions in the bag.
"""
from __future__ import annotations

import functools
import os
import sys
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from turnout_twin.bags.errors import BagError
from turnout_twin.interfaces import MESSAGE_NAMES, MSG_PACKAGE

SOURCE_MSG_DIR = Path(__file__).resolve().parents[2] / "msg_defs" / "msg"


def msg_dir() -> Path:
    """Directory holding the turnout_twin_msgs .msg files.

    Raises:
        BagError: if no candidate directory has all of them.
    """
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p] + [sys.prefix]
    candidates = [Path(p) / "share" / MSG_PACKAGE / "msg" for p in prefixes] + [SOURCE_MSG_DIR]
    for cand in candidates:
        if all((cand / f"{n}.msg").is_file() for n in MESSAGE_NAMES):
            return cand
    raise BagError(f"turnout_twin_msgs .msg files not found; looked in: {', '.join(map(str, candidates))}")


@functools.lru_cache(maxsize=1)
def typestore():
    """The ROS 2 Jazzy type store with turnout_twin_msgs registered (cached)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    folder = msg_dir()
    types: dict = {}
    for name in MESSAGE_NAMES:
        text = (folder / f"{name}.msg").read_text()
        types.update(get_types_from_msg(text, f"{MSG_PACKAGE}/msg/{name}"))
    store.register(types)
    return store


def msg_class(msgtype: str):
    """The rosbags dataclass of `msgtype` ("turnout_twin_msgs/msg/SensorBlock")."""
    try:
        return typestore().types[msgtype]
    except KeyError:
        raise BagError(f"unknown message type {msgtype!r}") from None
