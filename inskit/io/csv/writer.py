"""Incremental writer of the canonical CSV (docs/conventions.md §5).

A long recording (hours) must survive a kill: rows are handed to the operating system at least
every ``flush_interval_s`` (as long as the caller writes or calls :meth:`CanonicalCsvWriter.maybe_flush`
more often than that), always as whole lines, and the file is fsynced on close. Values are written
with Python's shortest round-trip ``repr``, so ``float(text) == value`` exactly.
"""

from __future__ import annotations

import errno
import math
import os
import re
import time
from typing import Callable, Sequence

import numpy as np

from ...errors import InputError, MissingFileError, OutputError

__all__ = ["CANONICAL_COLUMNS", "CanonicalCsvWriter"]

#: column order of the canonical CSV written by the recorders
CANONICAL_COLUMNS = (
    "t_s",
    "gyro_x_rad_s",
    "gyro_y_rad_s",
    "gyro_z_rad_s",
    "accel_x_m_s2",
    "accel_y_m_s2",
    "accel_z_m_s2",
    "temp_c",
)


def _checked_preamble(path: str, preamble) -> list:
    """The preamble's (key, number) pairs, refused when the CSV reader could not read them back
    as ``key,value`` lines (a key of one word that is no number, a finite number)."""
    out = []
    for item in preamble:
        key, value = item
        if (not isinstance(key, str) or not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", key)
                or isinstance(value, bool) or not isinstance(value, (int, float))
                or not math.isfinite(value)):
            raise InputError(f"cannot write {path}: preamble line {item!r} must be a word key and a "
                             "finite number")
        out.append((key, value))
    return out


#: fsync of a character device or pipe (``/dev/null``, ``/dev/stdout``) is refused: no error
_NO_SYNC = frozenset({errno.EINVAL, errno.EROFS, errno.ENOTSUP})


