"""Hostile input to the PX4 ULog and ROS bag readers (issue 10, second campaign).

Neither format checksums a sample, so one flipped bit in a stamp moves one sample in time; before
these fixes the reader sorted it into the wrong place (a 1073 s "gap", a wrong fitted rate) and a
user got exit 0 with displaced samples. Every sample a reader returns must be one that was
written, at the stamp it was written with; what it drops it counts. The truth is the generator's
own rows (tests/ulogwrite.py, tests/rosbagwrite.py), never the reader's output.
"""

from __future__ import annotations

import gc
import struct
import warnings

import numpy as np
import pytest

import inskit
from inskit.errors import ConfigError, FormatError, InskitError
from rosbagwrite import write_bag
from ulogwrite import TOPICS, write_ulog

N = 300
T_US = 1_000_000 + np.arange(N, dtype=np.int64) * 5000  # 200 Hz
RNG = np.random.default_rng(41)
G = RNG.normal(0, 0.01, (N, 3)).astype(np.float32)


def _rows(t_us=T_US, g=G):
    return [dict(timestamp=int(x) + 10, timestamp_sample=int(x), device_id=1, x=float(v[0]),
                 y=float(v[1]), z=float(v[2]), temperature=30.0) for x, v in zip(t_us, g)]


def _written_only(t_s, gyro, t_true_s, g_true, tol_s=1e-3):
    """Each returned (stamp, value) is a written one: the value found among the written rows,
    and its stamp within ``tol_s`` of that row's (a fitted clock moves stamps by its jitter)."""
    index = {tuple(np.float32(v)): k for k, v in enumerate(g_true)}
    off = np.median([t_true_s[index[tuple(np.float32(v))]] - t for t, v in zip(t_s, gyro)
                     if tuple(np.float32(v)) in index])
    for t, v in zip(t_s, gyro):
        k = index.get(tuple(np.float32(v)))
        assert k is not None, f"value {v} was never written"
        assert abs(t + off - t_true_s[k]) <= tol_s, f"sample {k} moved to {t + off:.6f} s"


# ---------------------------------------------------------------------------------------- ULog

def _data_offsets(blob: bytes) -> list[int]:
    """Offsets of the timestamp_sample field of every 'D' message (after 16-byte header)."""
    out, i = [], 16
    while i + 3 <= len(blob):
        size, kind = struct.unpack_from("<HB", blob, i)
        if kind == ord("D"):
            out.append(i + 3 + 2 + 8)  # msg_id (2), timestamp (8), then timestamp_sample
        i += 3 + size
    return out


@pytest.mark.parametrize("seed", range(6))
def test_ulog_one_flipped_stamp_bit_never_moves_a_sample(tmp_path, seed):
    blob = write_ulog(tmp_path / "base.ulg", [("sensor_gyro", 0, _rows())])
    offsets = _data_offsets(blob)
    rng = np.random.default_rng(seed)
    for case in range(8):
        b = bytearray(blob)
        k = int(rng.integers(2, N - 2))
        # 8 ms ... 1e12 us: a move of more than a step, so out of order (a flip of bits 10-12 moves
        # a sample 1-4 ms, less than the 5 ms step: in order, and nothing can tell it from jitter)
        bit = int(rng.integers(13, 40))
        pos = offsets[k] + bit // 8
        b[pos] ^= 1 << (bit % 8)
        p = tmp_path / f"flip{seed}-{case}.ulg"
        p.write_bytes(bytes(b))
        try:
            log = inskit.load(p)
        except InskitError as e:
            assert "\n" not in str(e) and str(p) in str(e)
            continue
        assert log.samples >= N - 1
        _written_only(log.t_s, log.gyro_rad_s, T_US * 1e-6, G)


def test_ulog_absurd_value_is_dropped_and_counted(tmp_path):
    g = G.copy()
    g[77] = [3e38, 0, 0]  # a flipped exponent bit
    write_ulog(tmp_path / "v.ulg", [("sensor_gyro", 0, _rows(T_US, g))])
    log = inskit.load(tmp_path / "v.ulg")
    assert log.samples == N - 1
    assert any("1 sensor_gyro sample(s) with values beyond" in w for w in log.quality.warnings)


def test_ulog_damaged_stamp_field_name_is_an_inskit_error(tmp_path):
    blob = write_ulog(tmp_path / "base.ulg", [("sensor_gyro", 0, _rows())])
    i = blob.index(b"uint64_t timestamp;")
    b = bytearray(blob)
    b[i + len("uint64_t timestam")] ^= 0x01  # 'timestamp' -> 'timestaqp': no stamp field left
    (tmp_path / "f.ulg").write_bytes(bytes(b))
    with pytest.raises(InskitError):  # was a KeyError from deep inside the reader
        inskit.load(tmp_path / "f.ulg")


