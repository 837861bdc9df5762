"""The intact stretches of a ULog file, found in time linear in its size, and a file object that
shows a parser only those.

A ULog file is a 16-byte header and then messages ``uint16 msg_size, uint8 msg_type, payload``
(PX4 "ULog File Format"). pyulog walks them one by one; where a header is not a message (type 0,
size 0, or an unknown type of more than 10,000 bytes) it steps one byte and tries again, a Python
loop iteration per byte: zero padding or garbage of 200 MB costs minutes. Here the message chain
is walked first (one step per message), and each break is resynchronised with numpy over the
bytes that follow: the next position where three messages of known types follow each other (or
run to the end of the file). The bytes between are cut out, so the parser sees the intact
messages back to back; the cut stretches are counted (zero padding apart from damage).

The file is read through an ``mmap`` whose pages are released after each chunk is screened
(``madvise(MADV_DONTNEED)``), so the resident memory stays a few chunks whatever the file's size.
"""

from __future__ import annotations

import bisect
import io
import mmap
import os
import struct
from dataclasses import dataclass

import numpy as np

from ..progress import report
from ._pages import release_pages

__all__ = ["UlogSpans", "SpanReader", "scan_ulog"]

_HEADER_BYTES = 16
#: the message types of the ULog specification (PX4 docs, "ULog File Format")
_KNOWN_TYPES = b"BFIMPQADLCSOR"
_KNOWN = np.zeros(256, dtype=bool)
_KNOWN[np.frombuffer(_KNOWN_TYPES, dtype=np.uint8)] = True
#: pyulog skips an unknown message type up to this size as a newer type, not damage
_UNKNOWN_MAX = 10000
_CHAIN = 8  # messages that must follow each other for a resynchronisation point
#: a message of a resynchronisation chain is at most this long [bytes]: PX4's topics and
#: definitions are far shorter, and random sizes (uniform to 65535) mostly exceed it
_RESYNC_MAX = 8192
_LOOKAHEAD = _CHAIN * (3 + _RESYNC_MAX)
_CHUNK = 1 << 20
_HEAD = struct.Struct("<HB")


@dataclass(frozen=True)
class UlogSpans:
    """Where the messages of a ULog file are.

    Attributes
    ----------
    spans : tuple of (int, int)
        ``(start, end)`` byte ranges kept, in file order; together they hold every message the
        chain walk found (and any tail the walk could not judge).
    padding_runs, padding_bytes : int
        Cut stretches of zero padding (a log padded to a card's size) and their zero bytes.
    damaged_runs, damaged_bytes : int
        Cut stretches of anything else (corruption, garbage), and the rest of a message cut by
        padding (the non-zero bytes before the zeros).
    size : int
        File size [bytes].
    """

    spans: tuple
    padding_runs: int = 0
    padding_bytes: int = 0
    damaged_runs: int = 0
    damaged_bytes: int = 0
    size: int = 0

    @property
    def cut(self) -> bool:
        """True when anything was cut out."""
        return bool(self.padding_runs or self.damaged_runs)


def _release(mm: mmap.mmap, upto: int) -> None:
    """Drop the mapped pages before ``upto`` from the resident set."""
    release_pages(mm, 0, upto)


def _resync(mm: mmap.mmap, start: int, n: int) -> int:
    """First position at or after ``start`` where ``_CHAIN`` messages of known types follow each
    other (fewer when they run exactly to the end of the file); ``n`` when there is none. In
    random bytes a header of a known type turns up at about one position in 20, so a chain of
    eight is a false start about once in 10**10 positions."""
    s = start
    while s < n:
        b = np.frombuffer(mm, dtype=np.uint8, count=min(n - s, _CHUNK), offset=s)
        nz = np.flatnonzero(b)  # a zero byte starts no message (its size or type would be 0)
        if nz.size == 0:
            _release(mm, s)
            s += b.size
            continue
        s += int(nz[0])
        w_end = min(n, s + _CHUNK + _LOOKAHEAD)
        w = np.frombuffer(mm, dtype=np.uint8, count=w_end - s, offset=s)
        m = w.size
        hdr = np.flatnonzero(_KNOWN[w[2:]]) if m > 2 else np.zeros(0, dtype=np.int64)
        size = w[hdr].astype(np.int64) | (w[hdr + 1].astype(np.int64) << 8)
        fits = (size > 0) & (size <= _RESYNC_MAX)
        hdr, size = hdr[fits], size[fits]
        good = np.zeros(m + 1, dtype=bool)
        good[hdr] = True
        step = np.zeros(m + 1, dtype=np.int64)
        step[hdr] = 3 + size
        limit = m if w_end == n else min(_CHUNK, m)
        cand = hdr[hdr < limit]
        nodes = [cand]
        cur = cand + step[cand]
        alive = np.ones(cand.size, dtype=bool)
        ended = np.zeros(cand.size, dtype=bool)  # the chain ran exactly to the end of the file
        for _ in range(_CHAIN - 1):
            ended |= (cur == n - s)
            inside = cur < m
            alive &= ended | (inside & good[np.minimum(cur, m)])
            nodes.append(np.where(ended | ~inside, -1, cur))
            cur = np.where(ended | ~inside, cur, cur + step[np.minimum(cur, m)])
        starts = cand[alive]
        if starts.size:
            # a chain that starts in garbage can land on intact messages a few of them late: a
            # message of the chain that swallows another chain's start is garbage, and so is
            # its chain (the intact messages are the chain whose messages swallow none)
            clean = np.ones(starts.size, dtype=bool)
            for node in nodes:
                at = node[alive]
                valid = at >= 0
                end = np.where(valid, at + step[np.where(valid, at, m)], -1)
                k = np.searchsorted(starts, at, side="right")
                nxt = starts[np.minimum(k, starts.size - 1)]
                clean &= ~(valid & (k < starts.size) & (nxt < end))
            if clean.any():
                return s + int(starts[np.argmax(clean)])
            if w_end == n:
                return s + int(starts[-1])
        if w_end == n:
            return n
        _release(mm, s)
        s += limit
    return n


