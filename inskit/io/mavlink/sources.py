"""What the MAVLink and DataFlash readers share: the IMU source type, choosing one source, and
handing the decoded arrays to :func:`inskit.io.quality.make_log`."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ...errors import ConfigError, FormatError, MissingFileError
from ..log import ImuLog, SourceInfo
from ..quality import make_log
from .._errors import as_id as _as_id, named
from ...limits import ACCEL_LIMIT_M_S2, GYRO_LIMIT_RAD_S
from ..plausible import SPIKE_STEPS, median_step, out_of_place, stamp_spikes  # noqa: F401 (re-exported)
from ..quality import TEMP_RANGE_C
from .messages import TLOG_IMU_MESSAGES

__all__ = ["ImuSource", "check_path", "finish", "mean_rate", "select"]


@dataclass(frozen=True)
class ImuSource:
    """One IMU stream found in a log.

    Attributes
    ----------
    message : str
        Message type (``RAW_IMU``, ``SCALED_IMU2``, ``HIGHRES_IMU``...; DataFlash ``IMU``, ``GYR``,
        ``ACC``, ``ISB_GYR``, ``ISB_ACC`` for the batch sampler).
    instance : int
        IMU instance (0 = first IMU).
    system, component : int
        MAVLink source ids (0 for DataFlash).
    count : int
        Messages (DataFlash batches: samples).
    rate_hz : float
        Mean rate from the message time stamps [Hz] (batch sampler: the logged sample rate).
    """

    message: str
    instance: int
    system: int
    component: int
    count: int
    rate_hz: float

    def describe(self) -> str:
        """One-line description, e.g. ``RAW_IMU instance 0 (sys 1 comp 1, 300 msgs, 50 Hz)``."""
        ids = (f"sys {self.system} comp {self.component}, "
               if self.message in TLOG_IMU_MESSAGES else "")
        return f"{self.message} instance {self.instance} ({ids}{self.count} msgs, {self.rate_hz:.4g} Hz)"


def check_path(path) -> str:
    """``path`` as a string, after checking it is a readable file (MissingFileError otherwise)."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise MissingFileError(f"{path}: no such file")
    try:
        with open(path, "rb"):
            pass
    except OSError as e:
        raise MissingFileError(f"{path}: cannot open ({e.strerror})") from None
    return path


def mean_rate(t_s: np.ndarray) -> float:
    """Mean rate [Hz] of time stamps ``t_s`` [s]; 0 when they do not advance."""
    if t_s.size < 2 or not t_s[-1] > t_s[0]:
        return 0.0
    return float((t_s.size - 1) / (t_s[-1] - t_s[0]))


def _as_name(message) -> str | None:
    if message is None:
        return None
    if not isinstance(message, str):
        raise ConfigError(f"message must be a message name such as 'RAW_IMU' or 'IMU', "
                          f"got {message!r}")
    return message.strip().upper()


def check_progress(progress) -> None:
    """A progress argument is None or callable: a ConfigError that blames the argument."""
    if progress is not None and not callable(progress):
        raise ConfigError(f"progress must be None or a callable taking one "
                          f"inskit.progress.Progress, got {progress!r}")


def select(path: str, sources: list[ImuSource], rank: dict, message, imu, system=None,
           component=None) -> tuple[ImuSource, list[str]]:
    """Choose one source; FormatError listing what is there when the choice is absent."""
    message = _as_name(message)
    imu, system, component = (_as_id(imu, "imu"), _as_id(system, "system"),
                               _as_id(component, "component"))
    have = "; ".join(s.describe() for s in sources)
    if not sources:
        raise FormatError(f"{path}: no IMU messages in the file")
    cand = [s for s in sources
            if (message is None or s.message == message)
            and (imu is None or s.instance == imu)
            and (system is None or s.system == system)
            and (component is None or s.component == component)]
    if not cand:
        want = " ".join(x for x in (message or "IMU", f"instance {imu}" if imu is not None else "",
                                    f"system {system}" if system is not None else "",
                                    f"component {component}" if component is not None else "") if x)
        raise FormatError(f"{path}: no {want} messages; the file has: {have}")
    cand.sort(key=lambda s: (s.instance, rank.get(s.message, 99), s.system, s.component))
    chosen = cand[0]
    warns = []
    if len(cand) > 1:
        listed = "; ".join(s.describe() for s in cand)
        warns.append(f"several IMU sources match ({listed}); using {chosen.describe()}; "
                     "choose with message= and imu=")
    return chosen, warns


#: a die temperature changes far slower than this between two records of an IMU stream [degC]
TEMP_JUMP_C = 20.0
#: damage is local when it touches at most this many records, or this fraction of them
_LOCAL_DAMAGE, _LOCAL_FRACTION = 8, 0.001


def damaged_temperatures(temp: np.ndarray) -> np.ndarray:
    """Mask of temperatures no sensor reads (outside ``TEMP_RANGE_C``, non-finite excluded) or
    more than :data:`TEMP_JUMP_C` away from both neighbours, which agree with each other."""
    t = np.asarray(temp, dtype=np.float64)
    lo, hi = TEMP_RANGE_C
    if t.size and lo <= t.min() and t.max() <= hi and t.max() - t.min() <= TEMP_JUMP_C:
        # every value in range and none more than TEMP_JUMP_C from any other: nothing to mark
        # (a NaN fails the comparisons and takes the full test)
        return np.zeros(t.size, dtype=bool)
    with np.errstate(invalid="ignore"):
        out = np.isfinite(t) & ((t < lo) | (t > hi))
        if t.size >= 3:
            a, m, b = t[:-2], t[1:-1], t[2:]
            agree = np.abs(b - a) <= TEMP_JUMP_C
            out[1:-1] |= agree & (np.abs(m - a) > TEMP_JUMP_C) & (np.abs(m - b) > TEMP_JUMP_C)
    return out