def test_ulog_instance_as_text_is_that_instance_and_bad_rate_floor_is_named(tmp_path):
    g2 = RNG.normal(0, 0.02, (N, 3)).astype(np.float32)
    write_ulog(tmp_path / "m.ulg", [("sensor_gyro", 0, _rows()), ("sensor_gyro", 1, _rows(T_US, g2))])
    np.testing.assert_array_equal(inskit.load(tmp_path / "m.ulg", imu="1").gyro_rad_s, g2)
    with pytest.raises(ConfigError, match="min_rate_hz must be"):
        inskit.load(tmp_path / "m.ulg", min_rate_hz="abc")


def test_ulog_stamps_that_never_advance_say_so(tmp_path):
    write_ulog(tmp_path / "z.ulg", [("sensor_gyro", 0, _rows(np.zeros(N, dtype=np.int64)))])
    with pytest.raises(InskitError, match="never advance"):
        inskit.load(tmp_path / "z.ulg")


def test_damaged_ulog_leaves_no_file_open(tmp_path):
    (tmp_path / "h.ulg").write_bytes(b"ULog\x01\x12\x35\x01")  # header cut short: pyulog raises
    gc.collect()  # handles other tests left behind warn now, not below
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        with pytest.raises(FormatError):
            inskit.load(tmp_path / "h.ulg")
        gc.collect()  # an unclosed handle warns when it is collected
    assert not [w for w in seen if issubclass(w.category, ResourceWarning) and "h.ulg" in str(w.message)]


# ---------------------------------------------------------------------------------------- bags

ST_NS = 1_700_000_000 * 10**9 + np.arange(N, dtype=np.int64) * 5_000_000
A = RNG.normal(0, 0.1, (N, 3)) + [0, 0, 9.81]
COV = ([0.0] * 9, [0.0] * 9)


def _bag(tmp_path, name, kind, stamps, **kw):
    p = tmp_path / (name + (".bag" if kind == "ros1" else ""))
    write_bag(p, {"/imu": (stamps, G.astype(float), A, COV)}, kind=kind, receive_ns=ST_NS + 1000, **kw)
    return p


@pytest.mark.parametrize("kind", ["ros1", "sqlite3", "mcap"])
@pytest.mark.parametrize("shift_ns", [2**20 * 10**9, -12_000_000, 13_000_000])
def test_bag_one_damaged_header_stamp_is_dropped_not_sorted_in(tmp_path, kind, shift_ns):
    s = ST_NS.copy()
    s[100] += shift_ns  # a flipped bit of sec (far) or of nanosec (a step or two)
    log = inskit.load(_bag(tmp_path, "s", kind, s))
    assert log.samples == N - 1
    assert any("dropped as damaged" in w for w in log.quality.warnings)
    t_true = (ST_NS - ST_NS[0]) * 1e-9
    _written_only(log.t_s + (log.source.details["t0_ns"] - ST_NS[0]) * 1e-9, log.gyro_rad_s, t_true, G)
    assert log.sample_rate_hz == pytest.approx(200.0, rel=1e-6)  # 5 ms steps as written


def test_bag_swapped_pair_is_put_in_order_not_dropped(tmp_path):
    s = ST_NS.copy()
    s[[100, 101]] = s[[101, 100]]  # delivered out of order, both stamps right
    log = inskit.load(_bag(tmp_path, "w", "ros1", s))
    assert log.samples == N


@pytest.mark.parametrize("kind", ["ros1", "mcap"])
def test_bag_clock_reset_is_refused_where_it_happens(tmp_path, kind):
    s = ST_NS.copy()
    s[150:] -= 400_000_000
    with pytest.raises(FormatError, match="go back 0.395 s at message index 150"):
        inskit.load(_bag(tmp_path, "b", kind, s))


def test_bag_topic_of_another_type_says_its_type(tmp_path):
    p = _bag(tmp_path, "x", "ros1", ST_NS, extra_topics=["/chatter"])
    with pytest.raises(FormatError, match="'/chatter' is std_msgs/msg/String, not sensor_msgs/msg/Imu"):
        inskit.load(p, topic="/chatter")


@pytest.mark.parametrize("kind,tool", [("ros1", "rosbag reindex"), ("mcap", "mcap recover")])
def test_bag_cut_short_says_how_to_repair(tmp_path, kind, tool):
    p = _bag(tmp_path, "c", kind, ST_NS)
    f = p if kind == "ros1" else next(p.glob("*.mcap"))
    cut = tmp_path / ("cut" + f.suffix)
    cut.write_bytes(f.read_bytes()[: f.stat().st_size // 2])
    log = inskit.load(cut)  # the messages before the cut are read from the records themselves
    text = " ".join(log.quality.warnings)
    assert "cut short" in text and tool in text, text
    assert 0 < log.samples < len(ST_NS)


assert "timestamp_sample" in dict((f, t) for t, f in TOPICS["sensor_gyro"])  # layout _data_offsets assumes
