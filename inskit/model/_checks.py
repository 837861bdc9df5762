"""What a model's numbers may be: checked once where they enter (a constructor or a report).

Two levels. A constructor (``ErrorModel``, ``GaussMarkov``, ``ImuErrorModel``) refuses what can
never be a model: a value of the wrong type, NaN, infinity, a negative density, a correlation
time of zero. A report read from a file is held to more (:func:`document_number`): a number in a
document is a JSON/YAML number (or a numeric string, as YAML 1.1 reads ``1e-05``), never a bool,
NaN or Infinity (``null`` is how a document says "absent"), and it must lie in the range a real
sensor can produce, so that an edited or damaged report is refused with its key named instead of
giving overflowing or meaningless filter files.

Plausibility bounds (generous on purpose, like ``inskit.io.plausible``): every coefficient of a
gyro at most :data:`inskit.io.plausible.GYRO_LIMIT_RAD_S` in its SI unit, of an accelerometer at
most ``ACCEL_LIMIT_M_S2`` (no sensor's noise exceeds its own full scale); a Gauss-Markov
correlation time within :data:`CORRELATION_TIME_S` (from a nanosecond, far below any IMU's sample
period, to 1e12 s, some 30,000 years); a sample rate within ``inskit.io.plausible.RATE_HZ``.
"""

from __future__ import annotations

import math
import numbers

from ..errors import InputError
from ..io.plausible import ACCEL_LIMIT_M_S2, GYRO_LIMIT_RAD_S, RATE_HZ

__all__ = ["CORRELATION_TIME_S", "COEFFICIENT_LIMIT", "RATE_HZ", "document_number", "real", "what_failed"]

#: the largest magnitude of any coefficient of a channel of each kind, in its SI unit
COEFFICIENT_LIMIT = {"gyro": GYRO_LIMIT_RAD_S, "accel": ACCEL_LIMIT_M_S2}
#: plausible Gauss-Markov correlation times [s]
CORRELATION_TIME_S = (1e-9, 1e12)


def real(value, where: str, *, positive: bool = False, allow_nan: bool = False) -> float:
    """``value`` as a float if it is a real number (not a bool, not text) that is finite and
    >= 0 (> 0 with ``positive``); NaN passes only with ``allow_nan`` (an unknown bound)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(f"{where} must be a number, got {value!r} ({type(value).__name__})")
    v = float(value)
    if math.isnan(v) and allow_nan:
        return v
    if not math.isfinite(v) or v < 0 or (positive and v == 0):
        need = "a finite number > 0" if positive else "a finite number >= 0"
        raise InputError(f"{where} must be {need}, got {value!r}")
    return v


def document_number(value, where: str, *, lo: float, hi: float, unit: str, lo_open: bool = False,
                    null: float | None = None) -> float:
    """A number read from a report: ``lo <= value <= hi`` (``lo < value`` with ``lo_open``).

    ``null`` is what a JSON/YAML null stands for (None: null is refused). A numeric string is
    read as its number (YAML 1.1 reads ``1e-05`` as text).
    """
    if value is None:
        if null is None:
            raise InputError(f"{where}: a number in {unit} is needed here, got null")
        return null
    if isinstance(value, str):
        try:
            v = float(value.strip())
        except ValueError:
            raise InputError(f"{where}: expected a number in {unit}, got the text {value!r}") from None
    elif isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(f"{where}: expected a number in {unit}, got {value!r} ({type(value).__name__})")
    else:
        v = float(value)
    if math.isnan(v) or math.isinf(v):
        raise InputError(f"{where}: {value!r} is not a value (an absent value is written null)")
    if v < lo or (lo_open and v == lo) or v > hi:
        low = f"> {lo:g}" if lo_open else f">= {lo:g}"
        raise InputError(f"{where}: {value!r} {unit} is out of range (valid {low} and <= {hi:g} {unit})")
    return v


def what_failed(exc: Exception) -> str:
    """A malformed block's fault in words: the missing key, or the wrong kind of value."""
    if isinstance(exc, KeyError):
        return f"missing key {exc.args[0]!r}" if exc.args else "a key is missing"
    return f"a value of the wrong kind ({exc})"
