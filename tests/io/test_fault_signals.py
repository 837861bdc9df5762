"""A stop signal at every point of a recorder's write path: the summary equals what is on disk.

The signal is injected deterministically: a line tracer sends SIGTERM to this process at the k-th
line executed in the CSV writer (resp. the tlog writer and the receive loop), for every k, with the
CLI's own SIGTERM handling installed. The reference is the file read back (every row, contiguous
sample clock; every frame parsed by pymavlink), never the recorder's own count.
"""

from __future__ import annotations

import csv
import os
import signal
import sys
from contextlib import contextmanager

import numpy as np
import pytest

from inskit.cli import record as cli_record
from inskit.io.csv import writer as csv_writer
from inskit.io.mavlink import live
from inskit.io.mpu6050 import EmulatedMpu6050, VirtualClock, record_mpu6050

pytestmark = pytest.mark.timeout(120)

RATE_HZ = 50.0
#: three polls and one timed flush (every 0.5 s), then the flush on close
DURATION_S = 0.7
#: the CSV writer's functions between "rows accepted" and "rows on disk"
WRITE_PATH = {"write_rows", "write_columns", "maybe_flush", "flush", "_write_all", "close",
              "__exit__"}


@contextmanager
def cli_signal_handling():
    """What ``inskit record`` installs before it calls the recorder."""
    old_int = signal.getsignal(signal.SIGINT)
    try:
        with cli_record._sigterm_as_interrupt():
            yield
    finally:
        signal.signal(signal.SIGINT, old_int)


class SignalAt:
    """Trace lines of the given files (of the named functions only, if given); send SIGTERM at
    the k-th one (k=None: only count)."""

    def __init__(self, files, k=None, functions=None):
        self.files, self.k, self.count = {os.path.realpath(f) for f in files}, k, 0
        self.functions = functions

    def _trace(self, frame, event, arg):
        if os.path.realpath(frame.f_code.co_filename) not in self.files:
            return None
        if self.functions is not None and frame.f_code.co_name not in self.functions:
            return None
        if event == "line":
            if self.count == self.k:
                os.kill(os.getpid(), signal.SIGTERM)
            self.count += 1
        return self._trace

    def __enter__(self):
        sys.settrace(lambda f, e, a: self._trace(f, e, a) if e == "call" else None)
        return self

    def __exit__(self, *exc):
        sys.settrace(None)


def _record_mpu(tmp_path, k):
    clock = VirtualClock()
    emu = EmulatedMpu6050(clock=clock, seed=1)
    path = tmp_path / f"rec{k}.csv"
    with cli_signal_handling(), SignalAt([csv_writer.__file__], k, WRITE_PATH) as tracer:
        try:
            s = record_mpu6050(emu, path, sample_rate_hz=RATE_HZ, duration_s=DURATION_S, clock=clock)
        except KeyboardInterrupt:
            s = None
    return s, path, tracer.count


def _rows_on_disk(path):
    # the recorder writes the chip's settings as key,value lines above the 8-column header
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(f) if len(r) != 2]
    return np.array([[float(x) for x in r] for r in rows[1:]]).reshape(-1, 8)


def test_mpu6050_sigterm_at_every_line_of_the_csv_write_path(tmp_path):
    _, _, n_lines = _record_mpu(tmp_path, None)
    assert n_lines > 30  # the tracer does see the writer
    for k in range(n_lines):
        s, path, _ = _record_mpu(tmp_path, k)
        if s is None:  # only acceptable before the recording began: then nothing on disk
            assert not path.exists() or len(_rows_on_disk(path)) == 0, f"writer line {k}"
            continue
        data = _rows_on_disk(path)
        assert s.samples == len(data), f"signal at writer line {k}: {s.samples} vs {len(data)}"
        # no row lost in the middle: the sample clock is contiguous from 0
        assert np.array_equal(data[:, 0], np.arange(len(data)) / RATE_HZ), f"line {k}"
        assert s.interrupted or s.samples == round(DURATION_S * RATE_HZ)
        path.unlink()


# ---------------------------------------------------------------------------- MAVLink
class FakeLink:
    """A vehicle that sends one heartbeat then ``n`` RAW_IMU frames, then closes the link."""

    def __init__(self, n=40, heartbeat=True):
        from pymavlink.dialects.v20 import ardupilotmega as mav2

        enc = mav2.MAVLink(None, srcSystem=1, srcComponent=1)
        frames = []
        if heartbeat:
            frames.append(enc.heartbeat_encode(2, 3, 0, 0, 0).pack(enc))
        for i in range(n):
            frames.append(enc.raw_imu_encode(i * 5000, i, -i, 1000, 1, 2, 3, 4, 5, 6).pack(enc))
        dec = mav2.MAVLink(None)
        self.msgs = [dec.decode(bytearray(f)) for f in frames]
        self.sent = frames

        class Mav:
            def __getattr__(self, name):
                return lambda *a, **k: None
        self.mav = Mav()

    def recv_msg(self):
        if not self.msgs:
            raise live._LinkClosed
        return self.msgs.pop(0)

    def probably_vehicle_heartbeat(self, msg):
        return True

    def select(self, timeout):
        pass

    def close(self):
        pass


def _tlog_frames(path):
    from pymavlink import mavutil

    m = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
    n = 0
    while True:
        msg = m.recv_msg()
        if msg is None:
            break
        if msg.get_type() != "BAD_DATA":
            n += 1
    m.close()
    return n


def _record_mav(tmp_path, monkeypatch, k):
    link = FakeLink()
    monkeypatch.setattr(live, "_open", lambda connect, baud: link)
    path = tmp_path / f"rec{k}.tlog"
    with cli_signal_handling(), SignalAt([live.__file__], k) as tracer:
        try:
            s = live.record_mavlink("udpin:127.0.0.1:1", path, heartbeat_timeout_s=5.0)
        except KeyboardInterrupt:
            s = None
    return s, path, tracer.count


def test_mavlink_sigterm_at_every_line_of_the_receive_and_write_path(tmp_path, monkeypatch):
    _, _, n_lines = _record_mav(tmp_path, monkeypatch, None)
    assert n_lines > 100
    # bounded: ~60 runs; the stride is odd so every line of the loop body is hit in some frame
    step = max(1, n_lines // 60) | 1
    for k in range(0, n_lines, step):
        s, path, _ = _record_mav(tmp_path, monkeypatch, k)
        if s is None:  # only acceptable before the recording began: then nothing on disk
            assert not path.exists() or _tlog_frames(path) == 0, f"signal at line {k}"
            continue
        if path.exists():
            assert s.frames == _tlog_frames(path), f"signal at line {k}"
            path.unlink()
        else:
            assert s.frames == 0
