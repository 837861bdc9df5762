"""The one sensor-error generator: exact discrete noise from an :class:`ErrorModel`, many runs at once.

Every simulated sample in inskit comes from here: the drift Monte Carlo, the MPU6050 emulator's
``--model`` source, the tests' synthetic logs. What is drawn per channel and run, per sample period
dt (densities as IEEE Std 952-1997 Annex C, two-sided; ``docs/conventions.md``):

* white rate noise of density N: an angle increment of std N sqrt(dt), i.e. a mean rate of std
  ``units.per_sample_std(N, f)`` = N sqrt(f);
* each Gauss-Markov bias (sigma, T) as the exact [angle, bias] pair over the step
  (``model.discrete.angle_gm_discrete``: Phi and Qd of Maybeck eq. 4-114), starting from its
  stationary distribution, so the increment is the exact integral of the bias over the period;
* the random walk K as the exact [angle, bias] pair (``model.discrete.rw_pair_discrete``), from 0;
* quantization Q as white *angle* noise: the increment gains Q (v_k+1 - v_k), v_0 = 0 (the angle
  is known at the start), so the integrated angle carries Q v_n (Var Q^2, IEEE 952 C.1);
* a turn-on bias: a constant per run drawn once, N(0, sigma_b0^2).

Samples are the mean rate over each period (increment / dt), which is what a rate-integrating
reading and an Allan analysis of ``theta = cumsum(rate) dt`` assume; the ADEV of these samples is
the model's closed form at every tau (no sampling approximation). :func:`sensor_output` adds the
sensor's LSB and full scale. The Generator is numpy's (seeded); the state (biases, the last
quantization draw) carries from one call to the next, so chunks of any size form one record.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from ..errors import ConfigError, InputError
from ..model.discrete import angle_gm_discrete, rw_pair_discrete
from ..model.errormodel import ErrorModel
from ..units import per_sample_std

__all__ = ["NoiseGenerator", "TERM_NAMES", "model_by_axis", "sensor_output"]

#: names of the error terms, as keys of :meth:`NoiseGenerator.increments` (``by_term``)
TERM_NAMES = ("white", "gauss_markov", "random_walk", "quantization", "turn_on_bias")


def _psd_sqrt(q: np.ndarray) -> np.ndarray:
    """A matrix L with L L^T = q for a symmetric PSD q (q may be singular: a zero density)."""
    w, v = np.linalg.eigh(0.5 * (q + q.T))
    return v * np.sqrt(np.clip(w, 0.0, None))


@dataclass(frozen=True)
class _Pair:
    """One bias state with its angle row: b_k+1 = phi b_k + e_b, increment = g b_k + e_a."""

    phi: float
    g: float
    sqrt_qd: np.ndarray  # (2, 2), [angle, bias]
    sigma0: float        # std of the initial bias (stationary GM; 0 for the random walk)


def _pairs(model: ErrorModel, dt_s: float, white: float = 0.0) -> list[tuple[str, _Pair]]:
    """The bias pairs of a model; ``white`` (N) folded into the first pair's angle noise, if any."""
    out = []
    for gm in model.gauss_markov:
        phi, qd = angle_gm_discrete(gm.driving_density_si, gm.correlation_time_s, dt_s,
                                    white if not out else 0.0)
        out.append(("gauss_markov", _Pair(float(phi[1, 1]), float(phi[0, 1]), _psd_sqrt(qd), float(gm.sigma_si))))
    if model.random_walk_si_per_s_per_sqrt_hz > 0:
        phi, qd = rw_pair_discrete(white if not out else 0.0, model.random_walk_si_per_s_per_sqrt_hz, dt_s)
        out.append(("random_walk", _Pair(1.0, float(phi[0, 1]), _psd_sqrt(qd), 0.0)))
    return out


