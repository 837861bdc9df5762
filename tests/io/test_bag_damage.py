"""One damaged stretch of a ROS bag costs the messages it hit, not the bag (issue 19, class 1).

Bags are written with rosbags' own writers; where each message lies in the storage file is found
by searching the file for the message as rosbags serializes it (tests/support/rosbagwrite.py
builds the same messages), never from the reader. Damage is seeded and placed inside a message's
bytes, so the messages it hits are known: every other message must come back with its values,
and the loss must be said with the count the bag's own index (or metadata) gives. A SQLite bag
loses the rows of the page the damage hits (a page is SQLite's unit), never more.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from callcount import python_calls
from rosbags.typesys import Stores, get_typestore
from rosbagwrite import IMU, _messages, write_bag

from inskit.errors import FormatError
from inskit.io.rosbag import list_bag_topics, read_rosbag

pytestmark = pytest.mark.timeout(120)

N = 2000
T0 = 1_600_000_000_000_000_000
PAGE = 4096  # rosbags' SQLite bags keep SQLite's default page size (checked in the fixture)


def _truth(seed=3):
    rng = np.random.default_rng(seed)
    stamps = T0 + np.arange(N, dtype=np.int64) * 5_000_000
    return stamps, rng.normal(0, 0.01, (N, 3)), rng.normal(0, 0.05, (N, 3)) + [0, 0, 9.81]


@pytest.fixture(scope="module", params=["ros1", "mcap", "sqlite3"])
def bag(request, tmp_path_factory):
    """(kind, storage file bytes, suffix, [(offset, length)] of each message, truth)."""
    kind = request.param
    stamps, g, a = _truth()
    cov = (np.zeros(9), np.zeros(9))
    d = tmp_path_factory.mktemp(kind)
    path = write_bag(d / ("b.bag" if kind == "ros1" else "b"), {"/imu": (stamps, g, a, cov)}, kind=kind,
                     extra_topics=["/chatter"])
    storage = path if kind == "ros1" else next(p for p in path.iterdir() if p.suffix in (".mcap", ".db3"))
    data = storage.read_bytes()
    store = get_typestore(Stores.ROS1_NOETIC if kind == "ros1" else Stores.ROS2_HUMBLE)
    ser = store.serialize_ros1 if kind == "ros1" else store.serialize_cdr
    spans, start = [], 0
    for _, msg in _messages(store, stamps, g, a, "imu_link", cov):
        raw = bytes(ser(msg, IMU))
        at = data.find(raw, start)
        at = data.find(raw) if at < 0 else at  # SQLite pages need not be in row order
        assert at >= 0 and data.find(raw, at + 1) < 0
        spans.append((at, len(raw)))
        start = at + len(raw)
    if kind == "sqlite3":
        assert int.from_bytes(data[16:18], "big") == PAGE
    return kind, data, storage.suffix, spans, (stamps, g, a)


def _read(tmp_path, bag, blob):
    _, _, suffix, _, _ = bag
    path = tmp_path / f"damaged{suffix}"
    path.write_bytes(blob)
    return read_rosbag(path)


def _kept(log, truth):
    """Indices (into the written messages) of the samples read, each checked value for value."""
    stamps, g, a = truth
    ns = log.source.details["t0_ns"] + np.round(log.t_s * 1e9).astype(np.int64)
    idx = np.searchsorted(stamps, ns)
    assert np.array_equal(stamps[idx], ns), "a sample whose stamp was never written"
    np.testing.assert_array_equal(log.gyro_rad_s, g[idx])
    np.testing.assert_array_equal(log.accel_m_s2, a[idx])
    return set(idx.tolist())


def _hit(bag, lo, hi):
    """Messages whose bytes meet [lo, hi) (an insertion at p: lo = p, hi = p + 1); for SQLite,
    every message on a page the damage meets."""
    kind, _, _, spans, _ = bag
    if kind == "sqlite3":
        lo, hi = lo // PAGE * PAGE, (hi + PAGE - 1) // PAGE * PAGE
    return {k for k, (s, n) in enumerate(spans) if s < hi and s + n > lo}


def _said_lost(log, lost):
    text = " ".join(log.quality.warnings)
    m = re.search(r"(\d+) of (\d+) message\(s\) lost to the damage", text)
    assert m and (int(m[1]), int(m[2])) == (lost, N), text


@pytest.mark.parametrize("what", ["zeros", "garbage"])
def test_overwritten_stretch_costs_only_the_messages_it_hit(tmp_path, bag, what):
    kind, data, _, spans, truth = bag
    rng = np.random.default_rng(17)
    k = 700
    lo = spans[k][0] + 40  # inside message k: its stamp is intact, its values are not
    junk = bytes(5000) if what == "zeros" else rng.integers(0, 256, 5000, dtype=np.uint8).tobytes()
    blob = data[:lo] + junk + data[lo + len(junk):]
    log = _read(tmp_path, bag, blob)
    kept = _kept(log, truth)
    hit = _hit(bag, lo, lo + len(junk))
    assert set(range(N)) - hit <= kept, sorted(set(range(N)) - hit - kept)[:5]
    if kind != "sqlite3":  # no checksum on a message: the hit ones are known only by framing
        assert kept == set(range(N)) - hit
    _said_lost(log, N - len(kept))


@pytest.mark.parametrize("what", ["zeros", "garbage"])
def test_inserted_stretch_costs_only_the_message_it_split(tmp_path, bag, what):
    kind, data, _, spans, truth = bag
    rng = np.random.default_rng(23)
    k = 1300
    at = spans[k][0] + 57
    junk = bytes(1 << 20) if what == "zeros" else rng.integers(0, 256, 3001, dtype=np.uint8).tobytes()
    log = _read(tmp_path, bag, data[:at] + junk + data[at:])
    kept = _kept(log, truth)
    hit = _hit(bag, at, at + 1)
    assert set(range(N)) - hit <= kept
    text = " ".join(log.quality.warnings)
    assert ("zeros" in text) if what == "zeros" else ("damaged" in text or "page grid" in text), text
    if kind != "sqlite3":
        assert kept == set(range(N)) - hit
        _said_lost(log, len(hit))


def test_zeros_inserted_cost_work_linear_in_nothing_but_the_file(tmp_path, bag):
    """16 MiB of zeros inside the bag cost C-speed work: the Python calls of the read do not
    grow with them (one step per record, not per byte)."""
    _, data, suffix, spans, truth = bag
    at = spans[N // 2][0] + 60
    calls = {}
    for pad in (1 << 20, 16 << 20):
        path = tmp_path / f"z{pad}{suffix}"
        path.write_bytes(data[:at] + bytes(pad) + data[at:])
        log, calls[pad] = python_calls(read_rosbag, path)
        assert len(_kept(log, truth)) >= N - len(_hit(bag, at, at + 1))
    assert calls[16 << 20] - calls[1 << 20] < 20_000, calls


def test_cut_short_keeps_every_whole_message_and_says_so(tmp_path, bag):
    kind, data, _, spans, truth = bag
    k = 1500
    cut = spans[k][0] + 30
    log = _read(tmp_path, bag, data[:cut])
    kept = _kept(log, truth)
    whole = set(range(k)) - (_hit(bag, cut, len(data)) if kind == "sqlite3" else set())
    assert whole <= kept and max(kept) < k + (1 if kind != "sqlite3" else PAGE // 300)
    tool = {"ros1": "rosbag reindex", "mcap": "mcap recover", "sqlite3": "sqlite3 .recover"}[kind]
    assert tool in " ".join(log.quality.warnings), log.quality.warnings


def test_damage_that_is_not_local_is_refused_in_one_line(tmp_path, bag):
    kind, data, _, spans, _ = bag
    if kind == "sqlite3":  # pages are read wherever they are: wipe most of them
        lo, hi = spans[100][0] // PAGE * PAGE, spans[N - 100][0] // PAGE * PAGE
    else:
        lo, hi = spans[100][0], spans[N - 100][0]
    rng = np.random.default_rng(5)
    blob = data[:lo] + rng.integers(0, 256, hi - lo, dtype=np.uint8).tobytes() + data[hi:]
    with pytest.raises(FormatError) as e:
        _read(tmp_path, bag, blob)
    msg = str(e.value)
    assert "not local" in msg and "damaged" in msg and "\n" not in msg, msg


def _chunks(kind: str, data: bytes, path) -> list[tuple[int, int, int, int]]:
    """(start, end, first, last receive time [ns]) of each chunk of the clean file: for ROS 1 from
    rosbags' own reading of the chunk info records, for MCAP from the chunk records' headers
    (``message_start_time u64, message_end_time u64`` after ``opcode u8, length u64``, MCAP
    specification), both independent of the reader under test."""
    if kind == "ros1":
        from rosbags.rosbag1 import Reader

        with Reader(path) as r:
            infos = sorted(r.chunk_infos, key=lambda c: c.pos)
        ends = [c.pos for c in infos[1:]] + [len(data)]
        return [(c.pos, e, c.start_time, c.end_time - 1) for c, e in zip(infos, ends)]
    out, p = [], 8
    while p + 9 <= len(data):
        op, length = int(data[p]), int.from_bytes(data[p + 1:p + 9], "little")
        if op == 0x06:
            t0, t1 = (int.from_bytes(data[p + 9 + k:p + 17 + k], "little") for k in (0, 8))
            out.append((p, p + 9 + length, t0, t1))
        p += 9 + length
    return out


@pytest.mark.parametrize("kind,compression", [("ros1", "bz2"), ("ros1", "lz4"), ("mcap", "zstd")])
def test_a_damaged_compressed_chunk_costs_its_messages_only(tmp_path, kind, compression):
    n = 6000  # an MCAP chunk holds about 1 MiB: several chunks
    rng = np.random.default_rng(41)
    stamps = T0 + np.arange(n, dtype=np.int64) * 5_000_000
    g, a = rng.normal(0, 0.01, (n, 3)), rng.normal(0, 0.05, (n, 3)) + [0, 0, 9.81]
    path = write_bag(tmp_path / ("c.bag" if kind == "ros1" else "c"), {"/imu": (stamps, g, a, (np.zeros(9),) * 2)},
                     kind=kind, compression=compression, chunk_bytes=64 << 10, receive_delay_ns=0)
    storage = path if kind == "ros1" else next(path.glob("*.mcap"))
    assert _kept(read_rosbag(storage), (stamps, g, a)) == set(range(n))  # undamaged: all of it
    data = storage.read_bytes()
    chunks = _chunks(kind, data, storage)
    assert len(chunks) >= 3
    lo, hi, t0, t1 = chunks[len(chunks) // 2]
    at = (lo + hi) // 2  # inside its compressed bytes
    junk = rng.integers(0, 256, 64, dtype=np.uint8).tobytes()
    damaged = tmp_path / f"d{storage.suffix}"
    damaged.write_bytes(data[:at] + junk + data[at + len(junk):])
    log = read_rosbag(damaged)
    kept = _kept(log, (stamps, g, a))
    lost = set(np.flatnonzero((stamps >= t0) & (stamps <= t1)).tolist())
    assert lost and kept == set(range(n)) - lost
    text = " ".join(log.quality.warnings)
    assert "1 compressed chunk(s) would not decompress" in text, text
    m = re.search(r"(\d+) of (\d+) message\(s\) lost to the damage", text)
    assert m and (int(m[1]), int(m[2])) == (len(lost), n), text


def test_topics_of_a_damaged_bag_are_listed_from_its_records(tmp_path, bag):
    kind, data, suffix, spans, _ = bag
    lo = spans[700][0] + 40
    path = tmp_path / f"listed{suffix}"
    path.write_bytes(data[:lo] + bytes(5000) + data[lo + 5000:])
    topics = {t.topic: t for t in list_bag_topics(path)}
    assert set(topics) == {"/imu", "/chatter"}
    hit = _hit(bag, lo, lo + 5000)
    count = topics["/imu"].count
    assert topics["/imu"].msgtype == IMU and count == read_rosbag(path).samples  # as a read finds
    assert count == N - len(hit) if kind != "sqlite3" else N - len(hit) <= count < N
    assert topics["/imu"].rate_hz == pytest.approx(200.0, rel=0.02)


@pytest.mark.parametrize("where", ["index", "chunk header"])
def test_damage_outside_every_message_costs_no_message(tmp_path, where):
    """Garbage over the bag's index at its end, or over a chunk's own header (a ROS 1 bag of
    64 KiB chunks; an MCAP file's summary), loses no message: each is still found by walking."""
    stamps, g, a = _truth(7)
    rng = np.random.default_rng(43)
    for kind in ("ros1", "mcap"):
        path = write_bag(tmp_path / (f"{where[:5]}.bag" if kind == "ros1" else f"{where[:5]}_mcap"),
                         {"/imu": (stamps, g, a, (np.zeros(9),) * 2)}, kind=kind, chunk_bytes=64 << 10)
        storage = path if kind == "ros1" else next(path.glob("*.mcap"))
        data = storage.read_bytes()
        if where == "index":
            lo, hi = len(data) - 600, len(data) - 40  # the summary / index records, before the end
        else:
            lo = _chunks(kind, data, storage)[-1][0]  # the last chunk's record header
            hi = lo + 30
        blob = data[:lo] + rng.integers(0, 256, hi - lo, dtype=np.uint8).tobytes() + data[hi:]
        damaged = tmp_path / f"d{where[:5]}{storage.suffix}"
        damaged.write_bytes(blob)
        log = read_rosbag(damaged)
        assert _kept(log, (stamps, g, a)) == set(range(N)), (kind, log.quality.warnings)
        text = " ".join(log.quality.warnings)
        assert "damaged stretch" in text, (kind, text)  # said even when it cost nothing
