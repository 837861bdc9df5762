"""Consistency of the filterpy EKF of ``export-ekf-config`` on a static log: NIS, and NEES where the
truth is known (emulated logs).

The filter is :func:`inskit.export.attitude_filter.run_attitude_filter`: the ``attitude`` layout
built by :func:`inskit.export.filterpy.build_filterpy_ekf`, the gyro integrated, the accelerometer
as the gravity reference. The tests (Bar-Shalom, Li & Kirubarajan 2001, *Estimation with
Applications to Tracking and Navigation*, sec. 5.4):

* NIS: for a consistent filter the innovations are white with covariance S, so the sum of the K
  NIS values after ``settle_s`` is chi^2_{3K}; the mean NIS is accepted inside
  [chi^2_{3K}(a/2), chi^2_{3K}(1 - a/2)] / K.
* NEES of the tilt (roll, pitch; yaw has no gravity reference and starts from the config's
  uniform-heading P0): e^T P^-1 e is chi^2_2 at each update, but successive errors are strongly
  correlated (the filter's memory), so the mean rests on K / tau_int independent values, tau_int the
  integrated autocorrelation time of the NEES series (Sokal's automatic window, c = 5; Sokal 1997,
  *Monte Carlo Methods in Statistical Mechanics*, sec. 3): its interval uses 2 K / tau_int degrees
  of freedom. That count is an estimate, so the NEES verdict is approximate where the NIS one is not.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .statistic import chi2_quantile

__all__ = ["EkfConsistency", "ekf_consistency", "integrated_autocorrelation_time"]


@dataclass(frozen=True)
class EkfConsistency:
    """Result of :func:`ekf_consistency` (all statistics dimensionless).

    Attributes
    ----------
    updates : int
        Gravity-reference updates used (after ``settle_s``).
    nis_mean : float
        Mean NIS; 3 for a consistent filter.
    nis_bounds : tuple of float
        Acceptance interval of the mean NIS at ``1 - significance``.
    nis_consistent : bool
    nees_mean : float or None
        Mean tilt NEES (2 for a consistent filter); None without a truth.
    nees_independent : float or None
        K / tau_int, the independent NEES values the interval rests on.
    nees_bounds : tuple of float or None
    nees_consistent : bool or None
    tilt_sigma_rad : tuple of float
        Final std of roll and pitch [rad].
    """

    updates: int
    nis_mean: float
    nis_bounds: tuple[float, float]
    nis_consistent: bool
    nees_mean: float | None
    nees_independent: float | None
    nees_bounds: tuple[float, float] | None
    nees_consistent: bool | None
    tilt_sigma_rad: tuple[float, float]


def integrated_autocorrelation_time(x) -> float:
    """tau_int = 1 + 2 sum_{k=1}^{W} rho_k with the smallest window W >= 5 tau_int (Sokal 1997); >= 1."""
    x = np.asarray(x, dtype=float) - np.mean(x)
    n = x.size
    if n < 4 or not np.any(x):
        return 1.0
    f = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n]
    csum = 1.0 + 2.0 * np.cumsum(acf[1:] / acf[0])
    w = np.arange(1, n)
    ok = np.nonzero(w >= 5.0 * csum)[0]
    return max(1.0, float(csum[ok[0]] if ok.size else csum[-1]))


def ekf_consistency(log, config, *, truth_tilt_rad=None, settle_s: float = 10.0,
                    significance: float = 0.01) -> EkfConsistency:
    """Run the config's filterpy EKF over a static log; test its NIS (and tilt NEES, given a truth).

    Parameters
    ----------
    log : ImuLog
        Static, with gyro [rad/s] and accelerometer [m/s^2].
    config : dict or path
        An ``inskit.ekf_config/1`` document of the ``attitude`` layout, or its file.
    truth_tilt_rad : (roll, pitch), optional
        The true tilt [rad] (an emulated log: known), for the NEES.
    settle_s : float
        Time left out at the start while the filter converges from P0 [s].
    significance : float
        Two-sided level of the acceptance intervals.
    """
    from ..export.attitude_filter import run_attitude_filter

    where = log.source.path or "log"
    if log.gyro_rad_s is None or log.accel_m_s2 is None or log.absent_channels:
        raise InputError(f"{where}: the EKF run needs all three gyro and accelerometer axes")
    run = run_attitude_filter(config, log.gyro_rad_s, log.accel_m_s2, log.sample_rate_hz)
    keep = run.t_s >= settle_s
    nis = run.nis[keep]
    k = int(nis.size)
    if k == 0:
        raise InputError(f"{where}: too short for the EKF run: no update after the {settle_s:g} s settling time")
    a = significance
    nis_mean = float(np.mean(nis))
    nis_bounds = (chi2_quantile(a / 2, 3 * k) / k, chi2_quantile(1 - a / 2, 3 * k) / k)
    nees_mean = nees_ind = nees_bounds = nees_ok = None
    if truth_tilt_rad is not None:
        e = run.attitude_rad[keep, :2] - np.asarray(truth_tilt_rad, dtype=float)
        p = run.p_attitude[keep][:, :2, :2]
        nees = np.einsum("ki,ki->k", e, np.linalg.solve(p, e[..., None])[..., 0])
        nees_ind = k / integrated_autocorrelation_time(nees)
        nees_mean = float(np.mean(nees))
        nees_bounds = (chi2_quantile(a / 2, 2 * nees_ind) / nees_ind,
                       chi2_quantile(1 - a / 2, 2 * nees_ind) / nees_ind)
        nees_ok = bool(nees_bounds[0] <= nees_mean <= nees_bounds[1])
    p_end = run.p_attitude[-1]
    return EkfConsistency(
        updates=k, nis_mean=nis_mean, nis_bounds=nis_bounds,
        nis_consistent=bool(nis_bounds[0] <= nis_mean <= nis_bounds[1]), nees_mean=nees_mean,
        nees_independent=None if nees_ind is None else float(nees_ind), nees_bounds=nees_bounds,
        nees_consistent=nees_ok, tilt_sigma_rad=(float(np.sqrt(p_end[0, 0])), float(np.sqrt(p_end[1, 1]))))
