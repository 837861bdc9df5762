"""Exporters: from an :class:`inskit.model.imu.ImuErrorModel` to the files filters and tools load.

One small module per target (docs/exporters.md): :mod:`.filterpy` (the ``inskit.ekf_config/1``
document and the filterpy builders), :mod:`.kalibr`, :mod:`.openvins`, :mod:`.px4`,
:mod:`.ardupilot`, :mod:`.matlab`, :mod:`.vins`, :mod:`.basalt`, :mod:`.ros`. Each takes the
model and :class:`ExportOptions` and returns an :class:`ExportResult` (the text, its usual suffix,
warnings); :func:`export` picks the target by name.
"""

from __future__ import annotations

import importlib

from ..errors import ConfigError, InputError, InskitError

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
    """Write ``imu`` in format ``fmt`` (one of :data:`FORMATS`) with ``opts``.

    Parameters
    ----------
    imu : ImuErrorModel
        From :func:`inskit.load_model` (a report path or a report dict is read with it).
    fmt : str
        One of :data:`FORMATS`.
    opts : ExportOptions, optional
    """
    if not isinstance(fmt, str) or fmt not in FORMATS:
        raise ConfigError(f"unknown format {fmt!r}; choose from {', '.join(FORMATS)}")
    from ._common import checked

    imu, opts = checked(imu, opts, "export")
    _check_steps(imu, fmt, opts)
    silent = [n for n in imu.names if imu[n].noise_free]
    if silent:  # e.g. a report written before characterize refused stuck channels
        where = f"report {imu.report_path}: " if imu.report_path else ""
        raise InputError(f"{where}{', '.join(silent)}: the model has no noise term (white, Gauss-Markov, "
                         "random walk or quantization); a filter given it would trust the sensor "
                         "as perfect: characterize the log again")
    mod, fn = FORMATS[fmt]
    func = getattr(importlib.import_module(f"{__name__}.{mod}"), fn)
    try:
        return func(imu, opts)
    except InskitError as exc:  # a fault of the model read from a file: name the file
        path = getattr(imu, "report_path", None)
        if not path or path in str(exc):
            raise
        raise type(exc)(f"report {path}: {exc}") from None


def _check_steps(imu, fmt: str, opts) -> None:
    """A prediction step shorter than the IMU period cannot be (dt <= 0 is refused by ExportOptions)."""
    period = 1.0 / imu.sample_rate_hz
    if fmt in ("px4", "ardupilot") and opts.autopilot_dt_s is not None and opts.autopilot_dt_s < period * (1 - 1e-9):
        raise ConfigError(f"autopilot_dt_s = {opts.autopilot_dt_s:g} s is shorter than the IMU period {period:g} s")
    if fmt == "filterpy" and opts.dt_s is not None and opts.dt_s < period * (1 - 1e-9):
        raise ConfigError(f"dt_s = {opts.dt_s:g} s is shorter than the IMU period {period:g} s "
                          f"({imu.sample_rate_hz:g} Hz)")
