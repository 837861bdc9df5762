"""``simulate``: an IMU error model to predicted attitude drift, analytic and Monte Carlo, as a document.

The drift document (schema ``inskit.drift/1``, ``docs/drift.md``)::

    schema, inskit_version, created
    settings   duration_s, sample_rate_hz, runs, seed, trajectory {...}, turn_on_bias {roll..yaw
               {value, unit}} | null, calibration_s, coning_correction, source_report
    time_s     [..]                                   output times after the start
    analytic   sigma_rad {roll, pitch, yaw: [..]}, contributions_rad {term: {roll, pitch, yaw}},
               dominant [{axis, term, from_s, to_s}], frame
    monte_carlo  the same plus percentiles_rad {"p50": {roll, pitch, yaw}, ...}, runs,
               sigma_rel_uncertainty (of each sigma value, 1/sqrt(2 runs))

Every array holding a quantity carries its unit in its key (``_rad``, ``_s``).
"""

from __future__ import annotations

import datetime as _dt
import math
from dataclasses import dataclass, field

import numpy as np

from .. import __version__
from ..errors import ConfigError, InputError
from ..limits import GYRO_LIMIT_RAD_S, RATE_HZ
from ..model.imu import ImuErrorModel, refuse_noise_free, turn_on_bias_std
from ..progress import ProgressCallback
from .covariance import AXES, DriftStats, analytic_drift, dominant_terms
from .mcchunks import DEFAULT_CHUNK_RUNS, chunked_monte_carlo, serial_map, thread_map
from .montecarlo import DEFAULT_PERCENTILES, monte_carlo_drift, plan_monte_carlo
from .noise import model_by_axis
from .trajectory import Coning, Static, Trajectory

__all__ = ["DRIFT_SCHEMA", "MAX_DURATION_S", "DriftResult", "simulate_drift", "turn_on_bias_from_model"]

DRIFT_SCHEMA = "inskit.drift/1"


@dataclass(frozen=True, eq=False)
class DriftResult:
    """Predicted drift of one model: analytic and (optionally) Monte Carlo statistics with settings."""

    analytic: DriftStats
    monte_carlo: DriftStats | None
    settings: dict = field(default_factory=dict)

    @property
    def time_s(self) -> np.ndarray:
        return self.analytic.time_s

    def to_dict(self) -> dict:
        """The ``inskit.drift/1`` document."""
        def axes(a: np.ndarray) -> dict:
            return {ax: [float(v) for v in a[i]] for i, ax in enumerate(AXES)}

        def block(st: DriftStats, frame: str) -> dict:
            dom = dominant_terms(st)
            out = {"frame": frame,
                   "sigma_rad": axes(st.sigma_rad),
                   "contributions_rad": {t: axes(v) for t, v in st.contributions_rad.items()},
                   "dominant": [dict(axis=ax, **span) for i, ax in enumerate(AXES) for span in dom[i]]}
            if st.percentiles_rad:
                out["percentiles_rad"] = {f"p{p:g}": axes(v) for p, v in st.percentiles_rad.items()}
                out["runs"] = st.runs
                out["sigma_rel_uncertainty"] = st.sigma_rel_uncertainty
            return out

        doc = {"schema": DRIFT_SCHEMA, "inskit_version": __version__,
               "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
               "settings": self.settings,
               "time_s": [float(t) for t in self.time_s],
               "analytic": block(self.analytic, "body axes (linear error model)")}
        doc["monte_carlo"] = (block(self.monte_carlo, "reference axes (q_est q_true^-1, full integration)")
                              if self.monte_carlo is not None else None)
        return doc


def turn_on_bias_from_model(model: ImuErrorModel) -> list[float]:
    """Per-axis turn-on bias std [rad/s] taken from the recording, the same the exported filters
    start from (:func:`inskit.model.imu.turn_on_bias_std`): the largest |mean| of the three gyro
    axes, on every axis.

    One recording shows one turn-on bias per axis; its size is taken as the 1-sigma spread of
    turn-on biases from power-up to power-up (a choice, stated in docs/drift.md; give your own
    otherwise).
    """
    try:
        return turn_on_bias_std(model, "gyro")[0]
    except InputError as exc:
        raise InputError(f"{exc}: give the turn-on bias explicitly") from None


#: the longest simulated time [s] (about three years: far past any drift question, small enough
#: that the sample count stays exact in float64)
MAX_DURATION_S = 1e8
#: the longest start-up bias calibration [s] (a day; a filter calibrates for seconds to minutes)
MAX_CALIBRATION_S = 86_400.0
#: the most output times
MAX_TIMES = 100_000


