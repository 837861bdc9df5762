"""Bounded memory and work on padded and garbage-filled logs of every binary format (issue 19,
class 2: "a 2 GiB padded .bin or .tlog still peaks at about the file's size in memory"; "no
reader's time grows faster than its file's size").

Memory is the peak resident set of a child process that reads the file (``VmHWM`` of
/proc/self/status, before and after the read: the pages of a memory-mapped file count there, so a
reader that keeps every page it touched peaks at the file's size). The padding is a sparse run
of zeros inside the log (a hole: made at once, read as zeros, resident once touched), at two
sizes: the peak must stay far below the file and must not grow with the padding.

Work is the number of Python-level calls of a read (tests/support/callcount.py, independent of
the machine's speed) with seeded garbage inserted: it may grow with the garbage by a bounded
number of calls per MiB (a reader stepping through garbage byte by byte in Python makes about a
million per MiB), so the read is linear in the file's size.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import mavgen
import numpy as np
import pytest
from callcount import python_calls
from rosbagwrite import write_bag

from inskit.io import load

pytestmark = [pytest.mark.timeout(120),
              pytest.mark.skipif(not os.path.exists("/proc/self/status"), reason="reads VmHWM (Linux)")]

ROOT = Path(__file__).resolve().parents[2]
MIB = 1 << 20
SMALL, BIG = 16 * MIB, 320 * MIB
FORMATS = (".bin", ".tlog", ".ulg", ".bag", ".mcap", ".db3")

_CHILD = r"""
import json, sys
import inskit.io.quality, inskit.io.rosbag, inskit.io.ulog, inskit.io.mavlink  # imports first
from inskit.io import load

def peak_kib():
    with open("/proc/self/status") as f:
        return next(int(x.split()[1]) for x in f if x.startswith("VmHWM:"))

before = peak_kib()
log = load(sys.argv[1])
print(json.dumps({"samples": log.samples, "grew_mib": (peak_kib() - before) / 1024}))
"""


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """The bytes of a small valid log of each format."""
    d = tmp_path_factory.mktemp("clean")
    rng = np.random.default_rng(8)
    n = 3000
    stamps = (1_000_000_000 + np.arange(n) * 5_000_000).astype(np.int64)
    imu = {"/imu": (stamps, rng.normal(0, 0.01, (n, 3)), rng.normal(0, 0.05, (n, 3)) + [0, 0, 9.81],
                    (np.zeros(9), np.zeros(9)))}
    out = {".bin": mavgen.make_dataflash(n=n, instances=(0,))[0],
           ".tlog": mavgen.make_tlog(n=n, rate_hz=50.0, messages=("RAW_IMU",))[0],
           ".ulg": (ROOT / "tests" / "data" / "pyulog" / "sample_log_small.ulg").read_bytes(),
           ".bag": write_bag(d / "b.bag", imu, kind="ros1").read_bytes()}
    for kind, suffix in (("mcap", ".mcap"), ("sqlite3", ".db3")):
        folder = write_bag(d / kind, imu, kind=kind)
        out[suffix] = next(folder.glob(f"*{suffix}")).read_bytes()
    return out


def _padded(path: Path, data: bytes, zeros: int) -> Path:
    """``data`` with a hole of ``zeros`` bytes in its middle (inside a record: the worst place)."""
    at = len(data) // 2 + 17
    with open(path, "wb") as f:
        f.write(data[:at])
        f.seek(at + zeros)
        f.write(data[at:])
    return path


def _child(path: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, "-c", _CHILD, str(path)], capture_output=True, text=True,
                       timeout=90, env=env, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("suffix", FORMATS)
def test_peak_memory_does_not_follow_the_padding(tmp_path, clean, suffix):
    data = clean[suffix]
    small = _child(_padded(tmp_path / f"small{suffix}", data, SMALL))
    big = _child(_padded(tmp_path / f"big{suffix}", data, BIG))
    assert big["samples"] == small["samples"] > 0
    # far below the file (a reader holding what it touched peaks at 320 MiB or more; the readers'
    # working sets are fixed windows, tens of MiB at most) ...
    assert big["grew_mib"] < BIG / MIB / 4, big
    # ... and not growing with the padding: 304 MiB more zeros, a few MiB more at most
    assert big["grew_mib"] - small["grew_mib"] < 16, (small, big)


@pytest.mark.parametrize("suffix", FORMATS)
def test_garbage_costs_a_bounded_number_of_python_calls_per_mib(tmp_path, clean, suffix):
    data = clean[suffix]
    garbage = np.random.default_rng(31).integers(0, 256, 8 * MIB, dtype=np.uint8).tobytes()
    at = len(data) // 2 + 17
    calls, samples = {}, {}
    for mib in (1, 8):
        path = tmp_path / f"g{mib}{suffix}"
        path.write_bytes(data[:at] + garbage[:mib * MIB] + data[at:])
        log, calls[mib] = python_calls(load, path)
        samples[mib] = log.samples
    assert samples[8] == samples[1] > 0  # the garbage costs the record it split, whatever its length
    per_mib = (calls[8] - calls[1]) / 7
    assert per_mib < 10_000, calls
