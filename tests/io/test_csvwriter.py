"""CanonicalCsvWriter: header, exact values, incremental flush, kill and interrupt safety."""

from __future__ import annotations

import csv
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from inskit.errors import InputError, MissingFileError
from inskit.io.csv.writer import CANONICAL_COLUMNS, CanonicalCsvWriter

# docs/conventions.md §5, written out here rather than imported
HEADER = ["t_s", "gyro_x_rad_s", "gyro_y_rad_s", "gyro_z_rad_s",
          "accel_x_m_s2", "accel_y_m_s2", "accel_z_m_s2", "temp_c"]


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def read_rows(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def test_header_and_values_round_trip_exactly(tmp_path):
    rng = np.random.default_rng(3)
    # awkward values: tiny, huge, negative zero, many digits, integers
    a = rng.standard_normal((500, 8)) * np.logspace(-300, 300, 8)
    a[0] = [0.0, -0.0, 1e-320, 1.7976931348623157e308, 0.1, 1 / 3, -2.0, 36.53]
    path = tmp_path / "x.csv"
    with CanonicalCsvWriter(path) as w:
        w.write_rows(a[:200])
        w.write_columns(a[200:, 0], a[200:, 1:4], a[200:, 4:7], a[200:, 7])
    header, rows = read_rows(path)
    assert header == HEADER
    assert list(CANONICAL_COLUMNS) == HEADER
    back = np.array([[float(x) for x in r] for r in rows])
    # repr is round-trip exact (Python float repr guarantee): bit-identical values
    assert back.shape == a.shape
    assert np.array_equal(back.view(np.int64), a.view(np.int64))


def test_reader_mid_write_sees_every_row_older_than_one_second(tmp_path):
    clock = FakeClock()
    path = tmp_path / "x.csv"
    w = CanonicalCsvWriter(path, clock=clock)
    written_at = []  # time each row was handed to the writer
    # a recorder-like caller: a block of rows every 0.2 s, sometimes only an idle tick
    for k in range(100):
        clock.t = 0.2 * k
        if k % 7 == 3:
            w.maybe_flush()
        else:
            n = 1 + k % 4
            w.write_rows(np.full((n, 8), float(k)))
            written_at += [clock.t] * n
        with open(path, "rb") as f:
            text = f.read().decode()
        assert text.endswith("\n")  # whole lines only
        seen = len(text.splitlines()) - 1
        older = sum(1 for t in written_at if t <= clock.t - 1.0)
        assert seen >= older, f"at t={clock.t:.1f}s the file misses rows older than 1 s"
    w.close()
    assert len(read_rows(path)[1]) == len(written_at)


def test_keyboard_interrupt_inside_with_keeps_all_rows(tmp_path):
    path = tmp_path / "x.csv"
    with pytest.raises(KeyboardInterrupt):
        with CanonicalCsvWriter(path, flush_interval_s=1e9) as w:
            w.write_rows(np.arange(80.0).reshape(10, 8))
            raise KeyboardInterrupt
    header, rows = read_rows(path)
    assert len(rows) == 10 and float(rows[-1][-1]) == 79.0


CHILD = textwrap.dedent("""
    import sys, time
    from inskit.io.csv.writer import CanonicalCsvWriter
    w = CanonicalCsvWriter(sys.argv[1], ["i", "t"])
    i = 0
    while True:
        w.write_rows([[i, time.monotonic()]])
        i += 1
        time.sleep(0.01)
""")


def test_sigkill_loses_at_most_the_last_second(tmp_path):
    path = tmp_path / "x.csv"
    proc = subprocess.Popen([sys.executable, "-c", CHILD, str(path)])
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            if path.exists() and len(path.read_bytes().splitlines()) > 2:
                break
            time.sleep(0.05)
        time.sleep(1.5)
        kill_t = time.monotonic()
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
    header, rows = read_rows(path)
    assert header == ["i", "t"]
    idx = [int(float(r[0])) for r in rows]
    assert idx == list(range(len(idx)))  # no row lost in the middle, no partial row
    # CLOCK_MONOTONIC is shared by processes on one host, so the stamps compare with kill_t
    assert float(rows[-1][1]) >= kill_t - 1.0


def test_bad_input_errors(tmp_path):
    with pytest.raises(MissingFileError, match="does not exist"):
        CanonicalCsvWriter(tmp_path / "no" / "x.csv")
    w = CanonicalCsvWriter(tmp_path / "x.csv")
    with pytest.raises(InputError, match=r"shape \(n, 8\)"):
        w.write_rows(np.zeros((3, 5)))
    w.close()
    w.close()  # idempotent
    assert w.closed
    with pytest.raises(InputError, match="closed"):
        w.write_rows(np.zeros((1, 8)))
    with pytest.raises(InputError):
        CanonicalCsvWriter(tmp_path / "y.csv", flush_interval_s=0)


def test_preamble_lines_are_read_back_as_the_header_metadata(tmp_path):
    from inskit.io.csv import read_csv

    path = tmp_path / "p.csv"
    with CanonicalCsvWriter(path, ("t_s", "gyro_x_rad_s"), preamble=(("DLPF_CFG", 3), ("rate_hint", 0.5))) as w:
        w.write_rows(np.column_stack([np.arange(200) / 50.0, np.random.default_rng(0).normal(0, 1e-3, 200)]))
    assert path.read_text().splitlines()[:3] == ["DLPF_CFG,3", "rate_hint,0.5", "t_s,gyro_x_rad_s"]
    assert read_csv(path).source.details["header"] == {"DLPF_CFG": "3", "rate_hint": "0.5"}
    for bad in ((("two words", 1),), (("K", float("nan")),), (("K", True),), (("3", 1),)):
        with pytest.raises(InputError, match="preamble line"):
            CanonicalCsvWriter(tmp_path / "bad.csv", preamble=bad)
