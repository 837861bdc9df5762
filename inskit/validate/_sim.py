"""The pieces of :mod:`inskit.sim` the validation uses, in one place.

TEMPORARY until inskit.sim.strapdown lands on branch ``sim``: a first-order sum stands in for the
quaternion integration. Replaced by the simulator's integrator before this branch is merged.
"""

from __future__ import annotations

import numpy as np

__all__ = ["rotation_vectors"]


def rotation_vectors(rates_rad_s: np.ndarray, dt_s: float) -> np.ndarray:
    """Rotation vector [rad] of the attitude reached by integrating (runs, n, 3) rates from rest."""
    return rates_rad_s.sum(axis=1) * dt_s


def predicted_sigma_rad(channel, horizons_s, calibration_s: float, rate_hz: float) -> np.ndarray:
    """Predicted attitude-error std [rad] at ``horizons_s`` after a start-up calibration.

    TEMPORARY closed forms (theta = int_C^{C+h} e - (h/C) int_0^C e) until inskit.sim.drift lands.
    """
    h = np.asarray(horizons_s, dtype=float)
    c = float(calibration_s)
    r = h / c
    n = channel.white_si_per_sqrt_hz
    var = n**2 * (h + h**2 / c)
    for gm in channel.gauss_markov:
        s, t = gm.sigma_si, gm.correlation_time_s

        def v(x):
            return 2 * s**2 * t**2 * (x / t - 1 + np.exp(-x / t))

        var = var + v(h) + r**2 * v(c) - r * (v(c + h) - v(c) - v(h))
    k = channel.random_walk_si_per_s_per_sqrt_hz
    if k:
        va, vb = c**3 / 3, (c + h) ** 3 / 3
        cab = c**2 * (c + h) / 2 - c**3 / 6
        var = var + k**2 * (vb + (1 + r) ** 2 * va - 2 * (1 + r) * cab)
    q = channel.quantization_si_s
    var = var + q**2 * (1 + (1 + r) ** 2 + r**2)
    return np.sqrt(var)
