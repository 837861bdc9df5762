"""Readers and recorders: every source of IMU samples ends as an :class:`~inskit.io.log.ImuLog`.

:func:`load` picks the reader from the file name (and, for unknown suffixes, the first bytes);
nothing downstream of :mod:`inskit.io` knows about file formats.
"""

from __future__ import annotations

import inspect
import os
import re
import stat
from importlib import resources
from pathlib import Path

from ..errors import ConfigError, FormatError, InputError, InskitError, MissingFileError
from .log import ImuLog
from .detect import TEXT_SUFFIXES, log_kind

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
        Passed to the reader (see each reader's parameters), except ``start_s`` and ``end_s``
        [s]: the time range kept, counted from the log's first sample
        (:func:`inskit.io.timerange.time_range`), for every format.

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

    Examples
    --------
    >>> import inskit
    >>> from inskit.io import bundled_log_path
    >>> log = inskit.load(bundled_log_path())  # the bundled real MPU6050 log, raw counts to SI
    >>> log.sample_rate_hz, log.gyro_rad_s.shape[1]
    (100.0, 3)
    """
    name = _path_arg(path)
    if "start_s" in options or "end_s" in options:
        from .timerange import check_bound, time_range

        start_s, end_s = options.pop("start_s", None), options.pop("end_s", None)
        check_bound(start_s, "start_s"), check_bound(end_s, "end_s")  # before a long read
        return time_range(load(path, **options), start_s, end_s)
    _check_common_options(options)
    p = Path(name)
    try:
        mode = os.stat(name).st_mode
    except FileNotFoundError:
        raise MissingFileError(f"{name}: no such file") from None
    except OSError as exc:  # a directory the user cannot enter, a broken mount
        raise MissingFileError(f"{name}: cannot be read ({exc.strerror or exc})") from None
    if stat.S_ISDIR(mode) and not (p / "metadata.yaml").is_file():
        raise MissingFileError(f"{name}: is a directory, not a log file (nor a ROS 2 bag folder)")
    if stat.S_ISCHR(mode) and not _is_tty(name):  # /dev/zero, /dev/urandom: endless, never a log
        raise FormatError(f"{name}: is a character device, not a log file")
    if not stat.S_ISREG(mode) and not stat.S_ISDIR(mode):  # a pipe, <(process substitution)
        return _load_stream(name, options)
    if stat.S_ISREG(mode) and os.stat(name).st_size == 0:  # whatever its name says it is
        raise FormatError(f"{name}: empty file (0 bytes): nothing was recorded into it")
    suffix = p.suffix.lower()
    kind = _new_kind(p) or log_kind(name)
    if kind == "ulog":
        from .ulog import read_ulog

        return _call(read_ulog, name, "PX4 ULog .ulg", options, ".ulg")
    if kind == "rosbag":
        from .rosbag import read_rosbag

        return _call(read_rosbag, name, "ROS bag", options)
    if kind == "text":
        from .csv.reader import read_csv

        return _call(read_csv, name, "delimited text", options, ".csv")
    if kind in ("tlog", "dataflash"):
        if kind == "tlog":
            from .mavlink.tlog import read_tlog as reader
        else:
            from .mavlink.dataflash import read_dataflash as reader
        return _call(reader, name, "MAVLink .tlog" if kind == "tlog" else "DataFlash .bin", options,
                     "." + ("tlog" if kind == "tlog" else "bin"))
    raise FormatError(
        f"{name}: unknown log format ({f'suffix {suffix!r}' if suffix else 'no suffix'}){_content_hint(name)}; "
        "supported: delimited text "
        "(.csv, .txt, .tsv), MAVLink telemetry (.tlog), ArduPilot DataFlash (.bin), PX4 ULog (.ulg), "
        "ROS bags (.bag, .db3, .mcap, a ROS 2 bag folder)"
    )


def _path_arg(path) -> str:
    """The file name of ``path`` (str, bytes or os.PathLike); a ConfigError that says what to
    pass for anything else (a list of paths, None, a number)."""
    if isinstance(path, (list, tuple, set)):
        raise ConfigError(f"load takes one path, got a {type(path).__name__} of {len(path)}: "
                          "call inskit.load on each file")
    if isinstance(path, bytes):
        return os.fsdecode(path)
    if not isinstance(path, (str, os.PathLike)):
        raise ConfigError(f"path must be a file name (str or pathlib.Path), got {type(path).__name__} "
                          f"{path!r}")
    name = os.fspath(path)
    if isinstance(name, bytes):
        name = os.fsdecode(name)
    if not name:
        raise ConfigError("path is empty: give the log file's name")
    return name


def _check_common_options(options: dict) -> None:
    """Options several readers take, checked once here so that a wrong type is a ConfigError
    naming the option, not a TypeError from deep inside a reader."""
    import numbers

    progress = options.get("progress")
    if progress is not None and not callable(progress):
        raise ConfigError(f"progress must be None or a callable taking one inskit.progress.Progress, "
                          f"got {progress!r}")
    for key, example in (("message", "IMU, RAW_IMU, sensor_combined"), ("topic", "/imu/data")):
        given = options.get(key)
        if isinstance(given, str) and not given.strip():
            # an empty name matches no message: saying "no IMU messages" would blame the log
            raise ConfigError(f"{key} is empty: name one (such as {example}) or leave the option "
                              "out to take the default stream")
    rate = options.get("sample_rate_hz")
    if rate is not None and (isinstance(rate, bool) or not isinstance(rate, (numbers.Real, str))):
        raise ConfigError(f"sample_rate_hz must be a number of Hz, got {rate!r}")


def _is_tty(name: str) -> bool:
    try:
        fd = os.open(name, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY)
    except OSError:
        return False
    try:
        return os.isatty(fd)
    finally:
        os.close(fd)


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


#: what a file's first bytes say it is, for a hint when its name says otherwise
_MAGICS = ((_ULOG_HEAD, "PX4 ULog", ".ulg"), (b"#ROSBAG V2.0", "ROS 1 bag", ".bag"),
           (b"\x89MCAP", "ROS 2 mcap bag", ".mcap"), (b"SQLite format 3\x00", "ROS 2 sqlite3 bag", ".db3"),
           (b"\x1f\x8b", "gzip-compressed file", None), (b"BZh", "bzip2-compressed file", None),
           (b"PK\x03\x04", "zip archive", None), (b"\xfd7zXZ\x00", "xz-compressed file", None))
_SNIFFED = {"tlog": ("MAVLink telemetry log", ".tlog"), "dataflash": ("ArduPilot DataFlash log", ".bin"),
            "text": ("delimited text log", ".csv")}


def _content_hint(name: str, read_as: str | None = None) -> str:
    """'; its content is a MAVLink telemetry log: rename it .tlog' when the bytes say another
    format than the name (a user's rename, a download that kept the wrong suffix), else ''.
    ``read_as`` is the suffix of the reader that already refused the file: advising that same
    format would contradict its refusal."""
    from .detect import sniff

    try:
        with open(name, "rb") as f:
            head = f.read(4096)
        doc = _document_hint(name, head)
        if doc:
            return doc
        kind = next(((k, s) for m, k, s in _MAGICS if head.startswith(m)), None)
        kind = kind or _SNIFFED.get(sniff(name) or "")
    except (OSError, InskitError):
        return ""
    if kind is None:
        return ""
    label, suffix = kind
    own = Path(name).suffix.lower()
    # a compressed file (no suffix to advise) is always named; a format is advised only when it
    # is neither the file's own nor the one whose reader already refused it
    if suffix is not None and (suffix in (own, read_as) or (suffix == ".csv" and own in TEXT_SUFFIXES)):
        return ""
    article = "an" if label[0] in "AEIOU" else "a"
    if suffix is None:
        return f"; its content is {article} {label}: uncompress it first"
    return f"; its content looks like {article} {label}: rename it {suffix}"


def _document_hint(name: str, head: bytes) -> str:
    """'; it is a JSON document (an inskit report), not an IMU log' for a report, drift or EKF
    file given where a log is expected: read as text it would only be 'an unknown layout'."""
    text = head.lstrip(b"\xef\xbb\xbf \t\r\n")
    own = Path(name).suffix.lower()
    if text[:1] in (b"{", b"[") or own == ".json":
        form = "JSON"
    elif own in (".yaml", ".yml") or text.startswith(b"---"):
        form = "YAML"
    else:
        return ""
    m = re.search(rb'schema"?\s*:\s*"?(inskit[.\w/-]*)', head)
    what = f"an inskit document ({m.group(1).decode()})" if m else f"a {form} document"
    return f"; it is {what}, not an IMU log: pass the recording it came from"


def _call(reader, name: str, what: str, options: dict, suffix: str | None = None) -> ImuLog:
    """Call a reader, turning options it does not take into a ConfigError (not a TypeError), and
    adding what the content looks like to a format error from a reader chosen by the name."""
    params = inspect.signature(reader).parameters
    if not any(p.kind is p.VAR_KEYWORD for p in params.values()):
        valid = [k for k, p in params.items() if p.kind is p.KEYWORD_ONLY]
        unknown = sorted(set(options) - set(valid))
        if unknown:
            raise ConfigError(
                f"{name}: option(s) {', '.join(unknown)} do not apply to {what} logs; "
                f"valid: {', '.join(valid) or 'none'}"
            )
    try:
        return reader(name, **options)
    except (InputError, MissingFileError) as exc:  # about the file (an option's error: ConfigError)
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        named = text if name in text else f"{name}: {text}"  # every line names the file it blames
        hint = _content_hint(name, suffix) if isinstance(exc, FormatError) and os.path.isfile(name) else ""
        if named == text and not hint:
            raise
        err = type(exc)(f"{named}{hint}")
        err.sample_index = exc.sample_index
        raise err from None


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
