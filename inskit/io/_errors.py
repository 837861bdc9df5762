"""Error wording the file readers share: a builder's error named after the file, a library's
exception shortened to one line, an instance id checked once for every reader."""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError, InskitError

__all__ = ["as_id", "brief", "named"]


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


def as_id(value, name: str) -> int | None:
    """An instance/system/component id as an int ("1" and 1 mean the same instance)."""
    if value is None:
        return None
    if isinstance(value, str) and value.strip().isdigit():
        return int(value)
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ConfigError(f"{name} must be an integer such as 0 or 1, got {value!r}")
    return int(value)
