"""Error wording the file readers share: a builder's error named after the file, a library's
exception shortened to one line."""

from __future__ import annotations

from ..errors import InskitError

__all__ = ["brief", "named"]


def named(path: str, build):
    """Call the shared log builder, naming the file in its errors (it knows only the arrays)."""
    try:
        return build()
    except InskitError as e:
        if path in str(e):
            raise
        raise type(e)(f"{path}: {e}") from None


def brief(e: BaseException) -> str:
    """A library's exception as one short line (some carry whole message definitions)."""
    text = " ".join(str(e).split())
    return f"{type(e).__name__}: {text[:160]}{'...' if len(text) > 160 else ''}"
