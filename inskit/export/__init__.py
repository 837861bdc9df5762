"""Exporters: from an :class:`inskit.model.imu.ImuErrorModel` to the files filters and tools load.

One small module per target (docs/exporters.md): :mod:`.filterpy` (the ``inskit.ekf_config/1``
document and the filterpy builders), :mod:`.kalibr`, :mod:`.openvins`, :mod:`.px4`,
:mod:`.ardupilot`, :mod:`.matlab`, :mod:`.vins`, :mod:`.basalt`, :mod:`.ros`. Each takes the
model and :class:`ExportOptions` and returns an :class:`ExportResult` (the text, its usual suffix,
warnings); :func:`export` picks the target by name.
"""

from __future__ import annotations

import importlib

from ..errors import ConfigError, InputError

__all__ = ["FORMATS", "ExportOptions", "ExportResult", "export"]

#: format name -> (module, function)
FORMATS = {
    "filterpy": ("filterpy", "export_filterpy"),
    "kalibr": ("kalibr", "export_kalibr"),
    "openvins": ("openvins", "export_openvins"),
    "px4": ("px4", "export_px4"),
    "ardupilot": ("ardupilot", "export_ardupilot"),
    "matlab": ("matlab", "export_matlab"),
    "vins": ("vins", "export_vins"),
    "basalt": ("basalt", "export_basalt"),
    "ros": ("ros", "export_ros"),
}


def __getattr__(name: str):
    # ExportOptions and ExportResult load on first use, so that `inskit --help` (which lists the
    # formats) does not pay for numpy/scipy
    if name in ("ExportOptions", "ExportResult"):
        from . import _common

        return getattr(_common, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def export(imu, fmt: str, opts=None):
    """Write ``imu`` in format ``fmt`` (one of :data:`FORMATS`) with ``opts``."""
    if fmt not in FORMATS:
        raise ConfigError(f"unknown format {fmt!r}; choose from {', '.join(FORMATS)}")
    from ._common import ExportOptions

    opts = opts or ExportOptions()
    _check_steps(imu, fmt, opts)
    silent = [n for n in imu.names if imu[n].noise_free]
    if silent:  # e.g. a report written before characterize refused stuck channels
        raise InputError(f"{', '.join(silent)}: the model has no noise term (white, Gauss-Markov, "
                         "random walk or quantization); a filter given it would trust the sensor "
                         "as perfect: characterize the log again")
    mod, fn = FORMATS[fmt]
    func = getattr(importlib.import_module(f"{__name__}.{mod}"), fn)
    return func(imu, opts)


def _check_steps(imu, fmt: str, opts) -> None:
    """A prediction step shorter than the IMU period cannot be (dt <= 0 is refused by ExportOptions)."""
    period = 1.0 / imu.sample_rate_hz
    if fmt in ("px4", "ardupilot") and opts.autopilot_dt_s is not None and opts.autopilot_dt_s < period * (1 - 1e-9):
        raise ConfigError(f"autopilot_dt_s = {opts.autopilot_dt_s:g} s is shorter than the IMU period {period:g} s")
    if fmt == "filterpy" and opts.dt_s < period * (1 - 1e-9):
        raise ConfigError(f"dt_s = {opts.dt_s:g} s is shorter than the IMU period {period:g} s "
                          f"({imu.sample_rate_hz:g} Hz)")
