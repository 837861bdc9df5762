"""Generalized least-squares fit of an Allan curve with the five IEEE 952 noise terms.

AVAR = 3Q^2/tau^2 + N^2/tau + (2 ln2/pi) B^2 + K^2 tau/3 + R^2 tau^2/2, fitted in Allan *variance*
with non-negative squared coefficients (IEEE Std 952-1997 Annex C; ``docs/theory.md`` §11.3). The
points are weighted by the full covariance of the estimates (their Greenhall variances and the
correlation of :mod:`inskit.allan.covariance`), not as independent points; terms the data do not
support are dropped by a likelihood-ratio criterion at 1 % (chi2 + 6.63 per term). The fit can be restricted to the taus
above the sensor's front end (:mod:`inskit.allan.frontend`), where the IEEE 952 terms govern, and
can carry the AVAR of periodic disturbances found in the samples' spectrum
(:mod:`inskit.allan.periodic`) as columns of their own, so that a sinusoid does not bend N into
its bump.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace
from typing import Optional

import numpy as np

from ._points import curve_points, nonnegative_lstsq
from .covariance import estimate_correlation, rate_spectrum
from .edf import edf_greenhall
from .periodic import line_avar
from .terms import (AVAR_BASIS, NO_POINTS, TERM_NAMES, DroppedTerm, FitResult, NoiseTerms, TermEstimate,
                    absent_term, term_units)

__all__ = ["TERM_PENALTY", "FOLLOW_RATIO", "fit_terms"]

#: the price of one term in chi2 (-2 ln L): 6.63, the 99 % point of chi-squared with one degree
#: of freedom, so a term is kept only when a likelihood-ratio test rejects the model without it at
#: 1 % (Akaike's 2 would keep a spurious term on one record in six, per term offered)
TERM_PENALTY = 6.63
#: a model follows its curve when model/measured ADEV stays within 1/FOLLOW_RATIO..FOLLOW_RATIO
FOLLOW_RATIO = 1.33
#: more points than this are thinned to a log grid before the fit (the covariance is n x n)
_MAX_POINTS = 120
_PASSES = 4
_TAIL = len(TERM_NAMES)  # the column of the front end's tail
#: a term holding less than this fraction of the AVAR at every fitted tau governs none of them
#: (it is never the larger part of the curve there) ...
_MIN_SHARE = 0.5
#: ... except bias instability, the flat bottom between N and K: where those two cross it shows
#: as the floor with a third of the AVAR
_MIN_SHARE_B = 1.0 / 3.0


#: the power-law exponent (fractional frequency) of each term's noise, for its edf (IEEE 952 C;
#: NIST SP 1065 Table 5): white angle = white PM, white rate = white FM, flicker FM, random-walk FM;
#: the ramp, a drift, is counted with the random walk
_MODEL_ALPHA = {"quantization": 2, "white": 0, "bias_instability": -1, "random_walk": -2, "ramp": -2}


def _min_share(col: int) -> float:
    return _MIN_SHARE_B if col == TERM_NAMES.index("bias_instability") else _MIN_SHARE


def _thin(tau, keep_per_decade=20):
    """Indices of at most about ``keep_per_decade`` points per decade (a dense user grid)."""
    if len(tau) <= _MAX_POINTS:
        return np.arange(len(tau))
    lt = np.log10(tau)
    cells = np.floor((lt - lt[0]) * keep_per_decade)
    _, first = np.unique(cells, return_index=True)
    return np.sort(first)


def _name(col: int) -> str:
    return TERM_NAMES[col] if col < _TAIL else ("front_end_tail" if col == _TAIL else "periodic")


class _Gls:
    """The whitened problem of one curve: design, data, and the covariance from a model."""

    def __init__(self, tau, v, rel_v, m, n_terms, t0, lowpass_pole, lines=(), alpha=None, overlapping=True):
        self.tau, self.v, self.rel_v = tau, v, rel_v
        self.m, self.n_terms, self.t0, self.pole = m, n_terms, t0, lowpass_pole
        self.alpha, self.overlapping = alpha, overlapping
        # the five terms, then the tail of a low-pass front end: AVAR = N^2/tau - N^2 c/tau^2,
        # then one column per periodic line (its AVAR per unit squared amplitude)
        line_cols = [line_avar(m, ln.frequency_hz, t0, ln.bin_hz) for ln in lines]
        self.full = np.column_stack([AVAR_BASIS[n](tau) for n in TERM_NAMES] + [-1.0 / tau**2] + line_cols)
        self.ncols = self.full.shape[1]

    def whitener(self, coef_all):
        model = self.full @ coef_all
        model = np.where(model > 0, model, self.v)
        spec = {n: c for n, c in zip(TERM_NAMES, coef_all)}  # the tail shapes no noise
        if not any(spec[n] > 0 for n in ("quantization", "white", "bias_instability", "random_walk")):
            spec["white"] = 1.0
        corr = estimate_correlation(self.m, self.n_terms,
                                    lambda nu: rate_spectrum(nu, spec, self.t0, self.pole))
        sd = self.rel_v * model
        cov = corr * np.outer(sd, sd)
        # a tiny ridge keeps the Cholesky factor of nearly collinear neighbours finite
        cov[np.diag_indices_from(cov)] *= 1.0 + 1e-6
        return np.linalg.cholesky(cov)

    def use_model_edf(self, coef_all) -> None:
        """Rescale the points' standard deviations to the noise the model says makes up each
        tau, instead of the one type identified from the samples at each tau: the lag-1
        identification of a few dozen clusters flips at random (white FM read as flicker PM
        gives 5 x the edf, an interval sqrt(5) too narrow), and one such point dominates chi2.
        The relative variance 2/edf of a point becomes the share-weighted mean of those of its
        terms' noise types (Greenhall's edf for each alpha, on one stretch of as many terms)."""
        if self.alpha is None:
            return
        parts = np.where(self.full[:, :_TAIL] * coef_all[None, :_TAIL] > 0,
                         self.full[:, :_TAIL] * coef_all[None, :_TAIL], 0.0)
        total = parts.sum(axis=1)
        if not np.any(total > 0):
            return
        scale = np.ones(len(self.tau))
        for i, (a_id, m, nt) in enumerate(zip(self.alpha, self.m, self.n_terms)):
            if not total[i] > 0:
                continue
            n_phase = int(nt + 2 * m)
            inv = sum(parts[i, c] / total[i] / edf_greenhall(_MODEL_ALPHA[TERM_NAMES[c]], int(m), n_phase,
                                                                self.overlapping)
                      for c in range(_TAIL) if parts[i, c] > 0)
            scale[i] = math.sqrt(edf_greenhall(int(a_id), int(m), n_phase, self.overlapping) * inv)
        self.rel_v = self.rel_v * scale

    def shares(self, cols, coef) -> np.ndarray:
        """The largest fraction of the model AVAR each column holds over the points."""
        parts = self.full[:, cols] * coef[None, :]
        total = np.sum(np.where(parts > 0, parts, 0.0), axis=1)
        return np.max(np.where(parts > 0, parts, 0.0) / np.maximum(total, 1e-300)[:, None], axis=0)

    def follows(self, cols, coef) -> bool:
        """Whether the model stays within FOLLOW_RATIO of the measured ADEV at every point where
        the point's own 2-sigma interval does not cover the gap."""
        model = self.full[:, cols] @ coef
        if np.any(model <= 0):
            return False
        gap = 0.5 * np.abs(np.log(model / self.v))
        return bool(np.all((gap <= math.log(FOLLOW_RATIO)) | (gap <= self.rel_v)))

    def solve(self, cols, chol=None, passes=0):
        """(coefficients of ``cols``, chi2, whitened design, the Cholesky factor used).

        Without ``chol`` the first weights are those of independent points weighted by the
        measured values; each of ``passes`` then rebuilds the covariance from the model."""
        if chol is None:
            w = 1.0 / (self.rel_v * self.v)
            coef = nonnegative_lstsq(self.full[:, cols] * w[:, None], self.v * w)
            passes = max(passes, 1)
        for i in range(passes):
            if i or chol is None:
                coef_all = np.zeros(self.ncols)
                coef_all[cols] = coef
                chol = self.whitener(coef_all)
            aw = np.linalg.solve(chol, self.full[:, cols])
            coef = nonnegative_lstsq(aw, np.linalg.solve(chol, self.v))
            coef_all = np.zeros(self.ncols)
            coef_all[cols] = coef
            chol = self.whitener(coef_all)
        aw = np.linalg.solve(chol, self.full[:, cols])
        vw = np.linalg.solve(chol, self.v)
        coef = nonnegative_lstsq(aw, vw)
        r = vw - aw @ coef
        return coef, float(r @ r), aw, chol


