"""The Allan variance of the sensor front ends in closed form (``docs/theory.md`` §11.1, §11.4):
white noise through a first-order digital low-pass (exact on the log's sample clock),
white noise held for a whole number of samples (sample-and-hold, or a moving average), and the
relations between the IEEE 952 quantization coefficient, its step and a converter's LSB.

Every discrete form comes from one identity: a stationary sequence of autocovariance R(k) has,
at m samples, AVAR(m) = (1/m^2) sum_|k|<m (m - |k|) [R(k) - R(k + m)] (the variance of an m-sample
mean minus the covariance of two adjacent ones).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["hold_white_avar", "lowpass_white_avar", "lsb_white_avar", "quantization_step"]


def _avar_from_autocovariance(m, r: np.ndarray) -> np.ndarray:
    """AVAR at averaging factors ``m`` of a stationary sequence whose autocovariance is ``r[k]``
    for k = 0..len(r) - 1 and 0 beyond (the identity of the module docstring)."""
    m = np.asarray(m, dtype=float)
    top = len(r) - 1
    out = np.empty_like(m)
    for i, mf in enumerate(m):
        mi = int(round(mf))
        k = np.arange(1, min(mi - 1, top) + 1)
        same = mi * r[0] + 2.0 * np.sum((mi - k) * r[k])
        j = np.arange(1, min(2 * mi - 1, top) + 1)
        cross = np.sum((mi - np.abs(j - mi)) * r[j])
        out[i] = (same - cross) / mi**2
    return out


def lowpass_white_avar(m, white: float, sample_period_s: float, pole: float) -> np.ndarray:
    """Exact AVAR of white noise (density ``white``) through the first-order digital low-pass
    y_k = p y_(k-1) + (1 - p) x_k at the sample rate, at averaging factors ``m`` (samples).

    R(k) = R0 p^|k|, R0 = (1 - p)/(1 + p) white^2/tau0, in the identity of the module docstring
    (``docs/theory.md`` §11.1). p = 0 gives white^2/(m tau0).
    """
    m = np.asarray(m, dtype=float)
    p = float(pole)
    r0 = (1 - p) / (1 + p) * white**2 / sample_period_s
    if p <= 0:
        return r0 / m
    # p^k below 1e-17 of R0 adds nothing a float holds
    kmax = int(min(max(np.max(m) * 2, 1), math.ceil(40.0 / -math.log(p)) + 2))
    return _avar_from_autocovariance(m, r0 * p ** np.arange(kmax + 1, dtype=float))


def hold_white_avar(m, white: float, sample_period_s: float, hold_samples: int) -> np.ndarray:
    """AVAR of white noise of density ``white`` that a sensor updates every H samples and the log
    repeats in between (sample-and-hold), at averaging factors ``m`` (samples).

    Averaged over the phase of the updates (the overlapping estimator does that), the held
    sequence has R(k) = (white^2/(H tau0)) (1 - |k|/H) for |k| < H and 0 beyond: a triangle, the
    same second-order statistics as a moving average of H samples (``docs/theory.md`` §11.4).
    Above the hold AVAR = (white^2/tau) (1 - H tau0/(2 tau)); H = 1 is white noise.
    """
    h = int(hold_samples)
    if h < 1:
        raise ValueError(f"hold_samples must be a whole number >= 1, got {hold_samples!r}")
    k = np.arange(h, dtype=float)
    return _avar_from_autocovariance(m, white**2 / (h * sample_period_s) * (1.0 - k / h))


def quantization_step(quantization: float) -> float:
    """The step S of the quantized angle (gyro, rad) or velocity (accelerometer, m/s) whose
    quantization noise has coefficient Q: S = sqrt(12) Q. IEEE Std 952-1997 C.1 (and El-Sheimy et
    al. 2008, Table I) give AVAR = 3 Q^2/tau^2 for white angle noise of std Q; a uniform rounding
    error of step S has variance S^2/12, so Q = S/sqrt(12) (``docs/theory.md`` §11.4). A rate log
    of sample period tau0 that carries such steps has a rate step S/tau0."""
    return math.sqrt(12.0) * float(quantization)


def lsb_white_avar(lsb: float, sample_period_s: float, tau_s) -> np.ndarray:
    """AVAR that rounding every rate sample to a converter step ``lsb`` adds when the noise spans
    several steps (the rounding errors are then uniform and independent, variance lsb^2/12;
    B. Widrow, I. Kollar, *Quantization Noise*, Cambridge
    University Press, 2008): white noise of density lsb sqrt(tau0/12), AVAR
    lsb^2 tau0/(12 tau), slope -1/2, not the -1 of an integrated output's quantization."""
    return float(lsb) ** 2 * float(sample_period_s) / 12.0 / np.asarray(tau_s, dtype=float)
