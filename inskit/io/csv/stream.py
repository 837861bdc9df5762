"""Read a delimited-text log in bounded pieces: head first, then the data block chunk by chunk.

Why in pieces: a whole-file read held the bytes, the decoded text and several working copies at
once (4.6 times the file for an 8-hour log) and showed no progress until the parse was over;
binary content was only looked for in the first 4 kB, so a NUL-padded file was decoded in full
before being refused. Here the file is read in :data:`CHUNK_BYTES` blocks; each block is checked
for NUL bytes and UTF-8 as it arrives (refused with the byte offset and line), cut at its last
line end, parsed on its own and copied into one growing array, and a progress event in bytes
follows every block.

The parse of a piece is the one of :mod:`inskit.io.csv.parse`: a plain piece (one-character
delimiter, no quotes, no decimal comma, no trailing delimiter) goes to ``pyarrow.csv``
(correctly rounded float parsing, so values equal Python's and numpy's bit for bit); a piece it
does not take cleanly (a comment, an empty field, a wrong field count, a blank line) and every
other piece go to the numpy path (one :func:`numpy.loadtxt` pass, then the line walk), which
owns every error message.
"""

from __future__ import annotations

import os
import re
import stat
from dataclasses import dataclass

import numpy as np

from ...errors import FormatError, MissingFileError
from ...progress import ProgressCallback, report
from . import tail as _tail
from .parse import _MAX_PREAMBLE, _fields, _parse_arrow, _parse_fast, _parse_slow, _preamble, _show

__all__ = ["CHUNK_BYTES", "TextLog"]

#: bytes read, checked and parsed at a time (memory beyond the result is a few times this)
CHUNK_BYTES = 16 << 20
#: a line longer than this is no IMU log row: refused instead of buffered
MAX_LINE_BYTES = 16 << 20
_HEAD_BLOCK = 1 << 16
#: a quoted number with one decimal comma: "-0,01", "9,81e-3"
_QUOTED_DECIMAL_COMMA = re.compile(r'"\s*([+-]?\d+),(\d+(?:[eE][+-]?\d+)?)\s*"')
_TERMINATOR = re.compile(rb"\r\n|\r|\n")


@dataclass(frozen=True)
class Head:
    """The lines before the data block, and what they say about it."""

    lines: list
    row: int  # index of the header row in ``lines``
    meta: dict  # key,value preamble (``Fs,100``)
    delimiter: str | None
    names: list
    trailing: bool  # every row ends with a delimiter
    header: bool = True  # False: no header row, ``row`` is the first data row, names are numbers
    skipped: int = 0  # lines skipped before ``lines[0]`` (skip_rows)


def _lines_in(raw: bytes) -> int:
    """Line ends in ``raw`` counted as the reader counts lines (CRLF, CR and LF each one)."""
    # numpy's vectorized compare counts a 16 MB piece about twice as fast as bytes.count
    n = (int(np.count_nonzero(np.frombuffer(raw, dtype=np.uint8) == 10)) if len(raw) > 1 << 16
         else raw.count(b"\n"))
    if b"\r" in raw:
        n += raw.count(b"\r") - raw.count(b"\r\n")
    return n


def _cut_in_a_character(raw: bytes) -> bool:
    """``raw`` ends inside a multi-byte UTF-8 character (and is otherwise UTF-8)."""
    try:
        raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        return exc.end == len(raw) and exc.reason == "unexpected end of data"
    return False


