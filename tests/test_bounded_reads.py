"""Bounded work on huge or sparse files (issue 10, section 4).

Work is measured, not wall time: the number of Python-level calls a read makes (``sys.setprofile``)
must not grow with the length of a zero padding (a reader that walks padding byte by byte in
Python makes millions more), and the bytes a CSV read has consumed when it refuses binary content
(its progress events) must stop one piece after the first NUL byte. The references are built by
the tests: frame and record boundaries by pymavlink on the clean file, line numbers and byte
offsets from how the test wrote the file, values by ``numpy.loadtxt`` on the same text.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest
from pymavlink import DFReader, mavutil

import mavgen
from inskit.errors import FormatError
from inskit.io.csv import read_csv
from inskit.io.csv import stream
from inskit.io.mavlink import read_dataflash, read_tlog

pytestmark = pytest.mark.timeout(120)

PAD_SMALL, PAD_BIG = 1 << 20, 16 << 20


def python_calls(fn, *args, **kw):
    """(result, number of Python function calls made while running ``fn``)."""
    count = [0]

    def prof(frame, event, arg):
        if event == "call":
            count[0] += 1

    sys.setprofile(prof)
    try:
        out = fn(*args, **kw)
    finally:
        sys.setprofile(None)
    return out, count[0]


def check_progress(events, size):
    assert events, "no progress events"
    assert all(e.unit == "B" and e.total == size for e in events)
    done = [e.done for e in events]
    assert done == sorted(done) and done[-1] == size


# ------------------------------------------------------------------------------- padded logs

@pytest.fixture(scope="module")
def tlog(tmp_path_factory):
    data, _ = mavgen.make_tlog(n=3000, rate_hz=50.0, messages=("RAW_IMU",), heartbeat_every=50)
    path = tmp_path_factory.mktemp("tlog") / "clean.tlog"
    path.write_bytes(data)
    m = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
    ends, pos = [], 0  # record boundaries by pymavlink's own frame lengths
    while (msg := m.recv_msg()) is not None:
        pos += 8 + len(msg.get_msgbuf())
        ends.append(pos)
    m.close()
    assert ends[-1] == len(data)
    return data, ends


def _padded(tmp_path, name, data, at, pad):
    """``data`` with ``pad`` zero bytes inserted at ``at`` and appended at the end."""
    path = tmp_path / name
    path.write_bytes(data[:at] + bytes(pad) + data[at:] + bytes(pad))
    return path


def test_padded_tlog_keeps_every_frame_with_bounded_work(tmp_path, tlog):
    data, ends = tlog
    clean = read_tlog(_padded(tmp_path, "clean.tlog", data, 0, 0))
    at = ends[len(ends) // 2]  # a record boundary in the middle
    calls, events = {}, {}
    for pad in (PAD_SMALL, PAD_BIG):
        path = _padded(tmp_path, f"pad{pad}.tlog", data, at, pad)
        events[pad] = []
        log, calls[pad] = python_calls(read_tlog, path, progress=events[pad].append)
        np.testing.assert_array_equal(log.gyro_rad_s, clean.gyro_rad_s)  # every frame kept
        np.testing.assert_array_equal(log.host_t_s, clean.host_t_s)
        text = " ".join(log.quality.warnings)
        assert f"{2 * pad} bytes of zero padding skipped" in text, text
        assert "corrupted" not in text, text
        check_progress(events[pad], path.stat().st_size)
    # 30 MB more zeros: a few more screening windows, not a call per byte (that would be ~3e7)
    assert calls[PAD_BIG] - calls[PAD_SMALL] < 20_000, calls
    assert len(events[PAD_BIG]) > len(events[PAD_SMALL])  # progress shown along the way


@pytest.fixture(scope="module")
def dataflash(tmp_path_factory):
    data, _, _ = mavgen.make_dataflash(n=2000, instances=(0,))
    path = tmp_path_factory.mktemp("df") / "clean.bin"
    path.write_bytes(data)
    r = DFReader.DFReader_binary(str(path))
    imu = next(t for t, f in r.formats.items() if f.name == "IMU")
    return data, r.offsets[imu]


@pytest.mark.parametrize("fast", [True, False])
def test_padded_dataflash_keeps_every_record_with_bounded_work(tmp_path, dataflash, fast):
    data, imu_offsets = dataflash
    clean = read_dataflash(_padded(tmp_path, "clean.bin", data, 0, 0), fast=fast)
    at = int(imu_offsets[len(imu_offsets) // 2])  # an IMU record's start, by pymavlink
    pads = (PAD_SMALL, PAD_BIG) if fast else (PAD_SMALL,)
    calls = {}
    for pad in pads:
        path = _padded(tmp_path, f"pad{pad}.bin", data, at, pad)
        events = []
        log, calls[pad] = python_calls(read_dataflash, path, fast=fast, progress=events.append)
        np.testing.assert_array_equal(log.gyro_rad_s, clean.gyro_rad_s)
        np.testing.assert_array_equal(log.t_s, clean.t_s)
        text = " ".join(log.quality.warnings)
        assert f"{2 * pad} bytes of zero padding skipped" in text, text
        assert "corrupted" not in text, text
        assert str(path) in text
        check_progress(events, path.stat().st_size)
        if fast:
            assert events[0].done == 0
    if fast:
        assert calls[PAD_BIG] - calls[PAD_SMALL] < 2_000, calls


def test_damage_next_to_padding_is_still_called_damage(tmp_path, dataflash):
    data, imu_offsets = dataflash
    at = int(imu_offsets[len(imu_offsets) // 2])
    bad = bytearray(data[:at] + bytes(4096) + data[at:])
    bad[at + 100] = 0x55  # one non-zero byte: this stretch is damage, not padding
    path = tmp_path / "bad.bin"
    path.write_bytes(bytes(bad))
    text = " ".join(read_dataflash(path).quality.warnings)
    assert "corrupted stretch" in text and "zero padding" not in text, text


# ------------------------------------------------------------------------------- CSV

HEADER = "t_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,accel_x_m_s2,accel_y_m_s2,accel_z_m_s2"


def csv_text(n: int, seed: int = 0, eol: str = "\n") -> str:
    rng = np.random.default_rng(seed)
    g = rng.normal(0, 0.01, (n, 3))
    a = rng.normal(0, 0.05, (n, 3)) + [0, 0, 9.81]
    rows = [f"{i / 200:.4f},{g[i, 0]:.9f},{g[i, 1]:.9f},{g[i, 2]:.9f},{a[i, 0]:.7f},"
            f"{a[i, 1]:.7f},{a[i, 2]:.7f}" for i in range(n)]
    return eol.join([HEADER] + rows) + eol


@pytest.fixture
def small_pieces(monkeypatch):
    """Pieces of a few kB, so that files of a few hundred kB span many of them."""
    monkeypatch.setattr(stream, "CHUNK_BYTES", 4099)
    monkeypatch.setattr(stream, "_HEAD_BLOCK", 512)


def test_nul_run_in_the_middle_is_refused_where_it_is(tmp_path, small_pieces):
    text = csv_text(4000).encode()
    cut = text.index(b"\n", len(text) // 3) + 1  # start of a line a third into the file
    line = text[:cut].count(b"\n") + 1
    nul_at = cut + 7  # inside that line
    body = text[:nul_at] + bytes(1 << 20) + text[nul_at:]
    path = tmp_path / "nul.csv"
    path.write_bytes(body)
    events = []
    with pytest.raises(FormatError) as e:
        read_csv(path, progress=events.append)
    msg = str(e.value)
    assert f"line {line}:" in msg and f"byte {nul_at}" in msg and "binary" in msg, msg
    assert str(path) in msg
    # refused as soon as met: nothing read beyond the piece holding the first NUL
    assert max(ev.done for ev in events) <= nul_at + stream.CHUNK_BYTES


def test_nul_in_the_head_is_refused_with_its_offset(tmp_path):
    path = tmp_path / "h.csv"
    path.write_bytes(b"t_s,gyro_x_rad_s\n0,1\n0.01,\x002\n")
    with pytest.raises(FormatError, match=r"line 3: binary data \(NUL byte at byte 26\)"):
        read_csv(path)


@pytest.mark.parametrize("eol", ["\n", "\r\n", "\r"])
def test_pieces_give_what_numpy_reads(tmp_path, small_pieces, eol):
    text = csv_text(3000, eol=eol)
    path = tmp_path / "a.csv"
    path.write_bytes(text.encode())
    events = []
    log = read_csv(path, progress=events.append)
    ref = np.loadtxt(text.replace("\r\n", "\n").replace("\r", "\n").splitlines()[1:], delimiter=",")
    np.testing.assert_array_equal(log.gyro_rad_s, ref[:, 1:4])  # bitwise: both strtod
    np.testing.assert_array_equal(log.accel_m_s2, ref[:, 4:7])
    np.testing.assert_array_equal(log.host_t_s, ref[:, 0])
    check_progress(events, path.stat().st_size)
    assert events[0].done == 0  # from the first byte
    assert len(events) >= path.stat().st_size // stream.CHUNK_BYTES


def test_numpy_path_without_pyarrow_gives_the_same(tmp_path, small_pieces, monkeypatch):
    path = tmp_path / "a.csv"
    path.write_text(csv_text(2000))
    with_arrow = read_csv(path)
    monkeypatch.setattr(stream, "_pacsv", None)
    without = read_csv(path)
    np.testing.assert_array_equal(with_arrow.gyro_rad_s, without.gyro_rad_s)
    np.testing.assert_array_equal(with_arrow.host_t_s, without.host_t_s)


@pytest.mark.parametrize("chunk", [4099, 1 << 24])
def test_bad_value_far_into_the_file_names_its_line(tmp_path, monkeypatch, chunk):
    monkeypatch.setattr(stream, "CHUNK_BYTES", chunk)
    lines = csv_text(3000).splitlines()
    lines.insert(2500, "# a comment line")  # the numpy walk skips it: line numbers still count it
    lines[2701] = lines[2701].replace(",", ",x", 1)
    path = tmp_path / "bad.csv"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(FormatError, match=r"line 2702: cannot read 'x"):
        read_csv(path)
