"""PX4 ULog reader: the two real pyulog sample logs and logs written to the ULog spec
(tests/ulogwrite.py), read back through pyulog and inskit.load."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from pyulog import ULog

import inskit
from inskit.errors import ConfigError, FormatError, InputError
from inskit.io.ulog import list_ulog_sources, read_ulog
from ulogwrite import write_ulog

DATA = Path(__file__).resolve().parents[1] / "data" / "pyulog"
SAMPLE = DATA / "sample.ulg"
SMALL = DATA / "sample_log_small.ulg"


def test_sample_sensor_combined_matches_pyulog_and_its_gaps():
    log = inskit.load(SAMPLE)
    d = ULog(str(SAMPLE), ["sensor_combined"]).get_dataset("sensor_combined").data
    # every message kept, values as pyulog decodes them (float32 widened)
    assert log.samples == d["timestamp"].size == 17070
    np.testing.assert_array_equal(log.gyro_rad_s[:, 1], d["gyro_rad[1]"].astype(np.float64))
    np.testing.assert_array_equal(log.accel_m_s2[:, 2], d["accelerometer_m_s2[2]"].astype(np.float64))
    # the time base: the gaps are the stamp steps longer than 1.5 nominal periods, counted here
    # from the raw stamps independently of inskit's clock fit
    step = np.diff(d["timestamp"].astype(np.float64)) * 1e-6
    period = np.median(step)
    assert len(log.quality.gaps) == int((step > 1.5 * period).sum())
    assert log.sample_rate_hz == pytest.approx(1 / period, rel=0.01)
    assert log.quality.timestamp_kind == "sample-clock"
    assert log.source.format == "ulog" and log.source.details["topic"] == "sensor_combined"
    # float32 seconds in this old layout (4 ms at 250 Hz), converted to microseconds
    assert log.source.details["gyro_integral_dt_us"] == pytest.approx(4000, rel=1e-3)


def test_small_log_lists_instances_and_refuses_the_1hz_topics():
    src = list_ulog_sources(SMALL)
    names = {(s.message, s.instance) for s in src}
    assert {("sensor_gyro", i) for i in range(3)} <= names and ("sensor_combined", 0) in names
    with pytest.raises(InputError, match=r"1 Hz, too low for Allan noise analysis.*sensor_combined"):
        read_ulog(SMALL, message="sensor_gyro", imu=2)
    with pytest.raises(FormatError, match=r"no sensor_accel instance 7; the file has: .*sensor_accel instance 2"):
        read_ulog(SMALL, message="sensor_accel", imu=7)
    with pytest.raises(ConfigError, match="not a ULog IMU topic"):
        read_ulog(SMALL, message="RAW_IMU")


def _gyro_rows(t_us, w, temp):
    return [dict(timestamp=int(t) + 150, timestamp_sample=int(t), device_id=2424842, x=float(v[0]),
                 y=float(v[1]), z=float(v[2]), temperature=float(c)) for t, v, c in zip(t_us, w, temp)]


def test_sensor_gyro_accel_instances_temperature(tmp_path):
    rng = np.random.default_rng(4)
    n = 3000
    t_us = 5_000_000 + np.arange(n) * 2500  # 400 Hz
    w0 = rng.normal(0, 0.01, (n, 3)).astype(np.float32)
    w1 = rng.normal(0.1, 0.01, (n, 3)).astype(np.float32)
    f = rng.normal([0, 0, -9.8], 0.05, (n, 3)).astype(np.float32)
    temp = np.linspace(30, 35, n).astype(np.float32)
    accel_rows = [dict(timestamp=int(t) + 150, timestamp_sample=int(t), device_id=7, x=float(v[0]),
                       y=float(v[1]), z=float(v[2]), temperature=40.0) for t, v in zip(t_us, f)]
    p = tmp_path / "x.ulg"
    write_ulog(p, [("sensor_gyro", 0, _gyro_rows(t_us, w0, temp)), ("sensor_gyro", 1, _gyro_rows(t_us, w1, temp)),
                   ("sensor_accel", 0, accel_rows), ("vehicle_status", 0, [dict(timestamp=1)])])
    log = inskit.load(p, message="sensor_gyro", imu=1)
    np.testing.assert_array_equal(log.gyro_rad_s, w1.astype(np.float64))
    assert log.accel_m_s2 is None
    np.testing.assert_allclose(log.temp_c, temp.astype(np.float64))
    assert log.sample_rate_hz == pytest.approx(400.0, rel=1e-9)
    assert log.quality.gaps == () and log.source.details["device_id"] == 2424842
    acc = read_ulog(p, message="sensor_accel")
    np.testing.assert_array_equal(acc.accel_m_s2, f.astype(np.float64))
    # no choice: the lowest instance, first topic rank, and a warning naming the others
    default = read_ulog(p)
    assert default.source.details["topic"] == "sensor_gyro" and default.source.details["instance"] == 0
    assert any("several IMU streams match" in w for w in default.quality.warnings)


def test_vehicle_imu_delta_angles_become_mean_rates(tmp_path):
    # a constant rate integrated over each interval: the delta over dt is exactly the rate
    n, dt_us = 2000, 4000
    rate = np.array([0.02, -0.01, 0.5])
    accel = np.array([0.1, 0.2, -9.81])
    t_us = 1_000_000 + np.arange(1, n + 1) * dt_us
    rows = [dict(timestamp=int(t) + 100, timestamp_sample=int(t), accel_device_id=1, gyro_device_id=2,
                 delta_angle=(rate * dt_us * 1e-6).astype(np.float32), delta_velocity=(accel * dt_us * 1e-6).astype(np.float32),
                 delta_angle_dt=dt_us, delta_velocity_dt=dt_us) for t in t_us]
    p = tmp_path / "imu.ulg"
    write_ulog(p, [("vehicle_imu", 0, rows)])
    log = read_ulog(p)
    # float32 delta / exact dt: relative error below float32 resolution
    np.testing.assert_allclose(log.gyro_rad_s, np.tile(rate, (n, 1)), rtol=2e-7)
    np.testing.assert_allclose(log.accel_m_s2, np.tile(accel, (n, 1)), rtol=2e-7)
    assert log.sample_rate_hz == pytest.approx(250.0, rel=1e-9)
    assert "mean rate" in log.source.details["conversion"]


def test_gyro_fifo_samples_scale_and_stamps(tmp_path):
    rng = np.random.default_rng(9)
    msgs, per, dt_us, scale = 200, 8, 125.0, 1.0 / 16.4 * np.pi / 180  # 8 kHz, ICM-style 2000 dps
    raw = rng.integers(-300, 300, (msgs, per, 3))
    rows = []
    for k in range(msgs):
        last = 2_000_000 + (k + 1) * per * dt_us - dt_us  # stamp of the last sample of the message
        arr = np.zeros((3, 32), dtype=np.int64)
        arr[:, :per] = raw[k].T
        rows.append(dict(timestamp=int(last) + 50, timestamp_sample=int(last), device_id=9, dt=dt_us,
                         scale=np.float32(scale), samples=per, x=arr[0], y=arr[1], z=arr[2]))
    p = tmp_path / "fifo.ulg"
    write_ulog(p, [("sensor_gyro_fifo", 0, rows)])
    log = read_ulog(p, message="sensor_gyro_fifo")
    assert log.samples == msgs * per
    np.testing.assert_allclose(log.gyro_rad_s, raw.reshape(-1, 3) * float(np.float32(scale)), rtol=1e-12)
    assert log.sample_rate_hz == pytest.approx(8000.0, rel=1e-9)
    assert log.quality.gaps == ()  # sample k at timestamp_sample - (n-1-k) dt tiles the axis


def test_1hz_only_log_is_refused(tmp_path):
    t_us = 1_000_000 + np.arange(30) * 1_000_000
    rng = np.random.default_rng(0)
    p = tmp_path / "slow.ulg"
    write_ulog(p, [("sensor_gyro", 0, _gyro_rows(t_us, rng.normal(0, 0.01, (30, 3)), np.full(30, 40.0)))])
    with pytest.raises(InputError, match="too low for Allan noise analysis.*no IMU topic in this file is faster"):
        inskit.load(p)


def test_no_imu_topic_and_not_a_ulog(tmp_path):
    p = tmp_path / "status.ulg"
    write_ulog(p, [("vehicle_status", 0, [dict(timestamp=k) for k in range(5)])])
    with pytest.raises(FormatError, match=r"no IMU topic .*the file has: vehicle_status"):
        inskit.load(p)
    q = tmp_path / "junk.ulg"
    q.write_bytes(b"not a ulog at all")
    with pytest.raises(FormatError, match="not a PX4 ULog file"):
        inskit.load(q)
    e = tmp_path / "empty.ulg"
    e.write_bytes(b"")
    with pytest.raises(FormatError, match=r"empty\.ulg: empty file \(0 bytes\)"):  # whatever its suffix
        inskit.load(e)


def test_cli_real_ulog_moves_then_static_auto(tmp_path, capsys):
    from inskit.cli import main

    assert main(["characterize", str(SAMPLE), "-q"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "the sensor moves" in err
    rep = tmp_path / "r.json"
    assert main(["characterize", str(SAMPLE), "-q", "--static", "all", "-o", str(rep)]) == 0
    import json

    d = json.loads(rep.read_text())
    assert d["source"]["format"] == "ulog" and d["stationarity"]["verdict"] == "moving"
    assert d["stationarity"]["used"]


def test_cli_written_vehicle_imu_white_noise_density(tmp_path):
    """5 min of white rate noise (sigma 0.01 rad/s per sample at 100 Hz) as vehicle_imu deltas:
    the graphical N read through the CLI is sigma / sqrt(fs) (IEEE 952 two-sided) within 10 %:
    at tau = 1 s the overlapping estimator's edf is about 1.5 n / m = 450, a 1-sigma of ~3.3 %
    on ADEV, so 10 % is 3 sigma."""
    import json

    from inskit.cli import main

    rng = np.random.default_rng(12)
    n, dt_us, sigma = 30_000, 10_000, 0.01
    rate = rng.normal(0, sigma, (n, 3))
    t_us = 1_000_000 + np.arange(1, n + 1) * dt_us
    rows = [dict(timestamp=int(t) + 80, timestamp_sample=int(t), accel_device_id=1, gyro_device_id=2,
                 delta_angle=(r * dt_us * 1e-6).astype(np.float32),
                 delta_velocity=np.array([0, 0, -9.81 * dt_us * 1e-6], dtype=np.float32),
                 delta_angle_dt=dt_us, delta_velocity_dt=dt_us) for t, r in zip(t_us, rate)]
    p = tmp_path / "long.ulg"
    write_ulog(p, [("vehicle_imu", 0, rows)])
    rep = tmp_path / "r.json"
    assert main(["characterize", str(p), "-q", "--sensors", "gyro", "-o", str(rep)]) == 0
    d = json.loads(rep.read_text())
    for ax in "xyz":
        n_read = d["channels"][f"gyro_{ax}"]["graphical"]["white"]["value"]
        assert n_read == pytest.approx(sigma / np.sqrt(100.0), rel=0.10)


def test_sensor_combined_written_accel_offsets_and_invalid_rows(tmp_path):
    """The current layout (gyro_integral_dt uint32 us); rows whose accelerometer stamp is
    INT32_MAX (no sample) are dropped and counted; the accelerometer offset is reported."""
    n = 1000
    rng = np.random.default_rng(3)
    g = rng.normal(0, 0.01, (n, 3)).astype(np.float32)
    a = rng.normal([0, 0, -9.8], 0.05, (n, 3)).astype(np.float32)
    rel = np.full(n, -120)
    rel[[10, 500]] = 2147483647
    rows = [dict(timestamp=3_000_000 + k * 4000, gyro_rad=g[k], gyro_integral_dt=4000,
                 accelerometer_timestamp_relative=int(rel[k]), accelerometer_m_s2=a[k],
                 accelerometer_integral_dt=4000) for k in range(n)]
    p = tmp_path / "sc.ulg"
    write_ulog(p, [("sensor_combined", 0, rows)])
    log = read_ulog(p)
    keep = np.ones(n, bool)
    keep[[10, 500]] = False
    np.testing.assert_array_equal(log.gyro_rad_s, g[keep].astype(np.float64))
    np.testing.assert_array_equal(log.accel_m_s2, a[keep].astype(np.float64))
    assert any("2 sensor_combined message(s) without an accelerometer" in w for w in log.quality.warnings)
    assert log.source.details["accel_offset_us"] == {"median": -120.0, "max_abs": 120.0}
    assert log.source.details["gyro_integral_dt_us"] == 4000.0
    # two messages dropped: two one-sample gaps in the sample clock
    assert [gp.missing_samples for gp in log.quality.gaps] == [1, 1]
