"""Drift validation on real MPU6050 logs (tests/data, see its PROVENANCE.md).

A model characterized on one half of a real static log must predict the drift of the other half;
the rotation log, integrated from rest to rest, must carry the start's gravity onto the end's within
the bound of inskit.validate.gravity (the model's drift plus the MPU6050 preset's tolerances).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from inskit.characterization.pipeline import characterize
from inskit.io import load
from inskit.model.imu import ImuErrorModel
from inskit.validate import validate_drift
from inskit.validate.gravity import validate_gravity

from validate_helpers import cut, scaled

DATA = Path(__file__).resolve().parents[1] / "data"
TOMI = DATA / "tomisuarez2-ImuCalibration"
STATIC = {
    "tomisuarez2-7.5min": TOMI / "static-7.5min-100hz-raw.csv",
    "sunsided-10min": DATA / "sunsided-sensor-fusion" / "unmoved-with-x-pointing-forward-10min" / "mpu6050.csv",
}


def _model(log) -> ImuErrorModel:
    return ImuErrorModel.from_characterization(characterize(log, sensors="gyro"))


@pytest.fixture(scope="module", params=sorted(STATIC))
def halves(request):
    log = load(STATIC[request.param])
    n = log.samples // 2
    first, second = cut(log, 0, n), cut(log, n, log.samples)
    return request.param, first, second, _model(first), _model(second)


def test_model_of_one_half_predicts_the_drift_of_the_other(halves):
    # a 10 s calibration leaves 4-29 independent windows per horizon in 3.7-5.4 min halves; the
    # horizons stay within the tau range each model was fitted on (25-36 s)
    name, first, second, m_first, m_second = halves
    for model, log in ((m_first, second), (m_second, first)):
        res = validate_drift(log, model, calibration_s=10.0)
        assert res.verdict == "pass", (name, [(h.horizon_s, h.test.ratio, h.test.p_value) for h in res.horizons])
        assert not res.warnings


def test_the_same_halves_reject_a_model_with_n_2x_off(halves):
    # the white term dominates these logs' drift at 1-10 s, so N 2x off is a 4x (or 1/4) variance
    # ratio on 30-90 degrees of freedom: far outside the acceptance region
    name, first, second, m_first, _ = halves
    for white in (2.0, 0.5):
        res = validate_drift(second, scaled(m_first, white=white), calibration_s=10.0)
        assert res.verdict == "fail", (name, white)


@pytest.fixture(scope="module")
def rotation():
    return load(TOMI / "rotation-90deg-about-x-100hz-raw.csv"), _model(load(STATIC["tomisuarez2-7.5min"]))


def test_rotation_log_carries_gravity_rest_to_rest(rotation):
    log, model = rotation
    r = validate_gravity(log, model)
    # the hand rotation about x: the source calls it about 90 deg
    assert 80 < math.degrees(r.rotation_angle_rad) < 100
    assert r.verdict == "pass", (math.degrees(r.mismatch_rad), math.degrees(r.bound_rad))
    # the rests found: the motion is between about 14 s and 22 s of the log (read off its rates)
    assert 12.0 < r.first_rest_s[1] < 16.0 and 21.0 < r.last_rest_s[0] < 25.0
    # the parts of the bound come from the preset: 3 % of the rotation angle for the gyro scale
    assert r.gyro_scale_rad == pytest.approx(0.03 * r.rotation_angle_rad)


def test_rotation_check_fails_on_a_wrong_gyro(rotation):
    log, model = rotation
    # a gyro reading 15 % low (5x its datasheet tolerance) or an x axis of the wrong sign must be
    # caught: the first turns gravity about 14 deg short, the second the wrong way round
    low = dataclasses.replace(log, gyro_rad_s=log.gyro_rad_s * 0.85)
    assert validate_gravity(low, model).verdict == "fail"
    flipped = log.gyro_rad_s * np.array([-1.0, 1.0, 1.0])
    r = validate_gravity(dataclasses.replace(log, gyro_rad_s=flipped), model)
    assert r.verdict == "fail" and math.degrees(r.mismatch_rad) > 90


def test_rotation_log_is_not_static(rotation):
    from inskit.errors import InputError

    log, model = rotation
    with pytest.raises(InputError, match="not a static log"):
        validate_drift(log, model, calibration_s=5.0)


# ---------------------------------------------------------------------------- the rotation log's poses
ROTATION = TOMI / "rotation-90deg-about-x-100hz-raw.csv"


def test_a_model_of_the_first_pose_fails_on_the_second_and_says_whose_noise_differs():
    # the board rests flat for 14 s, turns 90 deg about x (14-24 s) and rests on its side. On its
    # side the gyro carries 2-4x the first pose's spectrum below 20 Hz on gyro_x/gyro_y while above
    # 20 Hz both poses read the same white floor (Welch PSDs; gyro_y-gyro_z coherence 0.18 at
    # 0.4-5 Hz against 0.01 for independent noise): a rate signal, not the sensor's noise. A model
    # of the first pose must fail there, and the verdict must say that the log's own ADEV departs
    # from the model's at the averaging times the drift spans while the 0.01 s point agrees.
    first = load(ROTATION, end_s=14.0)
    side = load(ROTATION, start_s=50.0)
    res = validate_drift(side, _model(first), calibration_s=3.0)
    assert res.verdict == "fail"
    said = " ".join(res.warnings)
    assert "gyro_y: the log's own Allan deviation is" in said and "it agrees at 0.01 s" in said, said
    j = res.noise.axes.index("gyro_y")
    # outside truth: the Welch amplitude ratio of the two poses at 0.4-20 Hz is 2.7-4.0 on gyro_y,
    # so the ADEV at 0.1-1 s (which weighs those frequencies) is at least twice the first pose's
    band = (res.noise.tau_s >= 0.1) & (res.noise.tau_s <= 1.0)
    assert np.all(res.noise.ratio[band, j] > 2.0), res.noise.ratio[:, j]


def test_a_model_of_the_second_pose_passes_on_the_rest_of_that_pose():
    # the same pose on both sides of the cut: the model of 24.5-62 s (its static stretches: the
    # at-rest test finds a 3-s bump at 42.5-45.5 s) predicts 62-99.8 s
    model = ImuErrorModel.from_characterization(
        characterize(load(ROTATION, start_s=24.5, end_s=62.0), sensors="gyro", static="auto"))
    res = validate_drift(load(ROTATION, start_s=62.0), model, calibration_s=2.0)
    assert res.verdict == "pass", [(h.horizon_s, h.test.ratio, h.test.p_value) for h in res.horizons]