class TextLog:
    """One delimited-text log being read: :meth:`head`, then :meth:`numbers`.

    Parameters
    ----------
    path : str or os.PathLike
        A file, or a pipe (``<(cat log.csv)``): the file is only read forwards.
    progress : callable(Progress), optional
        Called with :class:`inskit.progress.Progress` events in bytes (unit ``"B"``, total the
        file size, None for a pipe), from 0 before the first read to the size at the end.
    """

    def __init__(self, path, progress: ProgressCallback | None = None):
        self.where = os.fspath(path)
        self._progress = progress
        self._stage = f"reading {os.path.basename(self.where)}"
        self._f = self._open()
        self._buf = b""  # bytes read but not yet consumed
        self._buf_at = 0  # file offset of self._buf[0]
        self._eof = False
        self._line = 1  # file line number of the first line in self._buf
        self._tail = b""  # the end of the last piece parsed: the rows a cut last line follows
        #: what the read found and mended (a cut last line), for the log's warnings
        self.warnings: list[str] = []
        #: file line of a cut last line that was dropped, else None
        self.dropped_line: int | None = None
        try:
            st = os.fstat(self._f.fileno())
            self.size = st.st_size if stat.S_ISREG(st.st_mode) else None
            report(progress, 0, self.size, "B", self._stage)  # a caller's callback may raise
        except BaseException:
            self._close()
            raise

    def __enter__(self) -> "TextLog":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        # the caller's own checks between head() and numbers() may raise (a column map naming
        # no column): the file is closed then too, not left to the garbage collector
        self._close()

    # ------------------------------------------------------------------ reading and checks

    def _open(self):
        name = self.where
        try:
            f = open(name, "rb", buffering=0)
        except FileNotFoundError:
            raise MissingFileError(f"{name}: no such file") from None
        except IsADirectoryError:
            raise MissingFileError(f"{name}: is a directory, not a log file") from None
        except OSError as exc:
            raise MissingFileError(f"{name}: cannot be read ({exc.strerror or exc})") from None
        if os.path.isdir(name):
            f.close()
            raise MissingFileError(f"{name}: is a directory, not a log file")
        return f

    def _close(self) -> None:
        if self._f is not None:
            self._f.close()
            self._f = None

    def _read_block(self, size: int) -> None:
        """Append one block to the buffer, refusing it at once if it holds a NUL byte."""
        try:
            block = self._f.read(size)
        except OSError as exc:
            self._close()
            raise MissingFileError(f"{self.where}: cannot be read ({exc.strerror or exc})") from None
        if not block:
            self._eof = True
            return
        nul = block.find(b"\x00")
        if nul >= 0:
            at = len(self._buf) + nul
            line = self._line + _lines_in(self._buf) + _lines_in(block[:nul])
            self._close()
            raise FormatError(f"{self.where}: line {line}: binary data (NUL byte at byte "
                              f"{self._buf_at + at}), not a delimited text log")
        self._buf = self._buf + block if self._buf else block
        report(self._progress, self._buf_at + len(self._buf), self.size, "B", self._stage)

    def _decode(self, raw: bytes, at: int, line: int, codec: str = "utf-8") -> str:
        """``raw`` (starting at file offset ``at``, line ``line``) as text with LF line ends."""
        try:
            text = raw.decode(codec)
        except UnicodeDecodeError as exc:
            self._close()
            bad = line + _lines_in(raw[:exc.start])
            raise FormatError(f"{self.where}: line {bad}: not UTF-8 text (byte {at + exc.start})") from None
        if "\r" in text:
            text = text.replace("\r\n", "\n").replace("\r", "\n")
        return text

    def _take(self, upto: int) -> bytes:
        """Consume ``self._buf[:upto]``."""
        raw, self._buf = self._buf[:upto], self._buf[upto:]
        self._line += _lines_in(raw)
        self._buf_at += upto
        return raw

    # ------------------------------------------------------------------ the head

    def skip(self, n: int) -> None:
        """Consume the first ``n`` lines unread (a logger's own preamble): ``skip_rows``."""
        left = n
        while left > 0:
            ends = []
            for m in _TERMINATOR.finditer(self._buf):
                if m.end() == len(self._buf) and m.group() == b"\r" and not self._eof:
                    break  # maybe half of a CRLF
                ends.append(m.end())
                if len(ends) == left:
                    break
            if ends:
                self._take(ends[-1])
                left -= len(ends)
            elif self._eof:
                lines = self._line - 1 + (1 if self._buf.strip() else 0)
                self._close()
                raise FormatError(f"{self.where}: skip_rows={n} skips the whole file ({lines} lines)")
            elif len(self._buf) > MAX_LINE_BYTES:
                self._close()
                raise FormatError(f"{self.where}: line {self._line}: longer than "
                                  f"{MAX_LINE_BYTES >> 20} MB, not a delimited text log")
            else:
                self._read_block(_HEAD_BLOCK)

    def head(self, delimiter, headerless: bool = False) -> Head:
        """Read the preamble and the header row (the first lines, at most a few MB).

        ``headerless``: a first row of numbers starts the data (no header row; the columns are
        then named by their numbers, ``"column 1"`` the first) instead of being refused."""
        want = _MAX_PREAMBLE + 1
        skipped = self._line - 1
        while not self._eof and _lines_in(self._buf) < want and len(self._buf) < MAX_LINE_BYTES:
            self._read_block(_HEAD_BLOCK)
        if not self._eof and self._buf.endswith(b"\r"):
            self._read_block(1)  # never cut a CRLF in two
        ends = [m.end() for m in _TERMINATOR.finditer(self._buf)]
        if self._eof or not ends:
            upto = len(self._buf)
            if ends and ends[-1] < upto and _cut_in_a_character(self._buf[ends[-1]:]):
                upto = ends[-1]  # a last line cut in a character: the data block's to judge
        else:  # whole lines only: a block may end inside a multi-byte character
            upto = ends[min(want, len(ends)) - 1]
        text = self._decode(self._buf[:upto], 0, 1, "utf-8-sig")
        lines = text.split("\n")
        if text.endswith("\n"):
            lines.pop()
        if not text.strip() and self._eof and upto == len(self._buf):
            self._close()
            raise FormatError(f"{self.where}: empty file" if not skipped else
                              f"{self.where}: nothing after the {skipped} skipped lines")
        try:
            hdr, meta, d, header = _preamble(lines, self.where, delimiter, headerless, skipped + 1)
        except Exception:
            self._close()
            raise
        names = _fields(lines[hdr].strip(), d)
        trailing = bool(d is not None and names and names[-1] == "" and len(names) > 1)
        if trailing:
            names = names[:-1]
        if not header:  # the data start at this row: named by column number
            names = [f"column {j + 1}" for j in range(len(names))]
            self._take(ends[hdr - 1] if hdr > 0 else 0)
            return Head(lines[:hdr + 1], hdr, meta, d, names, trailing, False, skipped)
        if len(set(n.lower() for n in names)) != len(names) or any(n == "" for n in names):
            self._close()
            raise FormatError(
                f"{self.where}: line {skipped + hdr + 1}: empty or repeated column names: {_show(lines[hdr])}")
        # the data block starts after the header row's line end
        self._take(ends[hdr] if hdr < len(ends) else len(self._buf))
        return Head(lines[:hdr + 1], hdr, meta, d, names, trailing, True, skipped)

    # ------------------------------------------------------------------ the data block

    def _pieces(self):
        """(text, first line, last) of the data block, cut at line ends, CHUNK_BYTES at a time."""
        while True:
            if not self._eof and len(self._buf) < CHUNK_BYTES:
                self._read_block(CHUNK_BYTES)
                continue
            if self._eof:
                cut = len(self._buf)
            else:
                cut = self._buf.rfind(b"\n") + 1
                if cut == 0:  # CR-only line ends, or one enormous line
                    cut = self._buf.rfind(b"\r", 0, len(self._buf) - 1) + 1
                if cut == 0:
                    if len(self._buf) > MAX_LINE_BYTES:
                        self._close()
                        raise FormatError(f"{self.where}: line {self._line}: longer than "
                                          f"{MAX_LINE_BYTES >> 20} MB, not a delimited text log")
                    self._read_block(CHUNK_BYTES)
                    continue
            at, line = self._buf_at, self._line
            raw = self._take(cut)
            last = self._eof and not self._buf
            if raw or last:
                yield raw, at, line, last
            if last:
                return

    def numbers(self, head: Head) -> tuple[np.ndarray, np.ndarray]:
        """The data block as an (n, columns) float array and the file line of each row."""
        rows = _Rows(len(head.names), self.size)
        state = _Decimal()
        try:
            for raw, at, line, last in self._pieces():
                rows.read_bytes = self._buf_at
                if last:
                    raw = self._mend_last(raw, line, head)
                else:
                    # a line the slice cuts at its start is left out of the judging
                    self._tail = raw[-_tail.TAIL_BYTES:].split(b"\n", 1)[-1] if (
                        len(raw) > _tail.TAIL_BYTES) else raw
                # lines of the piece: counted once already when it was taken
                done = None if last else _plain_piece(raw, self._line - line, line, head, state, rows)
                if done:
                    continue
                text = self._decode(raw, at, line)
                block = text.rstrip() if last else text[:-1] if text.endswith("\n") else text
                if block:
                    # the undecoded bytes serve the arrow parse when they are the same text
                    same = len(raw) == len(text) and b"\r" not in raw
                    nlines = self._line - line if same and not last else None
                    _parse_piece(block, line, head, self.where, state, rows,
                                 raw if same else None, nlines, arrow=done is None)
        finally:
            self._close()
        report(self._progress, self._buf_at, self.size, "B", self._stage)
        data, line_no = rows.result()
        if data.shape[0] == 0:
            if self.dropped_line is not None:
                raise FormatError(f"{self.where}: header but no complete data row: line "
                                  f"{self.dropped_line}, the only one, is cut short")
            raise FormatError(f"{self.where}: header but no data rows")
        return data, line_no

    def _mend_last(self, raw: bytes, line: int, head: Head) -> bytes:
        """The last piece (``raw``, from file line ``line``) without its last line when that line
        has no line end and is cut short (:mod:`inskit.io.csv.tail`), with a warning."""
        end = raw.rstrip(b" \t")
        if not end or end.endswith((b"\n", b"\r")):
            return raw  # the file ends with a line end: nothing was cut
        k = max(end.rfind(b"\n"), end.rfind(b"\r")) + 1
        try:
            last = end[k:].decode("utf-8")
        except UnicodeDecodeError as exc:
            if not _cut_in_a_character(end[k:]):
                return raw  # a bad byte, not a cut: the decode names it
            # dropped only when what precedes the cut character is the start of a row (not a
            # comment, not words); otherwise the decode names the line
            start = end[k:k + exc.start].decode("utf-8")
            if start.lstrip().startswith("#"):
                return raw[:k]  # a comment cut short: skipped as any comment, no row lost
            if _tail.cut_reason(start, [], _header_text(head), _header_row(head), len(head.names),
                                head.delimiter, head.trailing) is None:
                return raw
            reason = "no line end, a character cut in two"
        else:
            context = (self._tail + end[:k]).decode("utf-8", "replace")
            before = [b for b in context.replace("\r\n", "\n").replace("\r", "\n").split("\n")
                      if b.strip() and not b.lstrip().startswith("#")]
            reason = _tail.cut_reason(last, before, _header_text(head), _header_row(head), len(head.names),
                                      head.delimiter, head.trailing)
        if reason is None:
            return raw
        at = line + _lines_in(raw[:k])
        self.dropped_line = at
        self.warnings.append(f"{self.where}: line {at}: last line cut short ({reason}): dropped; "
                             "the rows before it are kept")
        return raw[:k]


