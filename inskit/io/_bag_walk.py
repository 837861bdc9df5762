"""The intact records of a damaged bag, found by walking its bytes (not its index).

rosbags finds a bag's messages through its index (a ROS 1 bag's chunk info and index data, an
MCAP file's summary, SQLite's b-tree): zeros or garbage inside the file, or a recording cut
short before the index was written, make it refuse the whole bag. The walkers here read the
storage file front to back and keep every record that is intact, the way ``rosbag reindex`` and
``mcap recover`` do, in time linear in the file's size: the damaged stretches between intact
records are found with C-speed searches (``bytes.find``, numpy masks), never byte by byte in
Python.

* ROS 1 (``.bag``, format 2.0, wiki.ros.org/Bags/Format/2.0): records are
  ``header_len u32, header (field_len u32, name=value)..., data_len u32, data``; the ``op``
  field says the kind. An uncompressed chunk holds the same records, so the walk goes into it;
  a bz2/lz4 chunk is decompressed and walked. After damage the walk resynchronises on the next
  ``op=`` field that starts a valid record followed by another valid record.
* MCAP (``.mcap``): :mod:`inskit.io._bag_mcap`.
* SQLite (``.db3``): :mod:`inskit.io._bag_sqlite`.

:func:`inskit.io.rosbag.recover_bag` picks the walker by the file's suffix.

A message record directly before a damaged stretch is dropped too: its declared length may
hold the first damaged bytes. What is skipped is counted (:class:`BagDamage`) and the reader
says it; zeros-only stretches are counted as padding, not damage.
"""

from __future__ import annotations

import bz2
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import FormatError
from ._pages import release_pages
from ..progress import report

__all__ = ["BagDamage", "RecoveredBag", "RecoveredTopic", "Walk", "recover_ros1", "ros_msgtype"]

_ROS1_MAGIC = b"#ROSBAG V2.0\n"
_MSGDATA, _BAGHEADER, _IDXDATA, _CHUNK, _CHUNK_INFO, _CONNECTION = 2, 3, 4, 5, 6, 7
#: no record header of a real bag is near this long (the longest: a connection's, a few fields)
_MAX_HEADER = 1 << 16
#: how far before an ``op=`` field a record may start (the fields sorted before it: conn, time,
#: a chunk info's counts; a connection's topic name)
_BACK = 512
_STEP = 1 << 20
#: a damaged stretch holding this many zero bytes or more is counted as zeros plus damage
_ZERO_RUN = 4096
_u32 = struct.Struct("<I").unpack_from
_u64 = struct.Struct("<Q").unpack_from


@dataclass(frozen=True)
class BagDamage:
    """What a walk skipped.

    Attributes
    ----------
    ranges : int
        Damaged byte stretches between intact records (zeros-only stretches not included).
    damaged_bytes : int
        Bytes in those stretches.
    padding_bytes : int
        Bytes in stretches holding only zeros (padding, a wiped block).
    suspect_messages : int
        Message records dropped because a damaged stretch starts right after them.
    lost_chunks : int
        Compressed chunks that would not decompress (their messages are lost).
    truncated_bytes : int
        Bytes of a last record cut by the end of the file (a recording cut short).
    missing_rows : int
        SQLite: ids of the messages table missing from the run 1..the largest found (rows on
        damaged pages).
    grid_shifts : int
        SQLite: places where the pages move off the page grid (bytes inserted or cut out).
    orphan_messages : int
        Messages of a connection (channel, topic id) whose own record did not survive: their
        topic and type are unknown, so they are not read.
    """

    ranges: int = 0
    damaged_bytes: int = 0
    padding_bytes: int = 0
    suspect_messages: int = 0
    lost_chunks: int = 0
    truncated_bytes: int = 0
    missing_rows: int = 0
    grid_shifts: int = 0
    orphan_messages: int = 0


@dataclass(frozen=True)
class RecoveredTopic:
    """The intact messages of one topic, in file order.

    Attributes
    ----------
    topic, msgtype : str
        ROS 2 style type name (``sensor_msgs/msg/Imu``).
    recv_ns : numpy.ndarray
        The bag's receive stamps [ns].
    raws : tuple of bytes
        The serialized messages (ROS 1 or CDR).
    expected : int or None
        Messages the bag's own index or metadata says the topic has, when that survived.
    """

    topic: str
    msgtype: str
    recv_ns: np.ndarray
    raws: tuple
    expected: int | None