def finish(*, path, fmt, details, t_s, gyro=None, accel=None, temp=None, sample_rate_hz=None,
           rate_source="timestamps", host_t_s=None, packet_loss=None, warnings=(),
           gyro_fs=None, accel_fs=None, reorders=True) -> ImuLog:
    """Drop non-finite rows and records with an implausible stamp, value or temperature
    (corruption: no CRC on a DataFlash record), then hand the arrays to quality.make_log.
    ``reorders=False`` for a stream that is written in order (no record is ever late)."""
    warnings = list(warnings)
    cols = [a for a in (gyro, accel) if a is not None]
    ok = np.isfinite(t_s)
    finite = bool(ok.all())
    stamps = t_s if finite else np.where(ok, t_s, np.nan)
    # every stamp finite: both checks judge by the same median step, taken once (without a
    # positive step, or under 5 stamps, neither marks anything)
    step = median_step(stamps) if finite and stamps.size >= 5 else None
    judged = step is not None or not finite
    spikes = stamp_spikes(stamps, step=step) if judged else np.zeros(ok.size, dtype=bool)
    if not reorders and judged:
        # a stream written in order (a DataFlash message type): one stamp outside the interval
        # of its two agreeing neighbours is damaged, even a few ms off; a clock that really
        # runs backwards moves its neighbours too and is left to the time base to refuse
        spikes |= out_of_place(stamps, swaps=False, step=step)
    if spikes.any():
        first = int(np.flatnonzero(spikes)[0])
        warnings.append(f"{path}: {int(spikes.sum())} record(s) with a time stamp implausible "
                        f"against its neighbours dropped as damaged, first at record index "
                        f"{first} ({t_s[first]:.9g} s)")
        ok &= ~spikes
    # a clean array (every value finite and within its limit: NaN fails both comparisons)
    # needs none of the column masks below: two reductions instead of a dozen passes
    clean = [a.size == 0 or (a.max() <= limit and a.min() >= -limit)
             for a, limit in ((gyro, GYRO_LIMIT_RAD_S), (accel, ACCEL_LIMIT_M_S2)) if a is not None]
    for a, fine in zip(cols, clean):
        if fine:
            continue
        for k in range(a.shape[1]):  # column by column: a reduction over rows of 3 is slow
            ok &= np.isfinite(a[:, k])
    if temp is not None:
        ok &= np.isfinite(temp)
    n_spikes = int(spikes.sum())
    n_nonfinite = int(ok.size - np.count_nonzero(ok)) - n_spikes
    if n_nonfinite:
        warnings.append(f"{path}: {n_nonfinite} message(s) with non-finite values dropped (corrupted?)")
    absurd = np.zeros(ok.size, dtype=bool)
    with np.errstate(invalid="ignore"):  # NaN rows are already out
        for a, limit in ((gyro, GYRO_LIMIT_RAD_S), (accel, ACCEL_LIMIT_M_S2)):
            if a is not None and not (a.size == 0 or (a.max() <= limit and a.min() >= -limit)):
                for k in range(a.shape[1]):
                    absurd |= np.abs(a[:, k]) > limit
    absurd &= ok
    if absurd.any():  # no CRC on a DataFlash float: a flipped exponent bit gives 1e38
        warnings.append(f"{path}: {int(absurd.sum())} message(s) with values beyond any "
                        f"sensor's range dropped as damaged, first at record index "
                        f"{int(np.flatnonzero(absurd)[0])}")
        ok &= ~absurd
    if temp is not None:
        hot = damaged_temperatures(temp) & ok
        if hot.any() and int(hot.sum()) <= max(_LOCAL_DAMAGE, _LOCAL_FRACTION * ok.size):
            first = int(np.flatnonzero(hot)[0])
            warnings.append(f"{path}: {int(hot.sum())} record(s) with a damaged temperature "
                            f"(outside {TEMP_RANGE_C[0]:g}..{TEMP_RANGE_C[1]:g} degC, or {TEMP_JUMP_C:g} "
                            "degC off both neighbours) dropped, first at record index "
                            f"{first} ({temp[first]:.6g} degC)")
            ok &= ~hot
        # damage that is not local (a wrong unit, a wrong field) is refused by make_log
    bad = int(ok.size - np.count_nonzero(ok))
    if bad:
        t_s = t_s[ok]
        gyro = gyro[ok] if gyro is not None else None
        accel = accel[ok] if accel is not None else None
        temp = temp[ok] if temp is not None else None
        host_t_s = host_t_s[ok] if host_t_s is not None else None
    src = SourceInfo(path=path, format=fmt, sensor="unknown", details=details)
    return named(path, lambda: make_log(
        gyro_rad_s=gyro, accel_m_s2=accel, temp_c=temp, t_s=t_s, sample_rate_hz=sample_rate_hz,
        rate_source=rate_source, timestamp_kind="sample-clock", source=src,
        gyro_full_scale_rad_s=gyro_fs, accel_full_scale_m_s2=accel_fs, packet_loss=packet_loss,
        extra_warnings=warnings, non_finite_dropped=n_nonfinite, host_t_s=host_t_s))
