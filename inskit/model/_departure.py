"""Where a model's ADEV departs from a measured curve by more than the curve's own uncertainty,
counting the correlation of neighbouring overlapping-ADEV points (:func:`departures`).

A run of adjacent points, each outside the ratio bound and outside its own 2-sigma interval, is a
departure only when the run as a whole is unlikely under the model: its Mahalanobis distance
d^2 = r^T C^-1 r (r = ln(model/measured) over the run, C = S R S with S the points' standard
deviation of ln ADEV from their intervals and R the correlation of the overlapping estimates,
:func:`inskit.allan.covariance.estimate_correlation`, on the model's own spectrum) exceeds the
1 % point of chi-squared with one degree of freedom per point of the run. Points of one
realization of an overlapping curve wander off their expectation together over whole stretches of
tau (about 0.9 correlation between neighbours of a 10-per-decade grid), so a run of four points
each 2.5 sigma off is about as likely as one point 3 sigma off. Judged point by point, the true
model of 160 seeded 20-50 s records failed on 12; judged by runs, on 2 (tests/model/test_follow.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..allan.covariance import estimate_correlation, rate_spectrum
from ..docfile import quantity

__all__ = ["DEPARTURE_ALPHA", "Departure", "departures", "model_spectrum"]

#: a run of points departs when the model leaves it at this significance or less
DEPARTURE_ALPHA = 0.01


@dataclass(frozen=True)
class Departure:
    """A stretch of tau where the model leaves the measured curve.

    Attributes
    ----------
    tau_from_s, tau_to_s : float
        The first and last tau [s] of the run.
    ratio : float
        model/measured ADEV at the run's worst point (above 1: the model lies above the curve).
    distance : float
        sqrt(d^2), the run's Mahalanobis distance in ln ADEV.
    significant : bool
        Whether d^2 exceeds the :data:`DEPARTURE_ALPHA` point of chi-squared (points of the run
        degrees of freedom).
    """

    tau_from_s: float
    tau_to_s: float
    ratio: float
    distance: float
    significant: bool

    def to_dict(self) -> dict:
        return {"tau_from_s": float(self.tau_from_s), "tau_to_s": float(self.tau_to_s),
                "model_over_measured": quantity(self.ratio, "1"),
                "mahalanobis_distance": quantity(self.distance, "sigma"),
                "significant": bool(self.significant), "significance": quantity(DEPARTURE_ALPHA, "1")}


def model_spectrum(model, sample_period_s: float):
    """nu [cycles/sample] -> the two-sided spectrum of the model's rate samples: its white,
    random-walk and quantization terms (:func:`inskit.allan.covariance.rate_spectrum`) and each
    Gauss-Markov term as the AR(1) sequence of its variance and pole exp(-tau0/T)."""
    coefs = {"white": model.white_si_per_sqrt_hz**2, "random_walk": model.random_walk_si_per_s_per_sqrt_hz**2,
             "quantization": model.quantization_si_s**2}
    gms = [(gm.sigma_si**2, math.exp(-sample_period_s / gm.correlation_time_s)) for gm in model.gauss_markov]

    def spectrum(nu):
        s = rate_spectrum(nu, coefs, sample_period_s)
        for var, p in gms:
            s = s + var * (1 - p * p) / (1 - 2 * p * np.cos(2 * math.pi * nu) + p * p)
        if not np.any(s > 0):
            s = np.ones_like(nu)
        return s

    return spectrum


def departures(tau: np.ndarray, off: np.ndarray, log_ratio: np.ndarray, s_log: np.ndarray, m: np.ndarray,
               n_terms: np.ndarray, spectrum) -> tuple[Departure, ...]:
    """The runs of adjacent ``off`` points and whether each departs (module docstring).

    Parameters
    ----------
    tau : array
        The curve's usable taus [s].
    off : array of bool
        The points outside both the ratio bound and their own 2-sigma interval.
    log_ratio, s_log : array
        ln(model/measured ADEV) and the standard deviation of ln ADEV at each point.
    m, n_terms : array
        Averaging factors and numbers of squared differences of the points.
    spectrum : callable
        nu [cycles/sample] -> the model's two-sided rate spectrum (:func:`model_spectrum`).
    """
    from scipy.stats import chi2

    idx = np.flatnonzero(off)
    if idx.size == 0:
        return ()
    runs, start = [], idx[0]
    for a, b in zip(idx[:-1], idx[1:]):
        if b != a + 1:
            runs.append((start, a))
            start = b
    runs.append((start, idx[-1]))
    corr = estimate_correlation(m, n_terms, spectrum)
    out = []
    for a, b in runs:
        sl = slice(a, b + 1)
        r = log_ratio[sl]
        cov = corr[sl, sl] * np.outer(s_log[sl], s_log[sl])
        cov[np.diag_indices_from(cov)] *= 1.0 + 1e-6
        try:
            d2 = float(r @ np.linalg.solve(cov, r))
        except np.linalg.LinAlgError:
            d2 = float(r @ np.linalg.pinv(cov) @ r)
        k = b - a + 1
        worst = a + int(np.argmax(np.abs(r)))
        out.append(Departure(tau_from_s=float(tau[a]), tau_to_s=float(tau[b]), ratio=float(math.exp(log_ratio[worst])),
                             distance=math.sqrt(max(d2, 0.0)), significant=bool(d2 > chi2.isf(DEPARTURE_ALPHA, k))))
    return tuple(out)
