"""Allan deviation of rate data: the tau grid, the estimators, edf and chi-squared intervals.

Estimators (rate samples Omega_i, i = 0..L-1 of one gap-free segment, tau0 = 1/sample_rate_hz,
tau = m tau0):

* overlapping (default): theta = [0, cumsum(Omega - mean)] tau0 (L + 1 phase points) and
  sigma^2(tau) = sum_k (theta_{k+2m} - 2 theta_{k+m} + theta_k)^2 / (2 tau^2 (L + 1 - 2m)):
  NIST SP 1065 eq. (11), the MathWorks/IEEE 952 form. Like ``allantools.oadev`` on frequency data
  it prepends theta_0 = 0, hence L + 1 - 2m terms (the MathWorks sum has L - 2m).
* non-overlapping: the reference paper's eq. 6 with K = floor(L/m) cluster averages,
  sigma^2 = sum_k (avg_{k+1} - avg_k)^2 / (2 (K - 1)); equal to ``allantools.adev``.

Each channel and segment is integrated once into a float64 cumulative-sum buffer; the second
differences are summed in cache-sized chunks with preallocated buffers (``_kernel``), so the
extra memory is about one float64 copy of a channel. Segments (gap-free stretches) are never
joined: their sums of squares and term counts add, avar = total_sum / (2 tau^2 total_terms).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ..errors import ConfigError, InputError, TooShortError
from ._kernel import _CHUNK, _sum_sq_d2
from .edf import chi2_interval, check_alpha, edf_greenhall, identify_alpha

__all__ = ["AllanCurve", "allan_deviation", "tau_grid"]

#: erf(1/sqrt(2)): the two-sided level of a 1-sigma interval, the default confidence everywhere
ONE_SIGMA = 0.6826894921370859
_FINITE_CHUNK = 1 << 20


@dataclass(frozen=True)
class AllanCurve:
    """Allan deviation of one or several rate channels on a common tau grid.

    Attributes
    ----------
    tau_s : ndarray, shape (m,)
        Averaging times [s].
    m : ndarray of int, shape (m,)
        Averaging factors (cluster sizes in samples), ``tau_s = m / sample_rate_hz``.
    adev : ndarray, shape (m,) or (m, c)
        Allan deviation in the channel's rate unit (rad/s, m/s^2).
    adev_low, adev_high : ndarray, same shape as ``adev``
        Bounds of the chi-squared confidence interval at level ``confidence``.
    edf : ndarray, same shape as ``adev``
        Equivalent degrees of freedom used for the interval.
    alpha : ndarray of int, same shape as ``adev``
        Power-law exponent of the noise (as fractional frequency) assumed for the edf at each tau:
        2 white angle (quantization), 0 white rate, -1 flicker rate, -2 rate random walk.
    n_terms : ndarray of int, shape (m,)
        Number of squared differences summed at each tau (over all segments).
    n_clusters : ndarray of int, shape (m,)
        Number of whole clusters of ``m`` samples the data hold at each tau (over all segments).
    percent_error : ndarray, shape (m,)
        The reference paper's eq. 7, ``1 / sqrt(2 (N/n - 1))``, as a fraction (not percent).
    sample_rate_hz : float
    overlapping : bool
    confidence : float
        Two-sided confidence level of ``adev_low``/``adev_high`` (0.683 is 1 sigma).
    """

    tau_s: np.ndarray
    m: np.ndarray
    adev: np.ndarray
    adev_low: np.ndarray
    adev_high: np.ndarray
    edf: np.ndarray
    alpha: np.ndarray
    n_terms: np.ndarray
    n_clusters: np.ndarray
    percent_error: np.ndarray
    sample_rate_hz: float
    overlapping: bool = True
    confidence: float = ONE_SIGMA

    @property
    def n_channels(self) -> int:
        """Number of channels (1 for a 1-D ``adev``)."""
        return 1 if self.adev.ndim == 1 else int(self.adev.shape[1])

    def channel(self, i: int) -> "AllanCurve":
        """The curve of channel ``i`` alone (1-D arrays)."""
        if self.adev.ndim == 1:
            if i != 0:
                raise IndexError(f"curve has one channel, asked for {i}")
            return self
        pick = lambda a: np.ascontiguousarray(a[:, i])  # noqa: E731
        return AllanCurve(
            tau_s=self.tau_s, m=self.m, adev=pick(self.adev), adev_low=pick(self.adev_low),
            adev_high=pick(self.adev_high), edf=pick(self.edf), alpha=pick(self.alpha),
            n_terms=self.n_terms, n_clusters=self.n_clusters, percent_error=self.percent_error,
            sample_rate_hz=self.sample_rate_hz, overlapping=self.overlapping,
            confidence=self.confidence,
        )


def _check_options(sample_rate_hz, grid, points_per_decade, min_clusters) -> float:
    try:
        fs = float(sample_rate_hz)
    except (TypeError, ValueError):
        raise ConfigError(f"sample_rate_hz must be a number, got {sample_rate_hz!r}") from None
    if not (np.isfinite(fs) and fs > 0):
        raise ConfigError(f"sample_rate_hz must be positive and finite, got {sample_rate_hz!r}")
    if grid not in ("log", "octave", "all"):
        raise ConfigError(f"grid must be 'log', 'octave' or 'all', got {grid!r}")
    try:
        ppd_ok = bool(np.isfinite(float(points_per_decade)) and float(points_per_decade) > 0)
        mc_ok = int(min_clusters) == min_clusters and int(min_clusters) >= 2
    except (TypeError, ValueError):
        ppd_ok = mc_ok = False
    if not ppd_ok:
        raise ConfigError(f"points_per_decade must be a positive number, got {points_per_decade!r}")
    if not mc_ok:
        raise ConfigError(f"min_clusters must be an integer >= 2, got {min_clusters!r}")
    return fs


def _m_grid(m_max: int, grid: str, points_per_decade: float) -> np.ndarray:
    if grid == "all":
        return np.arange(1, m_max + 1, dtype=np.int64)
    if grid == "octave":
        return 2 ** np.arange(int(np.floor(np.log2(m_max))) + 1, dtype=np.int64)
    decades = np.log10(m_max)
    num = int(np.ceil(points_per_decade * decades)) + 1
    m = np.unique(np.rint(np.logspace(0.0, decades, num)).astype(np.int64))
    return m[(m >= 1) & (m <= m_max)]


def tau_grid(n_samples: int, sample_rate_hz: float, *, grid: str = "log",
             points_per_decade: int = 10, min_clusters: int = 9) -> np.ndarray:
    """Averaging times for a log of ``n_samples`` rate samples.

    Parameters
    ----------
    n_samples : int
        Number of samples in the log.
    sample_rate_hz : float
        Sample rate [Hz].
    grid : {"log", "octave", "all"}
        ``"log"``: log-spaced unique integer averaging factors m from 1 to
        ``n_samples // min_clusters``, at ``points_per_decade`` per decade; ``"octave"``:
        m = 1, 2, 4, ...; ``"all"``: every m.
    points_per_decade : int
        Density of the ``"log"`` grid.
    min_clusters : int
        Fewest whole clusters a tau must leave; 9 is the reference paper's eq. 8 (percent error
        under 25 %).

    Returns
    -------
    ndarray
        ``tau_s`` [s], increasing, each an integer multiple of ``1 / sample_rate_hz``.

    Raises
    ------
    TooShortError
        When fewer than ``min_clusters`` samples leave no tau at all.
    """
    fs = _check_options(sample_rate_hz, grid, points_per_decade, min_clusters)
    n = int(n_samples)
    m_max = n // int(min_clusters)
    if m_max < 1:
        raise TooShortError(
            f"{n} samples give fewer than {min_clusters} clusters even at tau = {1.0 / fs:g} s; "
            f"at least {int(min_clusters)} samples are needed")
    return _m_grid(m_max, grid, points_per_decade) / fs


def _as_rate_array(rate) -> tuple[np.ndarray, bool]:
    x = np.asarray(rate)
    if x.dtype.kind not in "fiu":
        raise InputError(f"rate must be a real numeric array, got dtype {x.dtype}")
    if x.ndim not in (1, 2):
        raise InputError(f"rate must have shape (n,) or (n, channels), got {x.shape}")
    one_d = x.ndim == 1
    x2 = x[:, None] if one_d else x
    if x2.shape[0] == 0 or x2.shape[1] == 0:
        raise TooShortError(f"rate holds no samples (shape {x.shape})")
    return x2, one_d


def _check_segments(segments, n: int) -> list[tuple[int, int]]:
    if segments is None or len(segments) == 0:
        return [(0, n)]
    out: list[tuple[int, int]] = []
    for i, seg in enumerate(segments):
        try:
            a, b = (int(v) for v in seg)
        except (TypeError, ValueError):
            raise InputError(f"segments[{i}] must be a (start, stop) pair, got {seg!r}") from None
        if not 0 <= a < b <= n:
            raise InputError(f"segments[{i}] = ({a}, {b}) is not a range inside 0..{n}")
        if out and a < out[-1][1]:
            raise InputError(f"segments[{i}] = ({a}, {b}) overlaps or precedes segments[{i - 1}]")
        out.append((a, b))
    return out


def _check_finite(x: np.ndarray, segs: list[tuple[int, int]]) -> None:
    if x.dtype.kind != "f":
        return
    for a, b in segs:
        for s in range(a, b, _FINITE_CHUNK):
            blk = x[s:min(b, s + _FINITE_CHUNK)]
            fin = np.isfinite(blk)
            if not fin.all():
                row, col = np.argwhere(~fin)[0]
                where = f"sample {s + row}" + (f", channel {col}" if x.shape[1] > 1 else "")
                raise InputError(
                    f"rate {where} is {blk[row, col]}; drop non-finite samples or pass segments "
                    "that exclude them")


def _largest_m(lengths: np.ndarray, min_clusters: int) -> int:
    """Largest m with at least ``min_clusters`` clusters in all and two in one segment."""
    def ok(m: int) -> bool:
        return int(np.sum(lengths // m)) >= min_clusters and int(lengths.max()) >= 2 * m
    lo, hi = 0, int(lengths.sum())  # ok(lo) holds by convention, ok(hi + 1) fails
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if ok(mid):
            lo = mid
        else:
            hi = mid - 1
    return lo


def _choose_m(tau_s, lengths, fs, grid, ppd, min_clusters) -> np.ndarray:
    lmax = int(lengths.max())
    if tau_s is None:
        m_max = _largest_m(lengths, int(min_clusters))
        if m_max < 1:
            raise TooShortError(
                f"{int(lengths.sum())} samples (longest gap-free stretch {lmax}) are too few for "
                f"{min_clusters} clusters at tau = {1.0 / fs:g} s; at least {int(min_clusters)} "
                "samples are needed")
        return _m_grid(m_max, grid, ppd)
    tau = np.atleast_1d(np.asarray(tau_s, dtype=np.float64))
    if tau.ndim != 1 or tau.size == 0 or not np.all(np.isfinite(tau)):
        raise ConfigError(f"tau_s must be a non-empty 1-D array of finite times, got {tau_s!r}")
    m = np.rint(tau * fs).astype(np.int64)  # the estimators need whole clusters of samples
    if np.any(m < 1):
        bad = tau[np.argmax(m < 1)]
        raise ConfigError(f"tau_s = {bad:g} s is shorter than the sample period {1.0 / fs:g} s")
    m = np.unique(m)
    if 2 * m[-1] > lmax:
        raise TooShortError(
            f"tau_s = {m[-1] / fs:g} s needs at least {2 * m[-1]} gap-free samples (two clusters "
            f"of {m[-1]}); the longest stretch has {lmax}")
    return m


class _Progress:
    """Turns work done in (channel, segment, tau) units into calls progress(done_taus, taus)."""

    def __init__(self, callback, n_tau: int, units: int) -> None:
        self.callback, self.n_tau, self.units = callback, n_tau, units
        self.done, self.reported = 0.0, 0

    def add(self, units: float) -> None:
        if self.callback is None:
            return
        self.done += units
        now = min(self.n_tau, int(self.done * self.n_tau / self.units + 1e-9))
        if now > self.reported:
            self.reported = now
            self.callback(now, self.n_tau)


def allan_deviation(rate, sample_rate_hz: float, tau_s=None, *, overlapping: bool = True,
                    segments: Sequence[tuple[int, int]] | None = None, grid: str = "log",
                    points_per_decade: int = 10, min_clusters: int = 9,
                    confidence: float = ONE_SIGMA, alpha=None,
                    progress: Callable[[int, int], None] | None = None) -> AllanCurve:
    """Allan deviation of rate data with Greenhall-Riley edf and chi-squared intervals.

    Parameters
    ----------
    rate : array_like, shape (n,) or (n, c)
        Rate samples (rad/s, m/s^2, any unit: the result has the same), uniform at
        ``sample_rate_hz`` inside each segment. Channels share the tau grid.
    sample_rate_hz : float
        Sample rate [Hz].
    tau_s : array_like, optional
        Averaging times [s]. Each is rounded to the nearest whole number of samples m
        (``tau_s = m / sample_rate_hz`` in the result; duplicates merge, the grid is sorted). A tau
        must leave two clusters in the longest segment; one with fewer than ``min_clusters`` is
        computed normally (warning about it is the caller's job). Default: ``tau_grid``.
    overlapping : bool
        Fully overlapping estimator (default) or the reference paper's eq. 6.
    segments : sequence of (start, stop), optional
        Index ranges ``[start, stop)`` of gap-free stretches (``ImuLog.segments``). Sums of squares
        and term counts add across segments; a segment too short for an m adds nothing there.
        The edf is the sum of the segments' edfs (independent data). Samples outside every
        segment are ignored (they may be NaN).
    grid, points_per_decade, min_clusters
        The default grid, as in :func:`tau_grid` (with segments: clusters counted over all).
    confidence : float
        Two-sided level of ``adev_low``/``adev_high``; default erf(1/sqrt(2)) (1 sigma).
    alpha : int or array of int, optional
        Noise exponent(s) for the edf: one int, one per tau, or shape (taus, c). Default:
        identified per tau and channel from the data: lag-1 ACF of the cluster averages
        (Riley & Greenhall 2004, at most 32768 of them from the middle of the longest segment);
        below 30 clusters the previous tau's alpha, lowered (never raised) by the B1 ratio.
    progress : callable(done, total), optional
        Called as the work advances with ``total`` = number of taus and ``done`` = taus'
        worth of work finished (over all channels and segments), ending with (total, total).

    Returns
    -------
    AllanCurve
        Arrays of shape (taus,) for 1-D ``rate``, (taus, c) for 2-D.

    Raises
    ------
    InputError
        Non-numeric or non-finite samples (the first bad index is named), bad segments.
    TooShortError
        No tau leaves ``min_clusters`` clusters, or a given tau needs more samples than there are.
    ConfigError
        Invalid options.

    Notes
    -----
    The edf is Greenhall & Riley's, as Stable32 and ``allantools.edf_greenhall`` compute it. For
    alpha <= 0 and m <= 33 that algorithm models each phase point as averaged over tau0; for
    integrated white rate *samples* this overstates the edf at small m (782 instead of the exact
    666 at m = 1, N = 1000; within 3 % from m = 32 on), so the intervals there are slightly
    narrow. ``edf_greenhall(..., sampled_phase=True)`` gives the exact discrete value.
    """
    fs = _check_options(sample_rate_hz, grid, points_per_decade, min_clusters)
    try:
        conf_ok = 0.0 < float(confidence) < 1.0
    except (TypeError, ValueError):
        conf_ok = False
    if not conf_ok:
        raise ConfigError(f"confidence must be a number between 0 and 1, got {confidence!r}")
    x, one_d = _as_rate_array(rate)
    segs = _check_segments(segments, x.shape[0])
    _check_finite(x, segs)
    lengths = np.array([b - a for a, b in segs], dtype=np.int64)
    m = _choose_m(tau_s, lengths, fs, grid, points_per_decade, min_clusters)
    n_tau, n_ch = m.shape[0], x.shape[1]
    alpha_out = check_alpha(alpha, n_tau, n_ch)
    identify = alpha_out is None
    if identify:
        alpha_out = np.zeros((n_tau, n_ch), dtype=np.int64)

    # term and cluster counts do not depend on the channel
    k_seg = lengths[:, None] // m[None, :]
    t_seg = (lengths[:, None] + 1 - 2 * m[None, :]) if overlapping else (k_seg - 1)
    t_seg = np.maximum(t_seg, 0)
    n_terms = t_seg.sum(axis=0)
    n_clusters = k_seg.sum(axis=0)
    used = np.where(t_seg > 0, lengths[:, None], 0).sum(axis=0)
    percent_error = 1.0 / np.sqrt(2.0 * (used / m - 1.0))

    sums = np.zeros((n_tau, n_ch))
    buf = np.empty(int(lengths.max()) + 1)
    b1, b2 = np.empty(_CHUNK), np.empty(2 * _CHUNK)
    longest = int(np.argmax(lengths))
    bar = _Progress(progress, n_tau, n_ch * len(segs) * n_tau)
    for ch in range(n_ch):
        for si, (a, b) in enumerate(segs):
            theta = buf[:b - a + 1]
            seg = x[a:b, ch]
            theta[0] = 0.0
            # remove the mean before integrating: the phase then stays small and precise
            # dtype: numpy < 2 would subtract a float64 scalar from float32 samples in float32
            np.subtract(seg, seg.mean(dtype=np.float64), out=theta[1:], dtype=np.float64,
                        casting="unsafe")
            np.cumsum(theta, out=theta)
            live = np.flatnonzero(t_seg[si] > 0)
            if overlapping:
                sums[live, ch] += _sum_sq_d2(theta, m[live], b1, b2, bar.add)
            else:
                for j in live:
                    sums[j, ch] += _sum_sq_d2(theta[::int(m[j])], (1,), b1, b2)[0]
                    bar.add(1.0)
            bar.add(float(n_tau - live.size))  # taus this segment is too short for
            if identify and si == longest:
                previous = None
                for j, mj in enumerate(m):
                    previous = identify_alpha(theta, int(mj), previous)
                    alpha_out[j, ch] = previous

    # theta is in units of rate x samples (tau0 = 1), so tau0 cancels: avar = S / (2 m^2 terms)
    with np.errstate(invalid="ignore", divide="ignore"):
        avar = sums / (2.0 * (m.astype(np.float64) ** 2)[:, None] * n_terms[:, None])
    adev = np.sqrt(avar)
    edf = np.zeros((n_tau, n_ch))
    seg_len, seg_count = np.unique(lengths, return_counts=True)  # logs with many equal gaps
    for j, mj in enumerate(m):
        mj = int(mj)
        for a_j in np.unique(alpha_out[j]):
            edf[j, alpha_out[j] == a_j] = sum(
                int(cnt) * edf_greenhall(int(a_j), mj, int(lseg) + 1, bool(overlapping))
                for lseg, cnt in zip(seg_len, seg_count) if lseg >= 2 * mj)
    low, high = chi2_interval(adev, edf, float(confidence))

    def shape(arr: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(arr[:, 0]) if one_d else arr

    return AllanCurve(
        tau_s=m / fs, m=m, adev=shape(adev), adev_low=shape(low), adev_high=shape(high),
        edf=shape(edf), alpha=shape(alpha_out), n_terms=n_terms.astype(np.int64),
        n_clusters=n_clusters.astype(np.int64), percent_error=percent_error,
        sample_rate_hz=fs, overlapping=bool(overlapping), confidence=float(confidence))