class CanonicalCsvWriter:
    """Write a canonical CSV file incrementally.

    Parameters
    ----------
    path : str or os.PathLike
        File to create (an existing file is replaced). Its directory must exist.
    columns : sequence of str
        Header names, in order; defaults to :data:`CANONICAL_COLUMNS`.
    flush_interval_s : float
        Longest time [s] rows stay in memory: a write (or :meth:`maybe_flush`) flushes when the last
        flush is at least this old. With the default 0.5 s and a caller that writes or ticks at
        least every 0.5 s, no row older than 1 s is ever unwritten.
    clock : callable
        Returns a monotonic time [s]; defaults to :func:`time.monotonic` (the recorder passes its own
        clock so that the policy follows a virtual clock in tests).
    preamble : sequence of (str, int or float)
        ``key,value`` lines written above the header row, the settings a recorder knows (the
        MPU6050's ``DLPF_CFG``, ``SMPLRT_DIV``, ``FS_SEL``, ``AFS_SEL``); :func:`~inskit.io.csv.read_csv`
        keeps them as ``source.details["header"]`` (docs/conventions.md §5).

    Notes
    -----
    Rows are written with one ``os.write`` call per flush of whole lines, so a reader never sees
    half a row unless the operating system splits a write (a full disk) or the file is read while
    being written. Every row ends with a line end, the last one included: under this writer's
    canonical header :func:`~inskit.io.csv.read_csv` takes a last line without one for a cut
    and drops it, keeping every row before it. Use as a context manager: leaving the
    block, also by an exception or ``KeyboardInterrupt``, writes every row and fsyncs.
    """

    def __init__(
        self,
        path,
        columns: Sequence[str] = CANONICAL_COLUMNS,
        *,
        flush_interval_s: float = 0.5,
        clock: Callable[[], float] | None = None,
        preamble: Sequence[tuple[str, float]] = (),
    ) -> None:
        self.path = os.fspath(path)
        self.columns = tuple(columns)
        if not self.columns:
            raise InputError("CanonicalCsvWriter needs at least one column")
        if not flush_interval_s > 0:
            raise InputError(f"flush_interval_s must be positive, got {flush_interval_s}")
        self.flush_interval_s = float(flush_interval_s)
        self._clock = clock if clock is not None else time.monotonic
        lines = [f"{key},{value!r}\n" for key, value in _checked_preamble(self.path, preamble)]
        directory = os.path.dirname(os.path.abspath(self.path))
        if not os.path.isdir(directory):
            why = "is a file, not a directory" if os.path.exists(directory) else "does not exist"
            raise MissingFileError(f"cannot write {self.path}: directory {directory} {why}")
        try:
            self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        except OSError as exc:
            raise MissingFileError(f"cannot write {self.path}: {exc.strerror}") from exc
        self._row_format = ",".join(["%r"] * len(self.columns)) + "\n"
        self._pending: list[str] = []
        self._rows = 0
        self._closed = False
        self._write_all(("".join(lines) + ",".join(self.columns) + "\n").encode("ascii"))
        self._last_flush_s = self._clock()

    @property
    def rows(self) -> int:
        """Number of data rows accepted so far (written or pending)."""
        return self._rows

    @property
    def closed(self) -> bool:
        """True once :meth:`close` has run."""
        return self._closed

    def write_rows(self, rows) -> None:
        """Append rows.

        Parameters
        ----------
        rows : array_like, shape (n, len(columns))
            Values in the units named by the header. Written with shortest round-trip repr.
        """
        if self._closed:
            raise InputError(f"cannot write to {self.path}: the writer is closed")
        a = np.asarray(rows, dtype=float)
        if a.ndim != 2 or a.shape[1] != len(self.columns):
            raise InputError(
                f"rows for {self.path} must have shape (n, {len(self.columns)}), got {a.shape}"
            )
        if a.shape[0]:
            fmt = self._row_format
            self._pending.append("".join([fmt % tuple(r) for r in a.tolist()]))
            self._rows += a.shape[0]
        self.maybe_flush()

    def write_columns(self, *columns) -> None:
        """Append rows given column by column (1-D arrays, or 2-D arrays of several columns)."""
        parts = [np.asarray(c, dtype=float) for c in columns]
        parts = [p[:, None] if p.ndim == 1 else p for p in parts]
        self.write_rows(np.hstack(parts) if parts else np.empty((0, len(self.columns))))

    def maybe_flush(self) -> None:
        """Flush if the last flush is at least ``flush_interval_s`` old (call it when idle)."""
        if not self._closed and self._clock() - self._last_flush_s >= self.flush_interval_s:
            self.flush()

    def flush(self) -> None:
        """Hand every pending row to the operating system now."""
        if self._pending:
            data = "".join(self._pending).encode("ascii")
            self._pending.clear()
            self._write_all(data)
        self._last_flush_s = self._clock()

    def close(self) -> None:
        """Write every pending row, fsync and close (idempotent)."""
        if self._closed:
            return
        try:
            self.flush()
            try:
                os.fsync(self._fd)
            except OSError as exc:
                if exc.errno not in _NO_SYNC:
                    raise OutputError(f"cannot write {self.path}: {exc.strerror or exc}") from None
        finally:
            self._closed = True
            os.close(self._fd)

    def _write_all(self, data: bytes) -> None:
        view = memoryview(data)
        while view:
            try:
                n = os.write(self._fd, view)
            except OSError as exc:  # a full disk or device: the file is to blame, not stdout
                raise OutputError(f"cannot write {self.path}: {exc.strerror or exc}") from None
            view = view[n:]

    def __enter__(self) -> "CanonicalCsvWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close()

    def __del__(self) -> None:  # a forgotten writer still leaves its rows on disk
        try:
            self.close()
        except BaseException:
            # nothing raised here can reach a caller: Python would only print it to stderr as
            # "Exception ignored in __del__" (a stop signal arriving during a collection, say)
            pass
