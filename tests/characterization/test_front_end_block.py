"""The report's ``front_end`` block (docs/report-schema.md §6.8): every number with its unit, the
recorded DLPF as its known setting, and a report of the first version, without the fields this
block gained later, still loads as a model."""

from __future__ import annotations

import json
import math

import pytest

import inskit
from inskit.characterization.reportfile import load_model, read_report, write_report
from inskit.io.mpu6050.emulator import EmulatedMpu6050
from inskit.io.mpu6050.recorder import record_mpu6050

#: the first version's keys of the block
FIRST_KEYS = {"kind", "tau_from_s", "tau_to_s", "analysed_from_s", "tail_s", "correlation_time_s",
              "corner_hz", "setting_hz", "setting_source", "found"}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    d = tmp_path_factory.mktemp("fe")
    record_mpu6050(EmulatedMpu6050(seed=6), d / "rec.csv", duration_s=120.0, sample_rate_hz=100.0, dlpf_hz=42)
    path = write_report(inskit.characterize(d / "rec.csv"), d / "report.json")
    return path


def test_block_states_the_known_setting_and_the_lsb_with_units(report):
    doc = read_report(report)
    g, a = doc["channels"]["gyro_x"]["front_end"], doc["channels"]["accel_x"]["front_end"]
    assert g["kind"] == "low_pass" and g["setting_hz"] == 42.0 and a["setting_hz"] == 44.0  # RM §4.3, DLPF_CFG 3
    assert g["found_by"].startswith("log header DLPF_CFG = 3")
    # one count at FS_SEL = 0 / AFS_SEL = 0: 1/131 deg/s and 1/16384 g (PS-MPU-6000A-00 §6.1, §6.2)
    assert g["lsb"]["unit"] == "rad/s" and g["lsb"]["value"] == pytest.approx(math.radians(1 / 131))
    assert a["lsb"]["unit"] == "m/s^2" and a["lsb"]["value"] == pytest.approx(9.80665 / 16384)
    assert g["quantization"] is None and a["quantization_step"] is None  # no quantization governs
    assert g["lsb_white_fraction"]["unit"] == "1" and 0 < g["lsb_white_fraction"]["value"] < 1e-2
    assert g["hold_samples"] is None and g["hold_time_s"] is None


def test_a_first_version_block_still_loads(report, tmp_path):
    doc = json.loads(report.read_text())
    for ch in doc["channels"].values():
        ch["front_end"] = {k: v for k, v in ch["front_end"].items() if k in FIRST_KEYS}
    old = tmp_path / "old.json"
    old.write_text(json.dumps(doc))
    new_model, old_model = load_model(report), load_model(old)
    assert old_model.names == new_model.names
    assert all(old_model[n] == new_model[n] for n in new_model.names)