@dataclass(frozen=True)
class RecoveredBag:
    """Every intact message of a damaged bag, by topic, and what the walk skipped."""

    topics: tuple
    damage: BagDamage
    size: int
    #: True when the bag's index was found (a bag cut short has none)
    indexed: bool


class Walk:
    """What a walk collects: connections, messages by connection id, index counts, damage."""

    def __init__(self, progress=None, size: int = 0, mm=None):
        self.conns: dict[int, tuple[str, str]] = {}
        self.msgs: dict[int, list] = {}
        self.expected: dict[int, int] = {}
        self.indexed = False
        self.ranges = self.damaged = self.padding = self.suspect = self.lost_chunks = self.truncated = 0
        self.missing_rows = self.grid_shifts = 0
        self.channels: dict[int, tuple[str, int]] = {}  # MCAP: channel id -> (topic, schema id)
        self.schemas: dict[int, str] = {}  # MCAP: schema id -> message type
        self.last: int | None = None  # connection id of the last message kept (None: no message)
        self.progress, self.size, self._next = progress, size, _STEP
        self.mm, self._released = mm, 0  # the file's mmap, and how far the walk gave it back

    def release(self, buf, lo: int, hi: int) -> None:
        """Give the kernel back the mmap's pages inside ``[lo, hi)`` (clean pages of a file:
        read again if touched), so that walking or scanning a file costs memory bounded by a
        few windows, not the file's size (a no-op on a decompressed chunk or without madvise)."""
        if buf is self.mm:
            release_pages(buf, lo, hi)

    def message(self, conn: int, recv_ns: int, raw: bytes) -> None:
        self.msgs.setdefault(conn, []).append((recv_ns, raw))
        self.last = conn

    def other(self) -> None:
        """A record that is no message: damage after it costs no message."""
        self.last = None

    def skip(self, buf, lo: int, hi: int, blame: bool = True) -> None:
        """Account for the stretch ``[lo, hi)`` of ``buf`` that holds no intact record; with
        ``blame``, the message just before it is dropped (no record header follows it, so its
        declared length may reach into the damage)."""
        if hi <= lo:
            return
        nonzero = 0
        for a in range(lo, hi, _STEP):
            nonzero += int(np.count_nonzero(np.frombuffer(buf, np.uint8, min(hi, a + _STEP) - a, a)))
            self.release(buf, a, min(hi, a + _STEP))
        zeros = hi - lo - nonzero
        if not nonzero:
            self.padding += hi - lo
        elif zeros >= _ZERO_RUN:  # zeros written into a record: they are counted as zeros
            self.padding += zeros
            self.damaged += nonzero
            self.ranges += 1
        else:
            self.damaged += hi - lo
            self.ranges += 1
        # even zeros only: they may have been written over the message's own last bytes
        if blame and self.last is not None:
            self.msgs[self.last].pop()
            self.suspect += 1
        self.last = None

    def mark(self) -> tuple:
        """The state before a compressed chunk is walked (see :meth:`lose_chunk`)."""
        return ({c: len(v) for c, v in self.msgs.items()}, self.ranges, self.damaged, self.padding,
                self.suspect, self.truncated)

    def lose_chunk(self, mark: tuple, nbytes: int) -> None:
        """Drop every message a compressed chunk gave since ``mark``: damage inside compressed
        bytes spreads to everything decompressed after it (lz4 and zstd copy earlier output), and
        where it starts cannot be told, so the chunk is lost whole and counted."""
        lengths, self.ranges, self.damaged, self.padding, self.suspect, self.truncated = mark
        for c, v in self.msgs.items():
            del v[lengths.get(c, 0):]
        self.lost_chunks += 1
        self.ranges += 1
        self.damaged += nbytes
        self.last = None

    def tick(self, pos: int, buf=None) -> None:
        if pos >= self._next:
            if buf is not None and pos - _STEP > self._released:  # the walk is past them
                self.release(buf, self._released, pos - _STEP)
                self._released = pos - _STEP
            report(self.progress, min(pos, self.size), self.size, "B", "recovering")
            self._next = pos + _STEP

    def result(self, size: int, counts: dict[str, int] | None = None) -> RecoveredBag:
        """Messages grouped by topic (connections of one topic joined, file order kept)."""
        by_topic: dict[str, list] = {}
        types: dict[str, str] = {}
        orphans = 0
        for cid, items in self.msgs.items():
            if cid not in self.conns:
                orphans += len(items)  # a connection whose record did not survive: its type is unknown
                continue
            topic, msgtype = self.conns[cid]
            by_topic.setdefault(topic, []).extend(items)
            types[topic] = msgtype
        for cid, (topic, msgtype) in self.conns.items():
            by_topic.setdefault(topic, [])
            types.setdefault(topic, msgtype)
        expected: dict[str, int] = {}
        for cid, k in self.expected.items():
            if cid in self.conns:
                t = self.conns[cid][0]
                expected[t] = expected.get(t, 0) + k
        if counts:
            expected.update(counts)
        topics = tuple(RecoveredTopic(t, types[t], np.array([r for r, _ in items], dtype=np.int64),
                                      tuple(raw for _, raw in items), expected.get(t))
                       for t, items in sorted(by_topic.items()))
        damage = BagDamage(self.ranges, self.damaged, self.padding, self.suspect, self.lost_chunks,
                           self.truncated, self.missing_rows, self.grid_shifts, orphans)
        return RecoveredBag(topics, damage, size, self.indexed)


