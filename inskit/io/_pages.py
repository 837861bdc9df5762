"""Giving a file's mapped pages back to the kernel once a reader has walked past them.

The readers map a log read-only (``mmap``); the pages they touch are clean copies of the file, so
``madvise(MADV_DONTNEED)`` drops them from the resident set and the kernel reads them again from
the file (or its page cache) if they are ever touched. Called behind a walk or a copy, it keeps a
reader's memory to a few windows whatever the file's size.
"""

from __future__ import annotations

import mmap

__all__ = ["release_pages"]


def release_pages(buf, lo: int = 0, hi: int | None = None) -> None:
    """Drop the whole pages of ``buf[lo:hi]`` (all of it by default) from the resident set.

    A no-op when ``buf`` is not an open ``mmap.mmap`` (bytes, a decompressed chunk), on platforms
    without ``MADV_DONTNEED``, and when the range holds no whole page.
    """
    dontneed = getattr(mmap, "MADV_DONTNEED", None)
    if dontneed is None or not isinstance(buf, mmap.mmap) or buf.closed:
        return
    hi = len(buf) if hi is None else hi
    page = mmap.PAGESIZE
    lo = -(-lo // page) * page  # whole pages inside [lo, hi) only
    hi -= hi % page
    if hi > lo:
        try:
            buf.madvise(dontneed, lo, hi - lo)
        except (OSError, ValueError):  # a range past the mapping's end after a resize
            pass
