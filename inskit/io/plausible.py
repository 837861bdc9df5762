"""What can be an IMU recording: rates, stamp resolution and values a sensor can produce.

A file that passes the format checks can still be wrong in a way no later stage can see: stamps
in milliseconds under a ``t_s`` header (a 200 Hz log read as 0.2 Hz for 33 hours), stamps printed
with too few digits to tell samples apart, one value of 1e308. These checks run once per reader,
before the time base is decided, and refuse with one line that says what to pass instead.

The bounds themselves live in :mod:`inskit.limits` (model and sim check against them too).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError, InputError, TimestampError
from ..limits import rate_range_hz

__all__ = ["SPIKE_STEPS", "check_nominal_rate",
           "check_stamps", "check_values", "out_of_place", "stamp_spikes"]

_UNITS = (("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9))


def check_nominal_rate(rate_hz, where: str, what: str = "sample_rate_hz",
                       sensor: str | None = None) -> float | None:
    """A given rate [Hz] (an option or a file's ``Fs`` line) is a finite plausible number."""
    if rate_hz is None:
        return None
    try:
        rate = float(rate_hz)
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: {what} must be a number of Hz, got {rate_hz!r}") from None
    lo, hi = rate_range_hz(sensor)
    if not (math.isfinite(rate) and lo <= rate <= hi):
        raise ConfigError(f"{where}: {what} = {rate_hz!r} Hz cannot be an IMU's output rate "
                          f"(valid {lo:g} to {hi:g} Hz{' for ' + sensor if sensor else ''})")
    return rate


def check_stamps(t_s: np.ndarray, where: str, *, unit_told: bool, column: str,
                 sensor: str | None = None) -> None:
    """Refuse stamps whose rate cannot be an IMU's (a wrong unit) or whose resolution is
    coarser than the sample period (too few digits printed).

    Parameters
    ----------
    t_s : array
        The stamps converted to seconds with the unit the column claims.
    unit_told : bool
        The user stated the unit (``time_unit=``): the rate check is then theirs to make.
    column : str
        The time column's name, for the message.
    """
    t = np.asarray(t_s, dtype=np.float64)
    t = t[np.isfinite(t)]
    if t.size < 3:
        return
    d = np.diff(t)
    pos = d[d > 0]
    if pos.size == 0:
        return  # the time-base policy says what is wrong with stamps that never advance
    span = float(t.max() - t.min())
    period = span / (t.size - 1)  # by count: right whatever the stamps' resolution
    if not period > 0:
        return
    rate = 1.0 / period
    lo, hi = rate_range_hz(sensor)
    if not unit_told and not lo <= rate <= hi:
        fits = [u for u, f in _UNITS if lo <= rate / (f / _scale_of(column)) <= hi]
        if not fits:
            hint = "check the time column"
        elif _names_unit(column):  # a unit in the name wins over an option: rename it
            hint = f"if the column holds {fits[0]}, name it t_{fits[0]}"
        else:
            hint = (f"if the column holds {fits[0]}, say time_unit={fits[0]!r} "
                    f"or name it t_{fits[0]}")
        raise TimestampError(
            f"{where}: the stamps of column {column!r} give {rate:.4g} Hz over {span:.4g} s, "
            f"which cannot be an IMU (valid {lo:g} to {hi:g} Hz): a wrong time unit? {hint}; "
            "if they really are in the unit the header says, give time_unit=")
    quantum = float(np.min(pos))
    if np.count_nonzero(d == 0) and quantum > 1.5 * period:
        raise TimestampError(
            f"{where}: the stamps of column {column!r} advance in steps of {quantum:.6g} s, "
            f"coarser than the sample period {period:.6g} s ({rate:.4g} Hz): they were written "
            "with too few digits to place each sample; write more digits, or ignore them "
            "(timestamps='ignore') and give sample_rate_hz")


def _names_unit(column: str) -> bool:
    return any(column.lower().endswith("_" + u) for u, _ in _UNITS)


def _scale_of(column: str) -> float:
    """The factor to seconds that the column's name claims (1 when it names no unit)."""
    low = column.lower()
    for u, f in _UNITS:
        if low.endswith("_" + u):
            return f
    return 1.0


def check_values(values: np.ndarray | None, limit: float, kind: str, where: str,
                 label=None) -> None:
    """Refuse a finite value beyond any sensor's range, naming the first sample (and line)."""
    if values is None:
        return
    with np.errstate(invalid="ignore"):
        bad = np.abs(values) > limit
    if bad.any():
        rows = np.flatnonzero(bad.any(axis=1) if bad.ndim == 2 else bad)
        r = int(rows[0])
        v = values[r][bad[r]][0] if bad.ndim == 2 else values[r]
        at = label(r) if label is not None else f"sample index {r}"
        unit = "rad/s" if kind == "gyro" else "m/s^2"
        err = InputError(f"{where}: {at}: {kind} value {v:.6g} {unit} is beyond any sensor's "
                         f"range (|value| <= {limit:g} {unit}); {rows.size} such row(s): a "
                         "damaged row or a wrong unit")
        err.sample_index = r
        raise err


#: a stamp this many median steps away from where its two neighbours put it is damaged
SPIKE_STEPS = 50.0


def median_step(t_s: np.ndarray) -> float | None:
    """The median of the positive finite steps of ``t_s`` [s] (None when there is none): the
    step :func:`stamp_spikes` and :func:`out_of_place` judge by, computed once for both."""
    with np.errstate(invalid="ignore"):
        d = np.diff(np.asarray(t_s, dtype=np.float64))
        pos = d[np.isfinite(d) & (d > 0)]
    return float(np.median(pos)) if pos.size else None


def stamp_spikes(t_s: np.ndarray, step: float | None = None) -> np.ndarray:
    """Mask of single records whose stamp is implausible against their neighbours.

    Record ``i`` is a spike when its two neighbours agree with each other (they advance by at
    most 4 median steps) but ``t[i]`` lies more than :data:`SPIKE_STEPS` median steps outside
    the interval they span: one damaged stamp (a flipped bit), not a clock that runs backwards
    or a real gap (the neighbours of a gap disagree). The first and last records are judged by
    the two records next to them. Non-finite stamps are not spikes (dropped elsewhere).
    ``step``: :func:`median_step` of ``t_s`` when the caller has it already.
    """
    t = np.asarray(t_s, dtype=np.float64)
    n = t.size
    out = np.zeros(n, dtype=bool)
    if n < 5:
        return out
    if step is None:
        step = median_step(t)
        if step is None:
            return out
    with np.errstate(invalid="ignore"):
        tol = SPIKE_STEPS * step
        lo, hi = t[:-2], t[2:]
        agree = (hi >= lo) & (hi - lo <= 4 * step)
        mid = t[1:-1]
        out[1:-1] = agree & ((mid < lo - tol) | (mid > hi + tol))
        # ends: the next two (previous two) records agree and the end stamp is far from them
        if 0 <= t[2] - t[1] <= 4 * step and not (t[1] - tol - 4 * step <= t[0] <= t[1] + tol):
            out[0] = True
        if 0 <= t[-2] - t[-3] <= 4 * step and not (t[-2] - tol <= t[-1] <= t[-2] + tol + 4 * step):
            out[-1] = True
    return out


def out_of_place(t_s: np.ndarray, swaps: bool = True, step: float | None = None) -> np.ndarray:
    """Mask of single samples outside the interval of their two neighbours, which are in order
    and close (at most 4 median steps): a damaged stamp, even one too near to be a
    :func:`stamp_spikes` spike. With ``swaps``, two such samples side by side are taken for a
    swapped pair (delivered out of order, both stamps right) and left to be put in order; a
    source that never reorders (one PX4 topic instance) passes ``swaps=False``. ``step``: the
    :func:`median_step` of finite ``t_s`` when the caller has it (the same step: NaN steps are
    not positive, and finite stamps have no infinite step)."""
    t = np.asarray(t_s, dtype=np.float64)
    out = np.zeros(t.size, dtype=bool)
    if t.size < 5:
        return out
    with np.errstate(invalid="ignore"):
        if step is None:
            d = np.diff(t)
            pos = d[d > 0]
            if pos.size == 0:
                return out
            step = float(np.median(pos))
        lo, mid, hi = t[:-2], t[1:-1], t[2:]
        agree = (hi >= lo) & (hi - lo <= 4 * step)
        out[1:-1] = agree & ((mid < lo) | (mid > hi))
    pair = np.flatnonzero(out[:-1] & out[1:])
    if swaps:
        out[pair] = out[pair + 1] = False
    else:  # one stamp of the pair is damaged: keep the one a step from its outer neighbour
        for i in pair[(pair >= 1) & (pair + 2 < t.size)]:
            first_off = abs(t[i] - (t[i - 1] + step))
            second_off = abs(t[i + 1] - (t[i + 2] - step))
            out[i + 1 if first_off > second_off else i] = False
    return out