def ros_msgtype(name: str) -> str:
    """``sensor_msgs/Imu`` (ROS 1) as ``sensor_msgs/msg/Imu`` (what rosbags and ROS 2 call it)."""
    parts = name.split("/")
    return "/".join([parts[0], "msg", parts[1]]) if len(parts) == 2 else name


# ------------------------------------------------------------------------------------- ROS 1

def _header(buf, pos: int, end: int):
    """(fields, position after the header) of a ROS 1 record header at ``pos``, or None."""
    if pos + 4 > end:
        return None
    hlen = _u32(buf, pos)[0]
    stop = pos + 4 + hlen
    if hlen < 8 or hlen > _MAX_HEADER or stop + 4 > end:
        return None
    fields = {}
    q = pos + 4
    while q < stop:
        if q + 4 > stop:
            return None
        flen = _u32(buf, q)[0]
        q += 4
        if flen < 2 or q + flen > stop:
            return None
        name, sep, value = bytes(buf[q:q + flen]).partition(b"=")
        if not sep or not name:
            return None
        fields[name] = value
        q += flen
    return fields, stop


_NEEDS = {_MSGDATA: {b"conn": 4, b"time": 8}, _CONNECTION: {b"conn": 4, b"topic": None},
          _CHUNK: {b"compression": None, b"size": 4}, _IDXDATA: {b"ver": 4, b"conn": 4, b"count": 4},
          _CHUNK_INFO: {b"ver": 4, b"chunk_pos": 8, b"count": 4},
          _BAGHEADER: {b"index_pos": 8, b"conn_count": 4, b"chunk_count": 4}}


def _record(buf, pos: int, end: int):
    """(op, fields, data start, data end) of a valid ROS 1 record at ``pos``, or None."""
    got = _header(buf, pos, end)
    if got is None:
        return None
    fields, stop = got
    op = fields.get(b"op", b"")
    if len(op) != 1 or op[0] not in _NEEDS:
        return None
    op = op[0]
    for name, size in _NEEDS[op].items():
        if name not in fields or (size is not None and len(fields[name]) != size):
            return None
    dlen = _u32(buf, stop)[0]
    dstart = stop + 4
    if dstart + dlen > end:
        return None
    if op == _IDXDATA and dlen != 12 * _u32(fields[b"count"])[0]:
        return None
    if op == _CHUNK_INFO and dlen != 8 * _u32(fields[b"count"])[0]:
        return None
    return op, fields, dstart, dstart + dlen


def _resync_ros1(buf, pos: int, end: int, w: Walk) -> int:
    """The first offset at or after ``pos`` where a valid record starts that is followed by
    another valid record (or by the end); ``end`` when there is none. Searched a window at a
    time, each window's pages given back after it."""
    while pos < end:
        stop = min(end, pos + _STEP)
        h = buf.find(b"op=", pos, min(end, stop + 2))
        if h < 0:
            w.release(buf, pos, stop - _BACK)
            pos = stop
            continue
        if h >= 8 and _u32(buf, h - 4)[0] == 4:  # the op field is "op=X": 4 bytes
            for s in range(max(h - 8 - _BACK, 0), h - 7):
                hlen = _u32(buf, s)[0]
                if not (h - 4 < s + 4 + hlen <= s + 4 + _MAX_HEADER):
                    continue
                rec = _record(buf, s, end)
                if rec is not None and (rec[3] == end or _record(buf, rec[3], end) is not None
                                        or (rec[0] == _CHUNK and _record(buf, rec[2], end))):
                    return s
        pos = h + 1
    return end


