"""Tolerant reading of rosbag2 sqlite3 (.db3) files: damage costs only the rows it hits.

rosbags reads a .db3 through single queries over the whole messages table: a damaged page
anywhere in it fails the opening (its message counts scan the table), a file cut short
does not open. SQLite keeps no checksums, so a flipped byte inside a message's data reads
back as a valid row; bags written by BagWriter carry a CRC32 per message (topic, stamp and
data) in the side table `turnout_twin_crc32` (rosbag2 readers ignore tables they do not
know). This reader:

- reads the topics and message definitions (damaged there: the bag cannot be opened, a
  BagError names the file);
- walks the messages table in row-id order reading (id, topic, timestamp) only; where a
  page does not read (corrupt, past the end of a cut file) it probes row ids forward until
  the table reads again, and reports the rows in between as lost;
- yields the messages in time order, fetching each row's data by id; a row whose data
  cannot be read or is not a blob, whose timestamp is not an integer, whose topic is not
  in the topics table, or that fails its CRC, is reported and skipped. (The topics table
  itself carries no CRC: a renamed topic is not found.)

Opened read-only and immutable: nothing is ever written to a bag being read.
"""
from __future__ import annotations

import sqlite3
import struct
import zlib
from collections.abc import Callable, Collection, Iterator
from pathlib import Path

import numpy as np

from turnout_twin.bags.errors import BagError
from turnout_twin.bags.mcap import McapChannel

#: side table of BagWriter's sqlite3 bags: a CRC32 per message id (message_crc)
CRC_TABLE = "turnout_twin_crc32"


def message_crc(topic_id: int, timestamp: int, data: bytes | memoryview) -> int:
    """CRC32 of a message row: topic id and timestamp (i64 little-endian each), then the data;
    a flipped byte in the row's stamp or topic is found as well as one in its data."""
    return zlib.crc32(data, zlib.crc32(struct.pack("<qq", topic_id, timestamp)))
_MIN_ID, _MAX_ID = -2**63, 2**63 - 1     # SQLite row ids are signed 64-bit


