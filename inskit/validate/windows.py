"""Start-up windows of a static log: calibrate the bias as a filter would, then integrate.

A window is ``calibration_n`` samples over which the gyro bias is estimated by their mean (what a
filter does at start-up when told the sensor is at rest), followed by ``horizon_n`` samples whose
bias-corrected rates are integrated into an attitude error. Windows share no sample, so that under
the error model their attitude errors are independent (:mod:`.statistic`), and no window spans a gap.

The error is the integral of the bias-corrected rate, axis by axis: the first-order attitude error,
the very quantity whose variance the covariance propagation of :mod:`inskit.sim.covariance`
predicts (the error state theta' = e of every filter), at any size. The rotation vector of the
strapdown attitude equals it to first order, but not beyond small angles: its norm folds back at
pi rad, so where the predicted drift reaches radians (a random walk over an hour) it would read a
fraction of the drift the noise really made (``docs/validation.md``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["window_starts", "window_errors"]


def window_starts(segments, block_n: int) -> np.ndarray:
    """First sample of every block of ``block_n`` samples tiling the gap-free ``segments``."""
    starts = [np.arange(a, b - block_n + 1, block_n) for a, b in segments if b - a >= block_n]
    return np.concatenate(starts).astype(int) if starts else np.empty(0, dtype=int)


def count_windows(segments, block_n: int) -> int:
    """How many disjoint blocks of ``block_n`` samples the segments hold."""
    return int(sum((b - a) // block_n for a, b in segments))


def window_errors(gyro_rad_s: np.ndarray, segments, rate_hz: float, calibration_n: int,
                  horizon_n: int) -> np.ndarray:
    """First-order attitude error [rad] at the end of each window: the bias-corrected rates
    integrated over the horizon (module docstring).

    Parameters
    ----------
    gyro_rad_s : ndarray, shape (n, 3)
        Rates of a static log [rad/s].
    segments : sequence of (start, stop)
        Gap-free stretches of the log.
    rate_hz : float
        Sample rate [Hz].
    calibration_n, horizon_n : int
        Samples of the bias estimate and of the integration.

    Returns
    -------
    ndarray, shape (windows, 3)
        Per body axis [rad]. The body does not move, so this is the error itself. Earth rate is
        constant in the body frame and is taken out with the bias: the attitude is relative to the
        Earth-fixed frame.
    """
    block = calibration_n + horizon_n
    starts = window_starts(segments, block)
    if starts.size == 0:
        return np.empty((0, 3))
    # window sums from one cumulative sum: O(n) whatever the number of windows and horizons
    # less the log's mean first (the calibration takes out any constant exactly), so that the sums
    # stay small and their differences keep their digits
    g = np.asarray(gyro_rad_s, dtype=float)
    g = g - g.mean(axis=0)
    cum = np.vstack([np.zeros((1, g.shape[1])), np.cumsum(g, axis=0)])
    cal_sum = cum[starts + calibration_n] - cum[starts]
    hor_sum = cum[starts + block] - cum[starts + calibration_n]
    return (hor_sum - cal_sum * (horizon_n / calibration_n)) / float(rate_hz)
