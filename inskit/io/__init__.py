"""Readers and recorders: every source of IMU samples ends as an :class:`~inskit.log.ImuLog`.

:func:`load` picks the reader from the file name (and, for unknown suffixes, the first bytes);
nothing downstream of :mod:`inskit.io` knows about file formats.
"""

from __future__ import annotations

import inspect
import os
from importlib import resources
from pathlib import Path

from ..errors import ConfigError, FormatError, MissingFileError
from ..log import ImuLog
from .detect import log_kind

__all__ = ["bundled_log_path", "load"]

_BUNDLED = ("data", "tomisuarez2-ImuCalibration", "static-7.5min-100hz-raw.csv")


def load(path, **options) -> ImuLog:
    """Read any supported log into an :class:`ImuLog`.

    Parameters
    ----------
    path : str or os.PathLike
        ``.csv`` ``.txt`` ``.tsv`` ``.dat`` (delimited text, :func:`inskit.io.csv.read_csv`),
        ``.tlog`` (MAVLink telemetry, :func:`inskit.io.mavlink.read_tlog`), ``.bin`` / ``.BIN``
        (ArduPilot DataFlash, :func:`inskit.io.mavlink.read_dataflash`). Other names (``.log``
        included) are sniffed by :func:`inskit.io.detect.log_kind`: DataFlash by its record
        header, text by being UTF-8 without NUL bytes, a tlog by a MAVLink frame after its stamp.
    **options
        Passed to the reader (see each reader's parameters).

    Returns
    -------
    ImuLog

    Raises
    ------
    MissingFileError
        No such file.
    FormatError
        The format cannot be recognised (the message lists the supported ones), or the
        reader found the file malformed.
    """
    name = os.fspath(path)
    p = Path(name)
    if not p.exists():
        raise MissingFileError(f"{name}: no such file")
    if p.is_dir():
        raise MissingFileError(f"{name}: is a directory, not a log file")
    suffix = p.suffix.lower()
    kind = log_kind(name)
    if kind == "text":
        from .csv.reader import read_csv

        return _call(read_csv, name, "delimited text", options)
    if kind in ("tlog", "dataflash"):
        if kind == "tlog":
            from .mavlink.tlog import read_tlog as reader
        else:
            from .mavlink.dataflash import read_dataflash as reader
        return _call(reader, name, "MAVLink .tlog" if kind == "tlog" else "DataFlash .bin", options)
    raise FormatError(
        f"{name}: unknown log format (suffix {suffix or 'none'!r}); supported: delimited text "
        "(.csv, .txt, .tsv), MAVLink telemetry (.tlog), ArduPilot DataFlash (.bin)"
    )


def _call(reader, name: str, what: str, options: dict) -> ImuLog:
    """Call a reader, turning options it does not take into a ConfigError (not a TypeError)."""
    params = inspect.signature(reader).parameters
    if not any(p.kind is p.VAR_KEYWORD for p in params.values()):
        valid = [k for k, p in params.items() if p.kind is p.KEYWORD_ONLY]
        unknown = sorted(set(options) - set(valid))
        if unknown:
            raise ConfigError(
                f"{name}: option(s) {', '.join(unknown)} do not apply to {what} logs; "
                f"valid: {', '.join(valid) or 'none'}"
            )
    return reader(name, **options)


def bundled_log_path() -> Path:
    """Path of the example log shipped with inskit.

    A 7.5 min static MPU6050 recording at 100 Hz in raw counts (tomisuarez2/ImuCalibration,
    MIT licence; see ``inskit/data/PROVENANCE.md``).
    """
    ref = resources.files("inskit").joinpath(*_BUNDLED)
    path = Path(str(ref))
    if not path.is_file():
        raise MissingFileError(f"bundled example log missing from the installation: {path}")
    return path