def _checked(model, *, duration_s, runs, trajectory, seed, turn_on_bias_si, calibration_s, sample_rate_hz,
             times, progress):
    """The model and trajectory at :func:`simulate_drift`'s boundary, every argument checked once
    with its name and the valid range."""
    if not isinstance(model, ImuErrorModel):
        raise InputError(f"simulate_drift(model): expected an ImuErrorModel (inskit.load_model(report)), "
                         f"got {type(model).__name__}")

    def number(name, v, lo, hi, unit, lo_open=True):
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v) \
                or v < lo or (lo_open and v == lo) or v > hi:
            rng = f"{'above' if lo_open else 'from'} {lo:g} {'and at most' if lo_open else 'to'} {hi:g}{unit}"
            raise ConfigError(f"{name} must be a number {rng}, got {v!r}")

    number("duration_s", duration_s, 0.0, MAX_DURATION_S, " s")
    number("calibration_s", calibration_s, 0.0, MAX_CALIBRATION_S, " s", lo_open=False)
    if sample_rate_hz is not None:
        number("sample_rate_hz", sample_rate_hz, RATE_HZ[0], RATE_HZ[1], " Hz", lo_open=False)
    for name, v, hi in (("runs", runs, math.inf), ("times", times, MAX_TIMES)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 1 <= v <= hi:
            raise ConfigError(f"option {name} must be a whole number from 1{'' if hi == math.inf else f' to {hi:g}'}, "
                              f"got {v!r}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer, np.random.Generator))
                             or (isinstance(seed, (int, np.integer)) and seed < 0)):
        raise ConfigError(f"option seed must be a whole number >= 0 or None, got {seed!r}")
    if turn_on_bias_si is not None:
        tob = list(turn_on_bias_si) if isinstance(turn_on_bias_si, (list, tuple, np.ndarray)) else None
        if tob is None or len(tob) != 3:
            raise ConfigError(f"turn_on_bias_si must be three 1-sigma values [rad/s] (x, y, z), got {turn_on_bias_si!r}")
        for v in tob:
            number("turn_on_bias_si", v, 0.0, GYRO_LIMIT_RAD_S, " rad/s", lo_open=False)
    traj = trajectory if trajectory is not None else Static()
    if not isinstance(traj, Trajectory):
        raise ConfigError(f"trajectory must be a Static, Coning or LogRates, got {type(traj).__name__}")
    if progress is not None and not callable(progress):
        raise ConfigError(f"progress must be a callable taking Progress events, got {progress!r}")
    return model, traj


def _here(runs: int, chunk_runs: int):
    """The chunks' map in this process: a thread per core when there are chunks to share (the
    compiled loop and the noise draws release the GIL; the result is the same bits either way)."""
    from ._kernel import threads_available

    threads = min(threads_available(), -(-int(runs) // int(chunk_runs)))
    return thread_map(threads) if threads > 1 else serial_map


def simulate_drift(model: ImuErrorModel, *, duration_s: float, runs: int = 1000,
                   trajectory: Trajectory | None = None, seed: int | None = 1,
                   turn_on_bias_si: list[float] | None = None, calibration_s: float = 0.0,
                   sample_rate_hz: float | None = None, times: int = 200, monte_carlo: bool = True,
                   progress: ProgressCallback | None = None,
                   memory_limit_bytes: int | None = None, chunk_runs: int | None = None,
                   map_chunks=None, before_monte_carlo=None) -> DriftResult:
    """Predicted roll/pitch/yaw drift of ``model``'s gyros (analytic and Monte Carlo).

    Parameters
    ----------
    model : ImuErrorModel
        From :func:`inskit.load_model`; its gyro_x, gyro_y, gyro_z channels are used.
    duration_s : float
        Simulated time after the start-up calibration [s].
    runs : int
        Monte Carlo runs.
    trajectory : Trajectory
        Static (default), Coning, LogRates.
    seed : int
    turn_on_bias_si : list of 3 float, optional
        Per-axis std of the turn-on bias [rad/s]; None: none (see :func:`turn_on_bias_from_model`).
    calibration_s : float
        Start-up bias calibration at rest [s]; 0: none.
    sample_rate_hz : float, optional
        IMU rate; default the model's (the recording's).
    times : int
        About this many output times.
    monte_carlo : bool
        False: the analytic prediction only.
    progress : callable, optional
        :class:`inskit.progress.Progress` events of the Monte Carlo.
    memory_limit_bytes : int, optional
        Refuse a Monte Carlo needing more (default half the free memory).
    chunk_runs : int, optional
        Run the Monte Carlo in chunks of this many runs, each with its own seed spawned from
        ``seed``, merged exactly (:mod:`inskit.sim.mcchunks`; memory is that of one chunk, so a
        million runs fit; percentiles from a histogram within 3.7 %). None with no ``map_chunks``:
        all runs at once, exact percentiles.
    map_chunks : callable, optional
        Where the chunks run: ``map_chunks(func, jobs)`` yields (index, result) pairs in any order
        (``inskit.fleet.montecarlo`` maps them onto a Dask cluster). Default: here, on a thread
        per core.
    before_monte_carlo : callable, optional
        Called with the :class:`~inskit.sim.montecarlo.MonteCarloPlan` once it is made and before
        the Monte Carlo starts (the one plan of this simulation; a plan that cannot run is refused
        before any call).
    """
    model, traj = _checked(model, duration_s=duration_s, runs=runs, trajectory=trajectory, seed=seed,
                           turn_on_bias_si=turn_on_bias_si, calibration_s=calibration_s,
                           sample_rate_hz=sample_rate_hz, times=times, progress=progress)
    try:
        models = model_by_axis(model.channels, "gyro")
    except InputError as exc:
        raise InputError(f"report {model.report_path}: {exc}" if model.report_path else str(exc)) from None
    # its drift would print as 0 deg: a number, but not what the sensor does (a turn-on bias
    # alone drifts, so an axis given one is a real prediction)
    refuse_noise_free(model, [f"gyro_{a}" for a, b in zip("xyz", turn_on_bias_si or (0.0,) * 3) if not b],
                      "with no turn-on bias asked it predicts no drift")
    f = float(sample_rate_hz if sample_rate_hz is not None else model.sample_rate_hz)
    if getattr(traj, "sample_rate_hz", None):
        if sample_rate_hz is not None and abs(float(sample_rate_hz) / traj.sample_rate_hz - 1.0) > 1e-9:
            raise ConfigError(f"sample_rate_hz={sample_rate_hz:g} Hz, but the log trajectory "
                              f"is at {traj.sample_rate_hz:g} Hz: drop the option, the log sets the rate")
        f = float(traj.sample_rate_hz)
        if duration_s > traj.duration_s:
            raise InputError(f"the log trajectory lasts {traj.duration_s:g} s; asked for {duration_s:g} s")
    if 0 < calibration_s * f < 1:
        raise ConfigError(f"calibration_s={calibration_s:g} s is under one sample at {f:g} Hz; "
                          "give 0 for no calibration or at least one sample period")
    if isinstance(traj, Coning) and traj.cone_rate_hz >= f / 2:
        raise ConfigError(f"cone_rate_hz={traj.cone_rate_hz:g} Hz is not below the Nyquist "
                          f"rate {f / 2:g} Hz of the {f:g} Hz IMU: the gyro samples could not follow the coning")
    chunked = chunk_runs is not None or map_chunks is not None
    if chunked:
        chunk_runs = DEFAULT_CHUNK_RUNS if chunk_runs is None else chunk_runs
        if isinstance(chunk_runs, bool) or not isinstance(chunk_runs, (int, np.integer)) or chunk_runs < 1:
            raise ConfigError(f"chunk_runs must be a whole number >= 1, got {chunk_runs!r}")
    per_pass = min(int(runs), chunk_runs) if chunked else runs
    plan = plan_monte_carlo(duration_s, f, per_pass if monte_carlo else 1, times=times, calibration_s=calibration_s,
                            memory_limit_bytes=memory_limit_bytes)
    if monte_carlo and before_monte_carlo is not None:
        before_monte_carlo(plan)  # after the plan: a plan that cannot run is refused, not announced
    mc = None
    if monte_carlo and chunked:
        mc = chunked_monte_carlo(models, f, duration_s=duration_s, runs=runs, seed=seed, chunk_runs=chunk_runs,
                                 trajectory=traj, turn_on_bias_si=turn_on_bias_si, calibration_s=calibration_s,
                                 times=times, percentiles=DEFAULT_PERCENTILES, progress=progress,
                                 map_chunks=map_chunks or _here(runs, chunk_runs))
    elif monte_carlo:
        mc = monte_carlo_drift(models, f, duration_s=duration_s, runs=runs, trajectory=traj, seed=seed,
                               turn_on_bias_si=turn_on_bias_si, calibration_s=calibration_s, times=times,
                               percentiles=DEFAULT_PERCENTILES, progress=progress,
                               memory_limit_bytes=memory_limit_bytes, plan=plan)
    # the Monte Carlo calibrates over whole chunks: predict for the length it simulated
    cal = plan.calibration_s if monte_carlo else float(calibration_s)
    an = analytic_drift(models, plan.time_s, turn_on_bias_si=turn_on_bias_si, calibration_s=cal)
    settings = {
        "duration_s": float(plan.time_s[-1]),
        "sample_rate_hz": f,
        "runs": int(runs) if monte_carlo else 0,
        "seed": seed,
        # chunks of runs, each seeded from SeedSequence(seed).spawn (None: one pass, one stream)
        "chunk_runs": int(chunk_runs) if chunked and monte_carlo else None,
        "trajectory": traj.to_dict(),
        "turn_on_bias": (None if turn_on_bias_si is None else
                         {ax: {"value": float(v), "unit": "rad/s"} for ax, v in zip(AXES, turn_on_bias_si)}),
        "calibration_s": cal,
        "coning_correction": True,
        "source_report": model.report_path,
    }
    return DriftResult(analytic=an, monte_carlo=mc, settings=settings)