def _header_row(head) -> int:
    """The header's line index in the file without the ``key,value`` preamble above it (the
    recorder's settings), as :func:`inskit.io.csv.tail.cut_reason` takes it."""
    return head.row - len(head.meta) + head.skipped


def _header_text(head: Head) -> str:
    """The header line's text, for judging a cut last line ("" when there is none)."""
    return head.lines[head.row] if head.header else ""


class _Decimal:
    """Decimal comma or point, decided once for the file (``;``-separated logs)."""

    def __init__(self):
        self.comma: bool | None = None


def _plain_piece(raw: bytes, nlines: int, first_line: int, head: Head, state: _Decimal,
                 rows: "_Rows") -> bool | None:
    """Parse a piece that ends with a line end straight from its bytes with pyarrow, when they
    are the text (ASCII, LF line ends) and :func:`_parse_piece` would give it to pyarrow as it
    is (no trailing delimiter, no quotes, no decimal comma). True when done; None when the piece
    is not such a piece, False when pyarrow refused it (nothing is then changed, and the piece
    goes through :func:`_parse_piece`, without a second pyarrow try). Saves decoding and copying
    the text of every piece of a long plain log."""
    d = head.delimiter
    if (d is None or head.trailing or len(raw) < 2 or not raw.endswith(b"\n")
            or b"\r" in raw or b'"' in raw or not raw.isascii()):
        return None
    if d == ";":
        if b"." in raw:
            if state.comma:
                return None  # _parse_piece names the line
        elif b"," in raw and state.comma is not False:
            return None  # decimal commas
    ncols = len(head.names)
    if _parse_arrow(memoryview(raw)[:-1], ncols, d, nlines, out=rows.reserve(nlines)) is None:
        return False
    if d == ";" and b"." in raw:
        state.comma = False  # as _parse_piece decides it
    rows.commit(nlines, first_line)
    return True


