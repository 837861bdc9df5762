"""The intact rows of a damaged ROS 2 SQLite bag (``.db3``), read from its pages, not its b-tree.

A damaged page makes SQLite refuse every query that reaches it ("database disk image is
malformed"), and a damaged interior page hides every row below it. Here the rows of the
``messages`` table (``id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB``,
rosbag2's schema) are read straight from the table b-tree leaf pages, wherever they are in the
file (SQLite file format, sqlite.org/fileformat.html: §1.3 the header's page size and reserved
bytes, §1.6 b-tree pages, §2.1 the record format, §1.6 the local payload limit and overflow
pages). A leaf page (type byte 0x0D) is looked for at every offset, not only on the page grid,
so zeros or garbage inserted into the file (which shift every page after them) cost only the
pages they hit; candidates are found with a numpy mask, so the search is linear in the file's
size. A row's id is its rowid: ids missing from the run 1..max are the rows lost.

The topics (``id, name, type, ...``) come from SQLite itself when its schema and the topics
table are readable, else from their leaf pages the same way (rows of six or five text columns
whose type names a message, ``pkg/msg/Name``).
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

import numpy as np

from ._bag_walk import RecoveredBag, Walk

__all__ = ["recover_sqlite"]

_LEAF = 0x0D
_WINDOW = 1 << 20


def _varint(b, p: int, end: int):
    """(value, position after) of a SQLite varint (big-endian, 7 bits a byte, the 9th byte 8)."""
    v = 0
    for k in range(9):
        if p + k >= end:
            return None
        c = b[p + k]
        if k == 8:
            return (v << 8) | c, p + 9
        v = (v << 7) | (c & 0x7F)
        if c < 0x80:
            return v, p + k + 1
    return None


def _size(t: int) -> int:
    """Bytes of a value of serial type ``t`` (§2.1)."""
    return (0, 1, 2, 3, 4, 6, 8, 8, 0, 0, -1, -1)[t] if t < 12 else (t - 12) // 2 if t % 2 == 0 else (t - 13) // 2


def _values(payload: bytes):
    """The column values of one record, or None when it is not a well-formed record."""
    got = _varint(payload, 0, len(payload))
    if got is None or got[0] > len(payload) or got[0] < 2:
        return None
    hsize, p = got
    types = []
    while p < hsize:
        got = _varint(payload, p, hsize)
        if got is None or got[0] in (10, 11):
            return None
        types.append(got[0])
        p = got[1]
    out, q = [], hsize
    for t in types:
        n = _size(t)
        if q + n > len(payload):
            return None
        raw = payload[q:q + n]
        if t == 0:
            out.append(None)
        elif t in (8, 9):
            out.append(t - 8)
        elif t <= 6:
            out.append(int.from_bytes(raw, "big", signed=True))
        elif t == 7:
            out.append(float(np.frombuffer(raw, ">f8")[0]))
        elif t % 2 == 0:
            out.append(bytes(raw))
        else:
            out.append(bytes(raw).decode("utf-8", errors="replace"))
        q += n
    return out if q == len(payload) else None


class _Pages:
    """The file's page geometry, and reading a cell's payload with its overflow pages."""

    def __init__(self, mm, size: int):
        self.mm, self.size = mm, size
        head = bytes(mm[:100])
        page = int.from_bytes(head[16:18], "big") if len(head) >= 100 else 0
        page = 65536 if page == 1 else page
        if page < 512 or page & (page - 1):
            page = 4096  # a damaged header: SQLite's default page size
        self.page = page
        self.usable = page - (head[20] if len(head) >= 100 else 0)

    def payload(self, start: int, c: int, page_end: int):
        """(rowid, payload) of the table leaf cell at ``c`` of the page at ``start``, or None."""
        mm, u = self.mm, self.usable
        got = _varint(mm, c, page_end)
        if got is None:
            return None
        plen, q = got
        got = _varint(mm, q, page_end)
        if got is None:
            return None
        rowid, q = got
        x = u - 35
        if plen <= x:
            return (rowid, bytes(mm[q:q + plen])) if q + plen <= page_end else None
        m = (u - 12) * 32 // 255 - 23
        k = m + (plen - m) % (u - 4)
        local = k if k <= x else m
        if q + local + 4 > page_end:
            return None
        parts = [bytes(mm[q:q + local])]
        nxt = int.from_bytes(mm[q + local:q + local + 4], "big")
        left = plen - local
        hops = 0
        while left > 0:
            off = (nxt - 1) * self.page
            if nxt < 1 or off + 4 + min(left, u - 4) > self.size or hops > self.size // self.page:
                return None
            take = min(left, u - 4)
            parts.append(bytes(mm[off + 4:off + 4 + take]))
            nxt = int.from_bytes(mm[off:off + 4], "big")
            left -= take
            hops += 1
        return rowid, b"".join(parts)


def _leaf_cells(pg: _Pages, start: int):
    """[(rowid, values)] of a table leaf page at ``start`` (1 for page 1: after the file header
    its b-tree header starts at 100), or None when it is not one."""
    mm, u = pg.mm, pg.usable
    h = start + (100 if start == 0 else 0)
    end = start + u
    if end > pg.size or mm[h] != _LEAF:
        return None
    n = int.from_bytes(mm[h + 3:h + 5], "big")
    content = int.from_bytes(mm[h + 5:h + 7], "big") or 65536
    ptrs = h + 8
    if n == 0 or ptrs + 2 * n > start + content or content > u:
        return None
    cells, bad_pointer = [], False
    for k in range(n):
        c = int.from_bytes(mm[ptrs + 2 * k:ptrs + 2 * k + 2], "big")
        if c < content or c >= u:
            bad_pointer = True  # a damaged pointer costs its cell, not the page's others
            continue
        got = pg.payload(start, start + c, end)
        vals = _values(got[1]) if got is not None else None
        cells.append((c, got[0] if got else None, vals if vals is not None and _is_row(vals) else None))
    # damage is a stretch of bytes: a cell that parses next to one that does not (by address)
    # may hold its first or last damaged bytes, and so may the lowest cell when a pointer is
    # damaged (the stretch ran from the pointers up into the cells)
    cells.sort()
    ok = [v is not None for _, _, v in cells]
    keep = [ok[i] and (i == 0 or ok[i - 1]) and (i + 1 == len(ok) or ok[i + 1]) for i in range(len(ok))]
    if bad_pointer and keep:
        keep[0] = False
    out = [(r, v) for (_, r, v), k in zip(cells, keep) if k]
    return out or None


def _candidates(mm, lo: int, hi: int, u: int) -> np.ndarray:
    """Offsets in ``[lo, hi)`` that could start a table leaf page: the type byte, a cell count
    the page can hold, a content start after the pointers and inside the page."""
    n_bytes = min(hi - lo + 8, len(mm) - lo)
    b = np.frombuffer(mm, np.uint8, n_bytes, lo)
    m = len(b) - 8
    if m <= 0:
        return np.empty(0, dtype=np.int64)
    k = np.flatnonzero(b[:m] == _LEAF)  # the type byte first: few positions are left
    n = b[k + 3].astype(np.int32) << 8 | b[k + 4]
    content = b[k + 5].astype(np.int32) << 8 | b[k + 6]
    ok = (n > 0) & (8 + 2 * n <= content) & (content < u)
    return lo + k[ok]


def _zero_blocks(mm, lo: int, hi: int, page: int) -> int:
    """Bytes in the all-zero page-sized blocks of ``[lo, hi)`` (a SQLite page is never all zero:
    zeros inserted or written over pages)."""
    n = (hi - lo) // page
    if n == 0:
        return 0
    b = np.frombuffer(mm, np.uint8, n * page, lo).reshape(n, page)
    return int((~b.any(axis=1)).sum()) * page


def _is_row(v) -> bool:
    return _is_message(v) or _is_topic(v)


def _is_message(v) -> bool:
    return (len(v) == 4 and v[0] is None and isinstance(v[1], int) and isinstance(v[2], int)
            and isinstance(v[3], bytes))


def _is_topic(v) -> bool:
    return (len(v) in (5, 6) and v[0] is None and all(isinstance(x, str) for x in v[1:])
            and v[2].count("/") == 2 and "/msg/" in v[2] and not v[3].startswith("ros2"))


def _sqlite_tables(path: Path):
    """(topics {id: (name, type)}, message counts per topic or None) read by SQLite itself, or
    (None, None) when its schema or these tables are damaged."""
    try:
        con = sqlite3.connect(f"file:{path}?mode=ro&immutable=1", uri=True)
    except sqlite3.Error:
        return None, None
    try:
        topics = {int(i): (str(n), str(t)) for i, n, t in con.execute("SELECT id, name, type FROM topics")}
    except sqlite3.Error:
        topics = None
    counts = None
    try:
        import yaml

        text = con.execute("SELECT metadata FROM metadata").fetchone()[0]
        info = yaml.safe_load(text)
        info = info.get("rosbag2_bagfile_information", info)
        counts = {t["topic_metadata"]["name"]: int(t["message_count"]) for t in info["topics_with_message_count"]}
    except Exception:  # no metadata table (older bags) or a damaged one: the count is unknown
        counts = None
    finally:
        con.close()
    return topics, counts


def recover_sqlite(path: Path, mm, size: int, progress) -> RecoveredBag:
    """Every intact row of the messages table (see the module's docstring)."""
    w = Walk(progress, size, mm)
    pg = _Pages(mm, size)
    rows: dict[int, tuple] = {}
    pages: list[int] = []  # where pages of message rows were found
    carved_topics: dict[int, tuple[str, str]] = {}
    pos = 0
    while pos < size:
        hi = min(size, pos + _WINDOW)
        for s in _candidates(mm, pos, hi, pg.usable).tolist() + ([0] if pos == 0 else []):
            cells = _leaf_cells(pg, int(s))
            if cells and any(_is_message(v) for _, v in cells):
                pages.append(int(s))
            for rowid, v in cells or ():
                if _is_message(v):
                    rows.setdefault(rowid, v)
                elif _is_topic(v):
                    carved_topics.setdefault(rowid, (v[1], v[2]))
        w.padding += _zero_blocks(mm, pos, hi, pg.page)
        w.tick(hi, mm)
        pos = hi
    topics, counts = _sqlite_tables(path)
    w.conns = topics if topics else carved_topics
    for rowid in sorted(rows):
        _, topic_id, stamp, data = rows[rowid]
        w.message(topic_id, stamp, data)
    w.other()
    if rows:
        top = max(rows)
        w.missing_rows = top - len(rows)
    w.indexed = counts is not None
    phase = [s % pg.page for s in pages]
    w.grid_shifts = sum(a != b for a, b in zip(phase, phase[1:]))
    return w.result(size, counts)