class NoiseGenerator:
    """Streams the sensor error of several channels for many runs, exactly discretized.

    Parameters
    ----------
    models : sequence of ErrorModel
        One per channel (e.g. the three gyro axes).
    sample_rate_hz : float
        f [Hz]; the period dt = 1/f.
    runs : int
        Independent realizations drawn side by side.
    rng : numpy.random.Generator or int
        The generator, or a seed for ``numpy.random.default_rng``.
    turn_on_bias_si : sequence of float, optional
        Per channel, the std sigma_b0 of a constant bias drawn once per run [rate unit].
    include : sequence of str, optional
        Only these of :data:`TERM_NAMES` (default: all the model has).

    bias_step : int
        Draw the bias pairs (GM, random walk) exactly every ``bias_step`` samples (Van Loan over
        h = bias_step dt) and spread each step's bias angle evenly over its samples. 1 (default):
        every sample, exact at the sample level (what an Allan analysis needs). Larger: exact at
        every multiple of h (the bias value and its integrated angle have the exact joint law);
        inside a step the angle is interpolated, off by the bias's wander over h (std ~ q h^1.5,
        orders below the white noise's N sqrt(h) for MEMS gyros). The drift Monte Carlo uses it
        with h = its chunk, whose ends are the output times: two normals per h instead of per sample.

    Notes
    -----
    State between calls: each bias, the last quantization draw, the turn-on biases; so
    ``increments(a)`` then ``increments(b)`` is one record of a + b samples (multiples of
    ``bias_step``).
    """

    def __init__(self, models: Sequence[ErrorModel], sample_rate_hz: float, runs: int = 1,
                 rng: np.random.Generator | int | None = None, *,
                 turn_on_bias_si: Sequence[float] | None = None,
                 include: Sequence[str] | None = None, bias_step: int = 1) -> None:
        f = float(sample_rate_hz)
        if int(bias_step) < 1:
            raise ConfigError(f"bias_step must be a whole number of samples >= 1, got {bias_step!r}")
        self.bias_step = int(bias_step)
        if not (f > 0 and math.isfinite(f)):
            raise ConfigError(f"the sample rate must be a positive number of Hz, got {sample_rate_hz!r}")
        if int(runs) < 1:
            raise ConfigError(f"at least one run is needed, got {runs!r}")
        unknown = set(include or ()) - set(TERM_NAMES)
        if unknown:
            raise ConfigError(f"unknown noise terms {sorted(unknown)}; choose from {', '.join(TERM_NAMES)}")
        self.models = tuple(models)
        if not self.models:
            raise ConfigError("the noise generator needs at least one channel model")
        self.sample_rate_hz = f
        self.dt_s = 1.0 / f
        self.runs = int(runs)
        self.rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        keep = set(include) if include is not None else set(TERM_NAMES)
        r = self.runs
        self._white = [per_sample_std(m.white_si_per_sqrt_hz, f) * self.dt_s if "white" in keep else 0.0
                       for m in self.models]
        self._q = [m.quantization_si_s if "quantization" in keep else 0.0 for m in self.models]
        self._q_last = [np.zeros(r) for _ in self.models]
        self._pairs, self._joint = [], []
        for c, m in enumerate(self.models):
            full = _pairs(m, self.dt_s * self.bias_step)
            self._pairs.append([(name, p) for name, p in full if name in keep])
            # without the split by term, white noise rides in the first pair's angle noise (the
            # joint Qd of [angle, bias] with N^2 dt on the angle, model.discrete): a normal fewer
            if full and full[0][0] in keep and self._white[c] > 0 and self.bias_step == 1:
                self._joint.append([_pairs(m, self.dt_s, m.white_si_per_sqrt_hz)[0]] + self._pairs[c][1:])
            else:
                self._joint.append(None)
        self._bias = [[p.sigma0 * self.rng.standard_normal(r) for _, p in pairs] for pairs in self._pairs]
        if turn_on_bias_si is not None and len(turn_on_bias_si) != len(self.models):
            raise ConfigError(f"turn_on_bias_si has {len(turn_on_bias_si)} values for {len(self.models)} channels")
        sig0 = turn_on_bias_si if (turn_on_bias_si is not None and "turn_on_bias" in keep) else [0.0] * len(self.models)
        if any(not (s >= 0 and math.isfinite(s)) for s in sig0):
            raise ConfigError(f"turn-on bias stds must be finite and >= 0, got {list(sig0)}")
        self.turn_on_bias_values_si = np.array([s * self.rng.standard_normal(r) if s > 0 else np.zeros(r) for s in sig0])

    @property
    def terms(self) -> tuple[str, ...]:
        """The terms present in at least one channel, in :data:`TERM_NAMES` order."""
        have = set()
        for c, m in enumerate(self.models):
            if self._white[c] > 0:
                have.add("white")
            if self._q[c] > 0:
                have.add("quantization")
            have.update(name for name, _ in self._pairs[c])
            if np.any(self.turn_on_bias_values_si[c] != 0):
                have.add("turn_on_bias")
        return tuple(t for t in TERM_NAMES if t in have)

    def increments(self, n: int, by_term: bool = False):
        """The next ``n`` samples' error integrated over each period, (channels, runs, n) [unit*s].

        With ``by_term`` also a dict term -> (channels, runs, n) of each term's part (their sum is
        the total), for the contribution of each term to the drift.
        """
        n = int(n)
        if n < 0 or n % self.bias_step:
            raise InputError(f"cannot draw {n} samples (a multiple of bias_step = {self.bias_step} is needed)")
        r = self.runs
        rng = self.rng
        total = np.zeros((len(self.models), r, n))  # each channel's white noise is drawn into it
        parts = {t: np.zeros((len(self.models), r, n)) for t in self.terms} if by_term else None
        for c in range(len(self.models)):
            joint = None if by_term else self._joint[c]
            if self._white[c] > 0 and joint is None:
                w = total[c]  # drawn in place: the white noise is most of the work
                rng.standard_normal(out=w)
                w *= self._white[c]
                if by_term:
                    parts["white"][c] = w
            for i, (name, p) in enumerate(joint or self._pairs[c]):
                inc = self._pair_step(c, i, p, n)
                total[c] += inc
                if by_term:
                    parts[name][c] += inc
            if self._q[c] > 0:
                v = np.concatenate([self._q_last[c][:, None], rng.standard_normal((r, n))], axis=1)
                qinc = self._q[c] * np.diff(v, axis=1)
                self._q_last[c] = v[:, -1].copy()
                total[c] += qinc
                if by_term:
                    parts["quantization"][c] = qinc
            if np.any(self.turn_on_bias_values_si[c] != 0):
                tb = (self.turn_on_bias_values_si[c] * self.dt_s)[:, None]
                total[c] += tb
                if by_term:
                    parts["turn_on_bias"][c] = tb
        if by_term:
            return total, parts
        return total

    def increment_pieces(self, n: int, z: np.ndarray | None = None) -> "IncrementPieces":
        """The next ``n`` samples' error as the pieces :meth:`increments` adds up, for a compiled
        loop to add itself: the same draws in the same order, so summing the pieces in the order
        of :class:`IncrementPieces` gives :meth:`increments` bit for bit.

        ``z`` (channels, runs, n), when given, receives the white noise's standard normals (a
        buffer reused from call to call).
        """
        from ._kernel import fill_standard_normal

        n = int(n)
        if n < 0 or n % self.bias_step:
            raise InputError(f"cannot draw {n} samples (a multiple of bias_step = {self.bias_step} is needed)")
        r, ch, rng = self.runs, len(self.models), self.rng
        if z is None or z.shape != (ch, r, n):
            z = np.empty((ch, r, n))
        pairs = [self._joint[c] or self._pairs[c] for c in range(ch)]
        bs = self.bias_step
        blocks = np.empty((ch, max([len(p) for p in pairs] + [1]), r, n // bs))
        has_q = [self._q[c] > 0 for c in range(ch)]
        full = np.empty((ch, r, n)) if any(has_q) else np.zeros((ch, 1, 1))
        has_tb = np.array([bool(np.any(self.turn_on_bias_values_si[c] != 0)) for c in range(ch)])
        has_white = np.zeros(ch, dtype=np.bool_)
        for c in range(ch):
            if self._white[c] > 0 and self._joint[c] is None:
                fill_standard_normal(rng, z[c])
                has_white[c] = True
            for i, (_, p) in enumerate(pairs[c]):
                # as _pair_step: each coarse step's angle spread evenly over its samples
                steps = self._pair_steps(c, i, p, n // bs)
                blocks[c, i] = steps * (1.0 / bs) if bs > 1 else steps
            if has_q[c]:
                v = np.concatenate([self._q_last[c][:, None], rng.standard_normal((r, n))], axis=1)
                full[c] = self._q[c] * np.diff(v, axis=1)
                self._q_last[c] = v[:, -1].copy()
        return IncrementPieces(z=z, scale=np.array([w if h else 0.0 for w, h in zip(self._white, has_white)]),
                               has_white=has_white, blocks=blocks,
                               pairs=np.array([len(p) for p in pairs], dtype=np.int64), bias_step=bs, full=full,
                               has_full=np.array(has_q, dtype=np.bool_),
                               turn_on=self.turn_on_bias_values_si * self.dt_s, has_turn_on=has_tb)

    def _pair_step(self, c: int, i: int, p: _Pair, n: int) -> np.ndarray:
        """Increments of one bias pair over n samples, advancing its state."""
        bs = self.bias_step
        if bs > 1:
            coarse = self._pair_steps(c, i, p, n // bs)
            return np.repeat(coarse * (1.0 / bs), bs, axis=-1)
        return self._pair_steps(c, i, p, n)

    def _pair_steps(self, c: int, i: int, p: _Pair, n: int) -> np.ndarray:
        """Angle of one bias pair over each of n of its steps, advancing its state."""
        z = self.rng.standard_normal((2, self.runs, n))
        inc = p.sqrt_qd[0, 0] * z[0]
        inc += p.sqrt_qd[0, 1] * z[1]
        if n == 0:
            return inc
        eb = p.sqrt_qd[1, 0] * z[0]
        eb += p.sqrt_qd[1, 1] * z[1]
        b0 = self._bias[c][i]
        # y[k] = b_{k+1} = phi b_k + eb_k; the step k integrates b_k
        y = _first_order(eb, p.phi, b0)
        inc[:, 0] += p.g * b0
        inc[:, 1:] += p.g * y[:, :-1]
        self._bias[c][i] = y[:, -1].copy()
        return inc

    def rates(self, n: int) -> np.ndarray:
        """The next ``n`` samples' error as mean rates over each period, (channels, runs, n) [unit]."""
        return self.increments(n) * self.sample_rate_hz


@dataclass(frozen=True)
class IncrementPieces:
    """What :meth:`NoiseGenerator.increment_pieces` draws, per channel c, run r and sample k: the
    increment is ``z[c, r, k] * scale[c]`` (0 without white noise), plus each of the ``pairs[c]``
    bias pairs' ``blocks[c, p, r, k // bias_step]``, plus ``full[c, r, k]`` (quantization) when
    ``has_full[c]``, plus ``turn_on[c, r]`` when ``has_turn_on[c]``, added in that order [unit*s]."""

    z: np.ndarray
    scale: np.ndarray
    has_white: np.ndarray
    blocks: np.ndarray
    pairs: np.ndarray
    bias_step: int
    full: np.ndarray
    has_full: np.ndarray
    turn_on: np.ndarray
    has_turn_on: np.ndarray


#: steps of a bias recursion done by a numpy loop over steps; longer ones by scipy's lfilter
_LOOP_STEPS = 64


def _first_order(x: np.ndarray, phi: float, b0: np.ndarray) -> np.ndarray:
    """y[k] = phi y[k-1] + x[k] along the last axis, y[-1] = b0: scipy's ``lfilter([1], [1, -phi],
    x, zi=phi b0)``, the same arithmetic (x + phi y, in that order). A Monte Carlo advances its
    biases a few coarse steps at a time, where a loop over steps is faster than importing
    scipy.signal (~1 s); long records use lfilter itself."""
    n = x.shape[-1]
    if n > _LOOP_STEPS:
        from scipy.signal import lfilter

        return lfilter([1.0], [1.0, -phi], x, axis=-1, zi=(phi * b0)[:, None])[0]
    y = np.empty_like(x)
    prev = b0
    for k in range(n):
        prev = y[..., k] = x[..., k] + phi * prev
    return y


def sensor_output(rate_si: np.ndarray, lsb_si: float | None = None, full_scale_si: float | None = None,
                  ) -> np.ndarray:
    """What a digital sensor reports for ``rate_si``: rounded to its LSB, clipped at full scale.

    ``full_scale_si`` is the largest magnitude it can report (the MPU6050's int16 registers give
    -32768 .. 32767 counts, i.e. [-FS, FS - 1 LSB] with FS = 32768 LSB; pass that FS). None: no
    quantization / no saturation.
    """
    x = np.asarray(rate_si, dtype=float)
    if lsb_si is not None:
        if not (lsb_si > 0 and math.isfinite(lsb_si)):
            raise ConfigError(f"the LSB must be a positive number, got {lsb_si!r}")
        counts = np.rint(x / lsb_si)
        if full_scale_si is not None:
            top = math.floor(full_scale_si / lsb_si + 1e-9)
            counts = np.clip(counts, -top, top - 1)
        return counts * lsb_si
    if full_scale_si is not None:
        return np.clip(x, -full_scale_si, full_scale_si)
    return x


def model_by_axis(models: Mapping[str, ErrorModel], kind: str = "gyro") -> list[ErrorModel]:
    """The x, y, z models of ``kind`` from a channel mapping; an InputError names a missing one."""
    missing = [f"{kind}_{a}" for a in "xyz" if f"{kind}_{a}" not in models]
    if missing:
        raise InputError(f"the model has no {', '.join(missing)} channel: a {kind} model of all three axes is needed")
    return [models[f"{kind}_{a}"] for a in "xyz"]
