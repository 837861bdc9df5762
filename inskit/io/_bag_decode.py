"""``sensor_msgs/Imu`` messages of a bag, serialized, as arrays: stamps, gyro, accelerometer;
and the time base those stamps give (:func:`sample_times`).

``sensor_msgs/Imu`` ends with a fixed block of float64: orientation (4), its covariance (9),
angular_velocity (3), covariance (9), linear_acceleration (3), covariance (9); only the header's
frame_id string before it varies in length. ROS 1 starts with seq, sec, nsec (uint32) and the
string (uint32 length, bytes); ROS 2 CDR with a 4-byte encapsulation header, then sec (int32),
nanosec (uint32) and the string (uint32 length counting its NUL, bytes), the float64 block
aligned to 8 bytes from the end of the encapsulation header (OMG DDS-XTypes / CDR alignment).
So a message's length follows from its frame_id's: a message recovered from a damaged bag whose
length does not is dropped as damaged.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import FormatError
from .plausible import out_of_place, stamp_spikes

__all__ = ["decode_imu", "fits_layout", "imu_cov", "sample_times"]

_TAIL = 37 * 8
_NS = 1e-9


def imu_cov(msg) -> dict:
    """The three covariances of a decoded message (``[0] = -1``: not provided, REP 145)."""
    out = {}
    for field in ("orientation_covariance", "angular_velocity_covariance", "linear_acceleration_covariance"):
        c = np.asarray(getattr(msg, field), dtype=np.float64).ravel()
        out[field] = None if c.size == 0 or c[0] == -1 else [float(v) for v in c]
    return out


def _length(raw: bytes, ros1: bool) -> int | None:
    """The length a little-endian ``sensor_msgs/Imu`` with this frame_id has, or None."""
    if len(raw) < 16:
        return None
    n = int.from_bytes(raw[12:16], "little")
    if ros1:
        return 16 + n + _TAIL
    if raw[1] != 1:  # not CDR little endian
        return None
    rel = 12 + n  # after the string, counted from the end of the encapsulation header
    return 4 + (rel + 7) // 8 * 8 + _TAIL


def fits_layout(raw: bytes, ros1: bool) -> bool:
    """Whether a serialized message has the length its frame_id gives it."""
    return _length(raw, ros1) == len(raw)


def _decode_fast(raws: list, ros1: bool):
    """(stamp_ns, gyro, accel, covariance_changed) decoded at fixed offsets, or None."""
    if not raws or min(len(r) for r in raws) < _TAIL + 12:
        return None
    if not ros1 and any(r[1] != 1 for r in raws[:1]):  # CDR_LE only; big endian goes the slow way
        return None
    tail = np.frombuffer(b"".join(r[-_TAIL:] for r in raws), dtype="<f8").reshape(len(raws), 37)
    off = 4  # ROS 1: after seq; ROS 2: after the encapsulation header
    head = np.frombuffer(b"".join(r[off:off + 8] for r in raws), dtype="<u4").reshape(len(raws), 2)
    stamp = head[:, 0].astype(np.int64) * 1_000_000_000 + head[:, 1].astype(np.int64)
    covs = tail[:, np.r_[4:13, 16:25, 28:37]]
    changed = bool((covs != covs[0]).any())
    return stamp, tail[:, 13:16].copy(), tail[:, 25:28].copy(), changed


def _agrees(fast, msg) -> bool:
    """The fixed-offset decode of the first message equals rosbags' own decoding of it."""
    if msg is None:
        return False
    st = msg.header.stamp
    w, a = msg.angular_velocity, msg.linear_acceleration
    return (int(fast[0][0]) == int(st.sec) * 1_000_000_000 + int(st.nanosec)
            and np.array_equal(fast[1][0], [w.x, w.y, w.z]) and np.array_equal(fast[2][0], [a.x, a.y, a.z]))