def _select(gls, offered, lines=()):
    """The subset of the ``offered`` columns the data support, with its coefficients.

    The ``lines`` columns (periodic disturbances) are in every subset, exempt from the share and
    positivity rules; once the terms are chosen, each line is kept only when leaving it out raises
    chi2 by more than :data:`TERM_PENALTY` (the terms' likelihood-ratio test at 1 %).

    The covariance is that of the model with every offered term; every subset is then solved
    under it. A subset counts when all its coefficients are positive and each of its terms holds
    at least half the model AVAR at some fitted tau (a third for B, the floor between N and K;
    IEEE 952's order: each term governs somewhere). Among those, the least AIC = chi2 + 2 (number of terms) wins, preferring subsets
    whose model follows the measured curve (:meth:`_Gls.follows`). The winner's covariance is
    then rebuilt from its own model and the solve repeated.

    Returns (columns, coefficients, chi2, whitened design, Cholesky factor, dropped terms).
    """
    lines = list(lines)
    if not offered:
        return [], np.zeros(0), float("nan"), None, None, []
    coef0, _, _, _ = gls.solve(offered + lines, None, passes=_PASSES)
    full0 = np.zeros(gls.ncols)
    full0[offered + lines] = coef0
    gls.use_model_edf(full0)
    _, _, _, chol = gls.solve(offered + lines, None, passes=2)
    best_with = {a: None for a in offered}   # the best score of a valid subset holding the term
    weak_share = {a: 0.0 for a in offered}
    positive = set()
    cands = []
    for size in range(1, len(offered) + 1):
        for cols in itertools.combinations(offered, size):
            cols = list(cols)
            if cols == [_TAIL]:
                continue
            coef, chi2, _, _ = gls.solve(cols + lines, chol=chol)
            full_coef = coef
            coef = coef[:len(cols)]
            if np.any(coef <= 0):
                continue
            positive.update(cols)
            share = gls.shares(cols + lines, full_coef)[:len(cols)]
            bad = [i for i, c in enumerate(cols) if c != _TAIL and share[i] < _min_share(c)]
            if bad:
                for i in bad:
                    weak_share[cols[i]] = max(weak_share[cols[i]], float(share[i]))
                continue
            aic = chi2 + TERM_PENALTY * len(cols)
            cands.append((not gls.follows(cols + lines, full_coef), aic, cols))
            for c in cols:
                if best_with[c] is None or aic < best_with[c]:
                    best_with[c] = aic
    if not cands:
        dropped = [DroppedTerm(_name(a), "zero_bound", "coefficient at the zero bound (not supported by the data)")
                   for a in offered]
        return [], np.zeros(0), float("nan"), None, chol, dropped
    cands.sort(key=lambda c: (c[0], c[1]))
    off, aic_best, active = cands[0]
    coef, chi2, aw, chol = gls.solve(active + lines, chol, passes=2)
    terms_part = coef[:len(active)]
    if np.any(terms_part <= 0):  # the model's own covariance can still push a term to the bound
        active = [a for a, c in zip(active, terms_part) if c > 0]
        coef, chi2, aw, chol = gls.solve(active + lines, chol)
    kept = list(lines)
    for ln in lines:  # a line the curve does not need is no disturbance of it
        if ln not in kept:
            continue
        trial = [x for x in kept if x != ln]
        _, chi2_without, _, _ = gls.solve(active + trial, chol)
        if chi2_without - chi2 <= TERM_PENALTY or coef[(active + kept).index(ln)] <= 0:
            kept = trial
            coef, chi2, aw, _ = gls.solve(active + kept, chol)
    active = active + kept
    dropped = []
    for a in offered:
        if a in active:
            continue
        if best_with[a] is not None:
            cost = best_with[a] - aic_best
            why = (f"not supported by the data: the best model with it scores {cost:.2g} worse (chi2 + "
                   f"{TERM_PENALTY:g} per term, a likelihood-ratio test at 1 %)")
            if off is False and cost < 0:
                why = "the models with it do not follow the measured curve within the ratio 1.33"
            dropped.append(DroppedTerm(_name(a), "not_significant", why))
        elif a in positive:
            dropped.append(DroppedTerm(_name(a), "out_of_order", (
                f"it governs no tau of the analysed range (at most {100 * weak_share[a]:.0f} % of the "
                "AVAR), so the order of IEEE 952 Annex C (Q, N, B, K, R along tau) rules it out")))
        else:
            dropped.append(DroppedTerm(_name(a), "zero_bound",
                                       "coefficient at the zero bound (not supported by the data)"))
    return active, coef, chi2, aw, chol, dropped


