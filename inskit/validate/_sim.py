"""The pieces of :mod:`inskit.sim` the validation uses, in one place.

The attitude comes from the simulator's coning-corrected strapdown integrator; TEMPORARY: the
predicted drift below stands in until ``inskit.sim.drift`` lands on branch ``sim``.
"""

from __future__ import annotations

import numpy as np

from ..sim.strapdown import Strapdown, quat_to_rotation_vector

__all__ = ["predicted_sigma_rad", "rotation_vectors"]


def rotation_vectors(rates_rad_s: np.ndarray, dt_s: float) -> np.ndarray:
    """Rotation vector [rad] of the attitude reached from rest by integrating (runs, n, 3) rates.

    The attitude is body(end) to body(start); its rotation vector has start-frame components.
    """
    runs, n, _ = rates_rad_s.shape
    # zero increments are exact identity steps (the coning term of a zero step vanishes too), so
    # padding to a multiple of a square keeps the result and lets the integrator's blocked scan use
    # blocks of about sqrt(n) whatever the factors of n
    side = max(1, int(np.ceil(np.sqrt(n))))
    padded = np.zeros((runs, side * side, 3))
    padded[:, :n] = rates_rad_s * dt_s
    q = Strapdown(runs).update(padded, stride=side * side)[:, -1]
    return quat_to_rotation_vector(q)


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
