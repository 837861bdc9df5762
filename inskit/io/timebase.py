"""The sample clock and segments of a recording, from its time stamps (or from a nominal rate).

:func:`time_base` applies the time-stamp policy below and :func:`split_segments` turns the
resulting sample-clock indices into the uniform ``t_s``, the real gaps and the segments;
:func:`inskit.io.quality.make_log` calls both for every reader.

The time-stamp policy
---------------------
Allan variance needs uniformly spaced samples. **No sample is ever interpolated or resampled**;
instead the sample clock is modelled and the log is split where samples were really lost.

``timestamp_kind="none"``
    No stamps: sample ``i`` is at ``i / sample_rate_hz``; one segment.

``timestamp_kind="sample-clock"``
    Stamps from the sensor's own clock or a sample counter. The period ``T`` starts from the
    median stamp step (a nominal rate is only cross-checked) and is refined as
    ``span / (n - 1 + missing)``. A step larger than 1.5 ``T`` is a real gap of
    ``round(step / T) - 1`` lost samples. A stamp earlier than its predecessor is a
    :class:`~inskit.errors.TimestampError` (count and first index). A stamp equal to its
    predecessor is an error too, unless the whole sample repeats exactly (same stamp, same
    values): such a row is a double write, it is dropped, counted in ``duplicated`` and warned
    about.

``timestamp_kind="host-arrival"``
    Stamps taken when a sample reached the host: true sample time ``t0 + j T`` plus a latency
    that is never negative and comes in bursts (FIFO or USB buffering). A long stamp step
    followed by a quick run of samples is a burst, not a gap. The residual
    ``r_i = stamp_i - i T`` is examined through its *lower envelope*, the running minimum over
    a window of ``W`` samples (``W`` = 2 s of samples, at least 16). The envelope step at ``i``
    is ``min(r[i:i+W]) - min(r[i-W:i])``.

    * A downward step can only be a backlog draining (latency that came back down) or a host
      clock stepped back. An upward step is a backlog building up *or* lost samples, and host
      stamps cannot tell the two apart when it is small. Backlogs build faster than they drain
      (a stall versus a catch-up), so an upward step is called a **real gap** only if it is at
      least ``MIN_STEP`` (0.6) periods (a one-sample loss as measured through floor noise and
      clock drift) and at least ``DRAIN_FACTOR`` (3) times the largest downward step inside
      the log; that threshold (the resolution) is printed in the policy text and smaller upward
      steps of ``MIN_STEP`` or more are counted in a warning as "buffering or a few lost samples".
      Steps within one window of either end are not judged (persistence cannot be seen).
    * A gap is placed at the longest stamp step on the plateau of the envelope step (where the
      backlog after a stall starts: an overflowing FIFO loses its oldest samples,
      docs/datasheet-mpu6050.md §5); without a stall in the stamps the place is known only to
      within one window. Its size is
      ``round((after - before) / T)`` from the floors over two windows either side.
    * ``T`` starts from the median slope of the stamps' block minima one to four blocks apart
      (short logs: the nominal rate if it agrees with the mean step within 5 %, else the mean
      step; a nominal rate is otherwise only cross-checked), and is refined by a least-squares line through the block minima of
      ``stamp - j T`` (``j`` counting lost samples; blocks of ``W``; blocks far above the line
      dropped), iterated with the gap search until it settles (at most four rounds).
    * Slow wander of the floor about the fitted clock (sensor or host clock drift, NTP slewing,
      a lasting backlog) is allowed and reported as ``floor wander``.
    * Stamps earlier than their predecessor are counted in ``non_monotonic``. If the envelope
      stays in place across them (reordered delivery or stamping in another thread), they are
      latency noise and the analysis goes on with a warning. If the envelope drops there by
      at least a period and half the backward step, the host clock was stepped back or logs
      were joined: the relation between samples and time is in doubt and it is a
      :class:`~inskit.errors.TimestampError` naming the count and the first index. Equal stamps
      are counted in ``duplicated`` (coarse host clocks); they are latency noise.
    * ``max_latency_s`` is the largest lateness above the local floor (running minimum over
      ``2 W + 1`` samples); ``jitter_s`` is the RMS of that lateness about its mean.

In every case the returned ``ImuLog.t_s`` is the uniform sample clock ``t0 + j T`` (it jumps by
the missing time across a real gap), real gaps split the log into ``segments`` that are analysed
separately downstream, and the raw stamps are kept in ``ImuLog.host_t_s``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
from scipy.ndimage import minimum_filter1d

# the host-arrival envelope lives in _envelope; its constants are part of this module's policy
from ._envelope import DRAIN_FACTOR, ENVELOPE_WINDOW_S, MIN_STEP, _host_arrival
from .._frozen import ValueEquality
from ..errors import InputError, InskitError, TimestampError, TooShortError
from .log import Gap

__all__ = [
    "DRAIN_FACTOR", "ENVELOPE_WINDOW_S", "GAP_FACTOR", "MIN_STEP", "RATE_MISMATCH", "TimeBase",
    "about_sample", "split_segments", "time_base",
]

#: A sample-clock stamp step above this many periods is a real gap.
GAP_FACTOR = 1.5
#: Relative disagreement between a nominal rate and the stamps that earns a warning.
RATE_MISMATCH = 0.02


Label = Callable[[int], str]


def _index_label(i: int) -> str:
    return f"sample index {i}"


def about_sample(err: InskitError, index: int) -> InskitError:
    """``err`` with ``sample_index`` set: the sample it is about, as data rather than text."""
    err.sample_index = int(index)
    return err


# ---------------------------------------------------------------- sample-clock stamps


def _sample_clock(h: np.ndarray, channels, min_samples: int, label: Label = _index_label):
    """Return (keep mask, period, per-sample missing-before counts, dropped count).

    ``channels``: the value arrays, compared only at repeated stamps (never stacked whole: that
    would copy every value of a long log)."""
    dt = np.diff(h)
    back = np.nonzero(dt < 0)[0]
    if back.size:
        i = int(back[0]) + 1
        raise about_sample(TimestampError(
            f"{back.size} sample-clock stamp(s) go backwards, first at {label(i)} "
            f"({h[i]:.9g} s after {h[i - 1]:.9g} s); a sensor clock cannot do that: the file is "
            "reordered or joined"
        ), i)
    keep = np.ones(h.size, dtype=bool)
    eq = np.nonzero(dt == 0)[0]
    dropped = 0
    if eq.size:
        present = [a for a in channels if a is not None]
        values = np.column_stack([a[np.concatenate((eq, eq + 1))] for a in present])
        same = np.all(values[eq.size:] == values[:eq.size], axis=1)
        if not same.all():
            i = int(eq[~same][0]) + 1
            raise about_sample(TimestampError(
                f"{int((~same).sum())} sample-clock stamp(s) repeat with different values, "
                f"first at {label(i)} (t = {h[i]:.9g} s); the time base is ambiguous"
            ), i)
        keep[eq + 1] = False
        dropped = int(eq.size)
        h = h[keep]
        dt = np.diff(h)
    if h.size < 2:
        raise TooShortError(f"only {h.size} distinct time stamp(s); need at least {min_samples}")
    # The stamps are the sensor's clock: start from them, not from a nominal rate that may be
    # wrong (a wrong nominal would make every step look like a gap).
    period = float(np.median(dt))
    if not period > 0:
        raise TimestampError("sample-clock stamps do not advance; cannot derive a sample rate")
    span = float(h[-1] - h[0])
    # only the steps over GAP_FACTOR periods count missing samples: work on those alone (the
    # same numbers as the whole-array expression, a few passes fewer over a long log)
    at = np.zeros(0, dtype=np.int64)
    lost = np.zeros(0, dtype=np.int64)
    for _ in range(3):
        at = np.flatnonzero(dt > GAP_FACTOR * period)
        lost = np.maximum(np.rint(dt[at] / period).astype(np.int64) - 1, 0)
        period = span / (dt.size + int(lost.sum()))
    missing_steps = np.zeros(dt.size, dtype=np.int64)
    missing_steps[at] = lost
    return keep, period, missing_steps, dropped


# ---------------------------------------------------------------- the policy


@dataclass(frozen=True, eq=False)
class TimeBase(ValueEquality):
    """The sample clock decided for one recording.

    Sample ``i`` (of those kept) is at ``t0_s + j[i] * period_s`` [s]; ``j`` jumps by the number
    of lost samples across a real gap. ``keep`` marks the input samples kept (None: all of them;
    exact repeated sample-clock rows are dropped). ``host_t_s`` are the raw stamps of the kept
    samples (None without stamps). ``jitter_s`` and ``max_latency_s`` [s], ``non_monotonic`` and
    ``duplicated`` are as in :class:`~inskit.io.log.QualityReport`; ``warnings`` are in the order
    they arose.
    """

    period_s: float
    t0_s: float
    j: np.ndarray
    keep: np.ndarray | None
    rate_source: str
    policy: str
    warnings: tuple[str, ...]
    jitter_s: float
    max_latency_s: float
    non_monotonic: int
    duplicated: int
    host_t_s: np.ndarray | None


def time_base(
    timestamp_kind: str,
    h: np.ndarray | None,
    n: int,
    *,
    sample_rate_hz: float | None,
    rate_source: str,
    known_gaps: Sequence[Gap] = (),
    channels: Sequence[np.ndarray | None] = (),
    min_samples: int,
    sample_label: Label | None = None,
) -> TimeBase:
    """Apply the time-stamp policy (module docstring) to one recording of ``n`` samples.

    ``h`` are the raw stamps [s], already checked finite, None exactly when ``timestamp_kind`` is
    ``"none"``; ``sample_rate_hz`` [Hz] (validated, required without stamps), ``rate_source``,
    ``known_gaps`` (used only without stamps) are as in :func:`inskit.io.quality.make_log`;
    ``channels`` are the sample values (a sample-clock row is an exact repeat only when all of
    them repeat); ``min_samples`` is the fewest samples accepted after repeats are dropped;
    ``sample_label(i)`` names sample ``i`` in error messages (default ``"sample index i"``).

    Raises
    ------
    InputError
        A known gap outside the log.
    TooShortError
        Too few distinct samples left.
    TimestampError
        Stamps that do not allow a uniform sample clock; ``sample_index`` says where.
    """
    label = sample_label or _index_label
    if timestamp_kind == "none":
        return _no_stamps(n, sample_rate_hz, rate_source, known_gaps)
    dt = np.diff(h)
    common = dict(non_monotonic=int((dt < 0).sum()), duplicated=int((dt == 0).sum()))
    if timestamp_kind == "sample-clock":
        tb = _sample_clock_base(h, channels, min_samples, label, **common)
    else:
        tb = _host_arrival_base(h, dt, sample_rate_hz, label, **common)
    if sample_rate_hz and abs(1.0 / tb.period_s / sample_rate_hz - 1.0) > RATE_MISMATCH:
        warning = (f"stamps give {1 / tb.period_s:.6g} Hz but the nominal rate is "
                   f"{sample_rate_hz:.6g} Hz ({rate_source}); the stamped rate is used")
        tb = replace(tb, warnings=(*tb.warnings, warning))
    return tb


def _no_stamps(n: int, sample_rate_hz: float, rate_source: str, known_gaps: Sequence[Gap]) -> TimeBase:
    """Sample ``i`` at ``i / rate``, shifted by the gaps the reader knows of."""
    missing = np.zeros(n, dtype=np.int64)
    for g in sorted(known_gaps, key=lambda g: g.index):
        if not 0 < g.index < n or g.missing_samples < 1:
            raise InputError(f"known gap at index {g.index} is outside the log or empty")
        missing[g.index] += int(g.missing_samples)
    policy = f"no time stamps: uniform at {sample_rate_hz:.6g} Hz ({rate_source})"
    if known_gaps:
        policy += f"; {len(known_gaps)} gap(s) known to the reader"
    return TimeBase(period_s=1.0 / sample_rate_hz, t0_s=0.0, j=np.arange(n) + np.cumsum(missing),
                    keep=None, rate_source=rate_source, policy=policy, warnings=(), jitter_s=0.0,
                    max_latency_s=0.0, non_monotonic=0, duplicated=0, host_t_s=None)


def _sample_clock_base(h, channels, min_samples: int, label: Label, *, non_monotonic: int,
                       duplicated: int) -> TimeBase:
    """Stamps of the sensor's own clock: fitted period, gaps where a step exceeds GAP_FACTOR."""
    warnings: list[str] = []
    keep, period, miss_steps, dropped = _sample_clock(h, channels, min_samples, label)
    if dropped:
        warnings.append(f"{dropped} exact repeated sample(s) (same stamp, same values) dropped")
        h = h[keep]
        if h.size < min_samples:
            raise TooShortError(f"{h.size} distinct samples left; need {min_samples}")
    else:
        keep = None
    j = np.concatenate(([0], np.cumsum(miss_steps + 1)))
    t0 = float(np.mean(h - j * period))
    jitter = float(np.sqrt(np.mean((h - (t0 + j * period)) ** 2)))
    if jitter > 0.25 * period:
        warnings.append(
            f"sample-clock stamps scatter {jitter:.3g} s RMS about the uniform clock "
            f"({jitter / period:.2f} periods); are they host arrival stamps?"
        )
    n_gaps = int((miss_steps > 0).sum())
    policy = (
        f"sample-clock stamps: uniform {1 / period:.6g} Hz clock fitted to the stamps; "
        f"{n_gaps} real gap(s); jitter {jitter:.3g} s RMS"
    )
    return TimeBase(period_s=period, t0_s=t0, j=np.asarray(j, dtype=np.int64), keep=keep,
                    rate_source="timestamps", policy=policy, warnings=tuple(warnings),
                    jitter_s=jitter, max_latency_s=0.0, non_monotonic=non_monotonic,
                    duplicated=duplicated, host_t_s=h)


