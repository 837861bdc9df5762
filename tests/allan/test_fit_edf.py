"""The fit's covariance takes each point's edf from the noise its model says governs there, not
from the noise type identified at that tau alone (inskit.allan.fit, _Gls.use_model_edf).

The lag-1 noise identification of a few dozen clusters flips at random (the 10-min sunsided
MPU6050 accelerometer of tests/data reads flicker PM at 3 of 34 taus of a white curve, with 5 x
the edf of white FM there). Here the same white-noise curves (through a two-pole low-pass,
quantized) are given once with the identified types and once with flicker PM forced at every third
long tau: the fit must not care."""

from __future__ import annotations

import numpy as np
import pytest
import synth

from inskit.allan.deviation import allan_deviation
from inskit.allan.fit import fit_terms

FS_HZ = 100.0
N_TRUE = 1e-3


@pytest.mark.parametrize("seed", [0, 1, 3])
def test_a_misread_noise_type_does_not_inflate_chi2(seed):
    rng = np.random.default_rng(seed)
    n = 30_000
    rate = synth.dlpf(synth.white(4 * n, 4 * FS_HZ, N_TRUE, rng), 4 * FS_HZ, 30.0, 4)
    rate = np.round(rate / 2e-4) * 2e-4
    curve = allan_deviation(rate, FS_HZ)
    alpha = np.asarray(curve.alpha).copy()
    alpha[len(alpha) // 2::3] = 1  # flicker PM: 5 x the edf of white FM at those taus
    misread = allan_deviation(rate, FS_HZ, alpha=alpha)
    plain = fit_terms(curve, "gyro", tau_from_s=0.05, front_end_tail=True)
    fit = fit_terms(misread, "gyro", tau_from_s=0.05, front_end_tail=True)
    # a right model's reduced chi2 has mean 1 and, with ~25 correlated points, rarely exceeds 2;
    # weighted by the misread intervals it reached 4-38 on these records
    assert fit.reduced_chi2 < 2.0
    assert fit.reduced_chi2 == pytest.approx(plain.reduced_chi2, rel=0.1)
    assert fit.terms.white.value == pytest.approx(N_TRUE, rel=0.05)
