"""The filterpy EKF of ``export-ekf-config`` run on a static log: NIS and NEES consistency.

The filter is the one :func:`inskit.export.filterpy.build_filterpy_ekf` builds from an
``inskit.ekf_config/1`` document (``attitude`` layout: x = [att_x, att_y, att_z, gyro bias states],
F = Phi, Q = Qd at the config's ``dt_s``, R, P0). What the config leaves to the user is supplied here:

* an error-state (multiplicative) form: a nominal attitude q and bias estimate b^ are kept beside
  the filter, whose state is the small error; after each update the error is folded into the
  nominal and reset to zero (the usual indirect filter, e.g. Sola 2017, "Quaternion kinematics for
  the error-state Kalman filter", section 6). The nominal attitude is propagated by the
  coning-corrected strapdown step (:mod:`inskit.sim.strapdown`) with the rates minus b^ (the sum
  of each axis's bias states), b^ by its block of Phi; filterpy does P = F P F^T + Q.
* the gravity reference: the accelerometer averaged over the config's measurement interval,
  z = C^T (0, 0, g) with C the true body-to-level rotation; predicted from the nominal,
  h0 = C^^T (0, 0, g), so z = h0 + [h0 x] dtheta to first order for q = q^ (x) exp(dtheta) (a body-frame
  error), i.e. H = [h0 x] on the attitude and 0 on the biases. For a level sensor that is the
  config's at-rest H = [f x]; the error states are then truth minus estimate (the sign that makes
  the config's H and F consistent), folded in as q^ <- q^ (x) exp(dtheta), b^ <- b^ + db.
* x0: roll and pitch levelled from the first measurement interval, yaw 0, biases 0 (the config's).

Consistency (Bar-Shalom, Li, Kirubarajan, *Estimation with Applications to Tracking and
Navigation*, 2001, section 5.4): for a consistent filter the normalized innovation squared
NIS = y^T S^-1 y is chi^2 with dim z = 3 degrees of freedom and the innovations are white, so the
sum over K updates is chi^2_{3K}; the normalized estimation error squared NEES = e^T P^-1 e (tilt:
att_x, att_y; yaw has no gravity reference and starts from the config's uniform-heading P0) is
chi^2_2 at each time, but successive errors are correlated: the number of independent samples is
K / tau_int with tau_int the integrated autocorrelation time of the NEES series (Sokal's
automatic window, c = 5), and the interval of its mean uses 2 K / tau_int degrees of freedom.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, InputError
from ..sim.strapdown import (_qmul, coned_rotation_vectors, quat_conjugate, quat_from_rotation_vector,
                             quat_multiply, quat_to_rotation_vector)
from .statistic import chi2_quantile

__all__ = ["EkfConsistency", "ekf_consistency", "integrated_autocorrelation_time"]


@dataclass(frozen=True)
class EkfConsistency:
    """Result of :func:`ekf_consistency`.

    Attributes
    ----------
    updates : int
        Gravity-reference updates used (after ``settle_s``).
    nis_mean : float
        Mean NIS [1]; 3 for a consistent filter.
    nis_bounds : tuple of float
        Acceptance interval of the mean NIS at ``1 - significance``, chi^2_{3K} / K.
    nis_consistent : bool
    nees_mean : float or None
        Mean tilt NEES [1] (2 for a consistent filter); None without a truth.
    nees_independent : float or None
        K / tau_int, the independent NEES samples the interval rests on.
    nees_bounds : tuple of float or None
    nees_consistent : bool or None
    tilt_sigma_rad : tuple of float
        Final std of att_x, att_y [rad].
    dt_s, measurement_rate_hz : float
        The config's filter step [s] and gravity-reference rate [Hz].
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
    dt_s: float
    measurement_rate_hz: float


