"""IMU samples from ROS bags: ``sensor_msgs/Imu`` in ROS 1 ``.bag`` and ROS 2 (``.db3``, ``.mcap``).

Read with the ``rosbags`` library (no ROS install). A ROS 2 bag is named by its folder (the one
holding ``metadata.yaml``) or by one storage file (``.db3`` or ``.mcap``).

``sensor_msgs/Imu`` (ROS ``common_msgs``; REP 103 and REP 145 for frames and units):
``angular_velocity`` [rad/s], ``linear_acceleration`` [m/s^2], ``header.stamp`` (sec + nanosec)
the time the sample was taken: the **sample clock** here. The three covariance fields (row-major
3x3; ``[0] = -1`` means "not provided", REP 145) are kept as metadata in
``source.details["covariance"]``, as given by the driver (often a constant, not a measurement).
When every header stamp is zero or the stamps do not advance (drivers that never fill them),
the bag's receive stamps are used instead as host-arrival stamps, with a warning. ``t_s`` counts
from the first stamp, kept as ``source.details["t0_ns"]`` (ns since the Unix epoch, or the sim clock).

Topic choice: ``topic``; with none, the only ``sensor_msgs/Imu`` topic, else an error that lists
them with their message counts and rates.

Damage: when rosbags refuses the bag (its index is damaged or missing, zeros or garbage inside)
or reads fewer messages than the index promises, the storage files are walked for their intact
records (:mod:`inskit.io._bag_walk`); what was lost is said in the quality warnings, and the bag
is refused only when most of it is damaged (docs/formats.md §2).
"""

from __future__ import annotations

import mmap
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError, FormatError, MissingFileError
from ..progress import report
from .log import ImuLog, SourceInfo
from .quality import make_log
from ._errors import brief as _brief, named as _named
from ._bag_screen import screened
from ._bag_decode import decode_imu, fits_layout, sample_times
from ._bag_walk import RecoveredBag, recover_ros1
from ._bag_mcap import recover_mcap
from ._bag_sqlite import recover_sqlite

__all__ = ["IMU_MSGTYPE", "BagTopic", "list_bag_topics", "read_rosbag"]

IMU_MSGTYPE = "sensor_msgs/msg/Imu"
ROS_SUFFIXES = (".bag", ".db3", ".mcap")
_NS = 1e-9


@dataclass(frozen=True)
class BagTopic:
    """One topic of a bag.

    Attributes
    ----------
    topic : str
    msgtype : str
        ROS 2 style type name (``sensor_msgs/msg/Imu``; rosbags uses it for ROS 1 too).
    count : int
        Messages.
    rate_hz : float
        Mean message rate from the bag's receive stamps [Hz] (IMU topics only, else 0).
    """

    topic: str
    msgtype: str
    count: int
    rate_hz: float = 0.0

    def describe(self) -> str:
        """One line, e.g. ``/imu0 (sensor_msgs/msg/Imu, 2000 msgs, 200 Hz)``."""
        rate = f", {self.rate_hz:.4g} Hz" if self.rate_hz else ""
        return f"{self.topic} ({self.msgtype}, {self.count} msgs{rate})"


def _bag_path(path) -> Path:
    p = Path(os.fspath(path))
    if not p.exists():
        raise MissingFileError(f"{p}: no such file or folder")
    if p.is_dir():
        if not (p / "metadata.yaml").is_file():
            raise FormatError(f"{p}: a folder without metadata.yaml is not a ROS 2 bag; name the bag "
                              "folder or one .db3/.mcap storage file")
    elif p.suffix.lower() not in ROS_SUFFIXES:
        raise FormatError(f"{p}: not a ROS bag name (.bag, .db3, .mcap or a ROS 2 bag folder)")
    elif p.stat().st_size == 0:
        raise FormatError(f"{p}: empty file (0 bytes), not a ROS bag")
    return p


class _Unreadable(FormatError):
    """rosbags could not read the bag through its index: the records are walked instead."""


class _NotLocal(FormatError):
    """Most of the bag is damaged: refused even when rosbags read part of it."""


