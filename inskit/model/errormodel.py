"""The error model a filter uses, built from the noise terms: white + Gauss-Markov + random walk.

Per channel the rate error is e(t) = N w0(t) + sum_i b_i(t) + r(t), with unit white noises w_j
(E[w(t) w(s)] = delta(t - s)), first-order Gauss-Markov biases b_i' = -b_i/T_i + sigma_i sqrt(2/T_i) w_i
(stationary std sigma_i, docs/theory.md §4), and a random walk r' = K w_r. Quantization (white *angle*
noise, Q) has no finite state-space form; it is kept as a number and in :meth:`ErrorModel.adev`.

Bias instability to Gauss-Markov (the choice, docs/theory.md §4.3 option 1, peak matching as IEEE 952 C.6):
the GM whose ADEV peak sits at the measured minimum tau1 with the height of the bias part of the
curve there (the measured AVAR minus the white, random-walk and quantization terms at tau1). The
peak constants are not hard-coded: :func:`gm_peak_constants` finds u* = tau_peak/T and
ADEV_peak/sigma from the closed form (1.8926 and 0.6174, docs/theory.md §4.2). One GM peaks and falls
again (slope -1/2) while flicker stays flat; if the single GM does not follow the curve within its
intervals (:func:`check_model`), a bank of GMs one half decade apart in T is fitted instead
(non-negative least squares on the bias part of the AVAR; the closed form is linear in sigma_i^2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
from scipy.special import ndtri  # the normal quantile (scipy.stats.norm.ppf), light to import

from ..allan._points import nonnegative_lstsq
from ..allan.fit import FOLLOW_RATIO
from ..allan.terms import AVAR_BASIS, BI_FACTOR, RATE_UNITS, TERM_UNITS
from .._frozen import ValueEquality
from ..docfile import json_number as _num, quantity
from ..errors import ConfigError, InputError
from ..limits import COEFFICIENT_LIMIT, CORRELATION_TIME_S
from ._checks import document_number, real, what_failed
from ._departure import departures, model_spectrum
from .discrete import van_loan
from .statespace import AxisBlocks, axis_blocks

__all__ = ["BASIS_CODES", "CurveEnd", "FOLLOW_RATIO", "ErrorModel", "GaussMarkov", "ModelCheck", "avar_gauss_markov",
           "check_model",
           "gm_peak_constants", "model_from_terms"]


@dataclass(frozen=True)
class GaussMarkov:
    """First-order Gauss-Markov bias b' = -b/T + q w (w unit white noise).

    Attributes
    ----------
    sigma_si : float
        Stationary standard deviation, in the channel's SI rate unit (rad/s or m/s^2).
    correlation_time_s : float
        Correlation time T [s].
    """

    sigma_si: float
    correlation_time_s: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "sigma_si", real(self.sigma_si, "GaussMarkov sigma_si"))
        object.__setattr__(self, "correlation_time_s",
                           real(self.correlation_time_s, "GaussMarkov correlation_time_s [s]", positive=True))

    @property
    def driving_density_si(self) -> float:
        """q = sigma sqrt(2/T) [rate unit/sqrt(s)], the density of the white noise driving the GM
        (stationary variance q^2 T / 2 = sigma^2; docs/theory.md, Gauss-Markov process)."""
        return self.sigma_si * math.sqrt(2.0 / self.correlation_time_s)

    def to_dict(self, rate_unit: str) -> dict:
        return {"sigma": quantity(self.sigma_si, rate_unit),
                "correlation_time_s": _num(self.correlation_time_s)}

    @classmethod
    def from_dict(cls, d: dict, *, kind: str = "gyro", where: str = "gauss_markov") -> "GaussMarkov":
        """From a report's block; the numbers held to what a sensor can have (``_checks``)."""
        unit = RATE_UNITS[kind]
        return cls(sigma_si=document_number(d["sigma"]["value"], f"{where}.sigma.value", lo=0.0, lo_open=True,
                                            hi=COEFFICIENT_LIMIT[kind], unit=unit),
                   correlation_time_s=document_number(d["correlation_time_s"], f"{where}.correlation_time_s",
                                                      lo=CORRELATION_TIME_S[0], hi=CORRELATION_TIME_S[1],
                                                      unit="s"))