def fit_terms(curve, kind: str, *, tau_from_s: Optional[float] = None, lowpass_pole: float = 0.0,
              terms=TERM_NAMES, front_end_tail: bool = False, periodic=()) -> FitResult:
    """Generalized least-squares fit of the curve with the IEEE 952 terms.

    The model AVAR(tau) = 3Q^2/tau^2 + N^2/tau + (2 ln2/pi) B^2 + K^2 tau/3 + R^2 tau^2/2 is linear in
    the squared coefficients, constrained non-negative (Lawson-Hanson NNLS on the whitened
    design). The covariance of the AVAR estimates is C = D R D: D the standard deviation of each
    estimate, AVAR sqrt(2/edf) (chi-squared with the Greenhall edf), evaluated on the model rather
    than on the noisy measured values, the edf that of the noise types the model says make up each
    tau (2/edf the share-weighted mean of its terms', :meth:`_Gls.use_model_edf`) rather than the
    type identified at that tau; R the correlation of overlapping estimates
    from the spectrum of the current model (:func:`inskit.allan.covariance.estimate_correlation`).
    The model and C are iterated five times. The fit then minimises (v - A c)^T C^-1 (v - A c):
    a generalized least squares, so chi2 is a real goodness of fit (reduced chi2 about 1 for a
    right model) and the sigmas are honest for correlated points.

    Rule for keeping terms (:func:`_select`): every subset of the offered terms is solved under
    the covariance of the full model; a subset is valid when its coefficients are all positive and
    each of its terms holds at least half the model AVAR at some fitted tau (a third for B, the
    floor where N and K cross; IEEE 952 Annex C: the terms govern in turn along tau). The valid
    subset of least chi2 + 6.63 per term wins (an information criterion whose price per term is the 1 % point of
    chi-squared with one degree of freedom: a term stays only when a likelihood-ratio test
    rejects the model without it at 1 %; -2 ln L of the Gaussian GLS is chi2 plus a constant),
    preferring subsets whose model follows the measured ADEV within :data:`FOLLOW_RATIO` at every
    point whose own 2-sigma interval does not reach the model. A term left out is
    ``zero_bound`` (positive in no subset), ``out_of_order`` (it governs no tau) or
    ``not_significant`` (the best model with it scores worse).

    Uncertainty: 1-sigma of each squared coefficient from (A^T C^-1 A)^-1, multiplied by
    sqrt(reduced chi2) when that exceeds 1, propagated to the coefficient as sigma/(2 sqrt(c)).

    Parameters
    ----------
    curve : AllanCurve
        Single-channel curve, ADEV in rad/s (gyro) or m/s^2 (accel).
    kind : {"gyro", "accel"}
    tau_from_s : float, optional
        Fit only the points at and above this tau [s] (the range above the front end).
    lowpass_pole : float
        Pole phi of a first-order low-pass front end shaping the white noise in the covariance
        (0: none).
    terms : sequence of str
        The terms offered to the fit (default all five).
    front_end_tail : bool
        Offer the fit the tail of a low-pass front end, AVAR = N^2/tau (1 - c/tau): above a few
        filter time constants every low-pass leaves white noise short of N^2/tau by N^2 c/tau^2
        (c = D/2 for a moving average of D seconds, 3T/2 for a first-order filter of time
        constant T; docs/theory.md §11.1). It is a property of the front end, not of the sensor's
        noise: it is reported as ``FitResult.front_end_tail_s`` (c in s) and left out of the
        terms and the model.
    periodic : sequence of PeriodicLine
        Spectral lines of the samples (:func:`inskit.allan.periodic.find_periodic_lines`). Each
        is a column a^2 sin^4(pi f tau0 m)/(m^2 sin^2(pi f tau0)) in every subset of terms, kept
        when leaving it out raises chi2 by more than :data:`TERM_PENALTY`; the kept ones, with the
        fitted amplitude a, are ``FitResult.periodic``. They are a disturbance of the curve, not
        a noise term: left out of the terms and the model.

    Examples
    --------
    >>> import numpy as np
    >>> from inskit import allan_deviation, fit_terms
    >>> rate_rad_s = np.random.default_rng(1).normal(0.0, 0.01, 100_000)  # N = 1e-3 rad/s/sqrt(Hz)
    >>> fit = fit_terms(allan_deviation(rate_rad_s, 100.0), "gyro")
    >>> round(fit.terms.white.value / 1e-3, 1)
    1.0
    """
    units = term_units(kind)
    tau, y, _, s, _ = curve_points(curve)
    m_all = np.asarray(curve.m, dtype=float)
    nt_all = np.asarray(curve.n_terms, dtype=float)
    # the point selection of curve_points, repeated on the integer arrays
    order = {float(t): i for i, t in enumerate(np.asarray(curve.tau_s, dtype=float))}
    idx = np.array([order[float(t)] for t in tau], dtype=int)
    keep = np.ones(len(tau), bool) if tau_from_s is None else tau >= tau_from_s * (1 - 1e-9)
    tau, y, s, idx = tau[keep], y[keep], s[keep], idx[keep]
    sel = _thin(tau)
    tau, y, s, idx = tau[sel], y[sel], s[sel], idx[sel]
    if len(tau) < 2:
        code, why = ("no_points", NO_POINTS) if len(tau) == 0 else \
            ("too_short", f"only one usable tau ({tau[0]:.3g} s); the fit needs two or more")
        absent = {n: absent_term(n, units[n], code, why) for n in TERM_NAMES}
        return FitResult(terms=NoiseTerms(method="fit", **absent), chi2=float("nan"), dof=0,
                         reduced_chi2=float("nan"), tau_from_s=float("nan"), tau_to_s=float("nan"),
                         dropped=tuple(DroppedTerm(n, code, why) for n in TERM_NAMES))
    # AVAR is linear in the squared coefficients, so the fit runs in units of the curve's median
    # ADEV: exp(2 ln ADEV) would overflow above 1e154 and lose digits below 1e-154 (any unit)
    shift = float(np.median(y))
    v = np.exp(2.0 * (y - shift))
    rel_v = 2.0 * s  # relative std of AVAR = 2 x relative std of ADEV = sqrt(2/edf)
    t0 = 1.0 / float(curve.sample_rate_hz)
    # a line needs points of its own: with too few, the strongest ones only (they come sorted),
    # so that a model of two terms and the lines keeps four degrees of freedom
    periodic = tuple(periodic)[:max(len(tau) - 6, 0)]
    alpha = getattr(curve, "alpha", None)
    alpha = None if alpha is None else np.asarray(alpha, dtype=float).reshape(-1)[idx]
    gls = _Gls(tau, v, rel_v, m_all[idx], nt_all[idx], t0, lowpass_pole, periodic, alpha=alpha,
               overlapping=bool(getattr(curve, "overlapping", True)))
    active = [TERM_NAMES.index(n) for n in terms] + ([_TAIL] if front_end_tail else [])
    line_cols = [_TAIL + 1 + j for j in range(len(periodic))]
    dropped: list[DroppedTerm] = [DroppedTerm(n, "not_fitted", "not offered to the fit")
                                  for n in TERM_NAMES if n not in terms]
    active, coef, chi2, aw, chol, more = _select(gls, active, line_cols)
    dropped.extend(more)
    values = dict.fromkeys(TERM_NAMES)
    dof = len(tau) - len(active)
    if active:
        try:
            cov = np.linalg.inv(aw.T @ aw)
        except np.linalg.LinAlgError:
            cov = np.linalg.pinv(aw.T @ aw)
        infl = math.sqrt(chi2 / dof) if dof > 0 and chi2 > dof else 1.0
        sig = np.sqrt(np.clip(np.diag(cov), 0, None)) * infl
        for a, c, sg in zip(active, coef, sig):
            if a >= _TAIL:
                continue
            val = math.sqrt(c)
            values[TERM_NAMES[a]] = (val * math.exp(shift), float(sg / (2.0 * val)) * math.exp(shift))
    else:
        if chol is None:
            chol = gls.whitener(np.zeros(gls.ncols))
        vw = np.linalg.solve(chol, v)
        chi2, dof = float(vw @ vw), len(tau)
    why_dropped = {d.term: d for d in dropped}
    out = {}
    for n in TERM_NAMES:
        if values[n] is None:
            d = why_dropped.get(n, DroppedTerm(n, "not_fitted", "not fitted"))
            out[n] = absent_term(n, units[n], d.code, "dropped from the fit: " + d.reason)
        else:
            out[n] = TermEstimate(name=n, value=values[n][0], unit=units[n], sigma=values[n][1],
                                  tau_s=None, reason=None)
    red = chi2 / dof if dof > 0 else float("nan")
    tail = None
    if _TAIL in active and values["white"] is not None:
        tail = float(coef[active.index(_TAIL)]) / (values["white"][0] * math.exp(-shift)) ** 2
    kept_lines = tuple(replace(periodic[a - _TAIL - 1], amplitude_si=math.sqrt(float(coef[i])) * math.exp(shift))
                       for i, a in enumerate(active) if a > _TAIL and coef[i] > 0)
    return FitResult(terms=NoiseTerms(method="fit", **out), chi2=chi2, dof=int(dof), reduced_chi2=red,
                     tau_from_s=float(tau[0]), tau_to_s=float(tau[-1]),
                     dropped=tuple(d for d in dropped if d.term in TERM_NAMES), front_end_tail_s=tail,
                     periodic=kept_lines)