def decode_imu(raws: list, ros1: bool, deserialize):
    """(stamp_ns, gyro, accel, first covariances, frame_id, covariance_changed).

    Parameters
    ----------
    raws : list of bytes
        Serialized messages, none empty.
    ros1 : bool
        ROS 1 serialization (else CDR).
    deserialize : callable(bytes) -> message
        rosbags' decoder, used on the first message (the check of the fast path) and on every
        message of a layout the fixed offsets do not fit.
    """
    n = len(raws)
    stamp = np.empty(n, dtype=np.int64)
    gyro = np.empty((n, 3))
    accel = np.empty((n, 3))
    first = deserialize(raws[0]) if raws else None
    cov0, frame = (imu_cov(first), str(first.header.frame_id)) if first is not None else (None, "")
    fast = _decode_fast(raws, ros1)
    if fast is not None and _agrees(fast, first):
        stamp[:], gyro[:], accel[:], changed = fast
        return stamp, gyro, accel, cov0, frame, changed
    changed = False
    for k, raw in enumerate(raws):  # a layout the fixed-offset decoder does not know
        m = deserialize(raw)
        st = m.header.stamp
        stamp[k] = int(st.sec) * 1_000_000_000 + int(st.nanosec)
        w, a = m.angular_velocity, m.linear_acceleration
        gyro[k] = (w.x, w.y, w.z)
        accel[k] = (a.x, a.y, a.z)
        changed = changed or imu_cov(m) != cov0
    return stamp, gyro, accel, cov0, frame, changed


#: a header stamp going back more than this many median steps is a clock reset, not reordering
_RESET_STEPS = 20


def _refuse_clock_reset(p: Path, topic: str, t: np.ndarray) -> None:
    """Messages a little out of stamp order are put in order; a clock that jumps back far (a
    restarted driver or simulation, joined bags) would interleave two recordings: refused."""
    d = np.diff(t)
    pos = d[d > 0]
    if pos.size == 0:
        return
    back = np.flatnonzero(d < -_RESET_STEPS * float(np.median(pos)))
    if back.size:
        k = int(back[0]) + 1
        raise FormatError(f"{p}: the header stamps on {topic} go back {-d[k - 1]:.6g} s at message "
                          f"index {k} ({back.size} such place(s)): the clock was reset or bags were "
                          "joined; split the bag there")


def sample_times(p: Path, topic: str, stamp, recv, gyro, accel, warns: list):
    """The time base: header stamps (damaged ones dropped, reordering undone, a reset refused),
    or the receive stamps as host-arrival times when the headers are not filled in."""
    i = len(stamp)
    kind = "sample-clock"
    t0_ns = int(stamp[0]) if i else 0
    t = (stamp - t0_ns) * _NS  # integer difference first: epoch ns do not fit a float exactly
    if i > 1 and (np.all(stamp == 0) or not np.any(np.diff(stamp) > 0)):
        warns.append(f"{topic}: header stamps are not filled in; using the bag's receive "
                     "stamps as host-arrival times")
        kind = "host-arrival"
        t0_ns = int(recv[0])
        t = (recv - t0_ns) * _NS
    if kind == "sample-clock":  # no checksum on a header stamp: one flipped bit moves one message
        spikes = stamp_spikes(t) | out_of_place(t)
        if spikes.any():
            warns.append(f"{p}: {int(spikes.sum())} message(s) on {topic} with a header stamp "
                         "implausible against its neighbours dropped as damaged, first at message "
                         f"index {int(np.flatnonzero(spikes)[0])}")
            stamp, recv, gyro, accel, t = (a[~spikes] for a in (stamp, recv, gyro, accel, t))
        _refuse_clock_reset(p, topic, t)
    if i > 1 and kind == "sample-clock" and np.any(np.diff(stamp) < 0):
        order = np.argsort(stamp, kind="stable")
        warns.append(f"{topic}: {int((np.diff(stamp) < 0).sum())} message(s) recorded out of "
                     "header-stamp order; put in stamp order")
        t, gyro, accel, recv = t[order], gyro[order], accel[order], recv[order]
    return kind, t0_ns, t, stamp, recv, gyro, accel
