"""Exporters: from an :class:`inskit.model.imu.ImuErrorModel` to the files filters and tools load.

One small module per target (docs/exporters.md): :mod:`.filterpy` (the ``inskit.ekf_config/1``
document and the filterpy builders), :mod:`.kalibr`, :mod:`.openvins`, :mod:`.px4`,
:mod:`.ardupilot`, :mod:`.matlab`, :mod:`.vins`, :mod:`.basalt`, :mod:`.ros`. Each takes the
model and :class:`ExportOptions` and returns an :class:`ExportResult` (the text, its usual suffix,
warnings); :func:`export` picks the target by name.
"""

from __future__ import annotations

import importlib

from ..errors import ConfigError
from ._common import ExportOptions, ExportResult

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


def export(imu, fmt: str, opts: ExportOptions | None = None) -> ExportResult:
    """Write ``imu`` in format ``fmt`` (one of :data:`FORMATS`) with ``opts``."""
    if fmt not in FORMATS:
        raise ConfigError(f"unknown format {fmt!r}; choose from {', '.join(FORMATS)}")
    mod, fn = FORMATS[fmt]
    func = getattr(importlib.import_module(f"{__name__}.{mod}"), fn)
    return func(imu, opts or ExportOptions())
