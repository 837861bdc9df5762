"""Is the last line of a delimited-text log cut short? (a recorder killed, a disk full, a file
still being written).

Only the file's last line can be cut by such an end, and only a last line with no line end after
it: that line is judged here, every other line is parsed as it is (a short line in the middle
stays a :class:`~inskit.errors.FormatError` naming it). A cut last line is dropped with one
warning and the rows before it are kept; a last line that is whole is a row like any other (many
writers omit the final line end).

What counts as cut, with ``n`` the header's field count:

* fewer than ``n`` fields, or a last field that is empty or the start of a number (``1.5e-``,
  ``-``), or a multi-byte character cut in two: the fields before it must be numbers (a last
  line of words, a trailer, is no cut row and stays an error);
* a last field whose form differs from the same field in every one of the rows just before it,
  in a way only a cut makes: no decimal point (or exponent, closing quote, trailing delimiter)
  where every row before has one, a trailing decimal point none of them has, fewer exponent
  digits or fewer decimals than a fixed number they all share, or a line shorter than the fixed
  width of them all;
* any last line without a line end under the header of inskit's own recorders
  (:data:`~inskit.io.csv.writer.CANONICAL_COLUMNS`, as :class:`~inskit.io.csv.writer.CanonicalCsvWriter`
  writes it, under its ``key,value`` preamble if any): that writer ends every row, so such a line
  was cut, maybe inside its last field.

The choice left: in another writer's file, a last field cut between two digits of a number of
varying length (``0.12`` of ``0.1234``) looks whole, and is kept. Dropping every unended last
line would instead lose a row of every file whose writer omits the final line end.
"""

from __future__ import annotations

import re

from .parse import _fields, _is_number
from .writer import CANONICAL_COLUMNS

__all__ = ["TAIL_BYTES", "cut_reason"]

#: bytes of the end of the rows before the last line kept to judge its form
TAIL_BYTES = 4096
_RECORDER_HEADER = ",".join(CANONICAL_COLUMNS)
_BEFORE = 8  # rows before the last one its form is compared with
_MIN_BEFORE = 3  # fewer say nothing about a writer's fixed form


def cut_reason(line: str, before: list[str], header: str, header_row: int, ncols: int, d,
               trailing: bool) -> str | None:
    """Why the last line (no line end after it) is cut, or None when it is a whole row.

    Parameters
    ----------
    line : str
        The last line, without trailing white space.
    before : list of str
        The data lines just before it (blank and comment lines left out), oldest first.
    header, header_row : str, int
        The header line's text and its index in the file's lines, not counting the ``key,value``
        preamble lines above it (0: the first line after them).
    ncols : int
        Fields in the header.
    d : str or None
        The delimiter (None: white space).
    trailing : bool
        Every row ends with a delimiter.

    Returns
    -------
    str or None
        Said in the warning: ``"no line end, 3 of 7 fields"``...
    """
    s = line.strip()
    if not s or s.startswith("#"):
        return None  # no row: nothing to drop
    ended = True
    if trailing:
        ended = s.endswith(d)
        if ended:
            s = s[:-1].rstrip()
    parts = _fields(s, d)
    if len(parts) > ncols or not all(_number(p, d) for p in parts[:-1]):
        return None  # no cut of a row makes these: the parse names the line
    last = parts[-1]
    if not _number(last, d):
        if not _NUMBER_PREFIX.fullmatch(last.lower()):
            return None  # a word, not a number cut short
        cut = f", then {last!r}" if last else ""
        return f"no line end, {len(parts) - 1} of {ncols} fields{cut}"
    if len(parts) < ncols:
        return f"no line end, {len(parts)} of {ncols} fields"
    if not ended:
        return f"no line end, no trailing {d!r} as every row has"
    raw_last = (s.split(d) if d is not None else s.split())[-1].strip()
    why = _unlike(raw_last, line, [_last_field(b, d, trailing) for b in before[-_BEFORE:]],
                  before[-_BEFORE:], d)
    if why:
        return f"no line end, its last field {last!r} {why}"
    if header_row == 0 and header.strip() == _RECORDER_HEADER:
        return (f"no line end, and the inskit recorder ends every row: its last field {last!r} "
                "may be cut")
    return None


#: what a number cut short can be: a sign, digits, a point, an unfinished exponent, part of nan/inf
_NUMBER_PREFIX = re.compile(r"[+-]?(?:\d*\.?\d*(?:e[+-]?)?|n|na|i|in|inf|infi|infin|infini|infinit)")


def _number(field: str, d) -> bool:
    f = field.replace(",", ".") if d == ";" else field  # decimal commas
    return bool(f) and "_" not in f and _is_number(f)


def _last_field(line: str, d, trailing: bool) -> str:
    s = line.strip()
    if trailing and d is not None and s.endswith(d):
        s = s[:-1].rstrip()
    return (s.split(d) if d is not None else s.split())[-1].strip()


_SPLIT_EXP = re.compile(r"[eE]")


def _form(field: str, d) -> tuple[bool, bool, int | None, int | None, bool]:
    """(closing quote, decimal point, decimals or None, exponent digits or None, ends with point)."""
    quoted = field.endswith(("'", '"'))
    f = field.strip("'\"").strip()
    mant, *exp = _SPLIT_EXP.split(f, 1)
    point = "." if d != ";" else ("." if "." in mant else ",")
    has_point = point in mant
    decimals = len(mant.split(point, 1)[1]) if has_point else None
    exp_digits = len(exp[0].lstrip("+-")) if exp else None
    return quoted, has_point, decimals, exp_digits, f.endswith(point)


def _unlike(field: str, line: str, fields_before: list[str], lines_before: list[str], d) -> str | None:
    """How the last field's form shows a cut against the same field in the rows before, or None."""
    if len(fields_before) < _MIN_BEFORE:
        return None
    quoted, point, decimals, exp, ends_point = _form(field, d)
    if field.strip("'\"").lower().lstrip("+-") in ("nan", "inf", "infinity"):
        return None
    forms = [_form(f, d) for f in fields_before]
    if not quoted and all(f[0] for f in forms):
        return "has no closing quote, as every row before has"
    if ends_point and not any(f[4] for f in forms):
        return "ends with a decimal point, as no row before does"
    if not point and all(f[1] for f in forms):
        return "has no decimal point, as every row before has"
    if exp is None and all(f[3] is not None for f in forms):
        return "has no exponent, as every row before has"
    if exp is not None and all(f[3] is not None and f[3] > exp for f in forms):
        return "has fewer exponent digits than every row before"
    k = {f[2] for f in forms}
    if len(k) == 1 and None not in k and (decimals or 0) < k.pop():
        return "has fewer decimals than every row before"
    width = {len(b.rstrip()) for b in lines_before}
    if len(width) == 1 and len(line.rstrip()) < width.pop():
        return "ends a line shorter than the fixed width of every row before"
    return None
