"""True motions to simulate: at rest, classical coning, or the rates of a recorded log.

A trajectory gives the true angle increments of each gyro sample period and, where it has one, the
closed-form true attitude (body to reference, Hamilton scalar first) after a number of samples. The
error of a simulated run is the integrated attitude against that truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError, InputError

__all__ = ["Coning", "LogRates", "Static", "Trajectory"]


class Trajectory:
    """Base: ``increments(k0, n, dt_s)`` -> (3, n) [rad]; ``attitude(k, dt_s)`` -> (len(k), 4) or None."""

    name = "trajectory"

    def increments(self, k0: int, n: int, dt_s: float) -> np.ndarray:
        raise NotImplementedError

    def attitude(self, k: np.ndarray, dt_s: float) -> np.ndarray | None:
        """True attitude after k samples; None when it has no closed form (integrate the truth)."""
        return None

    def to_dict(self) -> dict:
        return {"name": self.name}


@dataclass(frozen=True)
class Static(Trajectory):
    """At rest, body axes on the reference axes: zero rate, identity attitude."""

    name = "static"

    def increments(self, k0: int, n: int, dt_s: float) -> np.ndarray:
        return np.zeros((3, n))

    def attitude(self, k: np.ndarray, dt_s: float) -> np.ndarray:
        q = np.zeros((len(k), 4))
        q[:, 0] = 1.0
        return q


@dataclass(frozen=True)
class Coning(Trajectory):
    """Classical coning: q(t) = [cos(b/2), sin(b/2) cos(W t), sin(b/2) sin(W t), 0].

    The body z axis sweeps a cone of half-angle ``half_angle_rad`` = b about reference z at
    ``cone_rate_hz`` = W/(2 pi). Body rate (from q' = q [0, w]/2):
    w = (-W sin b sin Wt, W sin b cos Wt, -2 W sin^2(b/2)); the increments are its exact integrals
    over each period (the motion used by Savage 1998 and Ignagni 1990 to rate coning algorithms).
    """

    half_angle_rad: float = math.radians(1.0)
    cone_rate_hz: float = 1.0
    name = "coning"

    def __post_init__(self) -> None:
        if not (0 <= self.half_angle_rad < math.pi and math.isfinite(self.cone_rate_hz)):
            raise ConfigError(f"coning needs 0 <= half angle < pi rad and a finite rate, got "
                              f"{self.half_angle_rad!r} rad, {self.cone_rate_hz!r} Hz")

    def _omega(self) -> float:
        return 2.0 * math.pi * self.cone_rate_hz

    def increments(self, k0: int, n: int, dt_s: float) -> np.ndarray:
        w, b = self._omega(), self.half_angle_rad
        t = (k0 + np.arange(n + 1)) * dt_s
        c, s = np.cos(w * t), np.sin(w * t)
        return np.stack([math.sin(b) * np.diff(c), math.sin(b) * np.diff(s),
                         np.full(n, -2.0 * math.sin(b / 2) ** 2 * w * dt_s)])

    def attitude(self, k: np.ndarray, dt_s: float) -> np.ndarray:
        t = np.asarray(k, dtype=float) * dt_s
        w, b = self._omega(), self.half_angle_rad
        sb = math.sin(b / 2)
        return np.stack([np.full_like(t, math.cos(b / 2)), sb * np.cos(w * t), sb * np.sin(w * t),
                         np.zeros_like(t)], axis=-1)

    def initial(self) -> np.ndarray:
        return self.attitude(np.array([0]), 1.0)[0]

    def to_dict(self) -> dict:
        return {"name": self.name, "half_angle_rad": self.half_angle_rad, "cone_rate_hz": self.cone_rate_hz}


@dataclass(frozen=True)
class LogRates(Trajectory):
    """The true rates are those of a recorded log (rad/s, (n, 3)) at its sample rate.

    The truth attitude has no closed form: it is the same integrator run on the clean rates.
    """

    rate_rad_s: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 3)))
    sample_rate_hz: float = 0.0
    source: str = ""
    name = "log"

    def __post_init__(self) -> None:
        r = np.asarray(self.rate_rad_s, dtype=float)
        if r.ndim != 2 or r.shape[1] != 3 or len(r) == 0:
            raise InputError(f"the log trajectory needs gyro rates of shape (n, 3), got {r.shape}")
        if not np.all(np.isfinite(r)):
            raise InputError("the log trajectory's rates contain NaN or inf")
        object.__setattr__(self, "rate_rad_s", r)

    @property
    def duration_s(self) -> float:
        return len(self.rate_rad_s) / self.sample_rate_hz

    def increments(self, k0: int, n: int, dt_s: float) -> np.ndarray:
        if abs(dt_s * self.sample_rate_hz - 1.0) > 1e-9:
            raise ConfigError(f"the log's rates are at {self.sample_rate_hz:g} Hz; simulate at that rate")
        if k0 + n > len(self.rate_rad_s):
            raise InputError(f"the log holds {len(self.rate_rad_s)} samples ({self.duration_s:g} s); "
                             f"asked for samples up to {k0 + n}")
        return self.rate_rad_s[k0:k0 + n].T * dt_s

    def to_dict(self) -> dict:
        return {"name": self.name, "source": self.source, "sample_rate_hz": self.sample_rate_hz,
                "duration_s": self.duration_s}
