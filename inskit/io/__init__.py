"""Readers and recorders: every source of IMU samples ends as an :class:`~inskit.log.ImuLog`.

:func:`load` picks the reader from the file name (and, for unknown suffixes, the first bytes);
nothing downstream of :mod:`inskit.io` knows about file formats.
"""

from __future__ import annotations

import inspect
import os
import stat
from importlib import resources
from pathlib import Path

from ..errors import ConfigError, FormatError, InskitError, MissingFileError
from ..log import ImuLog
from .detect import log_kind

__all__ = ["bundled_log_path", "load"]

_BUNDLED = ("data", "tomisuarez2-ImuCalibration", "static-7.5min-100hz-raw.csv")
_ULOG_HEAD = b"ULog\x01\x12\x35"  # PX4 ULog file magic (ULog file format, header)
_ROS_SUFFIXES = (".bag", ".db3", ".mcap")


def _new_kind(p: Path) -> str | None:
    """PX4 ULog or ROS bag by name (a ROS 2 bag folder by its metadata.yaml), ULog by magic."""
    if p.is_dir() or p.suffix.lower() in _ROS_SUFFIXES:
        return "rosbag"
    if p.suffix.lower() == ".ulg":
        return "ulog"
    try:
        with open(p, "rb") as f:
            return "ulog" if f.read(len(_ULOG_HEAD)) == _ULOG_HEAD else None
    except OSError:
        return None  # log_kind reports an unreadable file


def load(path, **options) -> ImuLog:
    """Read any supported log into an :class:`ImuLog`.

    Parameters
    ----------
    path : str or os.PathLike
        ``.csv`` ``.txt`` ``.tsv`` ``.dat`` (delimited text, :func:`inskit.io.csv.read_csv`),
        ``.tlog`` (MAVLink telemetry, :func:`inskit.io.mavlink.read_tlog`), ``.bin`` / ``.BIN``
        (ArduPilot DataFlash, :func:`inskit.io.mavlink.read_dataflash`), ``.ulg`` (PX4 ULog,
        :func:`inskit.io.ulog.read_ulog`), ``.bag`` / ``.db3`` / ``.mcap`` or a ROS 2 bag folder
        (:func:`inskit.io.rosbag.read_rosbag`). Other names (``.log`` included) are sniffed: ULog
        by its magic, the rest by :func:`inskit.io.detect.log_kind`: DataFlash by its record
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
    try:
        mode = os.stat(name).st_mode
    except FileNotFoundError:
        raise MissingFileError(f"{name}: no such file") from None
    except OSError as exc:  # a directory the user cannot enter, a broken mount
        raise MissingFileError(f"{name}: cannot be read ({exc.strerror or exc})") from None
    if stat.S_ISDIR(mode) and not (p / "metadata.yaml").is_file():
        raise MissingFileError(f"{name}: is a directory, not a log file (nor a ROS 2 bag folder)")
    if not stat.S_ISREG(mode) and not stat.S_ISDIR(mode):  # a pipe, <(process substitution)
        return _load_stream(name, options)
    suffix = p.suffix.lower()
    kind = _new_kind(p) or log_kind(name)
    if kind == "ulog":
        from .ulog import read_ulog

        return _call(read_ulog, name, "PX4 ULog .ulg", options)
    if kind == "rosbag":
        from .rosbag import read_rosbag

        return _call(read_rosbag, name, "ROS bag", options)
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
        "(.csv, .txt, .tsv), MAVLink telemetry (.tlog), ArduPilot DataFlash (.bin), PX4 ULog (.ulg), "
        "ROS bags (.bag, .db3, .mcap, a ROS 2 bag folder)"
    )


def _load_stream(name: str, options: dict) -> ImuLog:
    """Read a pipe once into a temporary file, then load that: sniffing a pipe would consume
    the bytes the reader needs. Messages and ``source.path`` name the pipe, not the copy."""
    import dataclasses
    import shutil
    import tempfile

    with tempfile.TemporaryDirectory(prefix="inskit-") as tmp:
        copy = os.path.join(tmp, os.path.basename(name) or "stdin")
        try:
            with open(name, "rb") as src, open(copy, "wb") as dst:
                shutil.copyfileobj(src, dst, 1 << 20)
        except OSError as exc:
            raise MissingFileError(f"{name}: cannot be read ({exc.strerror or exc})") from None
        if os.path.getsize(copy) == 0:
            raise FormatError(f"{name}: empty input (a pipe that gave no bytes)")
        try:
            log = load(copy, **options)
        except InskitError as exc:
            err = type(exc)(str(exc).replace(copy, name))
            err.sample_index = getattr(exc, "sample_index", None)
            raise err from None
    return dataclasses.replace(log, source=dataclasses.replace(log.source, path=name))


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
