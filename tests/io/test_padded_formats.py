"""Bounded work on ULog files and ROS bags padded with zeros or holding garbage (issue 19, class 2).

Work is counted, not timed: the Python-level calls of a read (``sys.setprofile``) must not grow
with the padding (pyulog alone steps one byte per loop over zeros: millions of calls for a few
MB). Every intact message is kept: the samples equal those of the clean file, read the same way.
Message boundaries come from the ULog specification's chain (``uint16 size, uint8 type``), walked
here on the file the test wrote; padding is inserted at such a boundary or, for damage, inside a
message. Garbage is seeded.
"""

from __future__ import annotations

import struct

import numpy as np
import pytest
from callcount import python_calls
from rosbagwrite import write_bag
from ulogwrite import write_ulog

from inskit.io.rosbag import read_rosbag
from inskit.io.ulog import read_ulog

pytestmark = pytest.mark.timeout(120)

PAD_SMALL, PAD_BIG = 1 << 20, 16 << 20


def ulog_boundaries(blob: bytes) -> list[int]:
    """Message starts of a ULog file, by the specification's chain from byte 16."""
    out, p = [], 16
    while p + 3 <= len(blob):
        out.append(p)
        p += 3 + struct.unpack_from("<H", blob, p)[0]
    return out


@pytest.fixture(scope="module")
def ulog(tmp_path_factory):
    rng = np.random.default_rng(11)
    n = 3000
    t_us = 1_000_000 + np.arange(n, dtype=np.int64) * 5000
    rows = [{"timestamp": int(t), "gyro_rad": rng.normal(0, 0.01, 3), "gyro_integral_dt": 5000,
             "accelerometer_timestamp_relative": 0,
             "accelerometer_m_s2": rng.normal(0, 0.05, 3) + [0, 0, -9.81],
             "accelerometer_integral_dt": 5000} for t in t_us]
    path = tmp_path_factory.mktemp("ulog") / "clean.ulg"
    blob = write_ulog(path, [("sensor_combined", 0, rows)])
    return blob, ulog_boundaries(blob), read_ulog(path)


def _write(tmp_path, name, blob):
    path = tmp_path / name
    path.write_bytes(blob)
    return path


# (where the padding goes, what the warnings must say)
ULOG_CASES = [("middle", "bytes of zero padding skipped"), ("end", "bytes of zero padding skipped"),
              ("middle+end", "bytes of zero padding skipped")]


@pytest.mark.parametrize("where, said", ULOG_CASES)
def test_padded_ulog_keeps_every_sample_with_bounded_work(tmp_path, ulog, where, said):
    blob, starts, clean = ulog
    at = starts[len(starts) // 2]
    calls, events = {}, {}
    for pad in (PAD_SMALL, PAD_BIG):
        zeros = bytes(pad)
        data = {"middle": blob[:at] + zeros + blob[at:], "end": blob + zeros,
                "middle+end": blob[:at] + zeros + blob[at:] + zeros}[where]
        path = _write(tmp_path, f"{where}{pad}.ulg", data)
        events[pad] = []
        log, calls[pad] = python_calls(read_ulog, path, progress=events[pad].append)
        np.testing.assert_array_equal(log.gyro_rad_s, clean.gyro_rad_s)
        np.testing.assert_array_equal(log.t_s, clean.t_s)
        text = " ".join(log.quality.warnings)
        assert said in text and str(path) in text, text
        assert "damaged" not in text, text
        assert events[pad][-1].done == path.stat().st_size
    # 15 MiB more zeros: a few more screening windows, not a call per byte (~1.5e7)
    assert calls[PAD_BIG] - calls[PAD_SMALL] < 5_000, calls


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_garbage_in_a_ulog_costs_only_the_messages_it_replaced(tmp_path, ulog, seed):
    blob, starts, clean = ulog
    rng = np.random.default_rng(seed)
    k = int(rng.integers(len(starts) // 4, 3 * len(starts) // 4))
    garbage = rng.integers(0, 256, 1 << 20, dtype=np.uint8).tobytes()
    data = blob[:starts[k]] + garbage + blob[starts[k]:]  # no message is overwritten
    path = _write(tmp_path, f"garbage{seed}.ulg", data)
    log, calls = python_calls(read_ulog, path)
    text = " ".join(log.quality.warnings)
    assert "damaged stretch" in text, text
    # every clean sample is kept (a message of garbage resembling a sample would be an extra one,
    # which the stamp checks drop as implausible)
    kept = np.isin(clean.t_s, log.t_s)
    assert kept.all(), np.flatnonzero(~kept)[:5]
    assert calls < 200_000, calls  # pyulog alone: about one loop per garbage byte


def test_a_message_cut_by_padding_is_named_as_damage(tmp_path, ulog):
    blob, starts, clean = ulog
    k = len(starts) // 2
    at = starts[k] + 5  # inside a message: its rest lands after the zeros
    data = blob[:at] + bytes(PAD_SMALL) + blob[at:]
    log = read_ulog(_write(tmp_path, "cut.ulg", data))
    text = " ".join(log.quality.warnings)
    assert "zero padding skipped" in text and "damaged stretch" in text, text
    assert clean.samples - 2 <= log.samples <= clean.samples


# ------------------------------------------------------------------------------------- bags

def _bag(tmp_path, kind):
    rng = np.random.default_rng(5)
    n = 600
    stamps = (1_000_000_000 + np.arange(n) * 5_000_000).astype(np.int64)
    g = rng.normal(0, 0.01, (n, 3))
    a = rng.normal(0, 0.05, (n, 3)) + [0, 0, 9.81]
    path = tmp_path / ("clean.bag" if kind == "ros1" else f"clean_{kind}")
    write_bag(path, {"/imu": (stamps, g, a, (np.zeros(9), np.zeros(9)))}, kind=kind)
    if kind == "ros1":
        return path, path
    storage = next(p for p in path.iterdir() if p.suffix in (".mcap", ".db3"))
    return path, storage


@pytest.mark.parametrize("kind", ["ros1", "mcap", "sqlite3"])
def test_a_bag_padded_after_its_end_keeps_every_message_with_bounded_work(tmp_path, kind):
    bag, storage = _bag(tmp_path, kind)
    clean = read_rosbag(bag)
    size = storage.stat().st_size
    calls = {}
    for pad in (PAD_SMALL, PAD_BIG):
        with open(storage, "r+b") as f:
            f.truncate(size + pad)  # zeros
        events = []
        log, calls[pad] = python_calls(read_rosbag, bag, progress=events.append)
        np.testing.assert_array_equal(log.gyro_rad_s, clean.gyro_rad_s)
        np.testing.assert_array_equal(log.t_s, clean.t_s)
        text = " ".join(log.quality.warnings)
        assert "bytes of zero padding after the end of the bag skipped" in text, text
        assert events
    assert calls[PAD_BIG] - calls[PAD_SMALL] < 5_000, calls


# zeros and garbage inside a bag (not after its end): tests/io/test_bag_damage.py
