"""Monte Carlo attitude drift: many runs of noisy gyro samples through the strapdown integrator.

All runs advance together, a chunk of samples at a time (chunks sized to stay in cache), so memory
is flat in duration: only the attitude error at the output times is kept, (runs, times, 3).
Each run: the gyro error of every sample from :class:`~inskit.sim.noise.NoiseGenerator` (exact
discrete model), added to the trajectory's true increments, integrated by
:class:`~inskit.sim.strapdown.Strapdown` (coning-corrected); the error is the rotation vector of
q_est * q_true^-1 (reference frame), roll/pitch/yaw its x/y/z components. With a start-up
calibration of S seconds the sensor first rests S seconds; the mean rate then is each run's bias
estimate, subtracted from every later sample, as a filter does at start-up.

Each term's contribution is measured on the same draws as the angle that term alone would give
(the sum of its increments, body axes): the linear part of the error, whose variances add.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import ConfigError, InputError
from ..model.errormodel import ErrorModel
from ..progress import ProgressCallback, report
from .covariance import DriftStats
from .noise import NoiseGenerator
from .strapdown import _CHUNK_ELEMENTS, Strapdown, _divisor_near, quat_conjugate, quat_multiply, \
    quat_to_rotation_vector
from .trajectory import Static, Trajectory

__all__ = ["DEFAULT_PERCENTILES", "MonteCarloPlan", "monte_carlo_drift", "monte_carlo_errors", "plan_monte_carlo"]

#: percentiles of |error| reported per axis (68.27 and 95.45: 1 and 2 sigma of a Gaussian)
DEFAULT_PERCENTILES = (50.0, 68.27, 95.45, 99.0)
#: bytes per kept number: the errors, each term's angle, and their sorted copy for percentiles
_BYTES = 8


@dataclass(frozen=True)
class MonteCarloPlan:
    """What a Monte Carlo will do and hold, known before it starts.

    Attributes
    ----------
    samples : int
        Gyro samples per run after the calibration.
    stride : int
        Samples between output times.
    time_s : ndarray
        Output times [s].
    calibration_samples : int
        Calibration at rest, in samples.
    chunk : int
        Samples advanced at a time (divides the stride or is a multiple of it).
    memory_bytes : int
        Peak memory the kept statistics and working arrays need (estimate).
    """

    samples: int
    stride: int
    time_s: np.ndarray
    calibration_samples: int
    chunk: int
    memory_bytes: int

    @property
    def calibration_s(self) -> float:
        """The calibration length actually simulated [s] (whole samples)."""
        return self.calibration_samples / self.sample_rate_hz

    sample_rate_hz: float = 1.0


def _available_bytes() -> int:
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):  # not POSIX: assume a modest machine
        return 2 * 1024**3


def plan_monte_carlo(duration_s: float, sample_rate_hz: float, runs: int, *, times: int = 200,
                     calibration_s: float = 0.0, terms: int = 5, memory_limit_bytes: int | None = None,
                     chunk_elements: int = _CHUNK_ELEMENTS) -> MonteCarloPlan:
    """Check the sizes and the memory of a Monte Carlo before running it.

    Raises
    ------
    ConfigError
        A non-positive duration, rate, run or time count.
    InputError
        The runs would not fit in memory: the message says how many would.
    """
    for name, v in (("duration", duration_s), ("sample rate", sample_rate_hz)):
        if not (v > 0 and math.isfinite(v)):
            raise ConfigError(f"the {name} must be a positive number, got {v!r}")
    if int(runs) < 1 or int(times) < 1:
        raise ConfigError(f"runs and output times must be at least 1, got {runs!r}, {times!r}")
    if not (calibration_s >= 0 and math.isfinite(calibration_s)):
        raise ConfigError(f"the calibration length must be >= 0 s, got {calibration_s!r}")
    n = int(round(duration_s * sample_rate_hz))
    if n < 1:
        raise ConfigError(f"{duration_s:g} s at {sample_rate_hz:g} Hz is not one sample")
    # output times: a count near ``times`` that divides the samples, so the run ends at duration_s
    n_out = next((c for c in range(min(int(times), n), max(1, int(times) // 2) - 1, -1) if n % c == 0), 0)
    stride = n // n_out if n_out else max(1, n // int(times))
    n_out = n // stride
    n = n_out * stride
    # kept: errors (runs, n_out, 3) + one (runs, n_out, 3) per term + a sorted copy for the
    # percentiles; working: ~60 chunk-sized arrays, plus per-run state
    per_run = (2 + terms) * n_out * 3 * _BYTES + 64 * _BYTES
    need = int(runs) * per_run + 60 * chunk_elements * _BYTES * 4
    limit = _available_bytes() // 2 if memory_limit_bytes is None else int(memory_limit_bytes)
    if need > limit:
        fit = max(0, (limit - 60 * chunk_elements * _BYTES * 4) // per_run)
        raise InputError(f"{runs} runs with {n_out} output times need ~{need / 1e9:.2g} GB, more than the "
                         f"{limit / 1e9:.2g} GB at hand; at most {fit} runs would fit (or ask fewer output times)")
    target = max(1, chunk_elements // int(runs))
    # chunks tile the run exactly (the noise's bias step is one chunk)
    chunk = stride * _divisor_near(n_out, max(1, target // stride)) if stride <= target \
        else _divisor_near(stride, target)
    cal = int(round(calibration_s * sample_rate_hz))
    if calibration_s > 0 and cal < 1:  # asked for a calibration: never silently none
        raise ConfigError(f"a calibration of {calibration_s:g} s is under one sample at {sample_rate_hz:g} Hz")
    return MonteCarloPlan(samples=n, stride=stride, time_s=np.arange(1, n_out + 1) * stride / sample_rate_hz,
                          calibration_samples=cal, chunk=chunk, memory_bytes=need,
                          sample_rate_hz=float(sample_rate_hz))


def monte_carlo_drift(models: Sequence[ErrorModel], sample_rate_hz: float, *, duration_s: float, runs: int,
                      trajectory: Trajectory | None = None, seed: int | np.random.Generator | None = None,
                      turn_on_bias_si: Sequence[float] | None = None, calibration_s: float = 0.0,
                      times: int = 200, percentiles: Sequence[float] = DEFAULT_PERCENTILES,
                      contributions: bool = True, coning: bool = True,
                      progress: ProgressCallback | None = None,
                      memory_limit_bytes: int | None = None, compiled: bool | None = None,
                      threads: int | None = 1, plan: MonteCarloPlan | None = None) -> DriftStats:
    """Attitude error statistics of ``runs`` simulated runs (see module docstring).

    The parameters are those of :func:`monte_carlo_errors`, plus ``percentiles``: the
    percentiles of |error| per axis to report (exact, from every run's error).
    """
    time_s, errors, term_out = monte_carlo_errors(
        models, sample_rate_hz, duration_s=duration_s, runs=runs, trajectory=trajectory, seed=seed,
        turn_on_bias_si=turn_on_bias_si, calibration_s=calibration_s, times=times, contributions=contributions,
        coning=coning, progress=progress, memory_limit_bytes=memory_limit_bytes, compiled=compiled,
        threads=threads, plan=plan)
    r = int(runs)
    contrib = {t: np.sqrt(np.mean(v ** 2, axis=0)).T for t, v in term_out.items()}
    sigma = np.sqrt(np.mean(errors**2, axis=0)).T
    absd = np.abs(errors)
    pct = {float(p): np.percentile(absd, p, axis=0).T for p in percentiles}
    return DriftStats(time_s=time_s, sigma_rad=sigma, contributions_rad=contrib, percentiles_rad=pct,
                      runs=r, sigma_rel_uncertainty=1.0 / math.sqrt(2.0 * r))


def _calibrate(gen, plan, terms, runs: int, dt: float, progress, total_work: int):
    """The start-up bias estimate of every run [rad/s] (the mean rate over the calibration), and
    each term's part of it; zeros without a calibration."""
    bias_hat = np.zeros((3, runs))
    term_hat = {t: np.zeros((3, runs)) for t in terms}  # each term's part of the estimate
    if not plan.calibration_samples:
        return bias_hat, term_hat
    left = plan.calibration_samples
    done = 0
    while left:
        m = min(left, plan.chunk)
        if terms:
            inc, parts = gen.increments(m, by_term=True)
            for t in terms:
                term_hat[t] += parts[t].sum(axis=-1)
        else:
            inc = gen.increments(m)
        bias_hat += inc.sum(axis=-1)
        left -= m
        done += m
        report(progress, done, total_work, "sample", "Monte Carlo: calibration")
    cal_s = plan.calibration_samples * dt
    bias_hat /= cal_s  # the mean rate over the window [rad/s]
    for t in terms:
        term_hat[t] /= cal_s
    return bias_hat, term_hat


def _integrators(traj, dt: float, runs: int, coning: bool, compiled: bool, threads):
    """The runs' strapdown integrator, and the truth's when the trajectory has no closed form."""
    q0 = traj.attitude(np.array([0]), dt)
    truth_sd = None
    if q0 is None:  # no closed form: the truth is the same integrator on the clean rates
        truth_sd = Strapdown(1, coning=coning)
        q0 = np.array([[1.0, 0.0, 0.0, 0.0]])
    return Strapdown(runs, q0=q0[0], coning=coning, compiled=compiled, threads=threads), truth_sd


def _term_angles(parts: dict, term_hat: dict, term_angle: dict, term_out: dict, plan, a: int, ln: int,
                 j: int, dt: float) -> None:
    """Each term's own angle over one chunk of ``ln`` samples from sample ``a``, written at the
    output times from output index ``j`` (the chunk's increments, less its calibration share)."""
    stride = plan.stride
    s = min(stride, ln)
    for t, part in parts.items():
        if t not in term_out:
            continue
        if plan.calibration_samples:
            part = part - (term_hat[t] * dt)[:, :, None]
        csum = np.cumsum(part, axis=-1)
        ends = csum[:, :, s - 1::s] + term_angle[t][:, :, None]
        term_angle[t] += csum[:, :, -1]
        if stride <= ln:
            term_out[t][:, j:j + ends.shape[-1]] = ends.transpose(1, 2, 0)
        elif (a + ln) % stride == 0:
            term_out[t][:, j] = term_angle[t].T


def monte_carlo_errors(models: Sequence[ErrorModel], sample_rate_hz: float, *, duration_s: float, runs: int,
                       trajectory: Trajectory | None = None, seed: int | np.random.Generator | None = None,
                       turn_on_bias_si: Sequence[float] | None = None, calibration_s: float = 0.0,
                       times: int = 200, contributions: bool = True, coning: bool = True,
                       progress: ProgressCallback | None = None,
                       memory_limit_bytes: int | None = None, compiled: bool | None = None,
                       threads: int | None = 1,
                       plan: MonteCarloPlan | None = None) -> tuple[np.ndarray, np.ndarray, dict]:
    """Every run's attitude error at the output times, and each term's angle (module docstring).

    compiled : bool or None
        Integrate with the compiled loop (:mod:`inskit.sim._kernel`; the same draws, attitudes
        equal to rounding); None: when the job has at least ``COMPILED_MIN_UPDATES`` updates.
    threads : int or None
        Threads of the compiled loop (None: every core).

    Returns
    -------
    time_s : ndarray (n,)
        Output times [s].
    errors : ndarray (runs, n, 3)
        Roll, pitch, yaw error of each run [rad].
    term_angles : dict of str -> ndarray (runs, n, 3)
        Each noise term's own angle [rad] (empty without ``contributions``).

    Parameters
    ----------
    models : sequence of 3 ErrorModel
        gyro x, y, z error models (rad/s).
    sample_rate_hz : float
        IMU rate f [Hz].
    duration_s : float
        Length of each run after the calibration [s] (rounded down to whole output intervals).
    runs : int
    trajectory : Trajectory
        The true motion (default :class:`Static`).
    seed : int or Generator
    turn_on_bias_si : sequence of 3 float, optional
        Per-axis std of a constant turn-on bias [rad/s].
    calibration_s : float
        Start-up bias calibration at rest [s]; 0 for none.
    times : int
        About this many evenly spaced output times.
    contributions : bool
        Measure each term's share (costs one more pass over each term's increments).
    coning : bool
        Use the coning correction in the integrator.
    progress : callable, optional
        Receives :class:`inskit.progress.Progress` events in samples.
    memory_limit_bytes : int, optional
        Refuse (InputError) a plan needing more; default half the free memory.
    plan : MonteCarloPlan, optional
        The plan of exactly these settings when the caller has made it already
        (:func:`plan_monte_carlo`), so that one simulation plans once.
    """
    if len(models) != 3:
        raise InputError(f"the drift simulation takes the three gyro axes, got {len(models)} models")
    traj = trajectory if trajectory is not None else Static()
    from ._kernel import COMPILED_MIN_UPDATES

    if compiled is None:
        compiled = int(runs) * duration_s * sample_rate_hz >= COMPILED_MIN_UPDATES
    if plan is None:
        plan = plan_monte_carlo(duration_s, sample_rate_hz, runs, times=times, calibration_s=calibration_s,
                                memory_limit_bytes=memory_limit_bytes)
    gen = NoiseGenerator(models, sample_rate_hz, runs, seed, turn_on_bias_si=turn_on_bias_si,
                         bias_step=math.gcd(plan.chunk, plan.calibration_samples))
    terms = gen.terms if contributions else ()
    if calibration_s > 0:  # the estimate holds the constant turn-on bias exactly: its share is 0
        terms = tuple(t for t in terms if t != "turn_on_bias")
    dt = 1.0 / sample_rate_hz
    r = int(runs)
    total_work = plan.calibration_samples + plan.samples
    bias_hat, term_hat = _calibrate(gen, plan, terms, r, dt, progress, total_work)
    done, reported = plan.calibration_samples, 0
    stride = plan.stride
    m = plan.chunk
    sd, truth_sd = _integrators(traj, dt, r, coning, compiled, threads)
    n_out = len(plan.time_s)
    errors = np.empty((r, n_out, 3))
    term_angle = {t: np.zeros((3, r)) for t in terms}
    term_out = {t: np.empty((r, n_out, 3)) for t in terms}
    j = 0
    # the compiled loop sums the noise's pieces itself (the same bits as the arrays below);
    # each term's share needs those arrays, so it keeps them
    fused = compiled and not terms
    z = np.empty((3, r, m)) if fused else None
    bias_dt = bias_hat * dt if plan.calibration_samples else None
    for a in range(0, plan.samples, m):
        ln = min(m, plan.samples - a)
        true_inc = traj.increments(a, ln, dt)
        s = min(stride, ln)
        parts = {}
        if fused:
            q = sd.update_pieces(gen.increment_pieces(ln, z if ln == m else None), true_inc, bias_dt, stride=s)
        else:
            if terms:
                inc, parts = gen.increments(ln, by_term=True)
            else:
                inc = gen.increments(ln)
            meas = inc + true_inc[:, None, :]
            if plan.calibration_samples:
                meas -= (bias_hat * dt)[:, :, None]
            q = sd.update_axes(meas[0], meas[1], meas[2], stride=s)
        qt = None
        if truth_sd is not None:
            qt = truth_sd.update_axes(true_inc[0][None], true_inc[1][None], true_inc[2][None], stride=s)[0]
        _term_angles(parts, term_hat, term_angle, term_out, plan, a, ln, j, dt)
        if stride > ln and (a + ln) % stride:
            done += ln
            continue
        if stride > ln:
            q = q[:, -1:]
            qt = None if qt is None else qt[-1:]
        k = j + q.shape[1]
        steps = (np.arange(j, k) + 1) * stride
        q_true = qt if qt is not None else traj.attitude(steps, dt)
        errors[:, j:k] = quat_to_rotation_vector(quat_multiply(q, quat_conjugate(q_true)[None]))
        j = k
        done += ln
        if done - reported >= total_work / 500 or done == total_work:  # a bar needs no more
            reported = done
            report(progress, done, total_work, "sample", "Monte Carlo")
    return plan.time_s, errors, term_out
