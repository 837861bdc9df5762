"""What a live recording produced: the one summary type of the MAVLink and MPU6050 recorders."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Mapping

from .._frozen import ValueEquality, freeze_mapping
from ..errors import DeviceError

__all__ = ["MAX_DURATION_S", "MAX_EMULATED_SAMPLES", "RecordSummary", "RecordingError"]


#: longest recording asked for [s]: 30 days; beyond it a duration is a typo (1e300), not a plan
MAX_DURATION_S = 30 * 86_400.0
#: most samples an emulated (virtual-clock) recording makes: it runs as fast as the CPU allows,
#: so its duration bounds the work and the file (about 1.5 GB of CSV), not the wall time
MAX_EMULATED_SAMPLES = 20_000_000


@dataclass(frozen=True, eq=False)
class RecordSummary(ValueEquality):
    """What a recording wrote and received.

    Fields that one recorder has no use for keep their default (0, empty, None); ``source``
    says which recorder wrote the summary.

    Attributes
    ----------
    out_path : str
        The file written (.tlog for MAVLink, canonical CSV for the MPU6050).
    source : str
        ``"mavlink"`` or ``"mpu6050"``.
    duration_s : float
        MAVLink: wall-clock time from the vehicle's first heartbeat to the end [s]. MPU6050:
        sample-clock span, (samples + missing samples) / sample_rate_hz [s].
    interrupted : bool
        True when Ctrl-C / SIGTERM (KeyboardInterrupt) ended the recording.
    error : str or None
        The persistent error that ended the recording, if any (MPU6050 bus failure).
    samples : int
        MPU6050: rows written.
    frames : int
        MAVLink: frames written to the .tlog.
    imu_messages : Mapping of str to int
        MAVLink: count of each IMU message type received (only the types seen); read-only.
    lost : int
        MAVLink: frames missing according to the sequence numbers, per (system, component),
        uint8 wrap.
    corrupted : int
        MAVLink: pieces of the byte stream that failed to parse (bad CRC, bad prefix); not written.
    stream_request : str
        MAVLink: how the IMU stream was asked for and what the vehicle answered.
    gaps : tuple of (int, int)
        MPU6050: ``(sample_index, missing_samples)``: index of the first row after the gap and
        the samples lost there (estimated from host time, exact within one sample).
    overflows : int
        MPU6050: FIFO overflows (each gives a gap).
    retries : int
        MPU6050: bus transfers retried after a transient OSError (and FIFO resyncs after a
        failed read).
    resyncs : int
        MPU6050: FIFO resynchronizations after a failed FIFO read (each gives a gap).
    sample_rate_hz : float or None
        MPU6050: configured rate [Hz].
    host_rate_hz : float or None
        MPU6050: the chip's sample rate measured with the host clock over the gap-free segments
        [Hz] (None if too short to tell).
    clock_ratio : float or None
        host_rate_hz / sample_rate_hz: 1.01 means the chip's clock runs 1 % fast.
    """

    out_path: str
    source: str
    duration_s: float = 0.0
    interrupted: bool = False
    error: str | None = None
    samples: int = 0
    frames: int = 0
    imu_messages: Mapping = field(default_factory=dict)
    lost: int = 0
    corrupted: int = 0
    stream_request: str = ""
    gaps: tuple[tuple[int, int], ...] = ()
    overflows: int = 0
    retries: int = 0
    resyncs: int = 0
    sample_rate_hz: float | None = None
    host_rate_hz: float | None = None
    clock_ratio: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "imu_messages", freeze_mapping(self.imu_messages))
        object.__setattr__(self, "gaps", tuple((int(i), int(m)) for i, m in self.gaps))

    @property
    def missing_samples(self) -> int:
        """Total samples lost in gaps (MPU6050)."""
        return sum(m for _, m in self.gaps)

    def to_dict(self) -> dict:
        """Plain JSON-ready values (durations and rates keep their unit-suffixed names)."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["imu_messages"] = dict(self.imu_messages)
        out["gaps"] = [list(g) for g in self.gaps]
        return out


class RecordingError(DeviceError):
    """The device failed persistently during a recording; ``summary`` describes what was saved."""

    def __init__(self, message: str, summary: RecordSummary) -> None:
        super().__init__(message)
        self.summary = summary
