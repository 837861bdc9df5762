"""The piece of :mod:`inskit.sim` the validation uses, in one place: the predicted drift after a
start-up calibration."""

from __future__ import annotations

import numpy as np

from ..sim.covariance import axis_variance

__all__ = ["predicted_sigma_rad"]


def predicted_sigma_rad(channel, horizons_s, calibration_s: float, rate_hz: float) -> np.ndarray:
    """Predicted attitude-error std [rad] at ``horizons_s`` (increasing) after a start-up bias
    calibration of ``calibration_s``: the simulator's covariance propagation (inskit.sim.covariance).

    ``rate_hz`` is the log's rate; the prediction is the continuous-time one, which the sampled
    windows follow to O(1/(rate h)).
    """
    del rate_hz  # the continuous-time prediction; kept in the signature for a discrete one
    return np.sqrt(axis_variance(channel, np.asarray(horizons_s, dtype=float), calibration_s=calibration_s))
