"""Overlapping Allan deviation of rate data, its tau grid, edf and confidence intervals.

(Contract placeholder: the AllanCurve dataclass below is the agreed shape; the estimator is being
implemented.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["AllanCurve", "allan_deviation", "tau_grid"]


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
    confidence: float = 0.6826894921370859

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


def tau_grid(n_samples, sample_rate_hz, *, grid="log", points_per_decade=10, min_clusters=9):
    raise NotImplementedError("being implemented")


def allan_deviation(rate, sample_rate_hz, tau_s=None, *, overlapping=True, segments=None,
                    grid="log", points_per_decade=10, min_clusters=9,
                    confidence=0.6826894921370859, alpha=None, progress=None):
    raise NotImplementedError("being implemented")