class _Bag:
    """An opened bag; every failure of rosbags (and of the storage libraries below it) becomes a
    FormatError naming the file."""

    def __init__(self, path: Path, shown: Path | None = None):
        self.path = path  # what rosbags reads (a copy without zero padding, perhaps)
        self.shown = shown or path  # what messages name
        self.reader = None
        self.short = False  # an IMU topic gave fewer messages than the index counts

    def __enter__(self):
        try:
            from rosbags.highlevel import AnyReader
            from rosbags.typesys import Stores, get_typestore
        except ImportError as exc:  # pragma: no cover - rosbags is a dependency
            raise FormatError(f"{self.shown}: the ROS bag reader needs rosbags ({exc})") from None
        ros1 = self.path.suffix.lower() == ".bag"
        # bags without embedded definitions (older ROS 2 .db3) are decoded with the standard types
        store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
        try:
            self.reader = AnyReader([self.path], default_typestore=store)
            self.reader.open()
        except Exception as e:  # rosbags raises its own, sqlite3, struct, yaml... errors
            raise _Unreadable(f"{self.shown}: cannot read as a ROS bag "
                              f"({_brief(e).replace(str(self.path), str(self.shown))})"
                              f"{_repair_hint(self.path, e)}") from None
        return self

    def __exit__(self, *exc):
        if self.reader is not None:
            try:
                self.reader.close()
            except Exception:  # closing a damaged bag may fail again; the first error is reported
                pass
        return False

    def topics(self) -> list[BagTopic]:
        out = []
        try:
            for name, info in sorted(self.reader.topics.items()):
                rate = 0.0
                if info.msgtype == IMU_MSGTYPE:
                    stamps = np.array([ts for _, ts, _ in self.reader.messages(connections=info.connections)],
                                      dtype=np.float64) * _NS
                    self.short = self.short or stamps.size < int(info.msgcount or 0)
                    if stamps.size > 1 and stamps[-1] > stamps[0]:
                        rate = float((stamps.size - 1) / (stamps[-1] - stamps[0]))
                out.append(BagTopic(name, str(info.msgtype), int(info.msgcount or 0), rate))
        except Exception as e:
            raise _Unreadable(f"{self.shown}: damaged ROS bag ({_brief(e)})") from None
        return out


#: rosbags' words for a bag whose index or summary at the end is missing: a recording cut short
_CUT_SHORT = ("Bag index looks damaged", "Header could not be read", "File end magic is invalid",
              "database disk image is malformed")


def _repair_hint(path: Path, e: BaseException) -> str:
    """What to run when the bag looks cut short (its index is written last, so a recording that
    was killed has none and rosbags reads nothing of it)."""
    if not any(w in str(e) for w in _CUT_SHORT):
        return ""
    tool = {".bag": "`rosbag reindex`", ".mcap": "`mcap recover`"}.get(path.suffix.lower(),
                                                                       "`ros2 bag reindex` or sqlite3 .recover")
    return f"; it looks cut short (a recording stopped before its index was written) or damaged: repair it with {tool} and read the result"


def list_bag_topics(path) -> list[BagTopic]:
    """Every topic of a bag (IMU topics with their rates).

    Raises
    ------
    MissingFileError, FormatError
    """
    p = _bag_path(path)
    listed, first = None, None
    with screened(p) as (q, _, damaged):
        if not damaged:
            try:
                with _Bag(q, p) as bag:
                    listed = bag.topics()
                    if not bag.short:
                        return listed
            except _Unreadable as e:
                first = e
    try:  # damaged: the topics and counts of the records that are intact
        found, _ = _recovered_topics(p, None, first)
    except FormatError:
        if listed is None:
            raise
        return listed  # what the index says, when nothing better can be read
    return [t for t, _ in found]


