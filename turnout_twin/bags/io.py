"""Read and write rosbag2 bags (MCAP or sqlite3) with the twin's types, via rosbags.

Bags written here embed the message definitions (rosbags does), so any rosbag2 tool
reads them back without turnout_twin_msgs installed. Reading never stops at the
first broken message: it is reported through `on_error` and skipped.
"""
from __future__ import annotations

import shutil
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer

from turnout_twin.bags.errors import BagError
from turnout_twin.bags.typestore import typestore
from turnout_twin.interfaces import DEFAULT_NAMESPACE, full_topic, relative_topic

STORAGES = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}


@dataclass(frozen=True)
class BagMessage:
    """One message of a bag. `name` is its contract name (None for foreign topics)."""

    topic: str
    name: str | None
    msgtype: str
    stamp_ns: int
    raw: bytes
    _reader: Any = None

    def decode(self) -> Any:
        """The message as a rosbags object. Raises BagError if the bytes do not decode."""
        try:
            return self._reader.deserialize(self.raw, self.msgtype)
        except Exception as exc:  # noqa: BLE001 - rosbags raises several types for bad CDR
            raise BagError(f"{self.topic} @ {self.stamp_ns} ns: cannot decode {self.msgtype}: {exc}") from exc


class BagWriter:
    """Write messages to a new bag.

    Args:
        path: bag directory to create.
        storage: "mcap" (default) or "sqlite3".
        namespace: prefix of contract topic names.
        overwrite: replace an existing bag directory.
        compress: zstd compression inside the storage (MCAP chunks); every rosbag2/MCAP
            reader decodes it.

    Raises:
        BagError: unknown storage, path exists and overwrite is False.
    """

    def __init__(self, path: str | Path, *, storage: str = "mcap", namespace: str = DEFAULT_NAMESPACE,
                 overwrite: bool = False, compress: bool = False) -> None:
        if storage not in STORAGES:
            raise BagError(f"unknown bag storage {storage!r}; expected one of {sorted(STORAGES)}")
        self.path = Path(path)
        if self.path.exists():
            if not overwrite:
                raise BagError(f"{self.path}: exists (pass overwrite=True to replace it)")
            shutil.rmtree(self.path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.namespace = namespace
        self._store = typestore()
        self._writer = Writer(self.path, version=9, storage_plugin=STORAGES[storage])
        if compress:
            self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        self._writer.open()
        self._conns: dict[str, Any] = {}
        self.counts: dict[str, int] = {}

    def write(self, name: str, msg: Any, stamp_ns: int) -> None:
        """Write `msg` (a rosbags object) on contract name or absolute topic `name`."""
        topic = full_topic(name, self.namespace)
        msgtype = msg.__msgtype__
        conn = self._conns.get(topic)
        if conn is None:
            conn = self._writer.add_connection(topic, msgtype, typestore=self._store)
            self._conns[topic] = conn
        self._writer.write(conn, int(stamp_ns), bytes(self._store.serialize_cdr(msg, msgtype)))
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def close(self) -> None:
        self._writer.close()

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_bag(path: str | Path, *, names: Iterable[str] | None = None, namespace: str | None = None,
             on_error: Callable[[BagError], None] | None = None) -> Iterator[BagMessage]:
    """Yield the messages of a bag in time order.

    Args:
        path: bag directory (or a single .mcap / .db3 file).
        names: contract names to keep (e.g. {"geophone/raw"}); None keeps everything.
        namespace: only topics under this namespace count as contract topics (None: any).
        on_error: called with a BagError for each part of the bag that cannot be read;
            reading goes on. Without it, the first error is raised.

    Raises:
        BagError: the bag does not exist or cannot be opened at all.
    """
    path = Path(path)
    if not path.exists():
        raise BagError(f"{path}: no such bag")
    wanted = set(names) if names is not None else None
    try:
        reader = AnyReader([path], default_typestore=typestore())
        reader.open()
    except Exception as exc:  # noqa: BLE001 - rosbags raises ReaderError and plain OSError/KeyError variants
        raise BagError(f"{path}: cannot open bag: {exc}") from exc
    try:
        conns = []
        for c in reader.connections:
            name = relative_topic(c.topic, namespace)
            if wanted is None or name in wanted:
                conns.append(c)
        try:
            for conn, stamp, raw in reader.messages(connections=conns):
                yield BagMessage(conn.topic, relative_topic(conn.topic, namespace), conn.msgtype, int(stamp),
                                 bytes(raw), reader)
        except BagError:
            raise
        except Exception as exc:  # noqa: BLE001 - truncated/corrupt chunk: report, keep what was read
            err = BagError(f"{path}: bag damaged after the messages read so far: {exc}")
            if on_error is None:
                raise err from exc
            on_error(err)
    finally:
        reader.close()


def bag_summary(path: str | Path) -> dict[str, Any]:
    """Topics, types, counts and time span of a bag (JSON-able)."""
    path = Path(path)
    try:
        with AnyReader([path], default_typestore=typestore()) as reader:
            topics = {c.topic: {"type": c.msgtype, "count": c.msgcount} for c in reader.connections}
            return {"path": str(path), "start_ns": reader.start_time, "end_ns": reader.end_time,
                    "duration_s": (reader.end_time - reader.start_time) / 1e9, "topics": topics}
    except Exception as exc:  # noqa: BLE001
        raise BagError(f"{path}: cannot open bag: {exc}") from exc
