"""The tau grid of an Allan analysis: which averaging factors m a record allows.

A tau = m / sample_rate_hz must leave whole clusters of m samples: at least ``min_clusters`` over
the whole record (the reference paper's eq. 8: nine keep its eq. 7 error under 25 %) and two in
one gap-free segment, as the estimators never join segments.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError, TooShortError

#: the fewest clusters the longest tau may leave: nine keep the reference paper's eq. 7 error of
#: an Allan deviation under 25 % (its eq. 8)
MIN_CLUSTERS = 9

__all__ = ["MIN_CLUSTERS", "check_grid_options", "choose_m", "tau_grid"]


#: a denser log grid has more points than distinct cluster sizes well before this
MAX_POINTS_PER_DECADE = 1000


def check_grid_options(sample_rate_hz, grid, points_per_decade, min_clusters) -> float:
    try:
        fs = float(sample_rate_hz)
    except (TypeError, ValueError):
        raise ConfigError(f"sample_rate_hz must be a number, got {sample_rate_hz!r}") from None
    if not (np.isfinite(fs) and fs > 0):
        raise ConfigError(f"sample_rate_hz must be positive and finite, got {sample_rate_hz!r}")
    if grid not in ("log", "octave", "all"):
        raise ConfigError(f"grid must be 'log', 'octave' or 'all', got {grid!r}")
    try:
        ppd_ok = bool(0 < float(points_per_decade) <= MAX_POINTS_PER_DECADE)
        mc_ok = int(min_clusters) == min_clusters and int(min_clusters) >= 2
    except (TypeError, ValueError):
        ppd_ok = mc_ok = False
    if not ppd_ok:
        raise ConfigError(f"points_per_decade must be a number above 0 and at most "
                          f"{MAX_POINTS_PER_DECADE}, got {points_per_decade!r}")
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
             points_per_decade: int = 10, min_clusters: int = MIN_CLUSTERS) -> np.ndarray:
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

    Examples
    --------
    >>> from inskit import tau_grid
    >>> tau = tau_grid(100_000, 100.0, points_per_decade=1)
    >>> float(tau[0]), bool(tau[-1] <= 100_000 / 100.0 / 9)  # from one sample period; 9 clusters at the end
    (0.01, True)
    """
    fs = check_grid_options(sample_rate_hz, grid, points_per_decade, min_clusters)
    n = int(n_samples)
    m_max = n // int(min_clusters)
    if m_max < 1:
        raise TooShortError(
            f"{n} samples give fewer than {min_clusters} clusters even at tau = {1.0 / fs:g} s; "
            f"at least {int(min_clusters)} samples are needed")
    return _m_grid(m_max, grid, points_per_decade) / fs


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


def choose_m(tau_s, lengths, fs, grid, ppd, min_clusters) -> np.ndarray:
    lmax = int(lengths.max())
    if tau_s is None:
        m_max = _largest_m(lengths, int(min_clusters))
        if m_max < 1:
            raise TooShortError(
                f"{int(lengths.sum())} samples (longest gap-free stretch {lmax}) are too few for "
                f"{min_clusters} clusters at tau = {1.0 / fs:g} s; at least {int(min_clusters)} "
                "samples are needed")
        return _m_grid(m_max, grid, ppd)
    if isinstance(tau_s, (str, bytes)):
        raise ConfigError(f"tau_s must be a sequence of averaging times [s] such as [0.1, 1.0], "
                          f"not a string; got {tau_s!r}")
    try:
        tau = np.atleast_1d(np.asarray(tau_s, dtype=np.float64))
    except (TypeError, ValueError):  # ragged lists, non-numbers
        raise ConfigError(f"tau_s must be a flat sequence of numbers [s], got {tau_s!r}") from None
    if tau.ndim != 1 or tau.size == 0 or not np.all(np.isfinite(tau)):
        raise ConfigError(f"tau_s must be a non-empty 1-D array of finite times, got {tau_s!r}")
    with np.errstate(over="ignore"):  # tau_s = 1e300 at 1 kHz is inf samples: refused below
        mf = np.rint(tau * fs)  # the estimators need whole clusters of samples
    if np.any(mf < 1):
        bad = tau[np.argmax(mf < 1)]
        raise ConfigError(f"tau_s = {bad:g} s is shorter than the sample period {1.0 / fs:g} s")
    if np.any(2 * mf > lmax):  # tested before the cast: 1e300 samples is no int64
        bad = float(tau[np.argmax(2 * mf > lmax)])
        raise TooShortError(
            f"tau_s = {bad:g} s is longer than this log allows: two clusters need "
            f"{2 * bad:g} s of gap-free samples and the longest stretch is {lmax / fs:g} s "
            f"({lmax} samples); give averaging times up to {lmax // 2 / fs:g} s")
    return np.unique(mf.astype(np.int64))
