"""Run configurations (top-level ``configs/``) and the one call the CLI makes.

A run configuration is a YAML/JSON mapping, schema ``inskit.export_run/1``, whose keys are the
options of ``inskit export-ekf-config`` with underscores (``format``, ``dt_s``, ``layout``,
``bias_model``, ``inflate``, ``axis``, ``autopilot_dt_s``, ``loop_rate_hz``, ``ekf``,
``tau_range_s``, ``p0_source``, ``vibration_factor``, ``measurement_rate_hz``, ``rostopic``,
``vins_convention``, ``matlab_noise_type``). Options given on the command line override the file.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from ..docfile import check_output_path, read_document, write_text
from ..errors import ConfigError
from . import FORMATS, export
from ._common import ExportOptions, ExportResult

__all__ = ["OUTPUT_SUFFIXES", "RUN_SCHEMA", "export_report", "load_run_config", "merge_options"]

RUN_SCHEMA = "inskit.export_run/1"
_OPTION_KEYS = tuple(f.name for f in dataclasses.fields(ExportOptions))
#: the suffixes each format may be written with
OUTPUT_SUFFIXES = {"filterpy": (".yaml", ".yml", ".json", ".npz"), "kalibr": (".yaml", ".yml"),
                   "openvins": (".yaml", ".yml"), "px4": (".params", ".txt"),
                   "ardupilot": (".param", ".parm", ".txt"), "matlab": (".m",), "vins": (".yaml", ".yml"),
                   "basalt": (".json",), "ros": (".yaml", ".yml")}


def load_run_config(path) -> dict:
    """The option mapping of a run configuration file (keys checked, ``format`` included)."""
    data = read_document(Path(path), "run configuration", RUN_SCHEMA)
    out = {}
    for key, value in data.items():
        if key in ("schema", "description"):
            continue
        if key != "format" and key not in _OPTION_KEYS:
            raise ConfigError(f"run configuration {path}: unknown key {key!r}; known: format, "
                              f"{', '.join(_OPTION_KEYS)}")
        out[key] = value
    return out


def merge_options(file_options: dict | None, cli_options: dict) -> tuple[str, ExportOptions]:
    """(format, ExportOptions) from a run configuration overridden by the command line's given
    (non-None) options; ExportOptions defaults for the rest."""
    merged = dict(file_options or {})
    merged.update({k: v for k, v in cli_options.items() if v is not None})
    fmt = merged.pop("format", None)
    if fmt is None:
        raise ConfigError("no format: give --format or a run configuration with 'format'")
    if not isinstance(fmt, str) or fmt not in FORMATS:
        raise ConfigError(f"unknown format {fmt!r}; choose from {', '.join(FORMATS)}")
    if merged.get("tau_range_s") is not None:
        try:
            lo, hi = (float(v) for v in merged["tau_range_s"])
        except (TypeError, ValueError):
            raise ConfigError(f"option tau_range_s must be two numbers [min, max] in s, got "
                              f"{merged['tau_range_s']!r}") from None
        merged["tau_range_s"] = (lo, hi)
    for key in ("dt_s", "inflate", "loop_rate_hz", "vibration_factor", "autopilot_dt_s", "measurement_rate_hz"):
        if merged.get(key) is not None:
            try:
                if isinstance(merged[key], bool):
                    raise TypeError(key)
                merged[key] = float(merged[key])
            except (TypeError, ValueError):
                raise ConfigError(f"option {key} must be a number, got {merged[key]!r}") from None
    return fmt, ExportOptions(**merged)


def export_report(report, fmt: str, opts: ExportOptions, output=None, *,
                  also_reads=()) -> tuple[ExportResult, Path | None]:
    """Read a characterization report, export it as ``fmt``, write it to ``output`` if given.

    Parameters
    ----------
    report : path or ImuErrorModel
    fmt : str
        One of :data:`inskit.export.FORMATS`.
    opts : ExportOptions
    output : path, optional
        The suffix must suit the format (:data:`OUTPUT_SUFFIXES`); ``.json``/``.npz`` for filterpy
        write the config as JSON or the matrices alone. It may not be the report itself nor one
        of ``also_reads`` (a run configuration): that would destroy the input.

    Returns
    -------
    (ExportResult, written path or None)
    """
    from ..model.imu import ImuErrorModel, load_model

    if not isinstance(fmt, str) or fmt not in FORMATS:
        raise ConfigError(f"unknown format {fmt!r}; choose from {', '.join(FORMATS)}")
    reads = ([] if isinstance(report, (ImuErrorModel, dict)) else [report]) + list(also_reads)
    out = None if output is None else check_output_path(output, f"{fmt} output", OUTPUT_SUFFIXES[fmt],
                                                         inputs=reads)
    imu = load_model(report)
    result = export(imu, fmt, opts)
    if out is None:
        return result, None
    if fmt == "filterpy" and out.suffix.lower() in (".json", ".npz"):
        from ..docfile import dumps
        from .filterpy import write_ekf_npz

        doc = result.values["config"]
        if out.suffix.lower() == ".npz":
            return result, write_ekf_npz(doc, out)
        return result, write_text(dumps(doc, ".json"), out, "EKF config")
    return result, write_text(result.text, out, f"{fmt} output")