def integrated_autocorrelation_time(x: np.ndarray, c: float = 5.0) -> float:
    """tau_int = 1 + 2 sum_{k=1}^{W} rho_k with the smallest window W >= c tau_int (Sokal 1997,
    *Monte Carlo Methods in Statistical Mechanics*, section 3); at least 1."""
    x = np.asarray(x, dtype=float) - np.mean(x)
    n = x.size
    if n < 4 or not np.any(x):
        return 1.0
    f = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n]
    rho = acf / acf[0]
    tau = 1.0
    for w in range(1, n):
        tau = 1.0 + 2.0 * float(np.sum(rho[1:w + 1]))
        if w >= c * tau:
            break
    return max(1.0, tau)


def _level_attitude(f_body: np.ndarray) -> np.ndarray:
    """Rotation vector of C = Ry(pitch) Rx(roll) (body to level), yaw 0, from a resting specific force."""
    roll = math.atan2(f_body[1], f_body[2])
    pitch = math.atan2(-f_body[0], math.hypot(f_body[1], f_body[2]))
    qy = quat_from_rotation_vector(np.array([0.0, pitch, 0.0]))
    qx = quat_from_rotation_vector(np.array([roll, 0.0, 0.0]))
    return quat_to_rotation_vector(quat_multiply(qy, qx))


def _gravity_in_body(q: np.ndarray, g: float) -> np.ndarray:
    """C^T (0, 0, g) = g times the third row of C, the body-to-level rotation of q = [w, x, y, z]."""
    w, x, y, z = q
    return g * np.array([2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)])


def _mul(p, q) -> np.ndarray:
    """Hamilton product of two single quaternions (the simulator's, without array broadcasting)."""
    return np.array(_qmul(p, q))