def _parse_piece(block: str, first_line: int, head: Head, where: str, state: _Decimal, rows: "_Rows",
                 raw: bytes | None = None, nlines: int | None = None, arrow: bool = True) -> None:
    """Parse one piece of the data block into ``rows``: pyarrow for a plain piece, else (or when
    pyarrow refuses it) the numpy path, which names the first bad line."""
    d = head.delimiter
    if head.trailing:
        block = re.sub(rf"{re.escape(d)}[ \t]*$", "", block, flags=re.M)
    quoted = '"' in block
    if quoted:
        if d == ",":
            # a quoted field is one field whatever it holds: in a comma-separated log a comma
            # inside the quotes is a decimal comma ("0,01" as spreadsheets of decimal-comma
            # locales write it), not a delimiter
            block = _QUOTED_DECIMAL_COMMA.sub(r"\1.\2", block)
        block = block.replace('"', "")
    comma = False
    if d == ";":
        if "." in block:
            if state.comma:
                k = block.index(".")
                line = first_line + block.count("\n", 0, k)
                raise FormatError(f"{where}: line {line}: a decimal point in a log whose earlier "
                                  "rows use decimal commas")
            state.comma = False
        elif "," in block and state.comma is not False:
            state.comma = comma = True
            block = block.replace(",", ".")
    ncols = len(head.names)
    if arrow and d is not None and not (quoted or comma or head.trailing):
        # the piece's bytes serve when they are the block as ASCII (with trailing white space)
        data = memoryview(raw)[:len(block)] if raw is not None else block.encode()
        if nlines is None:
            nlines = int(np.count_nonzero(np.frombuffer(data, dtype=np.uint8) == 10)) + 1
        # written straight into the rows' own buffer: no copy of the piece's values between
        if _parse_arrow(data, ncols, d, nlines, out=rows.reserve(nlines)) is not None:
            rows.commit(nlines, first_line)
            return
    data = _parse_fast(block, ncols, d)
    if data is not None:
        rows.add(data, np.arange(data.shape[0], dtype=np.int64) + first_line)
        return
    rows.add(*_parse_slow(block.split("\n"), first_line, ncols, d, where))