def _choose_topic(p: Path, topics, imu, topic: str | None):
    """The IMU topic asked for (or the only one), refused with the IMU topics listed."""
    listed = "; ".join(t.describe() for t in imu)
    if not imu:
        others = "; ".join(t.describe() for t in topics) or "no topics"
        raise FormatError(f"{p}: no {IMU_MSGTYPE} topic; the bag has: {others}")
    if topic is None:
        if len(imu) > 1:
            raise ConfigError(f"{p}: several IMU topics, choose one with topic=: {listed}")
        return imu[0]
    match = [t for t in imu if t.topic == topic]
    if not match:
        other = [t for t in topics if t.topic == topic]
        what = f"{topic!r} is {other[0].msgtype}, not {IMU_MSGTYPE}" if other else f"no IMU topic {topic!r}"
        raise FormatError(f"{p}: {what}; the IMU topics are: {listed}")
    return match[0]


def _decode_messages(bag, p: Path, chosen):
    """Header stamps, receive stamps [ns], gyro and accelerometer rows of the chosen topic, with
    the first message's covariances and frame and whether later covariances differ."""
    conns = [c for c in bag.reader.connections if c.topic == chosen.topic]
    n = chosen.count
    recv = np.empty(n, dtype=np.int64)
    i = 0
    try:
        raws = []
        for conn, ts, raw in bag.reader.messages(connections=conns):
            if i >= n:
                break
            recv[i] = ts
            raws.append(bytes(raw))
            i += 1
        ros1 = p.suffix.lower() == ".bag"
        stamp, gyro, accel, cov0, frame, changed = decode_imu(
            raws, ros1, lambda raw: bag.reader.deserialize(raw, conns[0].msgtype))
    except Exception as e:
        raise _Unreadable(f"{p}: damaged message on {chosen.topic} ({_brief(e)})") from None
    return stamp, recv[:i], gyro, accel, cov0, frame, changed


def _recover_file(path: Path, progress=None) -> RecoveredBag:
    """Walk one storage file (``.bag``, ``.mcap`` or ``.db3``) for its intact messages
    (:mod:`inskit.io._bag_walk`); FormatError when it is not a bag of that kind at all."""
    size = path.stat().st_size
    suffix = path.suffix.lower()
    with open(path, "rb") as f, mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as mm:
        if suffix == ".bag":
            out = recover_ros1(path, mm, size, progress)
        elif suffix == ".mcap":
            out = recover_mcap(path, mm, size, progress)
        else:
            out = recover_sqlite(path, mm, size, progress)
    report(progress, size, size, "B", "recovering")
    return out


