"""The intact records of a damaged MCAP file, walked front to back (:mod:`inskit.io._bag_walk`).

MCAP records are ``opcode u8, length u64, content`` (MCAP specification, "Records"); a chunk's
content holds more records, compressed or not, with the CRC-32 of the uncompressed records. An
uncompressed chunk is walked like the file (its records follow its header); an lz4 or zstd chunk
is decompressed, checked against its CRC and walked. Channels (``id u16, schema_id u16, topic,
message_encoding, metadata``) name the topic and schema; a schema (``id u16, name, encoding,
data``) names the message type; messages are ``channel_id u16, sequence u32, log_time u64,
publish_time u64, data``. A Statistics record's per-channel counts, when it survived, say how
many messages there were.

After damage the walk resynchronises on the first offset whose opcode and length (below 2**32)
make a record that checks structurally and is followed by another: candidates are found with a
numpy mask over the bytes, so a stretch of garbage costs C-speed work, not a Python step per byte.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

from ..errors import FormatError
from ._bag_walk import RecoveredBag, Walk

__all__ = ["recover_mcap"]

_MAGIC = b"\x89MCAP0\r\n"
_HEADER, _FOOTER, _SCHEMA, _CHANNEL, _MESSAGE, _CHUNK = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06
_MSG_INDEX, _STATISTICS, _DATA_END = 0x07, 0x0B, 0x0F
_LAST_OP = 0x0F
_WINDOW = 1 << 20
_u16 = struct.Struct("<H").unpack_from
_u32 = struct.Struct("<I").unpack_from
_u64 = struct.Struct("<Q").unpack_from


def _string(buf, p: int, end: int):
    """(text bytes, position after) of a ``u32 length + bytes`` field, or None."""
    if p + 4 > end:
        return None
    n = _u32(buf, p)[0]
    if p + 4 + n > end:
        return None
    return bytes(buf[p + 4:p + 4 + n]), p + 4 + n


def _check(buf, op: int, c: int, e: int, w: Walk, strict: bool) -> bool:
    """Whether the content ``[c, e)`` of a record of opcode ``op`` is well formed. ``strict``
    (when resynchronising) also asks that a message's channel be known."""
    n = e - c
    if op == _MESSAGE:
        return n >= 22 and (not strict or _u16(buf, c)[0] in w.channels)
    if op == _CHANNEL:
        if n < 16:
            return False
        t = _string(buf, c + 4, e)
        m = t and _string(buf, t[1], e)
        md = m and _string(buf, m[1], e)
        return bool(md) and md[1] == e
    if op == _SCHEMA:
        if n < 14:
            return False
        a = _string(buf, c + 2, e)
        b = a and _string(buf, a[1], e)
        d = b and _string(buf, b[1], e)
        return bool(d) and d[1] == e
    if op == _CHUNK:
        if n < 40:
            return False
        comp = _string(buf, c + 28, e)
        if not comp or comp[0] not in (b"", b"lz4", b"zstd") or comp[1] + 8 > e:
            return False
        return comp[1] + 8 + _u64(buf, comp[1])[0] == e
    if op == _MSG_INDEX:
        return n >= 6 and 6 + _u32(buf, c + 2)[0] == n and _u32(buf, c + 2)[0] % 16 == 0
    if op == _FOOTER:
        return n == 20
    if op == _DATA_END:
        return n == 4
    if op == _HEADER:
        a = _string(buf, c, e)
        b = a and _string(buf, a[1], e)
        return bool(b) and b[1] == e
    return 0 < op <= _LAST_OP and not strict


def _at(buf, p: int, end: int, w: Walk, strict: bool):
    """(opcode, content start, content end) of a well-formed record at ``p``, or None."""
    if p + 9 > end:
        return None
    op, length = struct.unpack_from("<BQ", buf, p)
    if op == 0 or op > _LAST_OP or length > end - p - 9:
        return None
    if not _check(buf, op, p + 9, p + 9 + length, w, strict):
        return None
    return op, p + 9, p + 9 + length


def _resync(buf, pos: int, end: int, w: Walk) -> int:
    """The first offset at or after ``pos`` where a record starts that checks strictly and is
    followed by a well-formed record, a chunk's first record, or the end."""
    lo = pos
    while lo + 9 <= end:
        hi = min(end, lo + _WINDOW + 9)
        b = np.frombuffer(buf, np.uint8, hi - lo, lo)
        m = len(b) - 8
        # an opcode in 1..15 and a length below 2**32 (its four high bytes zero)
        mask = (b[:m] > 0) & (b[:m] <= _LAST_OP) & (b[5:5 + m] == 0) & (b[6:6 + m] == 0) \
            & (b[7:7 + m] == 0) & (b[8:8 + m] == 0)
        for k in np.flatnonzero(mask):
            s = lo + int(k)
            rec = _at(buf, s, end, w, True)
            if rec is None:
                continue
            nxt = _inner_start(buf, rec) if rec[0] == _CHUNK else rec[2]
            if nxt >= end or _at(buf, nxt, end, w, False) is not None:
                return s
        w.release(buf, lo, hi - 8)
        lo = hi - 8
    return end


