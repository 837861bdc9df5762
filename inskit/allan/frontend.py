"""The sensor's front end on an Allan curve: where the digital low-pass filter (or an averaging
decimator, or sample-and-hold) governs the short taus, so that the IEEE 952 terms are identified
only above it.

White noise seen through a low-pass is not white at the taus of the filter: its ADEV lies below
the N/sqrt(tau) line near tau0 and joins it above a few filter time constants, as
N^2/tau (1 - c/tau) (``docs/theory.md`` §11.1: c = 3T/2 for a first-order filter of time constant T,
D/2 for a moving average of D seconds). A fit that gives those short-tau points their tiny
intervals bends every term to match them (N low, Gauss-Markov terms of two samples).

:func:`find_front_end` finds the shortest tau from which the IEEE 952 terms plus that tail follow
the curve (the generalized least squares of :mod:`inskit.allan.fit`, searched by bisection), and
states the front end's equivalent first-order corner. A filter setting known from the log or the
user (``cutoff_hz``) is used too: the analysed range then starts no lower than where a
first-order filter of that corner leaves white noise 5 % short in ADEV.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .._frozen import ValueEquality
from ..docfile import json_number as _num
from ..errors import ConfigError
from ._points import curve_points
from .fit import fit_terms
from .periodic import line_avar
from .terms import AVAR_BASIS, TERM_NAMES

__all__ = ["FRONT_END_KINDS", "FrontEnd", "MIN_BIAS_SAMPLES", "find_front_end", "lowpass_white_avar"]

#: a correlation time shorter than this many sample periods is the front end, never a bias term
MIN_BIAS_SAMPLES = 20
FRONT_END_KINDS = ("none", "low_pass")
#: the fitted tail may take at most this fraction of the white AVAR at the first analysed tau
_MAX_TAIL_FRACTION = 0.1
#: a known corner governs the taus where a first-order filter leaves ADEV this far short
_KNOWN_DEFICIT = 0.05
#: the shortest tau must lie at least this far (in ln ADEV) below the white line to be front end
_MIN_DEFICIT = 0.1
#: a start whose fit leaves more than this reduced chi2 does not follow the curve above it
_MAX_REDUCED_CHI2 = 3.0
#: the front end is sought within this many decades above tau0
_SEARCH_DECADES = 1.5


@dataclass(frozen=True, eq=False)
class FrontEnd(ValueEquality):
    """Where the sensor's front end governs one channel's Allan curve.

    Attributes
    ----------
    kind : {"none", "low_pass"}
        ``low_pass``: the curve lies below the white-noise line at short tau (a digital low-pass
        filter, an averaging decimator or sample-and-hold; they differ only below the range).
    tau_from_s, tau_to_s : float or None
        The taus [s] it governs (None for ``none``).
    analysed_from_s : float
        The first tau [s] of the range above it, where the IEEE 952 terms are identified.
    tail_s : float or None
        c [s] of AVAR = N^2/tau (1 - c/tau), the white noise's shortfall above the front end.
    correlation_time_s : float or None
        Time constant T [s] of the equivalent first-order low-pass (T = 2c/3), or of the given
        setting.
    corner_hz : float or None
        Its corner frequency 1/(2 pi T) [Hz].
    setting_hz : float or None
        A filter setting known from the log or the user [Hz] (None when not known).
    setting_source : str or None
        Where the setting came from (``--dlpf-hz``, a log parameter such as ``IMU_GYRO_CUTOFF``).
    found : str
        How it was found, in words.
    lowpass_pole : float
        Pole exp(-tau0/T) of the equivalent first-order digital low-pass at the log's rate (0
        when there is none), used for the covariance of the fit.
    """

    kind: str
    tau_from_s: Optional[float]
    tau_to_s: Optional[float]
    analysed_from_s: float
    tail_s: Optional[float]
    correlation_time_s: Optional[float]
    corner_hz: Optional[float]
    setting_hz: Optional[float]
    setting_source: Optional[str]
    found: str
    lowpass_pole: float = 0.0

    def to_dict(self) -> dict:
        """The report's ``channels.<name>.front_end`` block; every number with its unit."""
        return {
            "kind": self.kind,
            "tau_from_s": _num(self.tau_from_s),
            "tau_to_s": _num(self.tau_to_s),
            "analysed_from_s": _num(self.analysed_from_s),
            "tail_s": _num(self.tail_s),
            "correlation_time_s": _num(self.correlation_time_s),
            "corner_hz": _num(self.corner_hz),
            "setting_hz": _num(self.setting_hz),
            "setting_source": self.setting_source,
            "found": self.found,
        }


