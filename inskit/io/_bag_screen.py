"""Zero padding and damage in a bag's storage file, found before rosbags reads it, in time linear
in the file's size and with memory bounded by one chunk.

rosbags reads an MCAP file from its footer back (the summary, then the chunks it names): zero
padding after the closing magic makes it refuse the whole bag ("File end magic is invalid"), and
a run of zeros inside makes it read a length from the zeros and allocate without bound (minutes,
then MemoryError). ROS 1 bags and SQLite databases find their index by offset, so padding after
them is harmless, and inside them rosbags refuses at once.

Here the file's tail is screened for zeros (from the end, chunk by chunk); an MCAP file's records
(``opcode u8, length u64, content``; MCAP specification, "Records") are walked up to the footer.
A zero tail beyond the format's own end (an MCAP file's closing magic, a SQLite database's page
count, a ROS 1 bag's last non-zero byte and a few kB) is cut off: the bag is read from a copy of
what precedes it, and the warning says how many bytes. A record of opcode 0 (zeros or garbage
inside the file) marks the file damaged: its records are walked (:mod:`inskit.io._bag_walk`)
instead of being given to rosbags.
"""

from __future__ import annotations

import os
import shutil
import struct
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from ..errors import FormatError
from ..progress import report

__all__ = ["screened"]

_MCAP_MAGIC = b"\x89MCAP0\r\n"
_FOOTER_OP = 0x02
_CHUNK_OP = 0x06
_CHUNK = 1 << 20
#: a zero tail shorter than this is left to the reader (SQLite pages, block alignment)
_MIN_TAIL = 4096


def _zero_tail(f, size: int) -> int:
    """Bytes of zeros at the end of the open file ``f``, read backwards chunk by chunk."""
    end = size
    buf = bytearray(_CHUNK)
    while end > 0:
        start = max(0, end - _CHUNK)
        f.seek(start)
        view = memoryview(buf)[:end - start]
        f.readinto(view)
        nz = np.flatnonzero(np.frombuffer(view, dtype=np.uint8))
        if nz.size:
            return size - (start + int(nz[-1]) + 1)
        end = start
    return size


def _mcap_end(f, path: Path, size: int, progress) -> tuple[int, bool]:
    """(offset just past the closing magic of an MCAP file, whether its records must be walked:
    a record of opcode 0 or one running past the end was met, or a compressed chunk has no CRC),
    walking its records. The file's size when a record runs past its end (a file cut
    short) or at an opcode 0, which no MCAP record has (zeros or garbage inside the file: rosbags
    would read a length from them and allocate without bound, so the records are walked instead,
    :mod:`inskit.io._bag_mcap`)."""
    f.seek(0)
    if f.read(len(_MCAP_MAGIC)) != _MCAP_MAGIC:
        raise FormatError(f"{path}: no MCAP magic at the start: not an MCAP file")
    p = len(_MCAP_MAGIC)
    next_report = _CHUNK
    unchecked = False
    while p + 9 <= size:
        f.seek(p)
        op, length = struct.unpack("<BQ", f.read(9))
        if op == 0:
            return size, True
        if p + 9 + length > size:
            # a record running past the end: cut short, or a damaged length (rosbags would read
            # around it by the summary and say nothing): the records are walked and it is said
            return size, True
        if op == _CHUNK_OP and length >= 32:
            # a compressed chunk without its CRC (0: not written, as rosbags' own writer does):
            # damaged bytes in it can decompress to wrong messages that rosbags would take; the
            # walk checks each such chunk's records and times instead
            head = f.read(32)
            crc, clen = struct.unpack_from("<II", head, 24)
            unchecked = unchecked or (crc == 0 and clen > 0)
        p += 9 + length
        if op == _FOOTER_OP:
            return p + len(_MCAP_MAGIC), unchecked
        if p >= next_report:
            report(progress, p, size, "B", "screening")
            next_report = p + _CHUNK
    return size, unchecked  # cut short: rosbags says so


def _screen_file(path: Path, progress) -> tuple[int, int, bool]:
    """(bytes to keep, zero tail bytes cut, damaged inside) of one storage file."""
    size = path.stat().st_size
    with open(path, "rb") as f:
        tail = _zero_tail(f, size)
        suffix = path.suffix.lower()
        damaged = False
        if suffix == ".mcap":  # walked whatever its tail: zeros inside cost rosbags minutes
            keep, damaged = _mcap_end(f, path, size - tail, progress) if tail < size else (size, False)
        elif tail < _MIN_TAIL:
            keep = size
        elif suffix == ".db3":
            keep = max(_sqlite_size(f), size - tail)
        else:
            # a ROS 1 bag's last record may end in zero bytes: a few kB of them are kept (its
            # index is found by offset, so what follows is never read)
            keep = size - tail + _MIN_TAIL
    report(progress, size, size, "B", "screening")
    keep = min(keep, size)
    return keep, size - keep, damaged


def _sqlite_size(f) -> int:
    """Page size x page count from a SQLite database header (sqlite.org/fileformat.html §1.3)."""
    f.seek(16)
    head = f.read(16)
    if len(head) < 16:
        return 0
    page = struct.unpack(">H", head[:2])[0]
    page = 65536 if page == 1 else page
    return page * struct.unpack(">I", head[12:16])[0]


def _copy_head(src: Path, dst: Path, keep: int) -> None:
    with open(src, "rb") as a, open(dst, "wb") as b:
        left = keep
        while left > 0:
            chunk = a.read(min(left, _CHUNK))
            if not chunk:
                break
            b.write(chunk)
            left -= len(chunk)


@contextmanager
def screened(path: Path, progress=None):
    """The path rosbags should read (``path`` itself, or a copy without its zero padding), the
    warnings that say what was cut, and whether a storage file is damaged inside (then its
    records are walked, not given to rosbags).

    Parameters
    ----------
    path : Path
        A ``.bag``, ``.db3`` or ``.mcap`` file, or a ROS 2 bag folder.
    progress : callable(Progress), optional
        Events in bytes (unit ``"B"``).

    Yields
    ------
    (Path, list of str, bool)
    """
    files = sorted(q for q in path.iterdir() if q.suffix.lower() in (".mcap", ".db3")) \
        if path.is_dir() else [path]
    cuts = {q: _screen_file(q, progress) for q in files}
    padded = {q: c for q, c in cuts.items() if c[1] > 0}
    damaged = any(c[2] for c in cuts.values())
    warns = [f"{q}: {c[1]} bytes of zero padding after the end of the bag skipped" for q, c in cuts.items()
             if c[1] > 0]
    if not padded:
        yield path, warns, damaged
        return
    with tempfile.TemporaryDirectory(prefix="inskit-bag-") as tmp:
        if path.is_dir():
            out = Path(tmp) / path.name
            out.mkdir()
            for q in path.iterdir():
                if q in padded:
                    _copy_head(q, out / q.name, padded[q][0])
                elif q.is_file():
                    os.symlink(q.resolve(), out / q.name)
        else:
            out = Path(tmp) / path.name
            _copy_head(path, out, padded[path][0])
        yield out, warns, damaged
    shutil.rmtree(tmp, ignore_errors=True)
