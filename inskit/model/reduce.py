"""The bias model a filter uses: a deliberate choice, with the price of the choice stated.

A characterization may keep a bank of Gauss-Markov (GM) terms plus a rate random walk K. A
filter often wants fewer states (one per axis), so :func:`reduce_bias` turns the model's bias
part into one of

``bank``
    the model as fitted (every GM, and K if resolved);
``gm+rw``
    one GM, plus K when the model resolved one (K kept as it is);
``gm``
    one GM, standing for every bias term (K folded in);
``random-walk``
    one random walk K, standing for every bias term.

A reduction keeps N and Q and picks the parameters of the new bias part that minimize the worst
relative error of the whole channel's Allan deviation over a tau range (minimax of
|ln ADEV_reduced/ADEV_model| on a log grid of 200 taus): by default the range the model was fitted
on (``tau_min_s`` to ``tau_max_s``), the only range where the data vouch for the model. The report
says the worst relative ADEV error and where it falls; the closed forms are IEEE Std 952-1997
Annex C (white, random walk, quantization) and C.6 (Gauss-Markov), as ``ErrorModel.avar``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import minimize, minimize_scalar

from ..errors import ConfigError
from .errormodel import ErrorModel, GaussMarkov

__all__ = ["BIAS_MODELS", "ReductionReport", "reduce_bias"]

#: the bias-model choices, in the order the CLI lists them
BIAS_MODELS = ("gm", "random-walk", "gm+rw", "bank")
_GRID_POINTS = 200


@dataclass(frozen=True)
class ReductionReport:
    """What a bias-model reduction cost, in Allan deviation.

    Attributes
    ----------
    choice : str
        One of :data:`BIAS_MODELS`.
    adev_max_rel_error : float
        max over the grid of |ADEV_reduced / ADEV_model - 1| (0 when nothing was reduced).
    tau_at_max_s : float
        Where that worst error falls [s] (nan when nothing was reduced).
    tau_min_s, tau_max_s : float
        The tau range the reduction was fitted and judged on [s].
    description : str
        What was kept, replaced and left out, in words.
    """

    choice: str
    adev_max_rel_error: float
    tau_at_max_s: float
    tau_min_s: float
    tau_max_s: float
    description: str

    def to_dict(self) -> dict:
        return {"choice": self.choice,
                "adev_max_rel_error": {"value": self.adev_max_rel_error, "unit": "1"},
                "tau_at_max_s": self.tau_at_max_s if math.isfinite(self.tau_at_max_s) else None,
                "tau_min_s": self.tau_min_s,
                "tau_max_s": self.tau_max_s, "description": self.description}


def _range(model: ErrorModel, tau_range_s) -> tuple[float, float]:
    if tau_range_s is None:
        lo, hi = float(model.tau_min_s), float(model.tau_max_s)
        where = "the model's fitted range"
    else:
        try:
            lo, hi = (float(v) for v in tau_range_s)
        except (TypeError, ValueError):
            raise ConfigError(f"tau_range_s must be two numbers (tau_min_s, tau_max_s), got {tau_range_s!r}") from None
        where = "the asked range"
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise ConfigError(f"the tau range for a bias reduction ({where}) must satisfy 0 < tau_min < tau_max, "
                          f"got {lo!r} .. {hi!r} s")
    return lo, hi


def _worst(reduced: ErrorModel, full_adev: np.ndarray, tau: np.ndarray) -> tuple[float, float]:
    rel = np.abs(reduced.adev(tau) / full_adev - 1.0)
    k = int(np.argmax(rel))
    return float(rel[k]), float(tau[k])


def _fit_rw(base: ErrorModel, full_adev, tau) -> float:
    """K minimizing max |ln(ADEV_reduced/ADEV_model)|, base holding N and Q only."""
    def cost(log_k):
        trial = replace(base, random_walk_si_per_s_per_sqrt_hz=math.exp(log_k))
        return float(np.max(np.abs(np.log(trial.adev(tau) / full_adev))))

    # K^2 tau/3 reaching the model's AVAR somewhere in the range bounds K from above; the lower
    # bound is far below any value that changes the curve
    k_hi = float(np.max(full_adev * np.sqrt(3.0 / tau))) * 10.0
    res = minimize_scalar(cost, bounds=(math.log(k_hi) - 40.0, math.log(k_hi)), method="bounded",
                          options={"xatol": 1e-6})
    return math.exp(float(res.x))


def _fit_gm(base: ErrorModel, full_adev, tau, starts) -> GaussMarkov:
    """One GM (sigma, T) minimizing max |ln ADEV ratio|; Nelder-Mead from each start, best kept."""
    def cost(p):
        s, t = math.exp(p[0]), math.exp(p[1])
        trial = replace(base, gauss_markov=(GaussMarkov(sigma_si=s, correlation_time_s=t),))
        return float(np.max(np.abs(np.log(trial.adev(tau) / full_adev))))

    best = None
    for s0, t0 in starts:
        res = minimize(cost, x0=[math.log(s0), math.log(t0)], method="Nelder-Mead",
                       options={"xatol": 1e-7, "fatol": 1e-9, "maxiter": 2000})
        if best is None or res.fun < best.fun:
            best = res
    return GaussMarkov(sigma_si=float(math.exp(best.x[0])), correlation_time_s=float(math.exp(best.x[1])))


def _gm_starts(model: ErrorModel, tau_lo: float, tau_hi: float, full_adev, tau):
    starts = [(gm.sigma_si, gm.correlation_time_s) for gm in model.gauss_markov if gm.sigma_si > 0]
    if model.random_walk_si_per_s_per_sqrt_hz > 0:
        # a GM with T well past the range looks like the random walk K there: sigma = K sqrt(T/2)
        t = 10.0 * tau_hi
        starts.append((model.random_walk_si_per_s_per_sqrt_hz * math.sqrt(t / 2.0), t))
    if not starts:
        starts.append((float(np.min(full_adev)), math.sqrt(tau_lo * tau_hi)))
    return starts


def reduce_bias(model: ErrorModel, choice: str, tau_range_s=None) -> tuple[ErrorModel, ReductionReport]:
    """The channel's error model with its bias part reduced to ``choice`` (module docstring).

    Parameters
    ----------
    model : ErrorModel
    choice : {"gm", "random-walk", "gm+rw", "bank"}
    tau_range_s : (float, float), optional
        Range [s] to fit and judge the reduction on; default the model's ``tau_min_s``,
        ``tau_max_s``.

    Returns
    -------
    ErrorModel
        Same N, Q, units; the new bias terms; ``basis`` extended with what was done.
    ReductionReport

    Raises
    ------
    ConfigError
        Unknown choice, a bad tau range, or a model with no bias term to reduce (no GM, K = 0),
        for every choice but ``bank``.
    """
    if choice not in BIAS_MODELS:
        raise ConfigError(f"unknown bias model {choice!r}; choose from {', '.join(BIAS_MODELS)}")
    lo, hi = _range(model, tau_range_s)
    gms = tuple(model.gauss_markov)
    k = float(model.random_walk_si_per_s_per_sqrt_hz)
    unit = model.rate_unit
    if choice == "bank":
        what = (f"bias model as fitted: {len(gms)} Gauss-Markov term(s)"
                + (f" and random walk K = {k:.4g} {unit}/s/sqrt(Hz)" if k > 0 else ", no random walk"))
        return model, ReductionReport(choice, 0.0, float("nan"), lo, hi, what)
    if not gms and k == 0.0:
        raise ConfigError(f"the {model.kind} model has no bias term (no Gauss-Markov, no random walk) "
                          f"to build a {choice!r} bias model from")
    # nothing to reduce: the model already has the asked shape
    if ((choice == "random-walk" and not gms) or (choice == "gm" and len(gms) == 1 and k == 0.0)
            or (choice == "gm+rw" and len(gms) <= 1)):
        return model, ReductionReport(choice, 0.0, float("nan"), lo, hi,
                                      f"the model already is a {choice!r} bias model; nothing reduced")
    tau = np.logspace(math.log10(lo), math.log10(hi), _GRID_POINTS)
    full = model.adev(tau)
    base = replace(model, gauss_markov=(), random_walk_si_per_s_per_sqrt_hz=0.0)
    before = (f"{len(gms)} Gauss-Markov term(s)" + (f" + random walk K = {k:.4g}" if k > 0 else ""))
    if choice == "random-walk":
        k_eq = _fit_rw(base, full, tau)
        reduced = replace(base, random_walk_si_per_s_per_sqrt_hz=k_eq)
        what = (f"{before} replaced by one random walk K = {k_eq:.4g} {unit}/s/sqrt(Hz), fitted over "
                f"tau {lo:.3g}..{hi:.3g} s (minimax ADEV error)")
    else:
        keep_k = choice == "gm+rw"
        fixed = replace(base, random_walk_si_per_s_per_sqrt_hz=k if keep_k else 0.0)
        gm = _fit_gm(fixed, full, tau, _gm_starts(model, lo, hi, full, tau))
        reduced = replace(fixed, gauss_markov=(gm,))
        what = (f"{before} replaced by one Gauss-Markov sigma = {gm.sigma_si:.4g} {unit}, "
                f"T = {gm.correlation_time_s:.4g} s" + (" (random walk K kept)" if keep_k and k > 0 else "")
                + f", fitted over tau {lo:.3g}..{hi:.3g} s (minimax ADEV error)")
    err, tau_at = _worst(reduced, full, tau)
    what += f"; worst ADEV error {100 * err:.2f} % at tau = {tau_at:.3g} s"
    reduced = replace(reduced, basis=f"{model.basis}; bias reduced ({choice}): {what}")
    return reduced, ReductionReport(choice, err, tau_at, lo, hi, what)
