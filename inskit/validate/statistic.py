"""The drift-validation statistic: measured over predicted attitude-error variance, with chi-squared
intervals from the number of independent windows.

Derivation (documented in ``docs/validation.md``). Under the model, the attitude error about axis a at
horizon h of an independent window i is a zero-mean Gaussian z_ia = theta_ia / sigma_a(h) of unit
variance, sigma_a(h) being the predicted drift including the error of the start-up bias estimate.
The axes are independent (one error model per axis) and so are windows that share no sample, as
far as the noise has no memory longer than a window. Then, with nu = (axes) x (windows),

    R(h) = (1/nu) sum_ia z_ia^2,    nu R ~ chi^2_nu,

so R estimates the ratio rho of the true to the predicted variance, and [nu R / chi^2_nu(1 - a/2),
nu R / chi^2_nu(a/2)] is its two-sided 1 - a confidence interval (e.g. Papoulis, *Probability,
Random Variables and Stochastic Processes*, the confidence interval of a normal variance with known
mean). A model is consistent with the log at a horizon when rho = 1 lies in that interval. The
verdict tests J horizons at once: each at level a/J (Bonferroni), so that a true model fails on
any of them with probability at most a whatever the correlation between horizons.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.special import gammainc, gammaincc, gammaincinv

__all__ = ["RatioTest", "chi2_quantile", "variance_ratio_test"]


def chi2_quantile(p: float, dof: float) -> float:
    """The p-quantile of the chi-squared distribution with ``dof`` degrees of freedom."""
    return 2.0 * float(gammaincinv(0.5 * dof, p))


@dataclass(frozen=True)
class RatioTest:
    """A measured variance against its prediction.

    Attributes
    ----------
    ratio : float
        R = mean of z^2: measured over predicted variance [1].
    dof : int
        nu, the number of independent squared normals summed (axes x windows).
    low, high : float
        Two-sided confidence interval of the true ratio at ``confidence`` [1].
    confidence : float
        Level of [low, high].
    p_value : float
        Two-sided p-value of rho = 1: 2 min(P(chi^2_nu <= nu R), P(chi^2_nu >= nu R)).
    """

    ratio: float
    dof: int
    low: float
    high: float
    confidence: float
    p_value: float


def variance_ratio_test(sum_z2: float, dof: int, confidence: float = 0.95) -> RatioTest:
    """Test sum_z2 ~ chi^2_dof (module docstring) and give the interval of the variance ratio.

    Parameters
    ----------
    sum_z2 : float
        Sum of the squared normalized errors (theta / sigma_predicted)^2 [1].
    dof : int
        Number of terms in the sum (independent under the model); at least 1.
    confidence : float
        Two-sided level of the interval, in (0, 1).
    """
    if dof < 1:
        raise ValueError("variance_ratio_test needs at least one term")
    a = 1.0 - confidence
    ratio = sum_z2 / dof
    lo_q, hi_q = chi2_quantile(a / 2, dof), chi2_quantile(1 - a / 2, dof)
    x = 0.5 * sum_z2
    p = 2.0 * min(float(gammainc(0.5 * dof, x)), float(gammaincc(0.5 * dof, x)))
    return RatioTest(ratio=float(ratio), dof=int(dof), low=float(sum_z2 / hi_q),
                     high=float(sum_z2 / lo_q) if lo_q > 0 else math.inf,
                     confidence=float(confidence), p_value=min(1.0, p))