def scan_ulog(mm: mmap.mmap, progress=None, stage: str = "reading") -> UlogSpans:
    """Walk the message chain of a ULog file held in ``mm``; cut out what is not a message.

    Parameters
    ----------
    mm : mmap.mmap
        The whole file, read-only.
    progress : callable(Progress), optional
        Events in bytes (unit ``"B"``), about every 4 MiB.
    stage : str
        The events' label.

    Returns
    -------
    UlogSpans
    """
    n = len(mm)
    spans = []
    pad_runs = pad_bytes = bad_runs = bad_bytes = 0
    keep = 0  # start of the stretch being kept
    p = min(_HEADER_BYTES, n)
    unpack = _HEAD.unpack_from
    known = _KNOWN_TYPES
    next_report = _CHUNK
    while p + 3 <= n:
        size, typ = unpack(mm, p)
        if typ == 0 or size == 0 or (typ not in known and size > _UNKNOWN_MAX):
            q = _resync(mm, p + 1, n)
            spans.append((keep, p))
            zeros = _zeros(mm, p, q)
            rest = q - p - zeros
            if rest <= 3 + 0xFFFF and zeros > rest:
                # zero padding, perhaps after the rest of the one message it cut (damage)
                pad_runs, pad_bytes = pad_runs + 1, pad_bytes + zeros
                if rest:
                    bad_runs, bad_bytes = bad_runs + 1, bad_bytes + rest
            else:
                bad_runs, bad_bytes = bad_runs + 1, bad_bytes + q - p
            keep = p = q
        else:
            p += 3 + size
        if p >= next_report:
            _release(mm, p)
            report(progress, min(p, n), n, "B", stage)
            next_report = p + _CHUNK
    spans.append((keep, n))
    report(progress, n, n, "B", stage)
    return UlogSpans(spans=tuple(_merge(spans)), padding_runs=pad_runs, padding_bytes=pad_bytes,
                     damaged_runs=bad_runs, damaged_bytes=bad_bytes, size=n)


def _zeros(mm: mmap.mmap, a: int, z: int) -> int:
    """Zero bytes in ``mm[a:z]``, chunk by chunk (pages released as it goes)."""
    count = 0
    for s in range(a, z, _CHUNK):
        c = np.frombuffer(mm, dtype=np.uint8, count=min(z - s, _CHUNK), offset=s)
        count += c.size - int(np.count_nonzero(c))
        _release(mm, s)
    return count


def _merge(spans):
    out = []
    for a, z in sorted(spans):
        if z <= a:
            continue
        if out and a <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], z))
        else:
            out.append((a, z))
    return out


class SpanReader(io.RawIOBase):
    """A read-only, seekable file that is the concatenation of ``spans`` of the file ``fd``.

    Parameters
    ----------
    fd : int
        An open file descriptor (not closed here).
    spans : sequence of (int, int)
        Byte ranges of the real file, in order.
    """

    def __init__(self, fd: int, spans) -> None:
        super().__init__()
        self._fd = fd
        self._real = [a for a, _ in spans]
        lengths = [z - a for a, z in spans]
        self._virt = list(np.concatenate(([0], np.cumsum(lengths))).astype(int)) if spans else [0]
        self._size = self._virt[-1]
        self._pos = 0

    def readable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return True

    def tell(self) -> int:
        return self._pos

    def seek(self, offset: int, whence: int = os.SEEK_SET) -> int:
        base = {os.SEEK_SET: 0, os.SEEK_CUR: self._pos, os.SEEK_END: self._size}[whence]
        pos = base + int(offset)
        if pos < 0:
            raise OSError(22, "negative seek position")
        self._pos = pos
        return pos

    def readinto(self, buf) -> int:
        view = memoryview(buf).cast("B")
        done = 0
        while done < len(view) and self._pos < self._size:
            k = bisect.bisect_right(self._virt, self._pos) - 1
            off = self._pos - self._virt[k]
            take = min(len(view) - done, self._virt[k + 1] - self._pos)
            got = os.preadv(self._fd, [view[done:done + take]], self._real[k] + off)
            if got <= 0:
                break
            done += got
            self._pos += got
        return done
