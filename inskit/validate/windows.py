"""Start-up windows of a static log: calibrate the bias as a filter would, then integrate.

A window is ``calibration_n`` samples over which the gyro bias is estimated by their mean (what a
filter does at start-up when told the sensor is at rest), followed by ``horizon_n`` samples whose
bias-corrected rates are integrated into an attitude. Windows share no sample, so that under the
error model their attitude errors are independent (:mod:`.statistic`), and no window spans a gap.
"""

from __future__ import annotations

import numpy as np

from ._sim import rotation_vectors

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
    """Attitude error [rad] at the end of each window, as the rotation vector from start to end.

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
        Components in the body frame at the start of the integration [rad]. The body does not move,
        so this is the error itself. Earth rate is constant in the body frame and is taken out with
        the bias: the attitude is relative to the Earth-fixed frame.
    """
    block = calibration_n + horizon_n
    starts = window_starts(segments, block)
    if starts.size == 0:
        return np.empty((0, 3))
    idx = starts[:, None] + np.arange(block)[None, :]
    w = gyro_rad_s[idx]  # (windows, block, 3)
    bias = w[:, :calibration_n].mean(axis=1, keepdims=True)
    return rotation_vectors(w[:, calibration_n:] - bias, 1.0 / rate_hz)
