"""Issue 6, io side: absent axes are NaN, ISBH/ISBD paired by position, value equality of the
frozen io results, one progress signature, recorder policy in the library."""

from __future__ import annotations

import json

import numpy as np
import pytest

import mavgen
from inskit.io.mavlink import read_dataflash


# ------------------------------------------------------------------ ISBH/ISBD batch pairing

def _isb_log(n_ids, smp_cnt=64, rate_hz=1000.0, mul=938, drop_seqno_of=(), orphan_before=False,
             seed=5):
    """A DataFlash log of gyro batches whose ISBH.N are ``n_ids`` (repeats and wraps allowed).

    Returns the bytes and the expected samples of every intact batch, in file order."""
    rng = np.random.default_rng(seed)
    w = mavgen.DataflashWriter()
    w.define("ISBH", *mavgen.ISBH[:2])
    w.define("ISBD", *mavgen.ISBD[:2])
    zeros = np.zeros(32, dtype="<i2").tobytes()
    if orphan_before:  # an ISBD before any ISBH belongs to no batch
        w.write("ISBD", 1, n_ids[0], 0, zeros, zeros, zeros)
    intact = []
    for b, n_id in enumerate(n_ids):
        sample_us = 1_000_000 + b * 500_000
        w.write("ISBH", sample_us, n_id, 1, 0, mul, smp_cnt, sample_us, rate_hz)
        raw = rng.integers(-3000, 3000, size=(smp_cnt, 3)).astype(np.int16)
        for seq in range(smp_cnt // 32):
            if b in drop_seqno_of and seq == 1:
                continue
            blk = raw[seq * 32:(seq + 1) * 32]
            w.write("ISBD", sample_us + seq, n_id, seq,
                    *(blk[:, ax].astype("<i2").tobytes() for ax in range(3)))
        if b not in drop_seqno_of:
            intact.append(raw.astype(np.float64) / mul)
    return w.getvalue(), intact


@pytest.mark.parametrize("fast", [True, False])
def test_batches_with_repeated_and_wrapped_n_are_all_kept(tmp_path, fast):
    # 40 batches: N repeats every 5 batches, then a run across the uint16 wrap 65534, 65535, 0, 1
    n_ids = [b % 5 for b in range(30)] + [65530 + k for k in range(6)] + [0, 1, 2, 3]
    n_ids = [n % 65536 for n in n_ids]
    data, intact = _isb_log(n_ids, orphan_before=True)
    path = tmp_path / "isb.bin"
    path.write_bytes(data)
    log = read_dataflash(path, message="ISB_GYR", fast=fast)
    assert log.source.details["batches"] == 40 == len(intact)
    np.testing.assert_array_equal(log.gyro_rad_s, np.concatenate(intact))  # value = raw / mul
    assert not any("incomplete" in w for w in log.quality.warnings)


@pytest.mark.parametrize("fast", [True, False])
def test_a_damaged_batch_costs_only_itself(tmp_path, fast):
    n_ids = [7] * 12  # every header has the same N
    data, intact = _isb_log(n_ids, drop_seqno_of=(3, 8))
    path = tmp_path / "isb.bin"
    path.write_bytes(data)
    log = read_dataflash(path, message="ISB_GYR", fast=fast)
    assert log.source.details["batches"] == 10 == len(intact)
    np.testing.assert_array_equal(log.gyro_rad_s, np.concatenate(intact))
    assert any("2 incomplete" in w for w in log.quality.warnings)


def test_pair_batches_by_position():
    from inskit.io.mavlink.dataflash import pair_batches

    h_off = np.array([10, 50, 90])
    h_n = np.array([3, 3, 0])
    d_off = np.array([5, 20, 30, 60, 70, 95, 99])
    d_n = np.array([3, 3, 3, 3, 4, 0, 0])  # 5: before any header; 70: N of no header before it
    order, starts = pair_batches(h_off, h_n, d_off, d_n)
    groups = [order[starts[k]:starts[k + 1]].tolist() for k in range(3)]
    assert groups == [[1, 2], [3], [5, 6]]


# ------------------------------------------------------------------ absent axes are absent

def _csv_without_gyro_z(path, n=20000, rate_hz=100.0, seed=11):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate_hz
    cols = {"t_s": t, "gyro_x_rad_s": 1e-3 * rng.standard_normal(n),
            "gyro_y_rad_s": 1e-3 * rng.standard_normal(n),
            "accel_x_m_s2": 1e-2 * rng.standard_normal(n),
            "accel_y_m_s2": 1e-2 * rng.standard_normal(n),
            "accel_z_m_s2": 9.81 + 1e-2 * rng.standard_normal(n)}
    np.savetxt(path, np.column_stack(list(cols.values())), delimiter=",", header=",".join(cols),
               comments="", fmt="%.9g")
    return path


def test_csv_without_gyro_z_leaves_it_absent_never_zero(tmp_path):
    from inskit.characterization import characterize
    from inskit.io.csv import read_csv
    from inskit.report.reportfile import write_report

    log = read_csv(_csv_without_gyro_z(tmp_path / "no_gz.csv"))
    assert log.absent_channels == ("gyro_z",)
    assert np.all(np.isnan(log.gyro_rad_s[:, 2]))  # was 0.0: an ADEV of exactly 0
    assert np.all(np.isfinite(log.gyro_rad_s[:, :2])) and np.all(np.isfinite(log.accel_m_s2))
    axes, gyro = log.present_axes("gyro")
    assert axes == ("x", "y") and gyro.shape == (log.samples, 2) and np.all(np.isfinite(gyro))
    assert log.present_axes("accel")[0] == ("x", "y", "z")
    assert [c.name for c in log.channels()] == ["gyro_x", "gyro_y", "accel_x", "accel_y", "accel_z"]

    char = characterize(log, sensors=("gyro",))
    assert [c.name for c in char.channels] == ["gyro_x", "gyro_y"]
    for ch in char.channels:
        assert np.all(np.isfinite(ch.curve.adev)) and np.all(ch.curve.adev > 0)
    write_report(char, tmp_path / "r.json")
    report = json.loads((tmp_path / "r.json").read_text())
    assert "gyro_z" not in report["channels"]
    assert report["source"]["details"]["absent_channels"] == ["gyro_z"]
    assert any("gyro_z" in w and "absent" in w for w in report["source"]["quality"]["warnings"])


def test_make_log_blanks_absent_axes_whatever_the_placeholder():
    from inskit.log import SourceInfo
    from inskit.quality import make_log

    n = 50
    gyro = np.column_stack([np.linspace(0, 1, n), np.zeros(n), np.full(n, 7.0)])
    src = SourceInfo(details={"absent_channels": ["gyro_y", "gyro_z"]})
    log = make_log(gyro_rad_s=gyro, sample_rate_hz=10.0, rate_source="option", timestamp_kind="none",
                   source=src, gyro_full_scale_rad_s=5.0)
    assert np.array_equal(log.gyro_rad_s[:, 0], gyro[:, 0])
    assert np.all(np.isnan(log.gyro_rad_s[:, 1:]))
    assert "gyro_z" not in log.quality.saturated  # 7.0 > full scale, but no such axis was measured
    assert gyro[0, 2] == 7.0  # the caller's array is not changed


# ------------------------------------------------------------------ frozen results are values

def test_imulog_quality_source_equality_and_hash(tmp_path):
    from dataclasses import replace

    from inskit.io.csv import read_csv

    p = _csv_without_gyro_z(tmp_path / "a.csv", n=200)
    a, b = read_csv(p), read_csv(p)
    assert a is not b and a == b and hash(a) == hash(b)  # NaN columns compare equal as values
    assert a.quality == b.quality and hash(a.quality) == hash(b.quality)
    assert a.source == b.source and hash(a.source) == hash(b.source)
    assert {a.quality, b.quality} == {a.quality}
    c = read_csv(_csv_without_gyro_z(tmp_path / "c.csv", n=200, seed=12))
    assert a != c and a.quality != replace(a.quality, jitter_s=1.0)
    assert a.source != replace(a.source, details={**a.source.details, "extra": 1})
    assert (a == 3) is False
    with pytest.raises(TypeError):
        a.source.details["x"] = 1  # read-only: a frozen result cannot change under a hash
    with pytest.raises(TypeError):
        a.quality.saturated["gyro_x"] = 1