def avar_gauss_markov(tau_s, sigma: float, correlation_time_s: float) -> np.ndarray:
    """Allan variance of a first-order GM, (sigma^2 T/tau^2)[2 tau - T (3 - 4e^-u + e^-2u)], u = tau/T.

    docs/theory.md §4.1 (IEEE 952 C.6). For u < 1e-2 the bracket is replaced by its series
    2u^3/3 - u^4/2 + 7u^5/30 (times T) to avoid cancellation (relative error < 1e-6).
    """
    tau = np.asarray(tau_s, dtype=float)
    t = float(correlation_time_s)
    u = tau / t
    small = u < 1e-2
    us = np.where(small, u, 1.0)
    ul = np.where(small, 1.0, u)
    br_small = 2 * us**3 / 3 - us**4 / 2 + 7 * us**5 / 30
    br_large = 2 * ul - (3 - 4 * np.exp(-ul) + np.exp(-2 * ul))
    br = np.where(small, br_small, br_large)
    return sigma**2 * br / u**2


@lru_cache(maxsize=1)
def gm_peak_constants() -> tuple[float, float]:
    """(u*, ADEV_peak / sigma) of a first-order GM from the closed form (docs/theory.md §4.2)."""
    from scipy.optimize import minimize_scalar  # here: scipy.optimize costs ~0.5 s to import

    res = minimize_scalar(lambda lu: -avar_gauss_markov(math.exp(lu), 1.0, 1.0),
                          bracket=(-1.0, 0.5, 2.0), tol=1e-12)
    u = math.exp(res.x)
    return u, math.sqrt(-res.fun)



#: how each part of a model was derived (machine codes; the words are in ``ErrorModel.basis``)
BASIS_CODES = ("white_fit", "white_graphical", "no_white", "random_walk_fit", "random_walk_graphical",
               "no_random_walk", "quantization_fit", "quantization_graphical", "gm_peak_matched",
               "gm_bank", "bias_unmatched", "no_curve", "gm_folded_into_white")