def lowpass_white_avar(m, white: float, sample_period_s: float, pole: float) -> np.ndarray:
    """Exact AVAR of white noise (density ``white``) through the first-order digital low-pass
    y_k = p y_(k-1) + (1 - p) x_k at the sample rate, at averaging factors ``m`` (samples).

    From the autocovariance R(k) = R0 p^|k|, R0 = (1 - p)/(1 + p) white^2/tau0, and the AVAR of a
    stationary sequence, AVAR(m) = (1/m^2) sum_|k|<m (m - |k|) [R(k) - R(k + m)]
    (``docs/theory.md`` §11.1). p = 0 gives white^2/(m tau0).
    """
    m = np.asarray(m, dtype=float)
    p = float(pole)
    r0 = (1 - p) / (1 + p) * white**2 / sample_period_s
    if p <= 0:
        return r0 / m
    kmax = int(min(max(np.max(m) * 2, 1), math.ceil(40.0 / -math.log(p)) + 2))
    k = np.arange(1, kmax + 1, dtype=float)
    pk = p**k
    out = np.empty_like(m)
    for i, mi in enumerate(m):
        near = k < mi
        same = mi + 2.0 * np.sum((mi - k[near]) * pk[near])
        lag = k <= 2 * mi - 1
        cross = np.sum((mi - np.abs(k[lag] - mi)) * pk[lag])
        out[i] = r0 / mi**2 * (same - cross)
    return out


def _agrees(fit, curve_pts, e, t0) -> bool:
    """Whether the fit started at point ``e`` follows the curve (reduced chi2 at most 3), its first
    two points in particular, and needs little tail."""
    tau, y, s = curve_pts
    if not (fit.reduced_chi2 <= _MAX_REDUCED_CHI2):  # NaN too: a fit that fails as a whole
        return False
    terms = {t.name: t.value for t in fit.terms}
    if terms["white"] is None and fit.front_end_tail_s is not None:
        return False
    model = np.zeros(2)
    t2 = tau[e:e + 2]
    for n in TERM_NAMES:
        if terms[n] is not None:
            model = model + terms[n] ** 2 * AVAR_BASIS[n](t2)
    for ln in fit.periodic:
        model = model + ln.amplitude_si**2 * line_avar(np.round(t2 / t0), ln.frequency_hz, t0, ln.bin_hz)
    if fit.front_end_tail_s is not None:
        if fit.front_end_tail_s / tau[e] > _MAX_TAIL_FRACTION:
            return False
        model = model - terms["white"] ** 2 * fit.front_end_tail_s / t2**2
    if np.any(model <= 0):
        return False
    err = np.abs(0.5 * np.log(model) - y[e:e + 2])
    return bool(np.all(err <= np.maximum(0.03, 2.0 * s[e:e + 2])))