class SqliteFile:
    """One rosbag2 .db3 file, opened for tolerant reading (same interface as bags.mcap.McapFile).

    Attributes:
        channels: topic id -> McapChannel (topic, type, embedded definition).
        counts: topic id -> rows found for it.
        damage: what is wrong with the file's structure (rows lost to damaged pages, rows
            with impossible fields), found on opening; reading goes on with what is left.

    Raises:
        BagError: not an SQLite database, not a rosbag2 one, or its topics unreadable.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.channels: dict[int, McapChannel] = {}
        self.counts: dict[int, int] = {}
        self.damage: list[str] = []
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self._crc = False
        try:
            self._db = sqlite3.connect(f"{self.path.resolve().as_uri()}?mode=ro&immutable=1", uri=True)
        except sqlite3.Error as exc:
            raise BagError(f"{self.path}: cannot open: {exc}") from exc
        try:
            self._open()
            self._index()
        except sqlite3.DatabaseError as exc:
            self._db.close()
            raise BagError(f"{self.path}: cannot read the database ({exc}){self._cut()}") from exc
        except BaseException:
            self._db.close()
            raise

    def _open(self) -> None:
        db = self._db
        tables = {name for (name,) in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        if not {"messages", "topics"} <= tables:
            raise BagError(f"{self.path}: not a rosbag2 database (no messages and topics tables)")
        defs: dict[str, tuple[str, str]] = {}
        if "message_definitions" in tables:  # rosbag2 schema 4 (Iron and later)
            for name, enc, text in db.execute("SELECT topic_type, encoding, encoded_message_definition "
                                              "FROM message_definitions ORDER BY id"):
                defs.setdefault(str(name), (str(enc or ""), str(text or "")))
        for tid, topic, msgtype, fmt in db.execute("SELECT id, name, type, serialization_format FROM topics"):
            enc, text = defs.get(str(msgtype), ("", ""))
            self.channels[int(tid)] = McapChannel(int(tid), str(topic), str(msgtype), enc, text, str(fmt or "cdr"))
        self._crc = CRC_TABLE in tables

    def _cut(self) -> str:
        """Why SQLite refuses the file, if it is shorter than its header says (SQLite then reads
        none of it: a recording cut short, a partial copy)."""
        try:
            with self.path.open("rb") as f:
                head = f.read(100)
                size = f.seek(0, 2)
        except OSError:
            return ""
        if len(head) < 100 or not head.startswith(b"SQLite format 3\0"):
            return ": not an SQLite database"
        page = int.from_bytes(head[16:18], "big")
        page = 65536 if page == 1 else page
        claimed = int.from_bytes(head[28:32], "big") * page
        if claimed > size:
            return (f": cut at byte {size}, its header claims {claimed} bytes (recording cut short or a partial "
                    f"copy?); SQLite cannot read a cut database")
        return ""

    def _index(self) -> None:
        """(timestamp, id, topic) of every readable row, sorted by time; damaged ranges reported."""
        t_l: list[int] = []
        id_l: list[int] = []
        tid_l: list[int] = []
        last, resumed = _MIN_ID, False
        gap: int | None = None           # first row of the damage being reported
        while True:
            read = 0
            try:
                for rid, tid, t in self._db.execute("SELECT id, topic_id, timestamp FROM messages WHERE id > ? "
                                                    "ORDER BY id", (last,)):
                    last, read = rid, read + 1
                    if tid not in self.channels or not isinstance(t, int):
                        what = (f"topic id {tid!r} is not in the topics table" if tid not in self.channels
                                else f"timestamp {t!r} is not an integer")
                        self.damage.append(f"{self.path}: message row {rid}: {what}; skipped")
                        continue
                    t_l.append(t)
                    id_l.append(rid)
                    tid_l.append(tid)
                break
            except sqlite3.DatabaseError as exc:
                if resumed and read == 0:
                    # the probe read the next row's id, the scan cannot read its fields: lost too,
                    # and part of the same damage (one report for it)
                    last += 1
                    if gap is None:
                        gap = last
                    else:
                        self.damage.pop()
                else:
                    gap = last + 1 if last > _MIN_ID else 1   # rosbag2 numbers rows from 1
                nxt = self._next_readable(last) if last < _MAX_ID else None
                if nxt is None:
                    self.damage.append(f"{self.path}: message rows from row {gap} on unreadable ({exc}): "
                                       f"{len(id_l)} messages before them recovered, the rest is lost")
                    break
                if nxt > gap:
                    self.damage.append(f"{self.path}: message rows {gap} to {nxt - 1} unreadable ({exc}): "
                                       f"{nxt - gap} messages lost (a damaged page); skipped")
                else:
                    gap = None
                last, resumed = nxt - 1, True
        ts, ids, tids = (np.asarray(v, dtype=np.int64) for v in (t_l, id_l, tid_l))
        order = np.lexsort((ids, ts))
        self._t, self._id, self._tid = ts[order], ids[order], tids[order]
        for c, k in zip(*np.unique(self._tid, return_counts=True)):
            self.counts[int(c)] = int(k)
        if ts.size:
            self.start_ns, self.end_ns = int(self._t[0]), int(self._t[-1])

    def _probe(self, q: int) -> int | None:
        """The first row id after q (None: no more rows); raises if the page holding it is damaged."""
        row = self._db.execute("SELECT id FROM messages WHERE id > ? ORDER BY id LIMIT 1", (q,)).fetchone()
        return None if row is None else int(row[0])

    def _next_readable(self, last: int) -> int | None:
        """The first row id after `last` from which the table reads again, None if none does.

        Probes at last + 1, 2, 4, ... until one reads, then bisects back to the first
        position that reads (row ids of rosbag2 are consecutive: the skip is the damage)."""
        lo, step = last, 1
        while True:
            q = min(last + step, _MAX_ID)
            try:
                found = self._probe(q)
                break
            except sqlite3.DatabaseError:
                if q >= _MAX_ID:
                    return None
                lo, step = q, step * 2
        hi = q
        while hi - lo > 1:
            mid = (lo + hi) // 2
            try:
                found, hi = self._probe(mid), mid
            except sqlite3.DatabaseError:
                lo = mid
        # a probe at `hi` reads: the row at `hi` itself may be that first readable one
        try:
            if self._db.execute("SELECT 1 FROM messages WHERE id = ?", (hi,)).fetchone():
                return hi
        except sqlite3.DatabaseError:
            pass
        return found

    def messages(self, channel_ids: Collection[int], on_damage: Callable[[str], None]
                 ) -> Iterator[tuple[int, int, bytes]]:
        """(timestamp ns, topic id, raw data) of the topics' messages in time order.

        A row that cannot be read, is not a blob or fails its CRC is passed to `on_damage`
        and skipped.
        """
        sel = np.isin(self._tid, np.fromiter(channel_ids, dtype=np.int64))
        for t, rid, tid in zip(self._t[sel].tolist(), self._id[sel].tolist(), self._tid[sel].tolist()):
            where = f"{self.path}: message row {rid} ({self.channels[tid].topic} @ {t} ns)"
            try:
                row = self._db.execute("SELECT data FROM messages WHERE id = ?", (rid,)).fetchone()
                crc = (self._db.execute(f"SELECT crc32 FROM {CRC_TABLE} WHERE message_id = ?", (rid,)).fetchone()
                       if self._crc else None)
            except sqlite3.DatabaseError as exc:
                on_damage(f"{where}: unreadable ({exc}); skipped")
                continue
            data = None if row is None else row[0]
            if not isinstance(data, bytes):
                on_damage(f"{where}: data is {type(data).__name__}, not a blob of serialized bytes; skipped")
                continue
            if crc is not None and message_crc(tid, t, data) != crc[0]:
                on_damage(f"{where}: checksum mismatch (CRC32 in {CRC_TABLE}): the bytes were altered; skipped")
                continue
            yield t, tid, data

    def close(self) -> None:
        self._db.close()
