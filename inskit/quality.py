"""From raw samples and time stamps to an :class:`~inskit.log.ImuLog`: the time-stamp policy.

Every reader (CSV, MAVLink, the I2C recorder) hands its samples, converted to SI, to
:func:`make_log`, which validates them, decides the sample clock and writes the
:class:`~inskit.log.QualityReport`.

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
      backlog after a stall starts: an overflowing FIFO loses its oldest samples, REFERENCE 7);
      without a stall in the stamps the place is known only to within one window. Its size is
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

Values: NaN or infinity in any channel is an :class:`~inskit.errors.InputError` naming the
sample index. Saturation is counted per channel as samples with ``|value| >= 0.999`` of the
given full scale and warned about (not an error: the caller decides).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence

import numpy as np
from scipy.ndimage import minimum_filter1d

from .errors import InputError, TimestampError, TooShortError
from .log import AXES, Gap, ImuLog, QualityReport, SourceInfo

__all__ = ["MIN_SAMPLES", "SATURATION_FRACTION", "make_log"]

_log = logging.getLogger(__name__)

#: Fewest samples accepted: nine clusters of one sample (the reference paper's eq. 8 minimum).
MIN_SAMPLES = 9
#: A sample at or beyond this fraction of full scale counts as saturated.
SATURATION_FRACTION = 0.999
#: Span of the lower-envelope window for host-arrival stamps [s].
ENVELOPE_WINDOW_S = 2.0
#: A sample-clock stamp step above this many periods is a real gap.
GAP_FACTOR = 1.5
#: Relative disagreement between a nominal rate and the stamps that earns a warning.
RATE_MISMATCH = 0.02
#: An upward envelope step must exceed this many times the largest drain to count as a gap.
DRAIN_FACTOR = 3.0
#: Smallest envelope step [periods] called a gap: a one-sample loss measured with floor noise and
#: clock drift (it rounds to one sample).
MIN_STEP = 0.6

_KINDS = ("none", "sample-clock", "host-arrival")


def _as_array(name: str, a, n: int | None, width: int | None) -> np.ndarray:
    try:
        arr = np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be numeric: {exc}") from None
    if width is not None:
        if arr.ndim != 2 or arr.shape[1] != width:
            raise InputError(f"{name} must have shape (n, {width}), got {arr.shape}")
    elif arr.ndim != 1:
        raise InputError(f"{name} must be 1-D, got shape {arr.shape}")
    if n is not None and arr.shape[0] != n:
        raise InputError(f"{name} has {arr.shape[0]} samples but other channels have {n}")
    return arr


def _check_finite(name: str, arr: np.ndarray) -> None:
    bad = ~np.isfinite(arr)
    if bad.any():
        rows = np.nonzero(bad.reshape(arr.shape[0], -1).any(axis=1))[0]
        raise InputError(
            f"{name} has {rows.size} non-finite (NaN or inf) sample(s), first at sample index "
            f"{int(rows[0])}; remove or repair those samples"
        )


def _saturation(gyro, accel, gyro_fs, accel_fs) -> tuple[dict, list[str]]:
    counts: dict = {}
    warns: list[str] = []
    for kind, arr, fs in (("gyro", gyro, gyro_fs), ("accel", accel, accel_fs)):
        if arr is None or fs is None:
            continue
        if not (fs > 0 and math.isfinite(fs)):
            raise InputError(f"{kind} full scale must be positive, got {fs}")
        hit = np.abs(arr) >= SATURATION_FRACTION * fs
        for i, ax in enumerate(AXES):
            c = int(hit[:, i].sum())
            counts[f"{kind}_{ax}"] = c
            if c:
                first = int(np.argmax(hit[:, i]))
                warns.append(
                    f"{kind}_{ax}: {c} sample(s) at full scale (+-{fs:.6g} SI), first at index "
                    f"{first}; the sensor saturated there"
                )
    return counts, warns


# ---------------------------------------------------------------- sample-clock stamps


def _sample_clock(h: np.ndarray, values: np.ndarray):
    """Return (keep mask, period, per-sample missing-before counts, dropped count)."""
    dt = np.diff(h)
    back = np.nonzero(dt < 0)[0]
    if back.size:
        i = int(back[0]) + 1
        raise TimestampError(
            f"{back.size} sample-clock stamp(s) go backwards, first at sample index {i} "
            f"({h[i]:.9g} s after {h[i - 1]:.9g} s); a sensor clock cannot do that: the file is "
            "reordered or joined"
        )
    keep = np.ones(h.size, dtype=bool)
    eq = np.nonzero(dt == 0)[0]
    dropped = 0
    if eq.size:
        same = np.all(values[eq + 1] == values[eq], axis=1)
        if not same.all():
            i = int(eq[~same][0]) + 1
            raise TimestampError(
                f"{int((~same).sum())} sample-clock stamp(s) repeat with different values, "
                f"first at sample index {i} (t = {h[i]:.9g} s); the time base is ambiguous"
            )
        keep[eq + 1] = False
        dropped = int(eq.size)
        h = h[keep]
        dt = np.diff(h)
    if h.size < 2:
        raise TooShortError(f"only {h.size} distinct time stamp(s); need at least {MIN_SAMPLES}")
    # The stamps are the sensor's clock: start from them, not from a nominal rate that may be
    # wrong (a wrong nominal would make every step look like a gap).
    period = float(np.median(dt))
    if not period > 0:
        raise TimestampError("sample-clock stamps do not advance; cannot derive a sample rate")
    span = float(h[-1] - h[0])
    missing_steps = np.zeros(dt.size, dtype=np.int64)
    for _ in range(3):
        big = dt > GAP_FACTOR * period
        missing_steps = np.where(big, np.rint(dt / period).astype(np.int64) - 1, 0)
        missing_steps = np.maximum(missing_steps, 0)
        period = span / (dt.size + int(missing_steps.sum()))
    return keep, period, missing_steps, dropped


# ---------------------------------------------------------------- host-arrival stamps


def _forward_min(r: np.ndarray, w: int) -> np.ndarray:
    """``out[i] = min(r[i:i+w])`` (shorter window at the end)."""
    return minimum_filter1d(r, size=w, origin=-(w // 2), mode="nearest")


def _envelope_steps(r: np.ndarray, w: int) -> np.ndarray:
    """``s[i] = min(r[i:i+w]) - min(r[i-w:i])`` for i = 1..n-1 (s[0] = 0)."""
    fwd = _forward_min(r, w)
    bwd = np.empty_like(r)
    bwd[0] = r[0]
    k = min(w, r.size)
    bwd[1:k] = np.minimum.accumulate(r[: k - 1])
    bwd[w:] = fwd[: r.size - w]
    s = fwd - bwd
    s[0] = 0.0
    return s


def _regions(mask: np.ndarray) -> list[tuple[int, int]]:
    """Contiguous True runs of a boolean array as [start, stop)."""
    if not mask.any():
        return []
    d = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return list(zip(np.nonzero(d == 1)[0].tolist(), np.nonzero(d == -1)[0].tolist()))


def _block_minima(r: np.ndarray, w: int):
    nb = max(1, r.size // w)
    cut = nb * w
    blocks = r[:cut].reshape(nb, w)
    arg = blocks.argmin(axis=1)
    pos = arg + np.arange(nb) * w
    return pos, blocks[np.arange(nb), arg]


def _host_gaps(h, j_base, period, w):
    """Envelope steps for the given period.

    Returns ``(gaps, possible, resolution_periods, s)``: gaps as (index, missing samples),
    the number of upward steps too small to be told from buffering, the gap threshold in periods
    and the step signal.
    """
    n = h.size
    r = h - j_base * period
    s = _envelope_steps(r, w)
    interior = np.zeros(n, dtype=bool)
    interior[w : max(w, n - w)] = True
    # A downward step can only be a backlog draining (or a clock step, checked elsewhere).
    # Backlogs build faster than they drain (a stall versus a catch-up), so an upward step is
    # only called a loss when it is well above the largest interior drain of the same log.
    down = float(-s[interior].min()) / period if interior.any() else 0.0
    resolution = max(MIN_STEP, DRAIN_FACTOR * max(down, 0.0))
    dt = np.diff(h, prepend=h[0])
    gaps = []
    possible = 0
    # Near either end one window is cut short and cannot show that a step persists.
    edge = max(1, min(w, n // 4))
    valid = np.zeros(n, dtype=bool)
    valid[edge : n - edge + 1] = True
    for a, b in _regions((s >= 0.5 * period) & valid):
        top = float(s[a:b].max()) / period
        if top >= resolution:
            # The loss lies between the last low-latency sample before it and the first one
            # after it (the plateau of the step); the longest arrival step there is the best
            # guess at where.
            plateau = np.nonzero(s[a:b] >= (top - 0.5) * period)[0] + a
            g = int(plateau[np.argmax(dt[plateau])])
            # Count from floors over two windows either side of the chosen index: the region's
            # maximum is biased upward by the noise of a one-window floor.
            before = float(r[max(0, g - 2 * w) : g].min())
            after = float(r[g : g + 2 * w].min())
            gaps.append((g, max(1, int(np.rint((after - before) / period)))))
        elif top >= MIN_STEP:
            possible += 1
    return gaps, possible, resolution, s


def _initial_period(h: np.ndarray, period_s: float | None) -> float:
    """Starting period [s] for the host-arrival fit.

    Long logs: the median slope of the lower envelope between block minima one to four blocks
    apart (a lost-sample step spoils only the few pairs straddling it). Short logs: the given
    nominal period when it agrees with the stamps' mean step within 5 %, else that mean step.
    """
    n = h.size
    rough = float((h[-1] - h[0]) / (n - 1))
    if not (rough > 0 and math.isfinite(rough)):
        raise TimestampError("host stamps do not advance; cannot derive a sample rate")
    w = max(16, int(math.ceil(ENVELOPE_WINDOW_S / rough)))
    if n >= 8 * w:
        pos, mins = _block_minima(h, max(w, n // 512))
        slopes = np.concatenate(
            [(mins[k:] - mins[:-k]) / (pos[k:] - pos[:-k]) for k in range(1, min(5, pos.size))]
        )
        est = float(np.median(slopes))
        if est > 0 and math.isfinite(est):
            return est
    if period_s and abs(period_s / rough - 1.0) < 0.05:
        return float(period_s)
    return rough


def _host_arrival(h: np.ndarray, period_s: float | None, max_iter: int = 4):
    n = h.size
    i = np.arange(n, dtype=np.float64)
    period = _initial_period(h, period_s)
    j = i.copy()
    t0 = float(h[0])
    for _ in range(max_iter):
        w = max(16, int(math.ceil(ENVELOPE_WINDOW_S / period)))
        w = min(w, max(2, n // 2))
        gaps, possible, resolution, s = _host_gaps(h, i, period, w)
        missing = np.zeros(n, dtype=np.int64)
        for g, k in gaps:
            missing[g] += k
        j = i + np.cumsum(missing)
        r = h - j * period
        pos, mins = _block_minima(r, w)
        if pos.size < 3:
            t0 = float(np.min(r))
            break
        keep = np.ones(pos.size, dtype=bool)
        for _ in range(3):
            slope, icpt = np.polyfit(j[pos][keep], mins[keep], 1)
            res = mins - (icpt + slope * j[pos])
            mad = float(np.median(np.abs(res[keep] - np.median(res[keep])))) or period * 1e-3
            new = res <= np.median(res[keep]) + 4.0 * 1.4826 * mad
            if (new == keep).all() or new.sum() < 3:
                break
            keep = new
        new_period = period + float(slope)
        t0 = float(icpt)
        if not new_period > 0:
            break
        converged = abs(new_period - period) < 1e-9 * period
        period = new_period
        if converged:
            break
    return period, t0, j, gaps, possible, resolution, s, w


# ---------------------------------------------------------------- the builder


def make_log(
    *,
    gyro_rad_s=None,
    accel_m_s2=None,
    temp_c=None,
    t_s=None,
    sample_rate_hz=None,
    rate_source: str,
    timestamp_kind: str,
    source: SourceInfo,
    gyro_full_scale_rad_s: float | None = None,
    accel_full_scale_m_s2: float | None = None,
    known_gaps: Sequence[Gap] = (),
    packet_loss: int | None = None,
    extra_warnings: Sequence[str] = (),
    non_finite_dropped: int = 0,
) -> ImuLog:
    """Validate samples, apply the time-stamp policy and build an :class:`ImuLog`.

    Parameters
    ----------
    gyro_rad_s, accel_m_s2 : array_like, shape (n, 3), optional
        Angular rate [rad/s] and specific force [m/s^2]; at least one is required.
    temp_c : array_like, shape (n,), optional
        Sensor temperature [deg C].
    t_s : array_like, shape (n,), optional
        Raw time stamps [s]; required unless ``timestamp_kind="none"``.
    sample_rate_hz : float, optional
        Nominal rate [Hz]; required with ``timestamp_kind="none"``, otherwise the starting guess
        and cross-check for the rate fitted to the stamps.
    rate_source : str
        Where ``sample_rate_hz`` came from (``"header"``, ``"option"``, ``"device"``...). When the
        rate is fitted to stamps the report says ``"timestamps"``.
    timestamp_kind : {"none", "sample-clock", "host-arrival"}
        What the stamps mean; see the module docstring for the policy applied to each.
    source : SourceInfo
    gyro_full_scale_rad_s, accel_full_scale_m_s2 : float, optional
        Full-scale magnitude [rad/s], [m/s^2] for the saturation count.
    known_gaps : sequence of Gap
        Gaps the reader knows of from other evidence (e.g. sequence numbers); used only with
        ``timestamp_kind="none"`` (stamps find their own gaps).
    packet_loss : int, optional
        Transport messages lost, when known.
    extra_warnings : sequence of str
        Reader warnings to carry into the report.
    non_finite_dropped : int
        Samples with NaN or inf that the reader dropped before calling (e.g. corrupted
        messages); reported as ``non_finite``. Non-finite values given here are an error.

    Returns
    -------
    ImuLog
        ``t_s`` on the uniform sample clock, raw stamps in ``host_t_s``, segments split at real
        gaps, and the :class:`QualityReport`.

    Raises
    ------
    InputError
        Bad shapes, no channels, NaN or infinite values (the sample index is named).
    TooShortError
        Fewer than :data:`MIN_SAMPLES` samples.
    TimestampError
        Stamps that do not allow a uniform sample clock (see the module docstring).
    """
    if timestamp_kind not in _KINDS:
        raise InputError(f"timestamp_kind must be one of {_KINDS}, got {timestamp_kind!r}")
    if gyro_rad_s is None and accel_m_s2 is None:
        raise InputError("no gyro or accelerometer samples given; a log needs at least one")
    gyro = _as_array("gyro_rad_s", gyro_rad_s, None, 3) if gyro_rad_s is not None else None
    n = gyro.shape[0] if gyro is not None else None
    accel = _as_array("accel_m_s2", accel_m_s2, n, 3) if accel_m_s2 is not None else None
    n = n if n is not None else accel.shape[0]
    temp = _as_array("temp_c", temp_c, n, None) if temp_c is not None else None
    if n < MIN_SAMPLES:
        raise TooShortError(f"the log has {n} sample(s); at least {MIN_SAMPLES} are needed")
    for name, arr in (("gyro_rad_s", gyro), ("accel_m_s2", accel), ("temp_c", temp)):
        if arr is not None:
            _check_finite(name, arr)
    if sample_rate_hz is not None:
        try:
            sample_rate_hz = float(sample_rate_hz)
        except (TypeError, ValueError):
            raise InputError(f"sample_rate_hz must be a number, got {sample_rate_hz!r}") from None
        if not (sample_rate_hz > 0 and math.isfinite(sample_rate_hz)):
            raise InputError(f"sample_rate_hz must be positive and finite, got {sample_rate_hz}")
    warnings = list(extra_warnings)
    nominal_period = 1.0 / sample_rate_hz if sample_rate_hz else None
    gaps: list[Gap] = []
    non_monotonic = duplicated = 0
    jitter = max_latency = 0.0
    host = None

    if timestamp_kind == "none":
        if sample_rate_hz is None:
            raise InputError("no time stamps and no sample rate: give sample_rate_hz")
        if t_s is not None:
            raise InputError('timestamp_kind="none" but t_s was given; say what the stamps are')
        period = nominal_period
        missing = np.zeros(n, dtype=np.int64)
        for g in sorted(known_gaps, key=lambda g: g.index):
            if not 0 < g.index < n or g.missing_samples < 1:
                raise InputError(f"known gap at index {g.index} is outside the log or empty")
            missing[g.index] += int(g.missing_samples)
        j = np.arange(n) + np.cumsum(missing)
        t0 = 0.0
        policy = f"no time stamps: uniform at {sample_rate_hz:.6g} Hz ({rate_source})"
        if known_gaps:
            policy += f"; {len(known_gaps)} gap(s) known to the reader"
        final_rate_source = rate_source
    else:
        if t_s is None:
            raise InputError(f'timestamp_kind="{timestamp_kind}" needs t_s')
        h = _as_array("t_s", t_s, n, None)
        _check_finite("t_s", h)
        dt = np.diff(h)
        non_monotonic = int((dt < 0).sum())
        duplicated = int((dt == 0).sum())
        final_rate_source = "timestamps"
        if timestamp_kind == "sample-clock":
            stacked = np.column_stack([a for a in (gyro, accel, temp) if a is not None])
            keep, period, miss_steps, dropped = _sample_clock(h, stacked)
            if dropped:
                warnings.append(
                    f"{dropped} exact repeated sample(s) (same stamp, same values) dropped"
                )
                h = h[keep]
                gyro = gyro[keep] if gyro is not None else None
                accel = accel[keep] if accel is not None else None
                temp = temp[keep] if temp is not None else None
                n = h.size
                if n < MIN_SAMPLES:
                    raise TooShortError(f"{n} distinct samples left; need {MIN_SAMPLES}")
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
        else:
            period, t0, j, host_gaps, possible, resolution, steps, w = _host_arrival(
                h, nominal_period
            )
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
                if stepped.size:
                    i = int(stepped[0])
                    raise TimestampError(
                        f"{non_monotonic} host stamp(s) go backwards, first at sample index "
                        f"{int(back[0])}; at index {i} the time base steps back by "
                        f"{h[i - 1] - h[i]:.6g} s for good: the host clock was reset or logs were "
                        "joined; split the log there or ignore the stamps and give sample_rate_hz"
                    )
                warnings.append(
                    f"{non_monotonic} host stamp(s) go backwards (first at sample index "
                    f"{int(back[0])}, largest {float(-dt.min()):.3g} s) but the sample clock is "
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
        host = h
        if sample_rate_hz and abs(1.0 / period / sample_rate_hz - 1.0) > RATE_MISMATCH:
            warnings.append(
                f"stamps give {1 / period:.6g} Hz but the nominal rate is {sample_rate_hz:.6g} Hz "
                f"({rate_source}); the stamped rate is used"
            )
        t0 = float(t0)

    j = np.asarray(j, dtype=np.int64)
    t_clock = t0 + j * period
    steps = np.diff(j)
    cuts = np.nonzero(steps > 1)[0] + 1
    for c in cuts.tolist():
        k = int(steps[c - 1] - 1)
        gaps.append(Gap(index=c, t_s=float(t_clock[c]), duration_s=k * period, missing_samples=k))
    bounds = [0, *cuts.tolist(), n]
    segments = tuple((a, b) for a, b in zip(bounds[:-1], bounds[1:]))
    if gaps:
        biggest = max(gaps, key=lambda g: g.duration_s)
        warnings.append(
            f"{len(gaps)} real gap(s) ({sum(g.missing_samples for g in gaps)} samples lost), largest "
            f"{biggest.duration_s:.6g} s at sample index {biggest.index}; segments analysed separately"
        )
    saturated, sat_warn = _saturation(gyro, accel, gyro_full_scale_rad_s, accel_full_scale_m_s2)
    warnings.extend(sat_warn)
    temp_span = float(temp.max() - temp.min()) if temp is not None else None
    rate = 1.0 / period
    report = QualityReport(
        samples=int(n),
        duration_s=float(n / rate),
        sample_rate_hz=float(rate),
        rate_source=final_rate_source,
        timestamp_kind=timestamp_kind,
        gaps=tuple(gaps),
        jitter_s=jitter,
        max_latency_s=max_latency,
        non_monotonic=non_monotonic,
        duplicated=duplicated,
        non_finite=int(non_finite_dropped),
        saturated=saturated,
        temp_span_c=temp_span,
        policy=policy,
        packet_loss=packet_loss,
        warnings=tuple(warnings),
    )
    for wmsg in warnings:
        _log.info("%s: %s", source.path or source.format, wmsg)
    return ImuLog(
        t_s=t_clock,
        sample_rate_hz=float(rate),
        gyro_rad_s=gyro,
        accel_m_s2=accel,
        temp_c=temp,
        segments=segments,
        source=source,
        quality=report,
        host_t_s=host,
    )
