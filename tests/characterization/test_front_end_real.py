"""The front end found on the bundled real logs (issue 14 §1), each checked against a fact from
outside the code: the MPU6050 datasheet's LSB and the raw counts in the file, and the PX4 logs'
own filter parameters as pyulog reads them.

What is found (and asserted): the tomisuarez2 MPU6050 logs (raw counts, ±250 deg/s, ±2 g) show no
front end on any axis (their short taus follow the -1/2 line), and their LSB adds under 0.1 % to
the white AVAR; PX4 sample_log_small.ulg is bounded by its IMU_GYRO_CUTOFF = 40 Hz and
IMU_ACCEL_CUTOFF = 30 Hz; PX4 sample.ulg, a log of a PX4 from before those parameters, has a
low-pass found from the curve alone on every axis."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import inskit

DATA = Path(__file__).resolve().parents[1] / "data"
MPU_RAW = DATA / "tomisuarez2-ImuCalibration" / "static-7.5min-100hz-raw.csv"
ULOG = DATA / "pyulog" / "sample.ulg"
ULOG_SMALL = DATA / "pyulog" / "sample_log_small.ulg"
#: PS-MPU-6000A-00 rev 3.4 §6.1, §6.2: sensitivity at FS_SEL = 0 and AFS_SEL = 0
GYRO_LSB_PER_DPS, ACCEL_LSB_PER_G, G0 = 131.0, 16384.0, 9.80665


def test_mpu6050_raw_log_has_no_front_end_and_its_lsb_is_the_datasheets():
    char = inskit.characterize(MPU_RAW)
    counts = np.genfromtxt(MPU_RAW, delimiter=",", skip_header=5)  # ax,ay,az,gx,gy,gz below the preamble
    assert np.array_equal(counts, np.round(counts))  # the file holds whole counts
    column = {"accel_x": 0, "accel_y": 1, "accel_z": 2, "gyro_x": 3, "gyro_y": 4, "gyro_z": 5}
    for ch in char.channels:
        fe = ch.front_end
        lsb = math.radians(1 / GYRO_LSB_PER_DPS) if ch.kind == "gyro" else G0 / ACCEL_LSB_PER_G
        assert fe.kind == "none" and fe.found_by == "curve"
        assert fe.lsb == pytest.approx(lsb, rel=1e-12)
        assert ("±250 deg/s" if ch.kind == "gyro" else "±2 g") in fe.lsb_source
        # the share of the white AVAR one LSB's rounding adds, (1/12) LSB^2 over the per-sample
        # white variance; the latter from the counts alone: AVAR at one sample = var(diff)/2
        d = np.diff(counts[:, column[ch.name]])
        outside = (1 / 12) / (np.var(d) / 2)
        assert fe.lsb_white_fraction == pytest.approx(outside, rel=0.25)  # N^2/tau0 vs AVAR(tau0): white
        assert fe.lsb_white_fraction < 1e-3


def test_px4_log_parameters_bound_the_front_end():
    import pyulog

    params = pyulog.ULog(str(ULOG_SMALL)).initial_parameters
    char = inskit.characterize(ULOG_SMALL, static="auto")
    for ch in char.channels:
        name = "IMU_GYRO_CUTOFF" if ch.kind == "gyro" else "IMU_ACCEL_CUTOFF"
        fe = ch.front_end
        assert fe.kind == "low_pass" and fe.setting_hz == params[name]
        assert fe.found_by == f"log parameter {name}"
        assert fe.corner_hz == pytest.approx(params[name])
        assert ch.model.tau_min_s == pytest.approx(fe.analysed_from_s)


def test_px4_log_without_the_parameters_is_found_from_the_curve():
    import pyulog

    params = pyulog.ULog(str(ULOG)).initial_parameters
    assert not {"IMU_GYRO_CUTOFF", "IMU_ACCEL_CUTOFF"} & set(params)  # an older PX4
    char = inskit.characterize(ULOG, static="auto")
    nyquist_hz = char.sample_rate_hz / 2
    for ch in char.channels:
        fe = ch.front_end
        assert fe.kind == "low_pass" and fe.found_by == "curve" and fe.setting_hz is None
        assert 0 < fe.corner_hz < nyquist_hz  # a corner the log's rate can show
        assert fe.tau_from_s == pytest.approx(ch.curve.tau_s[0]) and fe.analysed_from_s > fe.tau_to_s
        assert not any(g.correlation_time_s < 20 / char.sample_rate_hz for g in ch.model.gauss_markov)


def test_lsb_read_from_the_value_grid_of_a_log_in_deg_s_and_g():
    """The sunsided MPU6050 log is written in deg/s and g with no range: its values lie on the
    grid of one count, which is the datasheet's sensitivity at ±250 deg/s (131 LSB/(deg/s)) for
    the gyro and at ±8 g (4096 LSB/g, AFS_SEL = 2) for the accelerometer."""
    char = inskit.characterize(DATA / "sunsided-sensor-fusion" / "unmoved-with-x-pointing-forward-10min"
                               / "mpu6050.csv")
    for ch in char.channels:
        fe = ch.front_end
        want = math.radians(1 / GYRO_LSB_PER_DPS) if ch.kind == "gyro" else G0 / 4096.0
        assert fe.lsb == pytest.approx(want, rel=1e-6) and "whole multiple" in fe.lsb_source
        assert fe.kind == "none" and fe.lsb_white_fraction < 1e-3


def test_filtered_floats_lie_on_no_grid():
    from inskit.characterization.fidelity import value_grid

    char = inskit.characterize(ULOG, static="auto")
    assert all(ch.front_end.lsb is None for ch in char.channels)
    rng = np.random.default_rng(0)
    assert value_grid(rng.normal(0, 1e-3, 1000)) is None
    assert value_grid(np.round(rng.normal(0, 10, 1000)) * 0.37) == pytest.approx(0.37)
