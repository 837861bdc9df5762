"""The prediction's own uncertainty (inskit.validate.uncertainty) and the Satterthwaite degrees of
freedom of the held-out test (inskit.validate.statistic.effective_dof).

Outside truths: a seeded Monte Carlo of the statistic's mixture, and the spread of the predicted
drift variance over models fitted to independent seeded logs of one known truth.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

import inskit
from inskit.characterization.reportfile import load_model, read_report, write_report
from inskit.sim.covariance import axis_variance
from inskit.validate.statistic import effective_dof, variance_ratio_test
from inskit.validate.uncertainty import prediction_relative_variance

from validate_helpers import static_log


def test_effective_dof_matches_the_variance_of_the_mixture():
    # R = (1/nu) sum_a rho_a chi^2_m with rho_a = exp(e_a - d_a^2 / 2), e_a ~ N(0, d_a^2) (mean 1,
    # relative variance ~ d_a^2): Var R from 200,000 seeded draws must match 2 / nu_eff within 3 %
    # (the Monte Carlo's own error of a variance is sqrt(2 / 200000) ~ 0.3 %; the rest is the
    # first-order expansion at d = 0.1-0.2)
    rng = np.random.default_rng(3)
    m, d = 40, np.array([0.1, 0.2, 0.15])
    draws = 200_000
    e = rng.normal(0.0, d, (draws, 3))
    rho = np.exp(e - d**2 / 2)
    r = (rho * rng.chisquare(m, (draws, 3))).sum(axis=1) / (3 * m)
    v_rho = np.exp(d**2) - 1.0  # the exact relative variance of the log-normal rho
    assert np.var(r) == pytest.approx(2.0 / effective_dof(m, v_rho), rel=0.03)
    assert effective_dof(m, [0.0, 0.0, 0.0]) == pytest.approx(3 * m, rel=1e-12)


def test_with_an_exact_prediction_the_test_is_the_chi_squared_one():
    t = variance_ratio_test(150.0, 174, 0.95, effective_dof=174.0)
    assert t.p_value == pytest.approx(2 * min(stats.chi2.cdf(150, 174), stats.chi2.sf(150, 174)), rel=1e-9)
    # fewer effective degrees of freedom: the same R, a wider interval, a larger p-value
    w = variance_ratio_test(150.0, 174, 0.95, effective_dof=40.0)
    nu_r = 40.0 * 150.0 / 174
    assert w.p_value == pytest.approx(2 * min(stats.chi2.cdf(nu_r, 40), stats.chi2.sf(nu_r, 40)), rel=1e-9)
    assert w.low < t.low and w.high > t.high and w.p_value > t.p_value


def test_the_stated_uncertainty_of_the_predicted_drift_is_its_spread_over_seeds(tmp_path):
    # one truth (white N 1e-3 rad/s/sqrt(Hz) + random walk K 1e-4 rad/s^2/sqrt(Hz), 1 h at 10 Hz),
    # eight seeded logs x three axes: 24 independent fitted models (white + K, some with a small
    # Gauss-Markov where the curve's minimum reads as a bias instability). Their predicted
    # drift variance at h = 100 s after a 10 s calibration spreads around the truth's by the
    # relative sd the method states from each one's own curve. 24 draws know a sd to about 15 %
    # (sqrt(1 / (2 x 23))); the bound 0.6-1.6 is about 3.5 of those either way.
    from inskit.model.errormodel import ErrorModel

    truth = ErrorModel(kind="gyro", rate_unit="rad/s", white_si_per_sqrt_hz=1e-3, gauss_markov=(),
                       random_walk_si_per_s_per_sqrt_hz=1e-4, quantization_si_s=0.0)
    h, cal = np.array([100.0]), 10.0
    v_true = axis_variance(truth, h, calibration_s=cal)[0]
    ratios, stated = [], []
    for seed in range(8):
        log = static_log(truth, 3600.0, seed=100 + seed, rate_hz=10.0)
        path = write_report(inskit.characterize(log, sensors=("gyro",)), tmp_path / f"r{seed}.json")
        model, rep = load_model(path), read_report(path)
        for a in "xyz":
            ch = model[f"gyro_{a}"]
            assert ch.white_si_per_sqrt_hz > 0 and ch.random_walk_si_per_s_per_sqrt_hz > 0
            ratios.append(axis_variance(ch, h, calibration_s=cal)[0] / v_true)
            stated.append(prediction_relative_variance(ch, rep["channels"][f"gyro_{a}"]["allan"], 10.0,
                                                       log.samples, h, cal)[0])
    spread = float(np.std(ratios, ddof=1))
    claimed = float(np.sqrt(np.mean(stated)))
    assert 0.6 <= spread / claimed <= 1.6, (spread, claimed)