def ekf_consistency(log, config, *, truth_attitude_rad=None, settle_s: float = 10.0,
                    significance: float = 0.01) -> EkfConsistency:
    """Run the config's filterpy EKF over a static log and test its NIS (and NEES, given a truth).

    Parameters
    ----------
    log : ImuLog
        Static, with gyro [rad/s] and accelerometer [m/s^2], at the config's IMU rate.
    config : dict or path
        An ``inskit.ekf_config/1`` document (``attitude`` layout) or its file.
    truth_attitude_rad : array (3,), optional
        The true attitude as a rotation vector, body to the level frame [rad] (an emulated log:
        known); its tilt is compared with the filter's for the NEES.
    settle_s : float
        Time left out at the start, while the filter converges from P0 [s].
    significance : float
        Two-sided level of the acceptance intervals.
    """
    from ..export.filterpy import build_filterpy_ekf, load_ekf_config

    cfg = load_ekf_config(config)
    if cfg.get("layout") != "attitude":
        raise ConfigError(f"EKF config layout {cfg.get('layout')!r}: the static-log run needs the "
                          "'attitude' layout (export-ekf-config --layout attitude)")
    where = log.source.path or "log"
    if log.gyro_rad_s is None or log.accel_m_s2 is None or log.absent_channels:
        raise InputError(f"{where}: the EKF run needs all three gyro and accelerometer axes")
    fs = float(log.sample_rate_hz)
    dt = float(cfg["dt_s"])
    k = int(round(dt * fs))
    rate_z = float(cfg["measurement"]["rate_hz"])
    m = int(round(fs / rate_z))
    if k < 1 or abs(k / fs - dt) > 1e-6 * dt or m % k:
        raise ConfigError(f"EKF config dt_s = {dt:g} s and measurement rate {rate_z:g} Hz must be whole "
                          f"multiples of the log's sample period 1/{fs:g} s, the measurement one of the step")
    g = float(cfg["measurement"]["gravity_m_s2"])
    names = [s["name"] for s in cfg["states"]]
    bias_of = [[i for i, nm in enumerate(names) if nm.startswith(f"gyro_bias_{a}")] for a in "xyz"]
    ekf = build_filterpy_ekf(cfg)
    n_x = ekf.x.shape[0]
    gyro, acc = log.gyro_rad_s, log.accel_m_s2
    att_idx = [names.index(f"att_{a}") for a in "xyz"]
    bias_idx = [i for idx in bias_of for i in idx]
    phi_bb = ekf.F[np.ix_(bias_idx, bias_idx)]
    b_hat = ekf.x[bias_idx, 0].copy()  # the nominal bias states (x0's), the filter holds their error
    q_hat = quat_from_rotation_vector(_level_attitude(acc[:m].mean(axis=0)))
    ekf.x = np.zeros((n_x, 1))
    prev = np.zeros(3)
    tilt = [att_idx[0], att_idx[1]]
    q_true = None if truth_attitude_rad is None else quat_from_rotation_vector(
        np.asarray(truth_attitude_rad, dtype=float))
    settle_n = int(round(settle_s * fs))
    n_steps = (log.samples // m) * (m // k)
    nis, nees = [], []

    def hx(_x):
        return _gravity_in_body(q_hat, g).reshape(3, 1)

    def hjac(_x):
        h0 = _gravity_in_body(q_hat, g)
        h = np.zeros((3, n_x))
        h[:, att_idx] = [[0.0, -h0[2], h0[1]], [h0[2], 0.0, -h0[0]], [-h0[1], h0[0], 0.0]]
        return h

    ekf.predict_x = lambda u=0: None  # the error state stays zero between updates (reset form)
    for step in range(n_steps):
        i = step * k
        b_axis = np.array([b_hat[[bias_idx.index(j) for j in idx]].sum() for idx in bias_of])
        dtheta = (gyro[i:i + k] - b_axis) * (1.0 / fs)
        for ph in coned_rotation_vectors(dtheta, prev):
            q_hat = _mul(q_hat, quat_from_rotation_vector(ph))
        q_hat = q_hat / np.linalg.norm(q_hat)
        prev = dtheta[-1]
        b_hat = phi_bb @ b_hat
        ekf.predict()
        end = i + k
        if end % m:
            continue
        z = acc[end - m:end].mean(axis=0).reshape(3, 1)
        ekf.update(z, hjac, hx)
        y = ekf.y.reshape(3)
        dx = ekf.x[:, 0]
        q_hat = _mul(q_hat, quat_from_rotation_vector(dx[att_idx]))
        q_hat = q_hat / np.linalg.norm(q_hat)
        b_hat = b_hat + dx[bias_idx]
        ekf.x = np.zeros((n_x, 1))
        if end < settle_n:
            continue
        nis.append(float(y @ np.linalg.solve(ekf.S, y)))
        if q_true is not None:
            # truth minus estimate as a body-frame rotation: q_true = q^ (x) exp(e)
            e = quat_to_rotation_vector(quat_multiply(quat_conjugate(q_hat), q_true))[:2]
            nees.append(float(e @ np.linalg.solve(ekf.P[np.ix_(tilt, tilt)], e)))
    if not nis:
        raise InputError(f"{where}: too short for the EKF run: no update after the {settle_s:g} s settling time")
    kn = len(nis)
    a = significance
    nis_mean = float(np.mean(nis))
    nis_bounds = (chi2_quantile(a / 2, 3 * kn) / kn, chi2_quantile(1 - a / 2, 3 * kn) / kn)
    nees_mean = nees_ind = nees_bounds = nees_ok = None
    if nees:
        tau = integrated_autocorrelation_time(np.asarray(nees))
        nees_ind = len(nees) / tau
        dof = 2.0 * nees_ind
        nees_mean = float(np.mean(nees))
        nees_bounds = (chi2_quantile(a / 2, dof) / nees_ind, chi2_quantile(1 - a / 2, dof) / nees_ind)
        nees_ok = bool(nees_bounds[0] <= nees_mean <= nees_bounds[1])
    return EkfConsistency(
        updates=kn, nis_mean=nis_mean, nis_bounds=nis_bounds,
        nis_consistent=bool(nis_bounds[0] <= nis_mean <= nis_bounds[1]), nees_mean=nees_mean,
        nees_independent=nees_ind, nees_bounds=nees_bounds, nees_consistent=nees_ok,
        tilt_sigma_rad=(float(math.sqrt(ekf.P[tilt[0], tilt[0]])), float(math.sqrt(ekf.P[tilt[1], tilt[1]]))),
        dt_s=dt, measurement_rate_hz=rate_z)
