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

When the prediction is itself an estimate (a model characterized on another log), sigma_a(h)^2
carries a relative error of variance delta_a^2 (:mod:`.uncertainty`), the same for all windows of
an axis. Then, to first order, E[R] = 1 and Var R = sum_a (m^2 delta_a^2 + 2 m) / nu^2 with m
windows per axis, and nu_eff R is taken as chi^2 with nu_eff = 2 / Var R degrees of freedom
(Satterthwaite, "An approximate distribution of estimates of variance components", Biometrics
Bulletin 2(6), 1946: a positive combination of chi-squared variables matched by its first two
moments). With an exact prediction nu_eff = nu and the test is the one above.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.special import gammainc, gammaincc, gammaincinv

__all__ = ["RatioTest", "chi2_quantile", "effective_dof", "variance_ratio_test"]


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
    effective_dof : float
        nu_eff of the interval and the p-value: nu when the prediction is exact, fewer when it
        carries its own uncertainty (module docstring).
    low, high : float
        Two-sided confidence interval of the true ratio at ``confidence`` [1].
    confidence : float
        Level of [low, high].
    p_value : float
        Two-sided p-value of rho = 1: 2 min(P(chi^2_nu <= nu R), P(chi^2_nu >= nu R)).
    """

    ratio: float
    dof: int
    effective_dof: float
    low: float
    high: float
    confidence: float
    p_value: float


def effective_dof(windows: int, rel_var) -> float:
    """nu_eff = 2 / Var R for ``windows`` per axis and the predictions' relative variances
    delta_a^2 per axis (module docstring); axes x windows when every delta is 0."""
    d = [float(x) for x in rel_var]
    m = float(windows)
    nu = m * len(d)
    var_r = sum(m * m * x + 2.0 * m for x in d) / nu**2
    return 2.0 / var_r


def variance_ratio_test(sum_z2: float, dof: int, confidence: float = 0.95,
                        effective_dof: float | None = None) -> RatioTest:
    """Test sum_z2 ~ chi^2_dof (module docstring) and give the interval of the variance ratio.

    Parameters
    ----------
    sum_z2 : float
        Sum of the squared normalized errors (theta / sigma_predicted)^2 [1].
    dof : int
        Number of terms in the sum (independent under the model); at least 1.
    confidence : float
        Two-sided level of the interval, in (0, 1).
    effective_dof : float, optional
        nu_eff when the prediction carries its own uncertainty (:func:`effective_dof`); default
        ``dof``.
    """
    if dof < 1:
        raise ValueError("variance_ratio_test needs at least one term")
    nu = float(dof if effective_dof is None else min(float(effective_dof), dof))
    a = 1.0 - confidence
    ratio = sum_z2 / dof
    s = nu * ratio  # ~ chi^2_nu; the sum itself when nu = dof
    lo_q, hi_q = chi2_quantile(a / 2, nu), chi2_quantile(1 - a / 2, nu)
    x = 0.5 * s
    p = 2.0 * min(float(gammainc(0.5 * nu, x)), float(gammaincc(0.5 * nu, x)))
    return RatioTest(ratio=float(ratio), dof=int(dof), effective_dof=nu, low=float(s / hi_q),
                     high=float(s / lo_q) if lo_q > 0 else math.inf,
                     confidence=float(confidence), p_value=min(1.0, p))