def _inner_start(buf, rec) -> int:
    """Where an uncompressed chunk's records start."""
    c = rec[1]
    return c + 28 + 4 + _u32(buf, c + 28)[0] + 8


def _decompress(comp: bytes, data: bytes, size: int, crc: int) -> bytes:
    if comp == b"lz4":
        import lz4.frame  # rosbags' dependency for MCAP

        out = lz4.frame.decompress(data)
    else:
        try:
            from compression import zstd  # Python 3.14
        except ImportError:
            from backports import zstd  # what rosbags uses before 3.14
        out = zstd.decompress(data)
    if len(out) != size or (crc and zlib.crc32(out) != crc):
        raise ValueError("chunk does not match its size or CRC")
    return out


def _walk(buf, pos: int, end: int, w: Walk) -> None:
    while pos < end:
        rec = _at(buf, pos, end, w, False)
        if rec is None:
            op, length = struct.unpack_from("<BQ", buf, pos) if pos + 9 <= end else (1, end)
            if 0 < op <= _LAST_OP and pos + 9 + length > end:  # a record the end of the file cuts
                comp = _string(buf, pos + 9 + 28, end) if op == _CHUNK else None
                if comp and comp[0] == b"" and comp[1] + 8 <= end:
                    w.other()
                    pos = comp[1] + 8  # an uncompressed chunk: its whole records are kept
                    continue
                w.truncated += end - pos
                return
            q = _resync(buf, pos + 1, end, w)
            w.skip(buf, pos, q)
            pos = q
            continue
        op, c, e = rec
        w.tick(pos, buf)
        if op == _MESSAGE:
            w.message(_u16(buf, c)[0], _u64(buf, c + 6)[0], bytes(buf[c + 22:e]))
            pos = e
            continue
        w.other()
        if op == _CHUNK:
            comp = _string(buf, c + 28, e)[0]
            start = _inner_start(buf, rec)
            if comp == b"":
                pos = start  # its records are walked like the file's own
                continue
            mark = w.mark()
            try:
                inner = _decompress(comp, bytes(buf[start:e]), _u64(buf, c + 16)[0], _u32(buf, c + 24)[0])
            except Exception:  # a damaged compressed chunk: its messages are lost, counted
                w.lose_chunk(mark, e - start)
            else:
                _walk(inner, 0, len(inner), w)
                w.other()
                # without a CRC (0: not written) damaged bytes may decompress: a record that does
                # not walk or a message logged outside the chunk's own time range tells them
                t0, t1 = _u64(buf, c)[0], _u64(buf, c + 8)[0]
                if w.ranges != mark[1] or w.truncated != mark[5] or not _within(w, mark, t0, t1):
                    w.lose_chunk(mark, e - start)
        elif op == _SCHEMA:
            name = _string(buf, c + 2, e)[0]
            w.schemas[_u16(buf, c)[0]] = name.decode(errors="replace")
        elif op == _CHANNEL:
            cid, sid = _u16(buf, c)[0], _u16(buf, c + 2)[0]
            w.channels[cid] = (_string(buf, c + 4, e)[0].decode(errors="replace"), sid)
        elif op == _STATISTICS:
            _statistics(buf, c, e, w)
        elif op == _FOOTER:
            pos = e
            if buf[pos:pos + len(_MAGIC)] == _MAGIC:
                pos += len(_MAGIC)
            continue
        pos = e


def _within(w: Walk, mark: tuple, t0: int, t1: int) -> bool:
    """Whether every message kept since ``mark`` was logged in ``[t0, t1]``."""
    return all(t0 <= t <= t1 for c, v in w.msgs.items() for t, _ in v[mark[0].get(c, 0):])


def _statistics(buf, c: int, e: int, w: Walk) -> None:
    """Per-channel message counts of a Statistics record (a map of u16 -> u64)."""
    p = c + 8 + 2 + 4 * 4 + 16
    if p + 4 > e:
        return
    n = _u32(buf, p)[0]
    if p + 4 + n != e or n % 10:
        return
    w.indexed = True
    for k in range(n // 10):
        cid, count = struct.unpack_from("<HQ", buf, p + 4 + 10 * k)
        w.expected[cid] = count


def recover_mcap(path: Path, mm, size: int, progress) -> RecoveredBag:
    """Every intact message of an MCAP file (see the module's docstring)."""
    if mm[:len(_MAGIC)] != _MAGIC:
        raise FormatError(f"{path}: no MCAP magic at the start: not an MCAP file")
    w = Walk(progress, size, mm)
    _walk(mm, len(_MAGIC), size, w)
    for cid, (topic, sid) in w.channels.items():
        if sid in w.schemas:
            w.conns[cid] = (topic, w.schemas[sid])
    return w.result(size)