def find_front_end(curve, kind: str, *, cutoff_hz: Optional[float] = None,
                   setting_source: Optional[str] = None, terms=TERM_NAMES, periodic=()) -> FrontEnd:
    """The front end of one channel's curve (the module docstring says how).

    Parameters
    ----------
    curve : AllanCurve
        Single-channel curve.
    kind : {"gyro", "accel"}
    cutoff_hz : float, optional
        A known low-pass setting [Hz] (``--dlpf-hz``, or a log parameter).
    setting_source : str, optional
        Where ``cutoff_hz`` came from, in words.
    terms : sequence of str
        The terms offered to the fits (:func:`inskit.allan.fit.fit_terms`).
    periodic : sequence of PeriodicLine
        Periodic disturbances of the samples, given to the fits as their own columns (a
        sinusoid's bump is not a front end).

    Returns
    -------
    FrontEnd
    """
    if cutoff_hz is not None and not (math.isfinite(cutoff_hz) and cutoff_hz > 0):
        raise ConfigError(f"the low-pass setting must be a positive frequency in Hz, got {cutoff_hz!r}")
    tau, y, _, s, _ = curve_points(curve)
    t0 = 1.0 / float(curve.sample_rate_hz)
    if len(tau) < 6:
        grid = np.asarray(curve.tau_s, dtype=float)
        first = float(tau[0]) if len(tau) else (float(grid[0]) if len(grid) else math.nan)
        return _front_end("none", None, None, first, None,
                          cutoff_hz, setting_source, "too few points to look for a front end", t0)
    pts = (tau, y, s)
    # candidates: the points within the search decades that leave a decade of curve to fit
    last = int(np.searchsorted(tau, min(tau[0] * 10**_SEARCH_DECADES, tau[-1] / 10.0), side="right"))
    last = max(0, min(last, len(tau) - 4))

    def fit_from(e):
        return fit_terms(curve, kind, tau_from_s=float(tau[e]), front_end_tail=True, terms=terms,
                         periodic=periodic)

    cache = {}

    def ok(e):
        if e not in cache:
            f = fit_from(e)
            cache[e] = (_agrees(f, pts, e, t0), f)
        return cache[e][0]

    e = 0
    if not ok(0):
        lo, hi = 0, last
        if ok(hi):
            while hi - lo > 1:  # the first agreeing start, by bisection (agreement grows with tau)
                mid = (lo + hi) // 2
                if ok(mid):
                    hi = mid
                else:
                    lo = mid
            e = hi
        else:  # agreement did not grow with tau: the first agreeing start, one by one
            e = next((k for k in range(1, last) if ok(k)), 0)
    fit = cache[e][1]
    tail = fit.front_end_tail_s
    known_e = 0
    if cutoff_hz is not None:
        t_known = 1.0 / (2 * math.pi * cutoff_hz)
        pole = math.exp(-t0 / t_known)
        ratio = np.sqrt(lowpass_white_avar(np.round(tau / t0), 1.0, t0, pole) * tau)
        short = np.flatnonzero(ratio < 1 - _KNOWN_DEFICIT)
        known_e = int(short[-1]) + 1 if short.size else 0
    start = max(e, known_e)
    if start == 0 and tail is None:
        words = "the curve follows the IEEE 952 terms from its shortest tau (no front end seen)"
        if cutoff_hz is not None:
            words += f"; the given low-pass of {cutoff_hz:g} Hz leaves no visible mark"
        return _front_end("none", None, None, float(tau[0]), None, cutoff_hz, setting_source, words, t0)
    below = y[:max(e, 1)] - 0.5 * np.log(np.maximum(_white_line(fit, tau[:max(e, 1)]), 1e-300))
    if known_e == 0 and not below[0] < -max(_MIN_DEFICIT, 2.0 * s[0]):
        # no start agreed from tau0, yet the shortest tau is not below the white line: nothing a
        # low-pass explains; the terms are read from tau0 (the fit's own misfit says the rest)
        return _front_end("none", None, None, float(tau[0]), None, cutoff_hz, setting_source,
                          f"the curve is not below the white-noise line at its shortest tau "
                          f"({tau[0]:.3g} s): no low-pass front end", t0)
    parts = []
    if e > 0:
        parts.append(f"the curve lies below the white-noise line at {tau[0]:.3g}-{tau[e - 1]:.3g} s "
                     f"(by {100 * (1 - math.exp(float(below.min()))):.0f} % at most) and follows the IEEE 952 "
                     f"terms from {tau[e]:.3g} s (generalized least squares, first tau that agrees)")
    if tail is not None:
        parts.append(f"white-noise shortfall N^2/tau (1 - c/tau) with c = {tail:.3g} s above it")
    if cutoff_hz is not None:
        parts.append(f"low-pass setting {cutoff_hz:g} Hz ({setting_source or 'given'}) governs up to "
                     f"{tau[max(known_e - 1, 0)]:.3g} s (first-order ADEV 5 % short)")
    t_eq = None
    if cutoff_hz is not None:
        t_eq = 1.0 / (2 * math.pi * cutoff_hz)
    elif fit.terms.white.value is not None and e > 0:
        t_eq = _first_order_time_constant(tau[:e + 2], y[:e + 2], s[:e + 2], fit.terms.white.value, t0)
        parts.append(f"equivalent first-order low-pass fitted to the points below: T = {t_eq:.3g} s")
    return _front_end("low_pass", float(tau[0]), float(tau[max(start - 1, 0)]), float(tau[start]), tail,
                      cutoff_hz, setting_source, "; ".join(parts), t0, t_eq)


def _first_order_time_constant(tau, y, s, white, t0) -> float:
    """T [s] of the first-order digital low-pass whose filtered white noise (density ``white``)
    best matches the points (weighted least squares in ln ADEV over a grid of T/tau0)."""
    m = np.round(tau / t0)
    best, best_t = math.inf, t0
    for t in t0 * np.geomspace(0.05, 100.0, 121):
        model = 0.5 * np.log(lowpass_white_avar(m, white, t0, math.exp(-t0 / t)))
        cost = float(np.sum(((model - y) / s) ** 2))
        if cost < best:
            best, best_t = cost, float(t)
    return best_t


def _white_line(fit, tau):
    w = fit.terms.white.value
    return (w**2 / tau) if w is not None else np.full(len(tau), np.nan)


def _front_end(kind, tau_from, tau_to, analysed_from, tail, cutoff_hz, source, found, t0, t_eq=None):
    return FrontEnd(kind=kind, tau_from_s=tau_from, tau_to_s=tau_to, analysed_from_s=analysed_from,
                    tail_s=tail, correlation_time_s=t_eq,
                    corner_hz=None if t_eq is None else 1.0 / (2 * math.pi * t_eq),
                    setting_hz=cutoff_hz, setting_source=source if cutoff_hz is not None else None,
                    found=found, lowpass_pole=math.exp(-t0 / t_eq) if t_eq else 0.0)
