"""Drift validation on synthetic static logs with a known truth (inskit.validate.replay).

Expected values come from outside the code under test: chi-squared quantiles from scipy.stats, the
closed-form rotation of a constant rate, and the model the log was drawn from (seeded).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import stats

from inskit.errors import ConfigError, InputError, TooShortError
from inskit.io.log import ImuLog, SourceInfo
from inskit.validate import validate_drift, variance_ratio_test, write_validation
from inskit.validate.windows import window_errors, window_starts

from validate_helpers import GM_SIGMA_RAD_S, GM_T_S, N_RAD_S, gyro_channel, imu_model, scaled, static_log


# ---------------------------------------------------------------------------- the statistic
@pytest.mark.parametrize("dof,sum_z2", [(3, 1.2), (12, 30.0), (174, 150.0), (60, 60.0)])
def test_ratio_interval_and_p_value_match_scipy_chi2(dof, sum_z2):
    t = variance_ratio_test(sum_z2, dof, confidence=0.95)
    assert t.ratio == pytest.approx(sum_z2 / dof, rel=1e-12)
    assert t.low == pytest.approx(sum_z2 / stats.chi2.ppf(0.975, dof), rel=1e-9)
    assert t.high == pytest.approx(sum_z2 / stats.chi2.ppf(0.025, dof), rel=1e-9)
    p = 2 * min(stats.chi2.cdf(sum_z2, dof), stats.chi2.sf(sum_z2, dof))
    assert t.p_value == pytest.approx(min(1.0, p), rel=1e-9)


def test_ratio_interval_covers_the_truth_at_its_level():
    # 2000 seeded draws of nu * R ~ chi^2_12: the 95 % interval must cover rho = 1 in 95 % of them;
    # the binomial std of the fraction is sqrt(.95 .05 / 2000) = 0.49 %, so +-1.5 % is 3 sigma
    rng = np.random.default_rng(7)
    cover = [(lambda t: t.low <= 1.0 <= t.high)(variance_ratio_test(float(np.sum(rng.standard_normal(12) ** 2)), 12))
             for _ in range(2000)]
    assert abs(np.mean(cover) - 0.95) < 0.015


# ---------------------------------------------------------------------------- the windows
def test_windows_tile_segments_without_sharing_samples():
    starts = window_starts(((0, 1000), (1005, 1500)), 300)
    assert list(starts) == [0, 300, 600, 1005]


def test_constant_rate_windows_integrate_to_zero_and_a_step_to_its_angle():
    # a constant rate (bias) is what the calibration removes: zero error, to rounding
    fs, n = 100.0, 20_000
    g = np.tile([0.3, -0.2, 0.1], (n, 1))
    theta = window_errors(g, ((0, n),), fs, 500, 1500)
    assert theta.shape == (10, 3)
    assert np.max(np.abs(theta)) < 1e-12
    # a rate that changes by w after the calibration about a fixed axis: rotation vector w * h
    # exactly (constant rate about a fixed axis integrates exactly, docs/drift.md)
    w = np.array([0.02, -0.01, 0.03])
    g2 = np.zeros((2000, 3))
    g2[500:] = w
    theta = window_errors(g2, ((0, 2000),), fs, 500, 1500)
    np.testing.assert_allclose(theta[0], w * 15.0, rtol=1e-12, atol=1e-15)


# ---------------------------------------------------------------------------- verdicts
@pytest.fixture(scope="module")
def long_log():
    """30 min at 100 Hz of white + Gauss-Markov rate noise on three axes (seeded)."""
    return static_log(gyro_channel(), 1800.0, seed=11)


@pytest.fixture(scope="module")
def true_result(long_log):
    return validate_drift(long_log, imu_model(gyro_channel()), calibration_s=30.0, confidence=0.95)


def test_true_model_passes_and_wrong_ones_fail(long_log, true_result):
    true = imu_model(gyro_channel())
    res = true_result
    assert res.verdict == "pass", [(h.horizon_s, h.test.ratio, h.test.p_value) for h in res.horizons]
    # every horizon's 95 % interval of the variance ratio should hold 1 (6 horizons, so one miss
    # in 6 is within chance; two would be p ~ 0.03)
    assert sum(not (h.test.low <= 1 <= h.test.high) for h in res.horizons) <= 1
    # N or the Gauss-Markov sigma 2x off changes the predicted variance 4x where that term
    # dominates (white at 1-10 s, the GM beyond 10 s with these numbers); with 12-170 degrees of
    # freedom per horizon the ratio 1/4 or 4 lies far outside the acceptance region
    for white, bias in ((2.0, 1.0), (0.5, 1.0), (1.0, 2.0)):
        wrong = validate_drift(long_log, scaled(true, white, bias), calibration_s=30.0)
        assert wrong.verdict == "fail", (white, bias, wrong.p_value)
        assert wrong.p_value < 1e-4


def test_false_rejection_rate_is_at_most_the_significance():
    # 12 independent seeded 10-min logs judged against their true model at significance 0.05: the
    # Bonferroni verdict fails a true model with probability <= 0.05, so P(>= 3 fails of 12) <= 2 %
    from inskit.sim.noise import NoiseGenerator

    chan = gyro_channel()
    model = imu_model(chan)
    fs, n, runs = 100.0, 60_000, 12
    rates = NoiseGenerator([chan] * 3, fs, runs=runs, rng=2024).rates(n)  # (3, runs, n)
    fails, ratios = 0, []
    for r in range(runs):
        log = ImuLog(t_s=np.arange(n) / fs, sample_rate_hz=fs, gyro_rad_s=rates[:, r, :].T + 0.01)
        res = validate_drift(log, model, calibration_s=20.0, significance=0.05, horizon_count=3)
        fails += res.verdict == "fail"
        ratios.append(res.horizons[0].test.ratio)
    assert fails <= 2
    # the shortest horizon pools 12 logs x 3 axes x 28 windows: their mean ratio is 1 within
    # 3 sqrt(2 / 1008) = 0.13 if the prediction (with the calibration error) is right
    assert abs(np.mean(ratios) - 1.0) < 0.13


def test_result_is_frozen_and_report_carries_units(true_result, tmp_path):
    res = true_result
    with pytest.raises(Exception):
        res.verdict = "fail"
    path = write_validation(res, tmp_path / "v.json")
    doc = json.loads(path.read_text())
    assert doc["schema"] == "inskit.validation/1"
    assert doc["verdict"] == res.verdict
    assert doc["calibration_s"] == pytest.approx(30.0)
    h0 = doc["horizons"][0]
    assert h0["predicted_sigma"]["gyro_x"]["unit"] == "rad"
    assert h0["variance_ratio"]["value"] == pytest.approx(res.horizons[0].test.ratio)

    # every number is a count, sits beside a "unit", or has a unit-suffixed key
    def walk(node, key="", parent=None):
        if isinstance(node, dict):
            for k, v in node.items():
                walk(v, k, node)
        elif isinstance(node, list):
            for v in node:
                walk(v, key, parent)
        elif isinstance(node, (int, float)) and not isinstance(node, bool):
            ok = (key.endswith(("_s", "_hz")) or key in ("windows", "degrees_of_freedom", "confidence")
                  or (isinstance(parent, dict) and "unit" in parent))
            assert ok, (key, node)

    walk(doc)


def test_plot_is_written(true_result, tmp_path):
    from inskit.validate.plot import plot_validation

    out = plot_validation(true_result, tmp_path / "v.png")
    assert out.stat().st_size > 10_000


# ---------------------------------------------------------------------------- bad input
def test_bad_input_is_one_clear_error():
    model = imu_model(gyro_channel())
    log = static_log(gyro_channel(), 120.0, seed=3)
    no_gyro = ImuLog(t_s=log.t_s, sample_rate_hz=100.0, accel_m_s2=log.accel_m_s2,
                     source=SourceInfo(path="acc.csv"))
    with pytest.raises(InputError, match="acc.csv: the log has no gyro"):
        validate_drift(no_gyro, model)
    with pytest.raises(TooShortError, match=r"calibration window \(200 s\) is not shorter than the log"):
        validate_drift(log, model, calibration_s=200.0)
    with pytest.raises(TooShortError, match="too short to validate"):
        validate_drift(log, model, calibration_s=60.0)
    with pytest.raises(ConfigError):
        validate_drift(log, model, calibration_s=-1.0)
    moving = ImuLog(t_s=log.t_s, sample_rate_hz=100.0, gyro_rad_s=log.gyro_rad_s.copy(),
                    source=SourceInfo(path="moved.csv"))
    moving.gyro_rad_s[6000:6200, 0] += math.radians(45.0)  # a 90 deg turn in 2 s about x
    with pytest.raises(InputError, match=r"moved.csv: not a static log: moving 59\.0-6[23]\.0 s .*: up to 4\d deg/s, 9\d(\.\d+)? deg turned"):
        validate_drift(moving, model, calibration_s=10.0)
    from inskit.model.imu import ImuErrorModel

    from dataclasses import replace

    accel = replace(gyro_channel(), kind="accel", rate_unit="m/s^2")
    accel_only = ImuErrorModel(channels={"accel_x": accel}, statistics={}, sample_rate_hz=100.0)
    with pytest.raises(InputError, match="no gyro channel"):
        validate_drift(log, accel_only, calibration_s=10.0)


# ---------------------------------------------------------------------------- the prediction
def _closed_form_var(n, gms, k, h, c):
    """Var of theta = int_C^{C+h} e - (h/C) int_0^C e, derived here term by term (docs/validation.md):
    white N^2 (h + h^2/C); a stationary GM from V(t) = 2 s^2 T^2 (t/T - 1 + e^-t/T) (docs/theory.md §7) and
    Cov(I[0,C], I[C,C+h]) = (V(C+h) - V(C) - V(h))/2; a random walk from Cov(int_0^s W, int_0^t W) =
    s^2 t/2 - s^3/6 (s <= t)."""
    r = h / c
    var = n**2 * (h + h**2 / c)
    for s, t in gms:
        v = lambda x: 2 * s**2 * t**2 * (x / t - 1 + np.exp(-x / t))  # noqa: E731
        var += v(h) + r**2 * v(c) - r * (v(c + h) - v(c) - v(h))
    va, vb, cab = c**3 / 3, (c + h) ** 3 / 3, c**2 * (c + h) / 2 - c**3 / 6
    var += k**2 * (vb + (1 + r) ** 2 * va - 2 * (1 + r) * cab)
    return var


@pytest.mark.parametrize("terms", [dict(n=N_RAD_S), dict(gms=((GM_SIGMA_RAD_S, GM_T_S),)),
                                   dict(k=2e-6), dict(n=N_RAD_S, gms=((GM_SIGMA_RAD_S, 5.0), (5e-5, 200.0)), k=1e-6)])
def test_predicted_drift_after_calibration_matches_closed_forms(terms):
    from inskit.model.errormodel import ErrorModel, GaussMarkov
    from inskit.validate._sim import predicted_sigma_rad

    n, gms, k = terms.get("n", 0.0), terms.get("gms", ()), terms.get("k", 0.0)
    ch = ErrorModel(kind="gyro", rate_unit="rad/s", white_si_per_sqrt_hz=n,
                    gauss_markov=tuple(GaussMarkov(sigma_si=s, correlation_time_s=t) for s, t in gms),
                    random_walk_si_per_s_per_sqrt_hz=k, quantization_si_s=0.0)
    h = np.array([0.5, 3.0, 20.0, 90.0, 400.0])
    for c in (10.0, 60.0):
        got = predicted_sigma_rad(ch, h, c, 100.0) ** 2
        np.testing.assert_allclose(got, _closed_form_var(n, gms, k, h, c), rtol=1e-6)


def test_a_model_without_noise_terms_is_refused():
    from inskit.model.errormodel import ErrorModel

    empty = ErrorModel(kind="gyro", rate_unit="rad/s", white_si_per_sqrt_hz=0.0, gauss_markov=(),
                       random_walk_si_per_s_per_sqrt_hz=0.0, quantization_si_s=0.0)
    log = static_log(gyro_channel(), 300.0, seed=8)
    with pytest.raises(InputError, match="no noise term for gyro_x, gyro_y, gyro_z .*nothing to validate"):
        validate_drift(log, imu_model(empty), calibration_s=10.0, check_static=False)


def test_drift_of_radians_is_judged_at_its_size_not_folded_at_pi():
    # a rate random walk K drifts by sigma^2 ~ K^2 h^3 / 3: with K = 2e-3 rad/s^2/sqrt(Hz) that is
    # radians within minutes. The prediction (covariance propagation) is of the integrated rate
    # error; a rotation vector's norm folds back at pi and would read a fraction of it. Under the
    # true model nu R ~ chi^2_nu at every horizon: each R must lie inside its two-sided 99.9 %
    # chi-squared interval (scipy.stats; a true model misses one of the three with probability
    # 0.3 %, and the fixed seed makes the check deterministic).
    from inskit.model.errormodel import ErrorModel

    ch = ErrorModel(kind="gyro", rate_unit="rad/s", white_si_per_sqrt_hz=1e-3, gauss_markov=(),
                    random_walk_si_per_s_per_sqrt_hz=2e-3, quantization_si_s=0.0)
    log = static_log(ch, 7200.0, seed=5, rate_hz=10.0)
    res = validate_drift(log, imu_model(ch, rate_hz=10.0), calibration_s=10.0,
                         horizons_s=[30.0, 100.0, 300.0], check_static=False)
    assert max(res.horizons[-1].predicted_sigma_rad) > math.pi  # the case the fold would spoil
    for h in res.horizons:
        nu = h.test.dof
        assert stats.chi2.ppf(0.0005, nu) / nu <= h.test.ratio <= stats.chi2.ppf(0.9995, nu) / nu, h


def test_the_logs_own_adev_names_a_white_density_that_is_not_the_models():
    # white noise only: ADEV = N / sqrt(tau) (IEEE 952), so a model with N/2 has half the log's
    # ADEV at every tau. Each measured point's 99 % interval covers the true ADEV (twice the
    # model's) with probability 0.99; over the compared taus and axes at least 85 % must (4
    # binomial sigma below 99 % even for independent points), and every axis must be named; a
    # true model must be named on none
    ch = gyro_channel(gm=())
    log = static_log(ch, 1200.0, seed=21)
    true = validate_drift(log, imu_model(ch), calibration_s=10.0)
    assert true.noise is not None and not true.noise.findings()
    half = validate_drift(log, scaled(imu_model(ch), white=0.5), calibration_s=10.0)
    assert half.verdict == "fail"
    nz = half.noise
    covered = (nz.low_rad_s <= 2.0 * nz.model_adev_rad_s) & (2.0 * nz.model_adev_rad_s <= nz.high_rad_s)
    assert covered.mean() >= 0.85, nz.ratio
    assert len(half.noise.findings()) == 3
    assert any(w.startswith("the log's noise is not the model's: gyro_x") for w in half.warnings)