def _host_arrival_base(h, dt, sample_rate_hz, label: Label, *, non_monotonic: int,
                       duplicated: int) -> TimeBase:
    """Host arrival stamps: the sample clock under the lower envelope (module docstring)."""
    warnings: list[str] = []
    nominal_period = 1.0 / sample_rate_hz if sample_rate_hz else None
    period, t0, j, host_gaps, possible, resolution, steps, w = _host_arrival(h, nominal_period)
    r = h - j * period
    # Lateness above the local floor: the running minimum centred over two windows.
    floor = minimum_filter1d(r, size=2 * w + 1, mode="nearest")
    lat = r - floor
    max_latency = float(lat.max())
    jitter = float(np.sqrt(np.mean((lat - lat.mean()) ** 2)))
    wander = float(np.max(np.abs(floor - np.median(floor))))
    if non_monotonic:
        back = np.nonzero(dt < 0)[0] + 1
        # Reordered delivery leaves the lower envelope in place; a clock stepped back
        # (or joined logs) drops it for good.
        drop = h[back - 1] - h[back]
        stepped = back[steps[back] <= -np.maximum(period, 0.5 * drop)]
        first = int(back[0])
        if stepped.size:
            i = int(stepped[0])
            raise about_sample(TimestampError(
                f"{non_monotonic} host stamp(s) go backwards, first at {label(first)}; "
                f"at index {i} the time base steps back by "
                f"{h[i - 1] - h[i]:.6g} s for good: the host clock was reset or logs were "
                "joined; split the log there or ignore the stamps and give sample_rate_hz"
            ), first)
        warnings.append(
            f"{non_monotonic} host stamp(s) go backwards (first at sample index "
            f"{first}, largest {float(-dt.min()):.3g} s) but the sample clock is "
            "consistent: treated as arrival-order noise"
        )
    if possible:
        warnings.append(
            f"{possible} step(s) of the arrival floor of {MIN_STEP:g} to {resolution:.3g} periods: "
            "buffering or a few lost samples, which host stamps cannot tell apart; "
            "treated as buffering"
        )
    if wander > 5 * period:
        warnings.append(
            f"arrival floor wanders {wander:.3g} s about the fitted sample clock "
            "(sensor or host clock drift, or a lasting backlog)"
        )
    policy = (
        f"host arrival stamps: uniform {1 / period:.6g} Hz sample clock fitted to the "
        f"lower envelope; {len(host_gaps)} real gap(s) (threshold "
        f"{resolution * period:.3g} s); bursts up to {max_latency:.3g} s treated as "
        f"latency; floor wander {wander:.3g} s"
    )
    return TimeBase(period_s=period, t0_s=float(t0), j=np.asarray(j, dtype=np.int64), keep=None,
                    rate_source="timestamps", policy=policy, warnings=tuple(warnings),
                    jitter_s=jitter, max_latency_s=max_latency, non_monotonic=non_monotonic,
                    duplicated=duplicated, host_t_s=h)


def split_segments(tb: TimeBase) -> tuple[np.ndarray, tuple[Gap, ...], tuple[tuple[int, int], ...]]:
    """The uniform sample clock, its real gaps and the segments between them.

    Parameters
    ----------
    tb : TimeBase

    Returns
    -------
    t_s : numpy.ndarray
        ``t0_s + j * period_s`` [s] for each kept sample.
    gaps : tuple of Gap
        One per jump of ``j`` by more than one (index of the first sample after it).
    segments : tuple of (start, stop)
        Half-open sample ranges between the gaps, covering the log.
    """
    j = tb.j
    period = tb.period_s
    t_clock = tb.t0_s + j * period
    steps = np.diff(j)
    cuts = np.nonzero(steps > 1)[0] + 1
    gaps = []
    for c in cuts.tolist():
        k = int(steps[c - 1] - 1)
        gaps.append(Gap(index=c, t_s=float(t_clock[c]), duration_s=k * period, missing_samples=k))
    bounds = [0, *cuts.tolist(), j.size]
    segments = tuple((a, b) for a, b in zip(bounds[:-1], bounds[1:]))
    return t_clock, tuple(gaps), segments
