"""The usable points of an Allan curve and the weighted-line helpers shared by the graphical
read-off (:mod:`inskit.allan.graphical`) and the fit (:mod:`inskit.allan.fit`)."""

from __future__ import annotations

import math

import numpy as np
from scipy.special import ndtri  # the normal quantile (scipy.stats.norm.ppf), light to import

from ..errors import InputError

__all__ = ["correlation_inflation", "curve_points", "nonnegative_lstsq", "wls_line"]


def curve_points(curve):
    """The usable points: tau, ln adev, effective and raw 1-sigma of ln adev, grid weight.

    The grid weight f = min(1, spacing in ln tau / the spacing of 10 points per decade) keeps a
    dense grid (``grid="all"``) from counting its many strongly correlated long-tau points as
    independent: the effective sigma is s / sqrt(f). On the default log grid f = 1.
    """
    tau = np.asarray(curve.tau_s, dtype=float)
    adev = np.asarray(curve.adev, dtype=float)
    if adev.ndim != 1:
        raise InputError("noise identification takes a single-channel curve; use curve.channel(i)")
    low = np.asarray(curve.adev_low, dtype=float)
    high = np.asarray(curve.adev_high, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        # half-width of the log interval, scaled to 1 sigma for any confidence level
        z = ndtri(0.5 + 0.5 * float(curve.confidence))
        s_log = (np.log(high) - np.log(low)) / (2.0 * z)
        fallback = 1.0 / np.sqrt(2.0 * np.asarray(curve.edf, dtype=float))
    s_log = np.where(np.isfinite(s_log) & (s_log > 0), s_log, fallback)
    ok = np.isfinite(tau) & (tau > 0) & np.isfinite(adev) & (adev > 0) & np.isfinite(s_log) & (s_log > 0)
    idx = np.flatnonzero(ok)
    idx = idx[np.argsort(tau[idx], kind="stable")]  # a user's tau list may come unsorted
    tau, s_log = tau[idx], s_log[idx]
    f = np.ones(len(tau))
    if len(tau) >= 2:
        f = np.minimum(1.0, np.gradient(np.log(tau)) / (math.log(10.0) / 10.0))
    return tau, np.log(adev[idx]), s_log / np.sqrt(f), s_log, f


def correlation_inflation(tau, f) -> float:
    """sqrt(effective points per half decade of tau), at least 1.

    Overlapping ADEV points closer than a few times in tau share most of their data, so they are
    far from independent. Counting the points within half a decade as one independent measurement
    is the inflation applied to the sigmas of the read-offs and of the fit. Seeded Monte Carlo
    (benchmarks/bench_noise_paper.py, 10 points per decade): the true scatter of N for white noise
    is 1.8 x the independent-point sigma, of K for white + rate random walk about 3.5 x; this
    factor is sqrt(5) = 2.24. After it, the pulls (value - truth)/sigma of the fit (30 seeds, 2 h of
    white + RRW at 100 Hz) have std 0.86 for N and 1.6 for K: K's sigma is still optimistic, as one
    record's random walk moves the whole long-tau curve together.
    """
    tau = np.asarray(tau, dtype=float)
    if len(tau) < 2:
        return 1.0
    half_decades = 2.0 * math.log10(tau[-1] / tau[0])
    return max(1.0, math.sqrt(float(np.sum(f)) / max(half_decades, 1.0)))


def wls_line(x, y, s):
    """Weighted straight line y = a + b x; returns (b, sigma_b)."""
    w = 1.0 / s**2
    sw, sx, sy = w.sum(), (w * x).sum(), (w * y).sum()
    sxx, sxy = (w * x * x).sum(), (w * x * y).sum()
    det = sw * sxx - sx * sx
    if det <= 0:
        return float("nan"), float("nan")
    return float((sw * sxy - sx * sy) / det), float(math.sqrt(sw / det))


def nonnegative_lstsq(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """argmin ||a x - b|| subject to x >= 0.

    scipy's Lawson-Hanson ``nnls`` stops with a RuntimeError after 3 n iterations, which a
    nearly rank-deficient design reaches: a noise-free ramp, fitted exactly by one term while the
    others sit at rounding level (condition ~1e10), needs more. It gets 50 n; should that too run
    out, the bounded-variable least squares of ``lsq_linear`` (which always returns) is used; so
    is it for a design with fewer rows than columns. No column: an empty solution.
    """
    # imported here: scipy.optimize costs ~0.5 s, which `simulate` and `export` never need
    from scipy.optimize import lsq_linear, nnls

    if a.shape[1] == 0:  # no column (scipy's compiled nnls aborts the process on it)
        return np.zeros(0)
    if a.shape[0] < a.shape[1]:  # a wide design
        return lsq_linear(a, b, bounds=(0.0, np.inf), method="bvls").x
    try:
        return nnls(a, b, maxiter=50 * a.shape[1])[0]
    except RuntimeError:
        return lsq_linear(a, b, bounds=(0.0, np.inf), method="bvls").x
