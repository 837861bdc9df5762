"""One progress-callback signature for every long job: Allan taus, file reads, recordings, Monte Carlo.

A callback takes one :class:`Progress` and returns nothing. The library never draws anything: the
CLI turns these events into a tqdm bar (known ``total``) or a status line (open-ended work).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Callable, Mapping, Optional

__all__ = ["Progress", "ProgressCallback", "report"]


@dataclass(frozen=True)
class Progress:
    """How far a job has come.

    Attributes
    ----------
    done : float
        Work done so far, in ``unit``.
    total : float or None
        Work in all, in ``unit``; None when open-ended (a recording without a duration).
    unit : str
        What ``done`` counts: ``"tau"``, ``"B"`` (bytes read), ``"sample"``, ``"run"``, ``"s"``...
    stage : str
        Short label of the job ("Allan deviation", "reading log.bin", "recording").
    detail : Mapping
        Live facts worth showing (frames, rate_hz, lost, gaps ...); each key names its unit.
    """

    done: float
    total: Optional[float]
    unit: str
    stage: str = ""
    detail: Mapping = field(default_factory=lambda: MappingProxyType({}))

    def __hash__(self) -> int:  # detail is a mapping: hash what identifies the event
        return hash((self.done, self.total, self.unit, self.stage))


ProgressCallback = Callable[[Progress], None]


def report(callback: Optional[ProgressCallback], done: float, total: Optional[float], unit: str,
           stage: str = "", **detail) -> None:
    """Call ``callback`` (if any) with a :class:`Progress`; the one place events are built."""
    if callback is not None:
        callback(Progress(done=done, total=total, unit=unit, stage=stage,
                          detail=MappingProxyType(dict(detail))))