class _Rows:
    """Rows of every piece in one array, grown by estimate so the total is copied rarely.

    Stored column by column (``(columns, rows)``) and handed out transposed: the readers take
    whole columns (a channel, the stamps), which are then contiguous. A piece is either parsed
    straight into :meth:`reserve`'s view and then :meth:`commit`-ted, or :meth:`add`-ed."""

    def __init__(self, ncols: int, size: int | None):
        self.ncols, self.size = ncols, size
        self.cols = np.empty((ncols, 0))
        self.line_no = np.empty(0, dtype=np.int64)
        self.n = 0
        self.read_bytes = 0  # of the file so far: the growth estimate's rows per byte

    def reserve(self, k: int) -> np.ndarray:
        """The ``(columns, k)`` view where the next ``k`` rows go (not yet counted)."""
        need = self.n + k
        if need > self.cols.shape[1]:
            # rows per byte so far times the bytes still to come, 5 % spare
            cap = need
            if self.size and self.read_bytes:
                cap = max(need, int(need * max(self.size, self.read_bytes) / self.read_bytes * 1.05) + 16)
            cap = max(cap, int(self.cols.shape[1] * 1.25))
            grown = np.empty((self.ncols, cap))
            grown[:, :self.n] = self.cols[:, :self.n]
            self.cols = grown
            self.line_no = _grown(self.line_no, self.n, cap)
        return self.cols[:, self.n:need]

    def commit(self, k: int, first_line: int) -> None:
        """Count the ``k`` rows written into :meth:`reserve`'s view: consecutive file lines."""
        self.line_no[self.n:self.n + k] = np.arange(first_line, first_line + k, dtype=np.int64)
        self.n += k

    def add(self, data: np.ndarray, line_no: np.ndarray) -> None:
        """Copy ``(rows, columns)`` values and their file line numbers in."""
        k = data.shape[0]
        self.reserve(k)[:] = data.T
        self.line_no[self.n:self.n + k] = line_no
        self.n += k

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        if self.n != self.line_no.shape[0]:
            self.line_no.resize(self.n, refcheck=False)  # realloc in place
        return self.cols[:, :self.n].T, self.line_no


def _grown(a: np.ndarray, n: int, cap: int) -> np.ndarray:
    out = np.empty((cap,) + a.shape[1:], dtype=a.dtype)
    out[:n] = a[:n]
    return out