@dataclass(frozen=True, eq=False)
class ErrorModel(ValueEquality):
    """The per-channel error model for a filter: white + Gauss-Markov biases + random walk.

    Names ending in ``_si`` are in the channel's SI rate unit ``rate_unit`` (rad/s for a gyro,
    m/s^2 for an accelerometer); densities follow IEEE Std 952 (two-sided, docs/conventions.md).

    Attributes
    ----------
    kind : {"gyro", "accel"}
    rate_unit : str
        ``"rad/s"`` or ``"m/s^2"``.
    white_si_per_sqrt_hz : float
        N [rate unit/sqrt(Hz)]: ADEV N/sqrt(tau) (angle/velocity random walk).
    gauss_markov : tuple of GaussMarkov
        First-order Gauss-Markov biases (bias instability), possibly a bank.
    random_walk_si_per_s_per_sqrt_hz : float
        K [rate unit/s/sqrt(Hz)]: ADEV K sqrt(tau/3) (rate/acceleration random walk); 0 if absent.
    quantization_si_s : float
        Q [rate unit * s, i.e. rad or m/s]: ADEV sqrt(3) Q/tau; 0 if none. White *angle* noise,
        so not a state of :meth:`state_space`.
    basis : str
        How the numbers were derived, in words.
    basis_codes : tuple of str
        The same as machine codes (:data:`BASIS_CODES`), for code that branches on it.
    tau_min_s, tau_max_s : float
        The tau range [s] of the curve the model was derived from (above the sensor's front end);
        outside it the model is an extrapolation (NaN when unknown).
    follows_curve : bool or None
        Whether the model's closed-form ADEV follows the measured curve over that range within
        the ratio 0.75-1.33 (:attr:`ModelCheck.follows`); None when not known (older reports).
    unmodelled : str
        What the curve holds that no term of the model represents (a periodic disturbance,
        :mod:`inskit.model.disturbance`), in words; empty when nothing. Exporters warn on it.

    Models are values: ``==`` compares every field (NaN tau bounds equal) and equal models hash
    alike.
    """

    kind: str
    rate_unit: str
    white_si_per_sqrt_hz: float
    gauss_markov: tuple[GaussMarkov, ...]
    random_walk_si_per_s_per_sqrt_hz: float
    quantization_si_s: float
    basis: str = ""
    basis_codes: tuple[str, ...] = ()
    tau_min_s: float = math.nan
    tau_max_s: float = math.nan
    follows_curve: bool | None = None
    unmodelled: str = ""

    def __post_init__(self) -> None:
        # every field checked where a model is made, so no stage downstream meets NaN or a text
        if self.kind not in RATE_UNITS:
            raise InputError(f"ErrorModel kind must be 'gyro' or 'accel', got {self.kind!r}")
        if self.rate_unit != RATE_UNITS[self.kind]:
            raise InputError(f"ErrorModel rate_unit of a {self.kind} is {RATE_UNITS[self.kind]!r}, "
                             f"got {self.rate_unit!r}")
        for name in ("white_si_per_sqrt_hz", "random_walk_si_per_s_per_sqrt_hz", "quantization_si_s"):
            object.__setattr__(self, name, real(getattr(self, name), f"ErrorModel {name}"))
        gms = self.gauss_markov
        if isinstance(gms, GaussMarkov) or not isinstance(gms, (tuple, list)) or \
                not all(isinstance(g, GaussMarkov) for g in gms):
            raise InputError(f"ErrorModel gauss_markov must be a tuple of GaussMarkov, got {gms!r}")
        object.__setattr__(self, "gauss_markov", tuple(gms))
        if isinstance(self.basis_codes, str) or not all(isinstance(c, str) for c in self.basis_codes):
            raise InputError(f"ErrorModel basis_codes must be a tuple of str, got {self.basis_codes!r}")
        object.__setattr__(self, "basis_codes", tuple(self.basis_codes))
        lo = real(self.tau_min_s, "ErrorModel tau_min_s [s]", positive=True, allow_nan=True)
        hi = real(self.tau_max_s, "ErrorModel tau_max_s [s]", positive=True, allow_nan=True)
        if lo > hi:  # False when either is NaN (unknown)
            raise InputError(f"ErrorModel tau range {lo:g} .. {hi:g} s: tau_min_s exceeds tau_max_s")
        object.__setattr__(self, "tau_min_s", lo)
        object.__setattr__(self, "tau_max_s", hi)
        if self.follows_curve is not None and not isinstance(self.follows_curve, bool):
            raise InputError(f"ErrorModel follows_curve must be true, false or null, got {self.follows_curve!r}")
        if not isinstance(self.unmodelled, str):
            raise InputError(f"ErrorModel unmodelled must be text, got {self.unmodelled!r}")

    @property
    def noise_free(self) -> bool:
        """True when no term is left (no white, Gauss-Markov, random walk or quantization): a
        filter or a drift simulation given this model would treat the sensor as perfect."""
        return not (self.white_si_per_sqrt_hz > 0 or self.gauss_markov
                    or self.random_walk_si_per_s_per_sqrt_hz > 0 or self.quantization_si_s > 0)

    @property
    def units(self) -> dict:
        """Unit of each coefficient: white, gauss_markov sigma, random_walk, quantization."""
        u = TERM_UNITS[self.kind]
        return {"white": u["white"], "gauss_markov_sigma": self.rate_unit,
                "random_walk": u["random_walk"], "quantization": u["quantization"]}

    def to_dict(self) -> dict:
        """The report's ``channels.<name>.model`` block; every number with its unit."""
        u = self.units
        return {
            "kind": self.kind,
            "rate_unit": self.rate_unit,
            "basis": self.basis,
            "basis_codes": list(self.basis_codes),
            "white_density": quantity(self.white_si_per_sqrt_hz, u["white"]),
            "gauss_markov": [gm.to_dict(self.rate_unit) for gm in self.gauss_markov],
            "random_walk_density": quantity(self.random_walk_si_per_s_per_sqrt_hz, u["random_walk"]),
            "quantization": quantity(self.quantization_si_s, u["quantization"]),
            "tau_min_s": _num(self.tau_min_s),
            "tau_max_s": _num(self.tau_max_s),
            "follows_measured_curve": self.follows_curve,
            "unmodelled": self.unmodelled or None,
        }

    @classmethod
    def from_dict(cls, d: dict, *, kind: str | None = None, where: str = "model") -> "ErrorModel":
        """Inverse of :meth:`to_dict`. ``kind`` is needed for reports written before ``kind`` was
        in the block (it is the channel's kind); units in the block are checked, not assumed."""
        try:
            kind = d.get("kind", kind)
            if kind not in RATE_UNITS:
                raise InputError(f"{where}: unknown sensor kind {kind!r}")
            u = TERM_UNITS[kind]
            for key, unit in (("white_density", u["white"]), ("random_walk_density", u["random_walk"]),
                              ("quantization", u["quantization"])):
                if d[key]["unit"] != unit:
                    raise InputError(f"{where}: {key} is in {d[key]['unit']!r}, expected {unit!r}")
            if not isinstance(d["gauss_markov"], list):
                raise InputError(f"{where}: gauss_markov must be a list of terms, got {d['gauss_markov']!r}")
            for gm in d["gauss_markov"]:
                if gm["sigma"]["unit"] != RATE_UNITS[kind]:
                    raise InputError(f"{where}: gauss_markov sigma in {gm['sigma']['unit']!r}, "
                                     f"expected {RATE_UNITS[kind]!r}")
            if d.get("rate_unit", RATE_UNITS[kind]) != RATE_UNITS[kind]:
                raise InputError(f"{where}: rate_unit {d['rate_unit']!r}, expected {RATE_UNITS[kind]!r} "
                                 f"for a {kind}")
            lim = COEFFICIENT_LIMIT[kind]
            # null = absent = 0 for a term; null = unknown (NaN) for a tau bound
            val = lambda key: document_number(d[key]["value"], f"{where}.{key}.value", lo=0.0,  # noqa: E731
                                              hi=lim, unit=u[key.replace("_density", "")], null=0.0)
            bound = lambda key: document_number(d.get(key), f"{where}.{key}", lo=0.0, lo_open=True,  # noqa: E731
                                                hi=CORRELATION_TIME_S[1], unit="s", null=math.nan)
            codes = d.get("basis_codes", [])
            if not isinstance(codes, list) or not all(isinstance(c, str) for c in codes):
                raise InputError(f"{where}.basis_codes: expected a list of codes, got {codes!r}")
            return cls(kind=kind, rate_unit=RATE_UNITS[kind], white_si_per_sqrt_hz=val("white_density"),
                       gauss_markov=tuple(GaussMarkov.from_dict(g, kind=kind, where=f"{where}.gauss_markov[{i}]")
                                          for i, g in enumerate(d["gauss_markov"])),
                       random_walk_si_per_s_per_sqrt_hz=val("random_walk_density"),
                       quantization_si_s=val("quantization"), basis=str(d.get("basis", "")),
                       basis_codes=tuple(codes), tau_min_s=bound("tau_min_s"),
                       tau_max_s=bound("tau_max_s"), follows_curve=d.get("follows_measured_curve"),
                       unmodelled=str(d.get("unmodelled") or ""))
        except InputError as exc:
            if str(exc).startswith(where):
                raise
            raise InputError(f"{where}: {exc}") from None  # a constructor's check, located
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise InputError(f"{where}: malformed model block ({what_failed(exc)})") from None

    def avar(self, tau_s) -> np.ndarray:
        """Closed-form Allan variance: the sum of the terms' variances (docs/theory.md §3 table, §4)."""
        try:
            tau = np.asarray(tau_s, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"ErrorModel.avar: tau_s must be numbers of seconds, got {tau_s!r}") from None
        bad = ~(tau > 0)
        if np.any(bad):
            raise InputError(f"ErrorModel.avar: tau_s must be positive, got {float(tau[bad].flat[0]):g} s")
        v = (self.white_si_per_sqrt_hz**2 * AVAR_BASIS["white"](tau)
             + self.random_walk_si_per_s_per_sqrt_hz**2 * AVAR_BASIS["random_walk"](tau)
             + self.quantization_si_s**2 * AVAR_BASIS["quantization"](tau))
        for gm in self.gauss_markov:
            v = v + avar_gauss_markov(tau, gm.sigma_si, gm.correlation_time_s)
        return v

    def adev(self, tau_s) -> np.ndarray:
        """Closed-form Allan deviation [rate unit] at ``tau_s`` [s]."""
        return np.sqrt(self.avar(tau_s))

    def blocks(self, *, turn_on_state: bool = False) -> AxisBlocks:
        """This channel's error states (:func:`inskit.model.statespace.axis_blocks`): the one
        builder the filter configuration, the drift simulation and the checks use."""
        return axis_blocks(self.white_si_per_sqrt_hz,
                           [(gm.sigma_si, gm.correlation_time_s) for gm in self.gauss_markov],
                           self.random_walk_si_per_s_per_sqrt_hz, quantization_si_s=self.quantization_si_s,
                           turn_on_state=turn_on_state)

    def discretize(self, dt_s: float, *, with_angle: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Transition matrix and process-noise covariance of the error states over ``dt_s`` [s].

        States: the Gauss-Markov biases, then the random walk (if K > 0); with ``with_angle`` the
        angle (velocity) error first, driven by the biases and N. Van Loan 1978
        (:func:`inskit.model.discrete.van_loan`); Q is not a state (white angle noise,
        :mod:`inskit.model.attitude`).

        Returns
        -------
        Phi, Qd : ndarray
        """
        f, g, qc, _ = self.blocks().matrices(with_angle=with_angle)
        return van_loan(f, g, qc, dt_s)

    def state_space(self) -> "control.StateSpace":
        """Shaping filter (python-control): inputs are unit white noises, the output is the rate error.

        Inputs, in order: w0 (white, D = N), one per GM (B = sigma sqrt(2/T)), then w_r if K > 0.
        States: the GM biases, then the random walk. Quantization is left out (white angle noise
        is not a proper finite-dimensional rate process). :meth:`AxisBlocks.state_space
        <inskit.model.statespace.AxisBlocks.state_space>` of :meth:`blocks`.
        """
        return self.blocks().state_space()


@dataclass(frozen=True)
class ModelCheck:
    """How well a model's closed-form ADEV follows a measured curve.

    ``worst_ratio`` is max over the analysed taus of max(model/measured, measured/model), at
    ``tau_at_worst_s``; ``fraction_within`` the fraction of taus where the model lies inside
    [adev_low, adev_high]; ``within`` is True when the model lies within 2 sigma (of ln ADEV, from
    the interval) of the measured point at no fewer than 75 % of the taus.

    Why that rule: the points of an overlapping ADEV curve are strongly correlated, so a single
    realization wanders off its expectation over whole stretches of tau. In a seeded Monte Carlo of
    2-h white + Gauss-Markov logs (12 seeds), the *true* model was within 1 sigma at only 46-79 %
    of the taus and its worst point reached 6.3 sigma, but it was within 2 sigma at 81-100 % of
    them; models 20 % off in N or 2 x off in the GM sigma scored 15-62 %.

    ``follows`` is the plainer rule a user can check on the plot: the model stays within a ratio
    of :data:`FOLLOW_RATIO` (0.75-1.33) of the measured ADEV at every analysed tau, except where
    the measured curve itself is known worse than that: a point whose 2-sigma interval in ln ADEV
    reaches the model, or a run of adjacent points outside both whose joint distance from the
    model, with the correlation of overlapping estimates, is not significant at 1 %
    (:mod:`inskit.model._departure`). ``departures`` lists those runs, significant or not.
    """

    worst_ratio: float
    tau_at_worst_s: float
    fraction_within: float
    within: bool
    follows: bool = False
    departures: tuple = ()


def _usable_mask(curve):
    tau = np.asarray(curve.tau_s, dtype=float)
    adev = np.asarray(curve.adev, dtype=float)
    if adev.ndim != 1:
        raise InputError("the model takes a single-channel curve; use curve.channel(i)")
    low, high = np.asarray(curve.adev_low, float), np.asarray(curve.adev_high, float)
    return np.isfinite(adev) & (adev > 0) & (tau > 0) & np.isfinite(low) & np.isfinite(high) & (high > low)


def _usable(curve):
    ok = _usable_mask(curve)
    tau = np.asarray(curve.tau_s, dtype=float)
    adev = np.asarray(curve.adev, dtype=float)
    low, high = np.asarray(curve.adev_low, float), np.asarray(curve.adev_high, float)
    z = ndtri(0.5 + 0.5 * float(curve.confidence))
    s_log = (np.log(high[ok]) - np.log(np.maximum(low[ok], 1e-300))) / (2 * z)
    return tau[ok], adev[ok], low[ok], high[ok], s_log


@dataclass(frozen=True)
class CurveEnd:
    """The measured ADEV at the longest usable tau of a channel's curve, with its upper limit.

    What bounds a random walk the recording did not resolve: K sqrt(tau/3) (IEEE Std 952-1997
    Annex C) cannot exceed the upper confidence limit of the measured ADEV at the longest tau, so
    K_upper = ADEV_high(tau_max) sqrt(3/tau_max) (:attr:`random_walk_upper_bound`).

    Attributes
    ----------
    tau_s : float
        The longest usable tau [s] (the model's ``tau_max_s``).
    adev_si, adev_high_si : float
        Measured ADEV there and the upper limit of its interval [rate unit].
    confidence : float
        The interval's confidence level.
    """

    tau_s: float
    adev_si: float
    adev_high_si: float
    confidence: float

    @property
    def random_walk_upper_bound(self) -> float:
        """K_upper = ADEV_high(tau_max) sqrt(3/tau_max) [rate unit/s/sqrt(Hz)]."""
        return self.adev_high_si * math.sqrt(3.0 / self.tau_s)


def curve_end(curve) -> CurveEnd | None:
    """The :class:`CurveEnd` of a single-channel curve (anything with ``tau_s``, ``adev``,
    ``adev_low``, ``adev_high``, ``confidence``), None when it has no usable point."""
    tau, adev, _, high, _ = _usable(curve)
    if len(tau) == 0:
        return None
    return CurveEnd(tau_s=float(tau[-1]), adev_si=float(adev[-1]), adev_high_si=float(high[-1]),
                    confidence=float(curve.confidence))


def check_model(model: ErrorModel, curve, *, extra_avar=None) -> ModelCheck:
    """Compare ``model.adev`` with a single-channel measured curve over its usable taus.

    ``extra_avar`` (tau [s] -> AVAR), when given, is added to the model's AVAR: a disturbance the
    model leaves out (a periodic line, :mod:`inskit.allan.periodic`), to ask whether the model
    and the disturbance together explain the curve.

    Examples
    --------
    >>> import numpy as np
    >>> from inskit import ErrorModel, allan_deviation, check_model
    >>> rate_rad_s = np.random.default_rng(1).normal(0.0, 0.01, 100_000)
    >>> curve = allan_deviation(rate_rad_s, 100.0)
    >>> model = ErrorModel(kind="gyro", rate_unit="rad/s", white_si_per_sqrt_hz=1e-3, gauss_markov=(),
    ...                    random_walk_si_per_s_per_sqrt_hz=0.0, quantization_si_s=0.0)
    >>> bool(0.75 < check_model(model, curve).worst_ratio < 1.33)  # the closed form follows the curve
    True
    """
    tau, adev, low, high, s_log = _usable(curve)
    if len(tau) == 0:
        return ModelCheck(worst_ratio=float("nan"), tau_at_worst_s=float("nan"), fraction_within=0.0,
                          within=False)
    mod = model.adev(tau) if extra_avar is None else np.sqrt(model.avar(tau) + extra_avar(tau))
    with np.errstate(divide="ignore"):  # an empty model (all terms absent) is infinitely off
        ratio = np.maximum(mod / adev, adev / mod)
        log_err = np.abs(np.log(mod / adev))
    k = int(np.argmax(ratio))
    inside = (mod >= low) & (mod <= high)
    frac = float(np.mean(inside))
    frac_2sigma = float(np.mean(log_err <= 2.0 * s_log))
    off = (ratio > FOLLOW_RATIO) & (log_err > 2.0 * s_log)
    runs = ()
    # a curve read back without its averaging factors (a plain table) is judged point by point
    if off.any() and np.all(np.isfinite(mod)) and np.all(mod > 0) and hasattr(curve, "n_terms"):
        keep = _usable_mask(curve)
        t0 = 1.0 / float(curve.sample_rate_hz)
        runs = departures(tau, off, np.log(mod / adev), s_log, np.asarray(curve.m, float)[keep],
                          np.asarray(curve.n_terms, float)[keep], model_spectrum(model, t0))
        follows = not any(d.significant for d in runs)
    else:
        follows = not bool(off.any())
    return ModelCheck(worst_ratio=float(ratio[k]), tau_at_worst_s=float(tau[k]), fraction_within=frac,
                      within=bool(frac_2sigma >= 0.75), follows=follows, departures=runs)


#: the fit's reason codes that mean it did not judge a term (so the read-off may answer)
_FIT_SILENT = ("not_fitted", "no_points", "too_short")


def _pick(fit_term, graphical_term):
    """The fitted value when the fit kept the term; the graphical one only when the fit did not
    judge it (not offered, too few points): a term the fit weighed and dropped (not significant,
    out of IEEE 952's order, at the zero bound) is not brought back by a slope read off the same
    curve, whose -1 or +1/2 stretch is then a bump of another process (a periodic disturbance, a
    front end), not the term."""
    if fit_term.value is not None:
        return fit_term.value, "fit"
    if graphical_term.value is not None and fit_term.code in _FIT_SILENT:
        return graphical_term.value, "graphical"
    return None, None


def _gm_bank(tau, avar, s_log, fixed_avar, min_correlation_time_s=0.0):
    """Non-negative fit of GMs, T one half decade apart, to the AVAR left by the fixed terms.

    The variance of each AVAR point is that of the whole estimate, 2 AVAR^2/edf (= (2 s_log AVAR)^2),
    reweighted with the model value as in the noise fit.
    """
    u_star, _ = gm_peak_constants()
    # below the shortest tau a GM is indistinguishable from white noise (N = sigma sqrt(2T)), and
    # well beyond the longest it is a random walk: keep T from tau_min to sqrt(10) tau_max/u*
    lo, hi = math.log10(max(tau[0], min_correlation_time_s)), math.log10(tau[-1] / u_star) + 0.5
    ts = 10 ** np.arange(math.ceil(lo * 2) / 2, hi + 0.25, 0.5)
    if ts.size == 0:  # a curve spanning well under half a decade can hold no grid T at all
        return ()
    design = np.column_stack([avar_gauss_markov(tau, 1.0, t) for t in ts])
    model = avar.copy()
    coef = np.zeros(len(ts))
    for _ in range(6):
        sig = 2 * s_log * np.maximum(model, 1e-300)
        coef = nonnegative_lstsq(design / sig[:, None], (avar - fixed_avar) / sig)
        model = fixed_avar + design @ coef
    return tuple(GaussMarkov(sigma_si=float(math.sqrt(c)), correlation_time_s=float(t))
                 for c, t in zip(coef, ts) if c > 0)


def model_from_terms(graphical, fit, curve, kind: str, *, min_correlation_time_s: float = 0.0) -> ErrorModel:
    """The filter error model of one channel from its graphical and fitted terms.

    White density N and random-walk density K (0 if absent) come from the fit when it kept them
    (the fit separates overlapping terms), else from the graphical read-off; so does Q. Bias
    instability becomes a Gauss-Markov by peak matching at the measured minimum tau1 (module
    docstring); if that single GM fails :func:`check_model`, a half-decade GM bank is fitted and
    kept when it follows the curve better.

    Parameters
    ----------
    graphical : NoiseTerms
    fit : FitResult
    curve : AllanCurve
        Single channel, ADEV in rad/s (gyro) or m/s^2 (accel).
    kind : {"gyro", "accel"}
    min_correlation_time_s : float
        No Gauss-Markov term decorrelates faster than this [s] (the pipeline passes 20 sample
        periods): a faster one is the sensor's front end, not a bias; a peak-matched GM below it
        is folded into the white density it looks like above its T (N^2 + 2 sigma^2 T,
        docs/theory.md §4) and the GM bank starts at it.

    Returns
    -------
    ErrorModel
        With ``basis_codes`` saying how each part was derived and ``tau_min_s``/``tau_max_s`` the
        usable tau range of ``curve``.

    Examples
    --------
    >>> import numpy as np
    >>> from inskit import allan_deviation, fit_terms, graphical_terms, model_from_terms
    >>> rate_rad_s = np.random.default_rng(1).normal(0.0, 0.01, 100_000)
    >>> curve = allan_deviation(rate_rad_s, 100.0)
    >>> model = model_from_terms(graphical_terms(curve, "gyro"), fit_terms(curve, "gyro"), curve, "gyro")
    >>> round(model.white_si_per_sqrt_hz / 1e-3, 1), model.gauss_markov
    (1.0, ())
    """
    if kind not in RATE_UNITS:
        raise ConfigError(f"unknown sensor kind {kind!r}; choose from 'gyro', 'accel'")
    rate_unit = RATE_UNITS[kind]
    tau, adev, _, _, s_log = _usable(curve)
    if len(tau) == 0:
        # the taus the curve was computed at still bound the model: a NaN range would fail later
        # in any code that evaluates the model at tau_max (export, simulate)
        grid = np.asarray(curve.tau_s, dtype=float)
        grid = grid[np.isfinite(grid) & (grid > 0)]
        lo, hi = (float(grid.min()), float(grid.max())) if grid.size else (math.nan, math.nan)
        return ErrorModel(kind=kind, rate_unit=rate_unit, white_si_per_sqrt_hz=0.0, gauss_markov=(),
                          random_walk_si_per_s_per_sqrt_hz=0.0, quantization_si_s=0.0,
                          basis="no usable Allan curve (constant or empty channel?): no model",
                          basis_codes=("no_curve",), tau_min_s=lo, tau_max_s=hi)
    n, n_src = _pick(fit.terms.white, graphical.white)
    k, k_src = _pick(fit.terms.random_walk, graphical.random_walk)
    q, q_src = _pick(fit.terms.quantization, graphical.quantization)
    n, k, q = n or 0.0, k or 0.0, q or 0.0
    # (code, words) pairs: the words are for people, the codes for code (no phrase matching)
    parts = [(f"white_{n_src}", f"white N from the {n_src}") if n_src else ("no_white", "no white term"),
             (f"random_walk_{k_src}", f"random walk K from the {k_src}") if k_src
             else ("no_random_walk", "no random walk (K = 0)")]
    if q_src:
        parts.append((f"quantization_{q_src}", f"quantization Q from the {q_src} (not in the state space)"))
    base = ErrorModel(kind=kind, rate_unit=rate_unit, white_si_per_sqrt_hz=float(n), gauss_markov=(),
                      random_walk_si_per_s_per_sqrt_hz=float(k), quantization_si_s=float(q),
                      tau_min_s=float(tau[0]), tau_max_s=float(tau[-1]))
    gm_part = None
    gms: tuple[GaussMarkov, ...] = ()
    bi = graphical.bias_instability
    if bi.value is not None:
        u_star, peak_ratio = gm_peak_constants()
        i = int(np.argmin(np.abs(np.log(tau / bi.tau_s))))
        bias_part = adev[i] ** 2 - base.avar(tau[i])
        if bias_part <= 0 and fit.terms.bias_instability.value is not None:
            bias_part = (BI_FACTOR * fit.terms.bias_instability.value) ** 2
        t_gm = float(bi.tau_s / u_star)
        if bias_part > 0 and t_gm < min_correlation_time_s:
            sig = math.sqrt(bias_part) / peak_ratio
            n = math.sqrt(n**2 + 2.0 * sig**2 * t_gm)
            base = replace(base, white_si_per_sqrt_hz=float(n))
            gm_part = ("gm_folded_into_white",
                       f"the minimum at tau1 = {bi.tau_s:.3g} s would give a Gauss-Markov of T = {t_gm:.3g} s, "
                       f"under {min_correlation_time_s:.3g} s (20 samples): front end, folded into N")
        elif bias_part > 0:
            gms = (GaussMarkov(sigma_si=float(math.sqrt(bias_part) / peak_ratio),
                               correlation_time_s=t_gm),)
            gm_part = ("gm_peak_matched",
                       f"one Gauss-Markov peak-matched to the bias part of the minimum at tau1 = "
                       f"{bi.tau_s:.3g} s (T = tau1/{u_star:.4f}, sigma = peak/{peak_ratio:.4f})")
    elif fit.terms.bias_instability.value is not None:
        gm_part = ("bias_unmatched", "bias instability fitted but no interior minimum to peak-match a "
                   "Gauss-Markov to")

    def build(gm_terms, bias_part_words):
        ps = parts + ([bias_part_words] if bias_part_words else [])
        return replace(base, gauss_markov=gm_terms, basis="; ".join(w for _, w in ps),
                       basis_codes=tuple(c for c, _ in ps))

    model = build(gms, gm_part)
    need_bank = (bi.value is not None or fit.terms.bias_instability.value is not None)
    single = check_model(model, curve) if need_bank else None
    # the bank is tried wherever the single GM leaves a point outside the ratio bound and its own
    # interval (any departure run, significant or not): a choice between candidates, not a verdict
    if single is not None and not (single.within and not single.departures):
        bank = _gm_bank(tau, adev**2, s_log, base.avar(tau), min_correlation_time_s)
        if bank:
            trial = build(bank, ("gm_bank", f"{len(bank)} Gauss-Markov terms (T half a decade apart) "
                                 "fitted by non-negative least squares to the bias part of the AVAR, "
                                 "as one GM did not follow the curve within its intervals"))
            if check_model(trial, curve).worst_ratio < single.worst_ratio:
                model = trial
    return model
