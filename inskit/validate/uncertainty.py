"""How well the characterized log knew the drift it predicts: the prediction's own uncertainty.

A model characterized on one log is an estimate: its coefficients carry the errors of the Allan
curve they were fitted to. A held-out check that takes the predicted drift variance V(h) as exact
rejects a model of the right form more often than its significance whenever the held-out log has
more windows than the characterized log had information (measured in ``docs/validation.md``). This
module gives the relative variance delta^2(h) of V(h) that the characterized curve allows.

Method (the delta method on a linear model, conditional on the model's form). The model is a sum of
components k (white N^2, each Gauss-Markov sigma_i^2 at its fixed T_i, the random walk K^2,
quantization Q^2), and both its AVAR and its drift variance after a calibration are linear in
those squared coefficients c_k:

    AVAR(tau) = sum_k c_k a_k(tau),      V(h) = sum_k c_k g_k(h).

The characterized curve's AVAR estimates v at the taus the model was fitted on (``tau_min_s`` to
``tau_max_s``, above the front end) have the covariance C of the fit (:mod:`inskit.allan.fit`):
variances 2 AVAR^2 / edf from the model's AVAR and the Greenhall edf stored with the curve, and
the correlation of overlapping estimates (:func:`inskit.allan.covariance.estimate_correlation`,
Percival 1995) under the model's spectrum. The generalized least-squares covariance of c is
(A^T C^-1 A)^-1, and

    delta^2(h) = g(h)^T Cov(c) g(h) / V(h)^2.

It is the spread the curve's own statistics leave in the prediction, not scaled by how far the
model strays from that curve: a model off its own curve (a report edited, a term misjudged) is not
excused by a wider acceptance, its held-out check fails. The form (which terms, the T_i) is taken
as given: its own choice is not propagated.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..allan.covariance import estimate_correlation, rate_spectrum
from ..characterization.reportfile import read_report
from ..errors import InskitError
from ..sim.covariance import axis_variance

__all__ = ["prediction_relative_variance", "report_relative_variance"]

#: at most this many curve points enter (the covariance is n x n), thinned on a log grid
_MAX_POINTS = 60


def _components(model):
    """(coefficient, single-component model) per term the model has."""
    zero = dataclasses.replace(model, white_si_per_sqrt_hz=0.0, gauss_markov=(),
                               random_walk_si_per_s_per_sqrt_hz=0.0, quantization_si_s=0.0)
    out = []
    if model.white_si_per_sqrt_hz > 0:
        out.append((model.white_si_per_sqrt_hz**2,
                    dataclasses.replace(zero, white_si_per_sqrt_hz=model.white_si_per_sqrt_hz)))
    for gm in model.gauss_markov:
        out.append((gm.sigma_si**2, dataclasses.replace(zero, gauss_markov=(gm,))))
    if model.random_walk_si_per_s_per_sqrt_hz > 0:
        k = model.random_walk_si_per_s_per_sqrt_hz
        out.append((k * k, dataclasses.replace(zero, random_walk_si_per_s_per_sqrt_hz=k)))
    if model.quantization_si_s > 0:
        out.append((model.quantization_si_s**2, dataclasses.replace(zero, quantization_si_s=model.quantization_si_s)))
    return out


def _spectrum(model, t0: float):
    """The model's two-sided rate spectrum per cycle/sample (white, random walk, quantization as
    :func:`~inskit.allan.covariance.rate_spectrum`; a Gauss-Markov 2 sigma^2 T / (1 + (2 pi f T)^2)
    per Hz at f = nu / t0, divided by t0)."""
    coef = {"white": model.white_si_per_sqrt_hz**2, "random_walk": model.random_walk_si_per_s_per_sqrt_hz**2,
            "quantization": model.quantization_si_s**2}

    def s(nu):
        out = rate_spectrum(nu, coef, t0)
        for gm in model.gauss_markov:
            f = np.asarray(nu) / t0
            out = out + 2.0 * gm.sigma_si**2 * gm.correlation_time_s / (1.0 + (2 * math.pi * f * gm.correlation_time_s) ** 2) / t0
        return out
    return s


def prediction_relative_variance(model, curve: dict, sample_rate_hz: float, samples: int,
                                 horizons_s, calibration_s: float) -> np.ndarray:
    """delta^2(h): the relative variance of the predicted drift variance at each horizon (module
    docstring); zeros when the curve holds fewer usable points than the model has terms.

    Parameters
    ----------
    model : ErrorModel
        One gyro axis (rad/s).
    curve : dict
        The report's ``allan`` block of that channel (``tau_s``, ``adev``, ``edf``).
    sample_rate_hz : float
        Rate of the characterized log [Hz].
    samples : int
        Samples of the characterized log (the number of differences at each tau follows from it).
    horizons_s : array of float
        Horizons, increasing [s].
    calibration_s : float
        Start-up calibration [s].
    """
    h = np.asarray(horizons_s, dtype=float)
    comps = _components(model)
    tau = np.asarray([np.nan if v is None else v for v in curve.get("tau_s", [])], dtype=float)
    adev = np.asarray([np.nan if v is None else v for v in curve.get("adev", [])], dtype=float)
    edf = np.asarray([np.nan if v is None else v for v in curve.get("edf", [])], dtype=float)
    if not (len(tau) == len(adev) == len(edf)) or not comps:
        return np.zeros(len(h))
    lo = model.tau_min_s if math.isfinite(model.tau_min_s) else -math.inf
    hi = model.tau_max_s if math.isfinite(model.tau_max_s) else math.inf
    ok = np.isfinite(tau) & np.isfinite(adev) & (adev > 0) & np.isfinite(edf) & (edf > 0)
    ok &= (tau >= lo * (1 - 1e-9)) & (tau <= hi * (1 + 1e-9))
    idx = np.flatnonzero(ok)
    if idx.size > _MAX_POINTS:
        idx = idx[np.unique(np.round(np.linspace(0, idx.size - 1, _MAX_POINTS)).astype(int))]
    if idx.size <= len(comps):
        return np.zeros(len(h))
    tau, edf = tau[idx], edf[idx]  # the variances come from the model, as in the fit
    coef = np.array([c for c, _ in comps])
    a = np.column_stack([m.avar(tau) / c for c, m in comps])  # (points, terms)
    g = np.column_stack([axis_variance(m, h, calibration_s=calibration_s) / c for c, m in comps])
    mv = a @ coef
    t0 = 1.0 / float(sample_rate_hz)
    m_fac = np.maximum(np.round(tau / t0), 1.0)
    n_terms = np.maximum(float(samples) - 2.0 * m_fac + 1.0, 1.0)
    corr = estimate_correlation(m_fac, n_terms, _spectrum(model, t0))
    sd = mv * np.sqrt(2.0 / edf)
    cov = corr * np.outer(sd, sd)
    try:
        chol = np.linalg.cholesky(cov)
    except np.linalg.LinAlgError:  # a near-singular correlation: a small ridge keeps it positive
        chol = np.linalg.cholesky(cov + np.diag(1e-9 * np.diag(cov)))
    aw = np.linalg.solve(chol, a)
    cov_c = np.linalg.pinv(aw.T @ aw)
    var_v = np.einsum("jk,kl,jl->j", g, cov_c, g)
    pred = g @ coef
    return np.clip(var_v, 0.0, None) / pred**2


def report_relative_variance(model, names, hor_s, cal_s: float) -> tuple[np.ndarray, str]:
    """delta^2, shape (horizons, axes), of each named gyro channel of an ``ImuErrorModel`` from
    the report it was read from (``model.report_path``), and where it came from in words; zeros
    (the model taken as exact) for a model in memory or a report whose curves cannot be used."""
    zeros = np.zeros((len(hor_s), len(names)))
    path = getattr(model, "report_path", None)
    if not path:
        return zeros, "none: a model without its report is taken as exact"
    try:
        rep = read_report(path)
        src = rep["source"]
        out = np.column_stack([
            prediction_relative_variance(model[n], rep["channels"][n]["allan"], float(src["sample_rate_hz"]),
                                         int(src["samples"]), hor_s, cal_s)
            for n in names])
    except (InskitError, KeyError, TypeError, ValueError, np.linalg.LinAlgError) as exc:
        return zeros, f"none: the report's Allan curves could not be used ({exc}); the model is taken as exact"
    return out, ("from the Allan curves of the report the model was read from (generalized least "
                 "squares on the model's terms, Satterthwaite degrees of freedom)")
