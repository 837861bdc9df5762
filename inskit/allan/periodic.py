"""Periodic disturbances of a rate record: spectral lines that no IEEE 952 or Gauss-Markov term
represents (a fan, a motor, mains pickup, a structural resonance).

A sinusoid y_k = a sin(2 pi f k tau0 + phi) adds to the Allan variance at m samples

    AVAR_f(m) = a^2 sin^4(pi f tau0 m) / (m^2 sin^2(pi f tau0))

(the Haar filter of the Allan variance, |G_m(nu)|^2 = 2 sin^4(pi nu m)/(m^2 sin^2(pi nu)), applied
to the two spectral lines of power a^2/4 at +-f; IEEE Std 952-1997 Annex C.7 gives the
continuous-time limit a^2 sin^4(pi f tau)/(pi f tau)^2): a bump near tau = 0.37/f, then a fall as
1/tau with nulls at whole periods. Left out of the fit, it bends the white density to reach the
bump and makes the curve look like quantization noise (-1 slope) or a bias term; a filter has no
state for it.

:func:`find_periodic_lines` finds them in the Welch spectrum of the samples (Hann window, 50 %
overlap, the segments between gaps averaged): a bin is part of a line when its power exceeds the
local floor (a running median, corrected for the median of the chi-squared distribution) by more
than the 1e-3 family-wise point of chi-squared with the Welch estimate's equivalent degrees of
freedom, 36 K^2 / (19 K - 1) for K Hann segments at 50 % overlap (Percival & Walden, *Spectral
Analysis for Physical Applications*, 1993, eq. 292b; Welch, IEEE Trans. Audio Electroacoust.
15(2), 1967), Bonferroni-corrected over the bins tested. The fit (:mod:`inskit.allan.fit`) then
takes each line's AVAR as a column of its own (``docs/theory.md`` §11.6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from .._frozen import ValueEquality
from ..docfile import json_number as _num
from ..docfile import quantity

__all__ = ["FAMILY_ALPHA", "MAX_LINES", "PeriodicLine", "find_periodic_lines", "line_avar"]

#: the chance that white or smoothly coloured noise shows a line anywhere in the tested band
FAMILY_ALPHA = 1e-3
#: at most this many lines (the strongest) are offered to the fit
MAX_LINES = 3
#: bins each side in the running median that estimates the local floor
_FLOOR_HALF_WIDTH = 16
#: the lowest bins (DC, the detrend's reach, a red floor turning fast) are not tested
_FIRST_BIN = 4
#: Welch segments of at most this many samples (0.05 Hz resolution at 100 Hz for 2048)
_MAX_SEGMENT = 2048
#: and at least this many segments averaged in the longest stretch
_MIN_AVERAGES = 8


@dataclass(frozen=True, eq=False)
class PeriodicLine(ValueEquality):
    """One spectral line of a channel's samples.

    Attributes
    ----------
    frequency_hz : float
        Power-weighted centre of the line's bins [Hz].
    amplitude_si : float
        Peak amplitude a of the sinusoid [rate unit], from the line's power above the floor
        (a^2/2 = integral of the one-sided PSD excess over the line's bins).
    peak_to_floor : float
        The highest bin's power over the local floor.
    bin_hz : float
        The Welch frequency resolution [Hz] (the line's frequency is known to about half of it).
    """

    frequency_hz: float
    amplitude_si: float
    peak_to_floor: float
    bin_hz: float

    def to_dict(self, rate_unit: str) -> dict:
        return {"frequency_hz": _num(self.frequency_hz),
                "amplitude": {"value": _num(self.amplitude_si), "unit": rate_unit},
                "peak_to_floor": quantity(self.peak_to_floor, "1"), "bin_hz": _num(self.bin_hz)}


def line_avar(m, frequency_hz: float, sample_period_s: float, bin_hz: float = 0.0) -> np.ndarray:
    """AVAR of a unit-amplitude sinusoid at averaging factors ``m`` (module docstring).

    Where the frequency's uncertainty (half of ``bin_hz``) moves the phase pi f tau0 m by more
    than half a radian, sin^4 is replaced by its mean 3/8: the nulls are not known there.
    """
    m = np.asarray(m, dtype=float)
    x = math.pi * frequency_hz * sample_period_s
    s4 = np.sin(x * m) ** 4
    if bin_hz > 0:
        s4 = np.where(math.pi * 0.5 * bin_hz * sample_period_s * m > 0.5, 0.375, s4)
    return s4 / (m**2 * math.sin(x) ** 2)


def _segment_length(longest: int) -> int:
    n = 2 ** int(math.floor(math.log2(max(longest // _MIN_AVERAGES, 1))))
    return int(min(n, _MAX_SEGMENT))


def _segment_periodograms(part: np.ndarray, nseg: int, window: np.ndarray, block: int = 256) -> np.ndarray:
    """Sum over the half-overlapping segments of ``part`` of |FFT(window * (segment - its
    mean))|^2, a block of segments at a time (scipy's welch detrends them one by one in Python:
    about 3 s for an 8-h channel at 1 kHz)."""
    from numpy.lib.stride_tricks import sliding_window_view

    frames = sliding_window_view(part, nseg)[::nseg // 2]
    total = np.zeros(nseg // 2 + 1)
    for a in range(0, len(frames), block):
        seg = frames[a:a + block]
        spec = np.fft.rfft((seg - seg.mean(axis=1, keepdims=True)) * window, axis=1)
        total += np.sum(spec.real**2 + spec.imag**2, axis=0)
    return total


def _welch(x: np.ndarray, spans, nseg: int):
    """(one-sided PSD at fs = 1, number of Hann segments) averaged over the stretches long enough:
    Welch's estimate (Welch 1967) with half-overlapping periodic Hann windows, each segment's
    mean removed, scaled as a density as scipy.signal.welch scales it."""
    window = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(nseg) / nseg)
    total, count = np.zeros(nseg // 2 + 1), 0
    for a, b in spans:
        part = x[a:b]
        if len(part) < nseg:
            continue
        total += _segment_periodograms(part, nseg, window)
        count += 1 + (len(part) - nseg) // (nseg // 2)
    if count == 0:
        return None, 0
    psd = total / (count * float(window @ window))
    psd[1:-1] *= 2.0  # one-sided: the negative frequencies' power folded in (nseg is even)
    return psd, count


def _running_median(psd: np.ndarray, half: int) -> np.ndarray:
    """The median of the bins within ``half`` of each bin, the window cut at the ends rather
    than padded, and without the DC and Nyquist bins (a one-sided spectrum holds half the power
    there: padding with them pulls the floor of the end bins down and makes lines of noise)."""
    inner = psd[1:-1]
    out = np.empty_like(psd)
    for i in range(len(psd)):
        a, b = max(i - 1 - half, 0), min(i - 1 + half + 1, len(inner))
        out[i] = np.median(inner[a:b])
    return out


def find_periodic_lines(samples, sample_rate_hz: float, *,
                        segments: Optional[Sequence[tuple[int, int]]] = None) -> tuple[PeriodicLine, ...]:
    """The spectral lines of one channel's samples (the module docstring says how).

    Parameters
    ----------
    samples : array, shape (n,)
        Rate samples in SI (rad/s or m/s^2) on the uniform clock.
    sample_rate_hz : float
    segments : sequence of (start, stop), optional
        The gap-free stretches (``ImuLog.segments``); the whole record when None.

    Returns
    -------
    tuple of PeriodicLine
        At most :data:`MAX_LINES`, strongest in the Allan variance first (the largest
        a^2/sin^2(pi f tau0), the envelope of its AVAR above the bump); empty when none passes the test or the record
        is too short for a spectrum of 64 bins.
    """
    from scipy.stats import chi2

    x = np.asarray(samples, dtype=float)
    spans = list(segments) if segments else [(0, len(x))]
    spans = [(int(a), int(b)) for a, b in spans if np.all(np.isfinite(x[int(a):int(b)]))]
    if not spans:
        return ()
    nseg = _segment_length(max(b - a for a, b in spans))
    if nseg < 64:
        return ()
    psd, k = _welch(x, spans, nseg)
    if psd is None or not np.all(np.isfinite(psd)) or not np.any(psd > 0):
        return ()
    fs = float(sample_rate_hz)
    df = fs / nseg
    dof = 36.0 * k * k / (19.0 * k - 1.0) if k > 1 else 2.0
    floor = _running_median(psd, _FLOOR_HALF_WIDTH)
    floor = floor / (chi2.median(dof) / dof)  # the median of chi2_dof/dof lies below its mean 1
    tested = np.arange(_FIRST_BIN, len(psd) - 1)
    limit = chi2.isf(FAMILY_ALPHA / len(tested), dof) / dof
    ratio = np.where(floor > 0, psd / np.maximum(floor, 1e-300), 0.0)
    hot = np.zeros(len(psd), bool)
    hot[tested] = ratio[tested] > limit
    lines = []
    i = 0
    while i < len(psd):
        if not hot[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(psd) and hot[j + 1]:
            j += 1
        lo, hi = max(i - 1, 1), min(j + 1, len(psd) - 1)  # the Hann main lobe spans +-1 bin more
        excess = np.maximum(psd[lo:hi + 1] - floor[lo:hi + 1], 0.0)
        power = float(np.sum(excess)) / nseg  # welch at fs=1: density per cycle/sample, bins 1/nseg wide
        freqs = np.arange(lo, hi + 1) * df
        if power > 0:
            lines.append(PeriodicLine(frequency_hz=float(np.sum(freqs * excess) / np.sum(excess)),
                                      amplitude_si=math.sqrt(2.0 * power),
                                      peak_to_floor=float(ratio[i:j + 1].max()), bin_hz=float(df)))
        i = j + 1
    # strongest in the Allan variance first: above its bump a line's AVAR has the envelope
    # a^2 (3/8) / (m^2 sin^2(pi f tau0)), so a slow tone weighs more than a fast one of equal a
    lines.sort(key=lambda ln: -(ln.amplitude_si / math.sin(math.pi * ln.frequency_hz / fs)) ** 2)
    return tuple(lines[:MAX_LINES])