def _decompress(comp: bytes, data: bytes, size: int) -> bytes:
    if comp == b"bz2":
        out = bz2.decompress(data)
    elif comp == b"lz4":
        import lz4.frame  # a rosbags dependency; only lz4 bags need it

        out = lz4.frame.decompress(data)
    else:
        raise ValueError(f"compression {comp!r}")
    if len(out) != size:
        raise ValueError("size")
    return out


def _conn_data(data: bytes) -> str | None:
    """The message type named in a connection record's data (header fields, data_len their
    length)."""
    fields = _header(struct.pack("<I", len(data)) + data + b"\0\0\0\0", 0, len(data) + 8)
    if fields is None or b"type" not in fields[0]:
        return None
    try:
        return ros_msgtype(fields[0][b"type"].decode())
    except UnicodeDecodeError:
        return None


def _cut(buf, pos: int, end: int):
    """(op, fields, data start) of a record whose header is whole but whose data the end of the
    file cuts, or None."""
    hlen = _u32(buf, pos)[0] if pos + 4 <= end else 0
    got = _header(buf, pos, pos + 4 + hlen + 4) if 8 <= hlen <= _MAX_HEADER and pos + 8 + hlen <= end else None
    if got is None or len(got[0].get(b"op", b"")) != 1:
        return None
    return got[0][b"op"][0], got[0], got[1] + 4


def _walk_ros1(buf, pos: int, end: int, w: Walk) -> None:
    while pos < end:
        rec = _record(buf, pos, end)
        if rec is None:
            cut = _cut(buf, pos, end)
            if cut is not None and cut[0] == _CHUNK and cut[1].get(b"compression") == b"none":
                w.other()
                pos = cut[2]  # a chunk the end of the file cuts: its whole records are kept
                continue
            if cut is not None and cut[0] in _NEEDS:  # the last record, cut short
                w.truncated += end - pos
                return
            q = _resync_ros1(buf, pos + 1, end, w)
            w.skip(buf, pos, q)
            pos = q
            continue
        op, fields, dstart, dend = rec
        w.tick(pos, buf)
        if op == _MSGDATA:
            sec, nsec = struct.unpack("<II", fields[b"time"])
            w.message(_u32(fields[b"conn"])[0], sec * 1_000_000_000 + nsec, bytes(buf[dstart:dend]))
            pos = dend
            continue
        w.other()
        if op == _CHUNK and fields[b"compression"] == b"none":
            pos = dstart  # its records are walked like the file's own
            continue
        if op == _CHUNK:
            mark = w.mark()
            try:
                inner = _decompress(fields[b"compression"], bytes(buf[dstart:dend]), _u32(fields[b"size"])[0])
            except Exception:  # a damaged compressed chunk: its messages are lost, counted
                w.lose_chunk(mark, dend - dstart)
            else:
                _walk_ros1(inner, 0, len(inner), w)
                w.other()
                if w.ranges != mark[1] or w.truncated != mark[5]:  # decompressed, but damaged
                    w.lose_chunk(mark, dend - dstart)
        elif op == _CONNECTION:
            topic = fields[b"topic"].decode(errors="replace")
            msgtype = _conn_data(bytes(buf[dstart:dend]))
            if msgtype:
                w.conns[_u32(fields[b"conn"])[0]] = (topic, msgtype)
        elif op == _CHUNK_INFO:
            w.indexed = True
            for k in range(_u32(fields[b"count"])[0]):
                cid, count = struct.unpack_from("<II", buf, dstart + 8 * k)
                w.expected[cid] = w.expected.get(cid, 0) + count
        pos = dend


def recover_ros1(path: Path, mm, size: int, progress) -> RecoveredBag:
    """Every intact message of a ROS 1 bag (see the module's docstring)."""
    if mm[:len(_ROS1_MAGIC)] != _ROS1_MAGIC:
        raise FormatError(f"{path}: no '#ROSBAG V2.0' line at the start: not a ROS 1 bag (2.0)")
    w = Walk(progress, size, mm)
    _walk_ros1(mm, len(_ROS1_MAGIC), size, w)
    return w.result(size)
