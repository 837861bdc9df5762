"""The IEEE 952 noise terms: their names, units and closed forms, and the result types of the
noise identification (slope regions, term estimates, the fit).

This is the bottom of the noise identification: :mod:`inskit.allan.graphical` (slope regions and
the graphical read-off), :mod:`inskit.allan.fit` (the weighted fit) and :mod:`inskit.allan.advice`
(record-length guidance) import from here and never from each other upwards.

AVAR of the five terms (IEEE Std 952-1997 Annex C; ``docs/theory.md``), tau in s:
AVAR = 3Q^2/tau^2 + N^2/tau + (2 ln2/pi) B^2 + K^2 tau/3 + R^2 tau^2/2.

An absent term carries a machine ``code`` (one of :data:`REASON_CODES`) for programs to branch on
and a ``reason`` in words for people; programs must not parse the words.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

from .._frozen import ValueEquality
from ..errors import ConfigError

__all__ = [
    "AVAR_BASIS", "BI_FACTOR", "DroppedTerm", "FitResult", "NO_POINTS", "NoiseTerms", "RATE_UNITS", "REASON_CODES",
    "SlopeRegion", "TERM_NAMES", "TERM_UNITS", "TermEstimate", "absent_term", "term_units",
]

TERM_NAMES = ("quantization", "white", "bias_instability", "random_walk", "ramp")
#: the SI rate unit of each sensor kind (the unit of its ADEV and of bias instability)
RATE_UNITS = {"gyro": "rad/s", "accel": "m/s^2"}
TERM_UNITS = {
    "gyro": {"quantization": "rad", "white": "rad/s/sqrt(Hz)", "bias_instability": "rad/s",
             "random_walk": "rad/s^2/sqrt(Hz)", "ramp": "rad/s^2"},
    "accel": {"quantization": "m/s", "white": "m/s^2/sqrt(Hz)", "bias_instability": "m/s^2",
              "random_walk": "m/s^3/sqrt(Hz)", "ramp": "m/s^3"},
}
#: sqrt(2 ln2 / pi): ADEV of the bias-instability plateau per unit B (IEEE 952 C.3).
BI_FACTOR = math.sqrt(2.0 * math.log(2.0) / math.pi)
#: AVAR per unit squared coefficient of each term, as a function of tau [s] (IEEE 952 Annex C):
#: the one copy of these closed forms, used by the fit, the error model and the plot.
AVAR_BASIS = {
    "quantization": lambda t: 3.0 / t**2,
    "white": lambda t: 1.0 / t,
    # t**0: a constant with the shape (and array type) of t
    "bias_instability": lambda t: BI_FACTOR**2 * t**0,
    "random_walk": lambda t: t / 3.0,
    "ramp": lambda t: t**2 / 2.0,
}

#: Why a term is absent (``TermEstimate.code``, ``DroppedTerm.code``): code -> meaning.
REASON_CODES = {
    "no_points": "the Allan curve has fewer than two finite positive points (constant or empty channel)",
    "no_region": "no region of the term's nominal slope on the curve",
    "region_outside": "the region given lies outside the curve's taus",
    "no_minimum": "the curve's minimum is its last point: no interior minimum in the analysed taus",
    "still_falling": "the curve is still falling at its longest tau: the minimum lies beyond it",
    "minimum_below_range": "the curve rises from its shortest tau: the minimum lies below it",
    "out_of_order": ("the term's region (or minimum) lies where IEEE 952 Annex C's order along tau "
                     "(Q, N, B, K, R) rules that term out, e.g. a -1 region after the white region"),
    "too_short": "too few usable taus for the fit",
    "zero_bound": "the fitted coefficient sits at the zero bound (not supported by the data)",
    "not_significant": "the fitted coefficient is not significant at 2 sigma",
    "not_fitted": "the term was not fitted",
}


#: the words of reason code "no_points"
NO_POINTS = "the Allan curve has fewer than two finite positive points (constant or empty channel?)"


def _check_code(code: Optional[str]) -> None:
    if code is not None and code not in REASON_CODES:
        raise ValueError(f"unknown reason code {code!r}; known: {sorted(REASON_CODES)}")


@dataclass(frozen=True, eq=False)
class SlopeRegion(ValueEquality):
    """A run of adjacent taus whose log-log slope is near one nominal value.

    ``slope`` and ``slope_sigma`` are the weighted least-squares slope of log ADEV on log tau over
    the region and its 1-sigma (from the intervals; optimistic, as adjacent overlapping points are
    correlated). ``tau_from_s``/``tau_to_s`` are the first and last tau [s] of the region.
    """

    nominal_slope: float
    slope: float
    slope_sigma: float
    tau_from_s: float
    tau_to_s: float
    n_points: int


@dataclass(frozen=True, eq=False)
class TermEstimate(ValueEquality):
    """One noise coefficient. ``value`` None means absent; ``code`` and ``reason`` say why.

    Attributes
    ----------
    name : str
        One of :data:`TERM_NAMES`.
    value : float or None
        The coefficient in ``unit``.
    unit : str
        SI unit of the coefficient (:data:`TERM_UNITS`).
    sigma : float or None
        1-sigma uncertainty of ``value`` in ``unit``.
    tau_s : float or None
        The tau [s] it was read at (graphical), None for a fitted value.
    reason : str or None
        Why the term is absent, in words (or a note on a present one).
    code : str or None
        Why the term is absent, as a key of :data:`REASON_CODES`; None for a present term.
    region : SlopeRegion or None
        The slope region a graphical read-off used: the line's region for Q, N, K, R, the flat
        region that gave tau1 for B when there was one; None for fitted and absent terms.
    """

    name: str
    value: Optional[float]
    unit: str
    sigma: Optional[float]
    tau_s: Optional[float]
    reason: Optional[str]
    code: Optional[str] = None
    region: Optional[SlopeRegion] = None

    def __post_init__(self) -> None:
        _check_code(self.code)


@dataclass(frozen=True, eq=False)
class NoiseTerms(ValueEquality):
    """The five IEEE 952 terms of one channel, by one ``method`` ("graphical" or "fit")."""

    method: str
    quantization: TermEstimate
    white: TermEstimate
    bias_instability: TermEstimate
    random_walk: TermEstimate
    ramp: TermEstimate

    def __iter__(self):
        return iter(tuple(getattr(self, n) for n in TERM_NAMES))


@dataclass(frozen=True, eq=False)
class DroppedTerm(ValueEquality):
    """A term the fit left out: its ``term`` name, the ``code`` (:data:`REASON_CODES`) and the
    ``reason`` in words."""

    term: str
    code: str
    reason: str

    def __post_init__(self) -> None:
        _check_code(self.code)


@dataclass(frozen=True, eq=False)
class FitResult(ValueEquality):
    """The weighted fit of the whole curve; ``dropped`` lists the terms left out, in order."""

    terms: NoiseTerms
    chi2: float
    dof: int
    reduced_chi2: float
    tau_from_s: float
    tau_to_s: float
    dropped: tuple[DroppedTerm, ...]
    #: c [s] of a low-pass front end's tail N^2/tau (1 - c/tau) when the fit was offered it
    front_end_tail_s: Optional[float] = None
    #: the periodic disturbances the fit kept (``PeriodicLine``, amplitude as fitted); not terms
    periodic: tuple = ()


def term_units(kind: str) -> dict:
    """The unit of each term for a sensor ``kind`` ("gyro" or "accel")."""
    try:
        return TERM_UNITS[kind]
    except KeyError:
        raise ConfigError(f"unknown sensor kind {kind!r}; choose from 'gyro', 'accel'") from None


def absent_term(name: str, unit: str, code: str, reason: str, tau_s=None) -> TermEstimate:
    """An absent term with its reason code and words."""
    return TermEstimate(name=name, value=None, unit=unit, sigma=None, tau_s=tau_s, reason=reason,
                        code=code)