def _metadata_counts(p: Path) -> dict | None:
    """Messages per topic from a ROS 2 bag folder's ``metadata.yaml`` (None when unreadable:
    a damaged metadata file costs the count, never the bag)."""
    if not p.is_dir():
        return None
    try:
        import yaml

        info = yaml.safe_load((p / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        return {t["topic_metadata"]["name"]: int(t["message_count"]) for t in info["topics_with_message_count"]}
    except Exception:
        return None


def _recovered_topics(p: Path, progress, first: FormatError | None):
    """[(BagTopic, its recovered messages)] of every topic found by walking the storage files,
    refused when the walk finds nothing or the damage is most of the file; with the warnings
    that say what the walk skipped."""
    files = [p] if p.is_file() else sorted(q for q in p.iterdir() if q.suffix.lower() in (".mcap", ".db3"))
    counts = _metadata_counts(p)
    walked = [_recover_file(f, progress) for f in files]
    if not any(w.topics for w in walked):
        raise first or FormatError(f"{p}: no intact ROS bag record found")
    missing = sum(w.damage.missing_rows for w in walked)
    found = sum(len(t.raws) for w in walked for t in w.topics)
    if missing > found:
        raise _NotLocal(f"{p}: {missing} rows of the messages table are missing and {found} are intact: "
                          "the damage is not local, so nothing of it is trusted")
    ranges = sum(w.damage.ranges for w in walked)
    if ranges * _SPREAD > found:
        raise _NotLocal(f"{p}: {ranges} damaged stretches among {found} intact messages: the damage is "
                        "spread through the bag, not local, so nothing of it is trusted")
    merged: dict[str, list] = {}
    for w in walked:
        for t in w.topics:
            merged.setdefault(t.topic, []).append(t)
    out = []
    for name, parts in sorted(merged.items()):
        recv = np.concatenate([t.recv_ns for t in parts])
        raws = [r for t in parts for r in t.raws]
        expected = counts.get(name) if counts and name in counts else (
            sum(t.expected for t in parts) if all(t.expected is not None for t in parts) else None)
        rate = 0.0
        if parts[0].msgtype == IMU_MSGTYPE and recv.size > 1 and recv.max() > recv.min():
            rate = float((recv.size - 1) / ((recv.max() - recv.min()) * _NS))
        out.append((BagTopic(name, parts[0].msgtype, len(raws), rate), (recv, raws, expected)))
    warns = []
    for f, w in zip(files, walked):
        d = w.damage
        if d.ranges:
            extra = (f"; {d.suspect_messages} message(s) just before the damage dropped as suspect"
                     if d.suspect_messages else "")
            extra += (f"; {d.lost_chunks} compressed chunk(s) would not decompress" if d.lost_chunks else "")
            warns.append(f"{f}: {d.ranges} damaged stretch(es) ({d.damaged_bytes} bytes) skipped, "
                         f"resynchronised on the next intact record{extra}")
        if d.padding_bytes:
            warns.append(f"{f}: {d.padding_bytes} bytes of zeros between records skipped")
        if d.missing_rows:
            warns.append(f"{f}: {d.missing_rows} row(s) of the messages table on damaged pages lost "
                         "(missing from the run of row ids); every intact page was read")
        if d.orphan_messages:
            warns.append(f"{f}: {d.orphan_messages} message(s) of a connection whose own record was lost "
                         "(its topic and type unknown) skipped")
        if d.grid_shifts:
            warns.append(f"{f}: the pages move off SQLite's page grid at {d.grid_shifts} place(s) "
                         "(bytes inserted or cut out); the pages were read where they are")
        if d.truncated_bytes:
            warns.append(f"{f}: the file ends inside a record ({d.truncated_bytes} bytes of it): "
                         "cut short")
        if not w.indexed and counts is None:
            warns.append(f"{f}: the bag's index is missing (cut short or damaged): its messages were "
                         f"found by walking its records ({_REPAIR.get(f.suffix.lower(), _REPAIR[''])} "
                         "makes a copy other tools can read)")
    return out, warns


#: more damaged stretches than one per this many intact messages: the damage is not local
_SPREAD = 20

_REPAIR = {".bag": "`rosbag reindex`", ".mcap": "`mcap recover`", "": "sqlite3 .recover"}


def _read_walked(p: Path, topic: str | None, progress, first: FormatError | None):
    """(IMU topics, the chosen one, its decoded messages, warnings) from the intact records."""
    found, warns = _recovered_topics(p, progress, first)
    topics = [t for t, _ in found]
    imu = [t for t in topics if t.msgtype == IMU_MSGTYPE]
    chosen = _choose_topic(p, topics, imu, topic)
    recv, raws, expected = dict((t.topic, r) for t, r in found)[chosen.topic]
    ros1 = p.suffix.lower() == ".bag"
    fits = np.array([fits_layout(r, ros1) for r in raws], dtype=bool)
    if raws and fits.any() and not fits.all():  # the layout is known: a length off it is damage
        warns.append(f"{chosen.topic}: {int((~fits).sum())} recovered message(s) of a damaged length dropped")
        recv, raws = recv[fits], [r for r, ok in zip(raws, fits) if ok]
    if not raws:
        raise first or FormatError(f"{p}: no intact message on {chosen.topic}")
    if expected is not None and 2 * len(raws) < expected:
        raise _NotLocal(f"{p}: {expected - len(raws)} of the {expected} messages on {chosen.topic} (the "
                        "bag's own count) are lost to the damage: it is not local, so nothing of it is trusted")
    if expected is not None and expected > len(raws):
        warns.append(f"{chosen.topic}: {expected - len(raws)} of {expected} message(s) lost to the damage "
                     "(the count from the bag's own index)")
    elif expected is None and any("damaged stretch" in w or "damaged pages" in w for w in warns):
        warns.append(f"{chosen.topic}: the bag's index did not survive to count the messages lost; the "
                     "gaps in the header stamps show where they were")
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    des = store.deserialize_ros1 if ros1 else store.deserialize_cdr
    try:
        stamp, gyro, accel, cov0, frame, changed = decode_imu(raws, ros1, lambda r: des(r, IMU_MSGTYPE))
    except Exception as e:
        raise FormatError(f"{p}: damaged message on {chosen.topic} ({_brief(e)})") from None
    chosen = BagTopic(chosen.topic, chosen.msgtype, len(raws), chosen.rate_hz)
    return imu, chosen, (stamp, recv, gyro, accel, cov0, frame, changed), warns


def read_rosbag(path, *, topic: str | None = None, progress=None) -> ImuLog:
    """Read one ``sensor_msgs/Imu`` topic of a ROS 1 or ROS 2 bag into an :class:`ImuLog`.

    Parameters
    ----------
    path : str or os.PathLike
        ROS 1 ``.bag``; ROS 2 bag folder, or its ``.db3`` / ``.mcap`` storage file.
    topic : str, optional
        The IMU topic (default: the only one).
    progress : callable(Progress), optional
        Called with :class:`inskit.progress.Progress` events in bytes (unit ``"B"``) while the
        storage files are screened for zero padding (:mod:`inskit.io._bag_screen`) and, for a
        damaged bag, walked for their intact records (:mod:`inskit.io._bag_walk`).

    Returns
    -------
    ImuLog
        Gyro [rad/s] and accelerometer [m/s^2]; header stamps as the sample clock; the driver's
        covariances in ``source.details["covariance"]`` (first message; ``changed`` says whether
        later messages differ).

    Raises
    ------
    MissingFileError, FormatError
        No such bag; damaged beyond a local stretch (a damaged stretch costs only the messages it
        hit: the others are read and the loss is said in the quality warnings); no IMU topic, or
        not the one asked (the message lists the IMU topics and their rates).
    """
    p = _bag_path(path)
    with screened(p, progress) as (q, cut, damaged):
        warns = list(cut)
        got, first = None, None
        if not damaged:
            try:
                with _Bag(q, p) as bag:
                    topics = bag.topics()
                    imu = [t for t in topics if t.msgtype == IMU_MSGTYPE]
                    chosen = _choose_topic(p, topics, imu, topic)
                    got = _decode_messages(bag, p, chosen)
            except _Unreadable as e:
                first = e
    if got is None or len(got[0]) < chosen.count:
        # damaged, cut short or zeros inside: the intact records, walked front to back
        try:
            rec = _read_walked(p, topic, progress, first)
        except FormatError as e:
            if got is None or isinstance(e, _NotLocal):
                raise
            rec = None  # rosbags' partial read stands, with its count of what it could not read
        if rec is not None and (got is None or len(rec[2][0]) > len(got[0])):
            imu, chosen, got, lost = rec
            warns += lost
    stamp, recv, gyro, accel, cov0, frame, changed = got
    i, n = len(stamp), chosen.count
    if i < n:
        warns.append(f"{chosen.topic}: {n - i} of {n} message(s) could not be read")
    kind, t0_ns, t, stamp, recv, gyro, accel = sample_times(p, chosen.topic, stamp, recv, gyro, accel,
                                                             warns)
    details = {
        "topic": chosen.topic, "frame_id": frame, "covariance": cov0,
        "covariance_changed": bool(changed), "t0_ns": t0_ns,
        "imu_topics": [t_.describe() for t_ in imu],
        "time_base": "header.stamp (sample clock)" if kind == "sample-clock" else "bag receive time",
    }
    src = SourceInfo(path=str(p), format="rosbag1" if p.suffix.lower() == ".bag" else "rosbag2",
                     sensor="unknown", details=details)
    host = (recv - t0_ns) * _NS if kind == "sample-clock" else None
    return _named(str(p), lambda: make_log(
        gyro_rad_s=gyro, accel_m_s2=accel, t_s=t, sample_rate_hz=chosen.rate_hz or None,
        rate_source="timestamps", timestamp_kind=kind, source=src, extra_warnings=warns, host_t_s=host))
