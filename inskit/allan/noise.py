"""Noise terms from an Allan-deviation curve: slope regions, IEEE 952 read-off, weighted fit.

Two methods, both on single-channel :class:`~inskit.allan.deviation.AllanCurve` objects:

* **graphical** (IEEE Std 952-1997 Annex C; the reference paper's eqs. 9-11): find regions of
  constant log-log slope (nominal -1, -1/2, 0, +1/2, +1), put the nominal line through each
  region's points and read it at the standard tau (Q at sqrt(3) s, N at 1 s, K at 3 s, R at
  sqrt(2) s); B is the curve's interior minimum divided by sqrt(2 ln2 / pi) = 0.6642824703.
* **fit**: weighted non-negative least squares of the whole curve in Allan *variance* with the five
  IEEE 952 terms, AVAR = 3Q^2/tau^2 + N^2/tau + (2 ln2/pi) B^2 + K^2 tau/3 + R^2 tau^2/2.

Plain-language advice on record length, :func:`guidance`, lives in :mod:`inskit.allan.advice` and
is re-exported here; so is the fit, :func:`fit_terms`, which lives in :mod:`inskit.allan.fit`.

Units: values are in the channel's SI units (see :data:`TERM_UNITS`); taus in seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtri  # the normal quantile (scipy.stats.norm.ppf), light to import

from ..errors import ConfigError, InputError
from .advice import guidance  # noqa: F401  (record-length advice lives in allan.advice)

__all__ = [
    "AVAR_BASIS", "BI_FACTOR", "FitResult", "NoiseTerms", "RATE_UNITS", "SlopeRegion", "TERM_NAMES",
    "TERM_UNITS", "TermEstimate",
    "find_regions", "fit_terms", "graphical_terms", "guidance",
]

TERM_NAMES = ("quantization", "white", "bias_instability", "random_walk", "ramp")
#: the SI rate unit of each sensor kind (the unit of its ADEV and of bias instability)
RATE_UNITS = {"gyro": "rad/s", "accel": "m/s^2"}
TERM_UNITS = {
    "gyro": {"quantization": "rad", "white": "rad/s/sqrt(Hz)", "bias_instability": "rad/s",
             "random_walk": "rad/s^2/sqrt(Hz)", "ramp": "rad/s^2"},
    "accel": {"quantization": "m/s", "white": "m/s^2/sqrt(Hz)", "bias_instability": "m/s^2",
              "random_walk": "m/s^3/sqrt(Hz)", "ramp": "m/s^3"},
}
#: sqrt(2 ln2 / pi): ADEV of the bias-instability plateau per unit B (IEEE 952 C.3).
BI_FACTOR = math.sqrt(2.0 * math.log(2.0) / math.pi)
#: AVAR per unit squared coefficient of each term, as a function of tau [s] (IEEE 952 Annex C;
#: REFERENCE 2): the one copy of these closed forms, used by the fit, the error model and the plot.
AVAR_BASIS = {
    "quantization": lambda t: 3.0 / t**2,
    "white": lambda t: 1.0 / t,
    "bias_instability": lambda t: np.full_like(t, BI_FACTOR**2),
    "random_walk": lambda t: t / 3.0,
    "ramp": lambda t: t**2 / 2.0,
}

# nominal slope of each term and the tau [s] its line is read at (IEEE 952 Annex C)
_SLOPE = {"quantization": -1.0, "white": -0.5, "bias_instability": 0.0, "random_walk": 0.5, "ramp": 1.0}
_READ_TAU_S = {"quantization": math.sqrt(3.0), "white": 1.0, "random_walk": 3.0, "ramp": math.sqrt(2.0)}
_NOMINALS = (-1.0, -0.5, 0.0, 0.5, 1.0)
#: half-width [decades of tau] of the window of the local slope used to label points
_WINDOW_DECADES = 0.2
#: a slope known worse than this (1 sigma) cannot tell nominal slopes 1/2 apart at 2 sigma
_MAX_SLOPE_SIGMA = 0.125
#: points whose local slope is known worse than this stay unlabelled
_MAX_LOCAL_SIGMA = 0.25
#: fewest points a region must hold
_MIN_REGION_POINTS = 3
_NO_POINTS = "the Allan curve has fewer than two finite positive points (constant or empty channel?)"


@dataclass(frozen=True)
class SlopeRegion:
    """A run of adjacent taus whose log-log slope is near one nominal value.

    ``slope`` and ``slope_sigma`` are the weighted least-squares slope of log ADEV on log tau over
    the region and its 1-sigma (from the intervals; optimistic, as adjacent overlapping points are
    correlated). ``tau_from_s``/``tau_to_s`` are the first and last tau [s] of the region.
    """

    nominal_slope: float
    slope: float
    slope_sigma: float
    tau_from_s: float
    tau_to_s: float
    n_points: int


@dataclass(frozen=True)
class TermEstimate:
    """One noise coefficient. ``value`` None means absent, and ``reason`` says why.

    ``tau_s`` is the tau [s] it was read at (graphical), None for a fitted value; ``sigma`` is its
    1-sigma uncertainty in ``unit``.
    """

    name: str
    value: float | None
    unit: str
    sigma: float | None
    tau_s: float | None
    reason: str | None


@dataclass(frozen=True)
class NoiseTerms:
    """The five IEEE 952 terms of one channel, by one ``method`` ("graphical" or "fit")."""

    method: str
    quantization: TermEstimate
    white: TermEstimate
    bias_instability: TermEstimate
    random_walk: TermEstimate
    ramp: TermEstimate

    def __iter__(self):
        return iter(tuple(getattr(self, n) for n in TERM_NAMES))


@dataclass(frozen=True)
class FitResult:
    """The weighted fit of the whole curve; ``dropped`` lists (term, reason) of the terms left out."""

    terms: NoiseTerms
    chi2: float
    dof: int
    reduced_chi2: float
    tau_from_s: float
    tau_to_s: float
    dropped: tuple[tuple[str, str], ...]


def _units(kind: str) -> dict:
    try:
        return TERM_UNITS[kind]
    except KeyError:
        raise ConfigError(f"unknown sensor kind {kind!r}; choose from 'gyro', 'accel'") from None


def _points(curve):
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


def _correlation_inflation(tau, f) -> float:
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


def _wls_line(x, y, s):
    """Weighted straight line y = a + b x; returns (b, sigma_b)."""
    w = 1.0 / s**2
    sw, sx, sy = w.sum(), (w * x).sum(), (w * y).sum()
    sxx, sxy = (w * x * x).sum(), (w * x * y).sum()
    det = sw * sxx - sx * sx
    if det <= 0:
        return float("nan"), float("nan")
    return float((sw * sxy - sx * sy) / det), float(math.sqrt(sw / det))


def _local_slopes(x, y, s):
    """Weighted slope over a +-0.2-decade window round each point (at least 3 points).

    Window sums by cumulative sums, so a dense grid costs O(n).
    """
    n = len(x)
    half = _WINDOW_DECADES * math.log(10.0)
    lo = np.searchsorted(x, x - half - 1e-12, side="left")
    hi = np.searchsorted(x, x + half + 1e-12, side="right")
    short = (hi - lo) < 3  # widen to the 3 nearest points (window edges, sparse grids)
    for i in np.flatnonzero(short):
        near = np.sort(np.argsort(np.abs(x - x[i]))[:3])
        lo[i], hi[i] = near[0], near[-1] + 1
    w = 1.0 / s**2
    sums = [np.concatenate(([0.0], np.cumsum(a))) for a in (w, w * x, w * y, w * x * x, w * x * y)]
    sw, sx, sy, sxx, sxy = (c[hi] - c[lo] for c in sums)
    with np.errstate(divide="ignore", invalid="ignore"):
        det = sw * sxx - sx * sx
        good = (hi - lo >= 3) & (det > 0)
        slope = np.where(good, (sw * sxy - sx * sy) / det, np.nan)
        err = np.where(good, np.sqrt(sw / det), np.nan)
    return slope[:n], err[:n]


def find_regions(curve) -> tuple[SlopeRegion, ...]:
    """Regions of the curve whose log-log slope is near -1, -1/2, 0, +1/2 or +1.

    Each point is labelled with the nominal slope nearest its local slope (weighted fit over
    +-0.2 decade of tau) when that is within 1/4 of it and known to 1/4 (1 sigma; noisy long-tau
    points stay unlabelled); runs of at least three adjacent points with the same label form a
    region, whose slope is then fitted (weighted least squares of ln ADEV on ln tau, weights from
    the confidence intervals) and the region kept if that slope is within 1/4 of the nominal and
    known to 1/8 (so that slopes 1/2 apart are told apart at 2 sigma). IEEE Std 952-1997 Annex C;
    the reference paper reports e.g. "-0.4974 for tau up to 0.228 s".

    Parameters
    ----------
    curve : AllanCurve
        A single-channel curve (1-D arrays).

    Returns
    -------
    tuple of SlopeRegion
        In order of increasing tau.
    """
    tau, y, s, _, _ = _points(curve)
    if len(tau) < _MIN_REGION_POINTS:
        return ()
    x = np.log(tau)
    local, local_sigma = _local_slopes(x, y, s)
    labels = []
    for v, e in zip(local, local_sigma):
        if not (np.isfinite(v) and e <= _MAX_LOCAL_SIGMA):
            labels.append(None)
            continue
        nom = min(_NOMINALS, key=lambda n: abs(v - n))
        labels.append(nom if abs(v - nom) <= 0.25 else None)
    regions = []
    i = 0
    while i < len(labels):
        j = i
        while j + 1 < len(labels) and labels[j + 1] == labels[i]:
            j += 1
        if labels[i] is not None and j - i + 1 >= _MIN_REGION_POINTS:
            sl = slice(i, j + 1)
            b, sb = _wls_line(x[sl], y[sl], s[sl])
            if abs(b - labels[i]) > 0.25 or not sb <= _MAX_SLOPE_SIGMA:
                i = j + 1
                continue
            regions.append(SlopeRegion(
                nominal_slope=float(labels[i]), slope=b, slope_sigma=sb, tau_from_s=float(tau[i]),
                tau_to_s=float(tau[j]), n_points=j - i + 1))
        i = j + 1
    return tuple(regions)


def _absent(name: str, unit: str, reason: str, tau_s=None) -> TermEstimate:
    return TermEstimate(name=name, value=None, unit=unit, sigma=None, tau_s=tau_s, reason=reason)


def _range_text(tau) -> str:
    return f"{tau[0]:.3g}-{tau[-1]:.3g} s"


def _bias_minimum(tau, y, s, regions=()):
    """Index of the minimum that gives B, or (None, reason).

    The paper reads B at "the flat region round the minimum": where a slope-0 region was found,
    tau1 is the lowest point inside it, so that the scatter of the last few points (about 25 % at
    nine clusters) cannot push the global minimum to the end of the curve and hide a plateau that
    is plainly there. Without a flat region the minimum must be interior and the curve must not
    still be falling at its end.
    """
    flat = [r for r in regions if r.nominal_slope == 0.0]
    if flat:
        reg = max(flat, key=lambda r: r.n_points)
        sel = np.flatnonzero((tau >= reg.tau_from_s * (1 - 1e-9)) & (tau <= reg.tau_to_s * (1 + 1e-9)))
        if len(sel):
            return int(sel[np.argmin(y[sel])]), None
    i = int(np.argmin(y))
    if i == len(y) - 1:
        return None, "no minimum within the analysed range; record longer"
    # the slope over the last half decade: noisy single points near the end must not fake a minimum
    tail = np.flatnonzero(np.log(tau) >= np.log(tau[-1]) - 0.5 * math.log(10.0))
    if len(tail) >= 3:
        end_slope = _wls_line(np.log(tau[tail]), y[tail], s[tail])[0]
        if end_slope < -0.25:
            return None, ("no minimum within the analysed range (the curve is still falling at "
                          f"{tau[-1]:.3g} s); record longer")
    if i == 0:
        return None, (f"the curve rises from the shortest tau ({tau[0]:.3g} s): its minimum lies below "
                      "the analysed range")
    return i, None


def graphical_terms(curve, kind: str, regions=None) -> NoiseTerms:
    """IEEE 952 graphical read-off of the five terms.

    N is the value at tau = 1 s of the slope -1/2 line put (weighted, slope fixed) through the
    points of the -1/2 region (paper eq. 9); K the +1/2 line at 3 s (eq. 11); Q the -1 line at
    sqrt(3) s; R the +1 line at sqrt(2) s; B = ADEV_min / sqrt(2 ln2/pi) at the interior minimum
    tau1 (eq. 10). Where several regions share a slope, the one with most points is used. A term
    with no region (or no interior minimum) is absent, with the reason. Sigma of a line read-off is
    from the intervals of its points, inflated by sqrt(points per half decade) for their correlation
    (``_correlation_inflation``); sigma of B is the 1-sigma interval of the minimum's point.

    Parameters
    ----------
    curve : AllanCurve
        Single-channel curve, ADEV in rad/s (gyro) or m/s^2 (accel).
    kind : {"gyro", "accel"}
    regions : tuple of SlopeRegion, optional
        From :func:`find_regions` (computed if not given).
    """
    units = _units(kind)
    if regions is None:
        regions = find_regions(curve)
    tau, y, s, s_raw, f = _points(curve)
    if len(tau) == 0:  # e.g. a constant (stuck) channel: absent terms, not an error for the log
        return NoiseTerms(method="graphical", **{n: _absent(n, units[n], _NO_POINTS) for n in TERM_NAMES})
    span = _range_text(tau)
    out = {}
    for name, nominal in _SLOPE.items():
        if name == "bias_instability":
            continue
        cands = [r for r in regions if r.nominal_slope == nominal]
        words = {"quantization": "-1", "white": "-1/2", "random_walk": "+1/2", "ramp": "+1"}[name]
        if not cands:
            out[name] = _absent(name, units[name], f"no {words} region in {span}")
            continue
        reg = max(cands, key=lambda r: r.n_points)
        sel = (tau >= reg.tau_from_s * (1 - 1e-9)) & (tau <= reg.tau_to_s * (1 + 1e-9))
        if not sel.any():
            out[name] = _absent(name, units[name], f"the {words} region given lies outside {span}")
            continue
        w = 1.0 / s[sel] ** 2
        # ln ADEV = c + nominal ln tau; c is the weighted mean of (y - nominal ln tau)
        c = float(np.sum(w * (y[sel] - nominal * np.log(tau[sel]))) / w.sum())
        sig_c = float(1.0 / math.sqrt(w.sum())) * _correlation_inflation(tau[sel], f[sel])
        t_read = _READ_TAU_S[name]
        value = math.exp(c + nominal * math.log(t_read))
        out[name] = TermEstimate(name=name, value=value, unit=units[name], sigma=value * sig_c,
                                 tau_s=t_read, reason=None)
    i, reason = _bias_minimum(tau, y, s, regions)
    if i is None:
        out["bias_instability"] = _absent("bias_instability", units["bias_instability"], reason)
    else:
        b = math.exp(y[i]) / BI_FACTOR
        out["bias_instability"] = TermEstimate(
            name="bias_instability", value=b, unit=units["bias_instability"], sigma=b * float(s_raw[i]),
            tau_s=float(tau[i]), reason=None)
    return NoiseTerms(method="graphical", **out)


def __getattr__(name: str):
    # the fit lives in allan.fit (it imports this module's types and helpers); re-exported lazily
    if name in ("fit_terms", "_wnnls", "_BASIS"):
        from . import fit

        return getattr(fit, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
