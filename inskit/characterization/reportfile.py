"""The characterization report file (schema ``inskit.characterization/1``), JSON or YAML.

Every number in the report sits in an object that names its unit (or carries the unit in its key,
as ``tau_s`` does). The later commands (``export-ekf-config``, ``simulate``, ``validate``) read it.

This module is the report's one owner: it writes the document (:func:`write_report`,
:func:`characterization_to_dict`) and reads it back, as a dict (:func:`read_report`) or as the
model every later stage uses (:func:`load_model`, :func:`model_from_report`); the fleet summary's
error model is written with :func:`model_blocks` and read by the same reader.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Mapping

import numpy as np

from .pipeline import Characterization
from ..docfile import (DOCUMENT_SUFFIXES, check_output_path, dumps, json_number as _num, quantity as _q,
                       read_document, write_text)
from ..errors import InputError
from ..limits import COEFFICIENT_LIMIT, RATE_HZ
from ..allan.terms import RATE_UNITS
from ..io.channelstats import ChannelStats
from ..model._checks import document_number, what_failed
from ..model.errormodel import FOLLOW_RATIO, CurveEnd, ErrorModel, curve_end
from ..model.imu import CHANNEL_NAMES, ImuErrorModel, details_number
from ..units import QUOTED_UNITS, STANDARD_GRAVITY_M_S2

# a key that ends in one of these names its number's unit (tau_s, sample_rate_hz, temp_span_c ...)
UNIT_SUFFIXES = ("_s", "_hz", "_c", "_rad_s", "_m_s2", "_dps", "_g", "_us", "_ms", "samples_kept",
                 "samples_read", "skipped_rows")

__all__ = ["FLEET_SCHEMA", "REPORT_SCHEMA", "SCHEMA", "characterization_to_dict", "check_output_path",
           "check_report_path", "load_model", "model_blocks", "model_from_report", "read_report", "write_report"]

#: the schema of the characterization report, which this module writes and reads
REPORT_SCHEMA = "inskit.characterization/1"
SCHEMA = REPORT_SCHEMA
#: the fleet summary (inskit.fleet), whose ``error_model`` block is read like a report
FLEET_SCHEMA = "inskit.fleet/1"


def _array(a) -> list:
    return [_num(v) for v in np.asarray(a).ravel()]


def _term(term, kind: str) -> dict:
    if term.value is None:
        return {"value": None, "unit": term.unit, "reason": term.reason, "code": term.code}
    out = {
        "value": _num(term.value),
        "unit": term.unit,
        "sigma": _num(term.sigma),
        "tau_s": _num(term.tau_s),
        "quoted": [
            {"value": _num(term.value * f), "sigma": _num(None if term.sigma is None else term.sigma * f),
             "unit": u}
            for u, f in QUOTED_UNITS[kind][term.name]
        ],
    }
    if term.reason:
        out["note"] = term.reason
    if term.code:
        out["code"] = term.code
    return out


def _details(node, key: str = ""):
    """Reader facts as found in the source. A number whose key does not name its unit (a raw
    header field such as ``Fs``) is kept as the text it was, so no bare number hides in the report."""
    if isinstance(node, Mapping):  # SourceInfo.details is a read-only mapping
        return {k: _details(v, str(k)) for k, v in node.items()}
    if isinstance(node, (list, tuple)):
        return [_details(v, key) for v in node]
    if isinstance(node, (bool, str)) or node is None:
        return node
    if isinstance(node, (int, float, np.integer, np.floating)):
        return _num(node) if key.endswith(UNIT_SUFFIXES) else repr(node.item() if hasattr(node, "item") else node)
    return str(node)


def _terms(terms, kind: str) -> dict:
    return {t.name: _term(t, kind) for t in terms}


def _quality(q) -> dict | None:
    if q is None:
        return None
    # samples, duration_s and sample_rate_hz are written once, in ``source`` (the analysed log's)
    return {
        "rate_source": q.rate_source,
        "timestamp_kind": q.timestamp_kind,
        "policy": q.policy,
        "gaps": {
            "count": len(q.gaps),
            "largest_s": _num(max((g.duration_s for g in q.gaps), default=0.0)),
            "missing_samples": int(sum(g.missing_samples for g in q.gaps)),
            "list": [
                {"index": int(g.index), "t_s": _num(g.t_s), "duration_s": _num(g.duration_s),
                 "missing_samples": int(g.missing_samples)}
                for g in q.gaps[:100]
            ],
        },
        "jitter_s": _num(q.jitter_s),
        "max_latency_s": _num(q.max_latency_s),
        "non_monotonic": int(q.non_monotonic),
        "duplicated": int(q.duplicated),
        "non_finite": int(q.non_finite),
        "saturated": {k: int(v) for k, v in q.saturated.items()},
        "temp_span_c": _num(q.temp_span_c),
        "packet_loss": None if q.packet_loss is None else int(q.packet_loss),
        "warnings": list(q.warnings),
    }


def _statistics(char) -> dict:
    """Top-level statistics: the accelerometer's mean specific-force vector and its norm (at rest
    it should be one g: the gravity check), when all three accel axes were analysed."""
    st = {ch.name: ch.statistics for ch in char.channels if ch.statistics is not None}
    if not all(f"accel_{a}" in st for a in "xyz"):
        return {}
    mean = [st[f"accel_{a}"].mean_si for a in "xyz"]
    return {"accel_mean": {"value": [_num(v) for v in mean], "unit": "m/s^2"},
            "accel_mean_norm": {"value": _num(math.sqrt(sum(v * v for v in mean))), "unit": "m/s^2"},
            "standard_gravity": {"value": STANDARD_GRAVITY_M_S2, "unit": "m/s^2"}}


def _deviation(d, unit: str) -> dict:
    """One modified/Hadamard/total deviation curve: every number named by its key or its unit."""
    out = {
        "name": d.name,
        "confidence": _num(d.confidence),
        "unit": unit,
        "tau_s": _array(d.tau_s),
        "dev": _array(d.dev),
        "dev_low": _array(d.dev_low),
        "dev_high": _array(d.dev_high),
        "edf": _array(d.edf),
        "alpha": _array(d.alpha),
        "terms": _array(d.n_terms),
    }
    if d.kind == "totdev":  # the bias the total variance was divided by (SP 1065 §5.2.11)
        out["bias_divided_out"] = {"value": _array(d.bias), "unit": "1"}
    return out


def _temperature(t) -> dict | None:
    """The ``temperature`` block: the bias(T) fits, the compensation applied, and with one the terms
    and Allan curves of the analysis without it."""
    if t is None:
        return None
    block = {**t.model.to_dict(), "compensation": t.compensation}
    if t.uncompensated is not None:
        block["uncompensated"] = {
            ch.name: {**{term.name: {"value": term.value, "unit": term.unit}
                         for term in (ch.graphical.white, ch.graphical.bias_instability, ch.graphical.random_walk)},
                      "allan": {"tau_s": [float(v) for v in ch.curve.tau_s],
                                "adev": [float(v) for v in ch.curve.adev], "unit": ch.unit}}
            for ch in t.uncompensated.channels}
    return block


def _model_check(ch) -> dict:
    """The channel's ``model_check`` block."""
    return {
        "worst_ratio": _num(ch.check.worst_ratio),
        "tau_at_worst_s": _num(ch.check.tau_at_worst_s),
        "fraction_within_interval": _num(ch.check.fraction_within),
        "within_intervals": bool(ch.check.within),
        "follows_measured_curve": bool(ch.check.follows),
        "ratio_bounds": {"low": _num(1 / FOLLOW_RATIO), "high": _num(FOLLOW_RATIO), "unit": "1"},
        "tau_from_s": _num(ch.model.tau_min_s),
        "tau_to_s": _num(ch.model.tau_max_s),
        # runs of points outside the bounds and their own intervals, judged together (issue 14)
        "departures": [d.to_dict() for d in ch.check.departures],
    }


def characterization_to_dict(char) -> dict:
    """The report as plain JSON/YAML-ready data (schema ``inskit.characterization/1``)."""
    channels = {}
    for ch in char.channels:
        c = ch.curve
        channels[ch.name] = {
            "kind": ch.kind,
            "unit": ch.unit,
            "allan": {
                "estimator": "overlapping" if c.overlapping else "non-overlapping",
                "confidence": _num(c.confidence),
                "unit": ch.unit,
                "tau_s": _array(c.tau_s),
                "adev": _array(c.adev),
                "adev_low": _array(c.adev_low),
                "adev_high": _array(c.adev_high),
                "edf": _array(c.edf),
                "alpha": _array(c.alpha),
                "clusters": _array(c.n_clusters),
                # the reference paper's eq. 7 error of sigma(tau) from a finite number of clusters
                "percent_error_eq7": {"value": _array(100.0 * np.asarray(c.percent_error)), "unit": "%"},
            },
            "regions": [
                {"nominal_slope": _num(r.nominal_slope), "slope": _num(r.slope),
                 "slope_sigma": _num(r.slope_sigma), "tau_from_s": _num(r.tau_from_s),
                 "tau_to_s": _num(r.tau_to_s), "points": int(r.n_points)}
                for r in ch.regions
            ],
            "graphical": _terms(ch.graphical, ch.kind),
            "fit": {
                "terms": _terms(ch.fit.terms, ch.kind),
                "chi2": _num(ch.fit.chi2),
                "dof": int(ch.fit.dof),
                "reduced_chi2": _num(ch.fit.reduced_chi2),
                "tau_from_s": _num(ch.fit.tau_from_s),
                "tau_to_s": _num(ch.fit.tau_to_s),
                "dropped": [{"term": d.term, "reason": d.reason, "code": d.code} for d in ch.fit.dropped],
                "method": ("generalized least squares in AVAR with the covariance of the overlapping "
                           "estimates (Greenhall edf, wavelet-variance correlation); terms dropped by the "
                           "Akaike information criterion"),
                "front_end_tail_s": _num(ch.fit.front_end_tail_s),
            },
            # issue 14: where the sensor's front end governs the curve; the fit, the model and its
            # check use only the taus above it
            "front_end": None if ch.front_end is None else ch.front_end.to_dict(),
            # a periodic disturbance the curve holds and no model term represents (issue 14)
            "disturbance": (None if getattr(ch, "disturbance", None) is None
                            else ch.disturbance.to_dict(ch.unit)),
            "term_choice": {c.term: c.to_dict() for c in ch.choices},
            "statistics": None if ch.statistics is None else ch.statistics.to_dict(ch.unit),
            "model": ch.model.to_dict(),
            "model_check": _model_check(ch),
            "guidance": list(ch.guidance),
            # issue 16 §3: the other estimators, when asked for (characterize --deviation)
            "deviations": {d.kind: _deviation(d, ch.unit) for d in getattr(ch, "deviations", ())},
        }
    src = char.source
    return {
        "schema": SCHEMA,
        "inskit_version": char.inskit_version,
        "created": char.created,
        "source": {
            "path": src.path,
            "format": src.format,
            "sensor": src.sensor,
            "details": _details(src.details),
            "sample_rate_hz": _num(char.sample_rate_hz),
            "duration_s": _num(char.duration_s),
            "samples": int(char.samples),
            "quality": _quality(char.quality),
        },
        "options": dict(char.options),
        "warnings": list(char.warnings),
        "statistics": _statistics(char),
        "channels": channels,
        # additive blocks (issue 9): the motion verdict and the bias-vs-temperature fits
        "stationarity": char.stationarity.to_dict() if getattr(char, "stationarity", None) else None,
        "temperature": _temperature(char.temperature),
    }


def check_report_path(path) -> Path:
    """``path`` as a Path if a report can be written there (known suffix, existing directory).

    The CLI calls it before the analysis, so that a mistyped ``-o`` fails at once, not after it.
    """
    return check_output_path(path, "report", DOCUMENT_SUFFIXES)


def write_report(char, path) -> Path:
    """Write the report as JSON (``.json``) or YAML (``.yaml``/``.yml``), chosen by suffix.

    Raises
    ------
    InputError
        Unknown suffix.
    OutputError
        The directory is missing or the file cannot be written (permission, full disk).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import inskit
    >>> from inskit.io import bundled_log_path
    >>> char = inskit.characterize(inskit.load(bundled_log_path()), sensors=("gyro",))
    >>> path = inskit.write_report(char, pathlib.Path(tempfile.mkdtemp()) / "report.json")
    >>> inskit.read_report(path)["schema"]
    'inskit.characterization/1'
    """
    if not isinstance(char, Characterization):
        raise InputError(f"write_report needs the Characterization that inskit.characterize "
                         f"returns, got {type(char).__name__}")
    path = check_report_path(path)
    return write_text(dumps(characterization_to_dict(char), path.suffix), path, "report")


def read_report(path) -> dict:
    """Read a report written by :func:`write_report` and check its schema (a dict; for the
    model use :func:`inskit.load_model`).

    Examples
    --------
    See :func:`write_report` for a round trip:

    >>> import inskit
    >>> callable(inskit.read_report)
    True
    """
    return read_document(path, "report", SCHEMA)


# -- the model part, read back -------------------------------------------------------------------

def model_blocks(imu: ImuErrorModel) -> dict:
    """The model part of a report, as :func:`model_from_report` reads it: ``channels.<name>.model``
    and ``.statistics``, plus the facts that sit in the report's ``source`` (rate, sensor, ranges).
    The fleet summary writes its error model with it."""
    return {
        "sensor": imu.sensor,
        "sample_rate_hz": imu.sample_rate_hz,
        "gyro_range_dps": imu.gyro_range_dps,
        "accel_range_g": imu.accel_range_g,
        "source_path": imu.source_path,
        "inskit_version": imu.inskit_version,
        "channels": {n: {"model": imu.channels[n].to_dict(),
                         "statistics": imu.statistics[n].to_dict(imu.channels[n].rate_unit)}
                     for n in imu._order if n in imu.statistics},
    }


def model_from_report(report: dict, report_path: str | None = None) -> ImuErrorModel:
    """From a characterization report (as read from JSON/YAML; schema checked), or from a
    fleet summary (``inskit.fleet/1``), whose ``error_model`` block holds the same ``source``
    and ``channels`` blocks for the fleet's percentile board."""
    where = f"report {report_path}" if report_path else "report"
    if isinstance(report, dict) and report.get("schema") == FLEET_SCHEMA:
        block = report.get("error_model")
        if not isinstance(block, dict):
            raise InputError(f"{where}: a fleet summary without an error model (no board was "
                             "characterized); nothing to export")
        report = {**block, "schema": REPORT_SCHEMA, "inskit_version": report.get("inskit_version", "")}
    if not isinstance(report, dict) or report.get("schema") != REPORT_SCHEMA:
        found = report.get("schema") if isinstance(report, dict) else type(report).__name__
        raise InputError(f"{where}: schema {found!r}, expected {REPORT_SCHEMA!r}")
    try:
        src, chans = report["source"], report["channels"]
        for key, v in (("source", src), ("channels", chans)):
            if not isinstance(v, dict):
                raise InputError(f"{where}: {key} must be a mapping, got {type(v).__name__}")
        details = src.get("details") or {}
        models, stats, ends = {}, {}, {}
        for name, block in chans.items():
            at = f"{where}: channels.{name}"
            if name not in CHANNEL_NAMES:
                raise InputError(f"{at}: unknown channel; a report's channels are {', '.join(CHANNEL_NAMES)}")
            kind = name.split("_")[0]
            if not isinstance(block, dict) or block.get("kind", kind) != kind:
                raise InputError(f"{at}: expected the block of a {kind} channel, got "
                                 f"{block.get('kind') if isinstance(block, dict) else block!r}")
            models[name] = ErrorModel.from_dict(block["model"], kind=kind, where=f"{at}.model")
            if models[name].kind != kind:
                raise InputError(f"{at}.model: a {models[name].kind} model in a {kind} channel")
            if block.get("statistics") is not None:
                stats[name] = _read_statistics(block["statistics"], kind, f"{at}.statistics")
            end = _read_curve_end(block.get("allan"))
            if end is not None:
                ends[name] = end
        sensor = src.get("sensor") or "unknown"
        if not isinstance(sensor, str):
            raise InputError(f"{where}: source.sensor must be a name, got {sensor!r}")
        rate = document_number(src["sample_rate_hz"], f"{where}: source.sample_rate_hz", lo=RATE_HZ[0],
                               hi=RATE_HZ[1], unit="Hz")
        return ImuErrorModel(channels=models, statistics=stats, sample_rate_hz=rate, sensor=sensor,
                   gyro_range_dps=details_number(details.get("gyro_range_dps")),
                   accel_range_g=details_number(details.get("accel_range_g")),
                   source_path=str(src.get("path", "")), report_path=report_path,
                   inskit_version=str(report.get("inskit_version", "")), curve_ends=ends)
    except InputError as exc:
        if str(exc).startswith(where):
            raise
        raise InputError(f"{where}: {exc}") from None
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise InputError(f"{where}: malformed report ({what_failed(exc)})") from None


def _read_statistics(d, kind: str, where: str) -> ChannelStats:
    """A channel's ``statistics`` block, units and numbers checked (null = no finite sample)."""
    if not isinstance(d, dict):
        raise InputError(f"{where}: expected a mapping, got {d!r}")
    unit, lim = RATE_UNITS[kind], COEFFICIENT_LIMIT[kind]
    vals = {}
    for key in ("mean", "std", "min", "max"):
        if d[key]["unit"] != unit:
            raise InputError(f"{where}.{key} is in {d[key]['unit']!r}, expected {unit!r}")
        vals[key] = document_number(d[key]["value"], f"{where}.{key}.value", lo=0.0 if key == "std" else -lim,
                                    hi=lim, unit=unit, null=math.nan)
    n = d["samples"]
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise InputError(f"{where}.samples must be a count >= 0, got {n!r}")
    return ChannelStats(mean_si=vals["mean"], std_si=vals["std"], min_si=vals["min"], max_si=vals["max"],
                        samples=n)


def _read_curve_end(allan) -> CurveEnd | None:
    """The curve's end from a report's ``allan`` block (None without one: a fleet model, an old
    or hand-made report); a malformed block gives None too, the bound then says it is the model's."""
    if not isinstance(allan, dict):
        return None
    try:
        arrays = {k: np.array([math.nan if v is None else float(v) for v in allan[k]], dtype=float)
                  for k in ("tau_s", "adev", "adev_low", "adev_high")}
        conf = float(allan["confidence"])
    except (KeyError, TypeError, ValueError):
        return None
    if len({a.size for a in arrays.values()}) != 1 or not 0 < conf < 1:
        return None
    with np.errstate(invalid="ignore", divide="ignore"):
        return curve_end(SimpleNamespace(confidence=conf, **arrays))


def load_model(path) -> ImuErrorModel:
    """Read a characterization report (``inskit characterize -o``, JSON or YAML) as a model.

    Parameters
    ----------
    path : str or os.PathLike, dict or ImuErrorModel
        The report file; a report already read as a dict; a model (returned as it is).

    Returns
    -------
    ImuErrorModel
        Its ``report_path`` is ``path``.

    Raises
    ------
    MissingFileError
        No such file, or it cannot be read.
    FormatError
        Not JSON/YAML, or a report of another schema or version. A fleet summary
        (``inskit characterize-many``, schema ``inskit.fleet/1``) is read as its error model.
    InputError
        A report whose model blocks are malformed.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import inskit
    >>> from inskit.io import bundled_log_path
    >>> char = inskit.characterize(inskit.load(bundled_log_path()), sensors=("gyro",))
    >>> imu = inskit.load_model(inskit.write_report(char, pathlib.Path(tempfile.mkdtemp()) / "r.json"))
    >>> sorted(imu.channels), imu.sample_rate_hz
    (['gyro_x', 'gyro_y', 'gyro_z'], 100.0)
    """
    if isinstance(path, ImuErrorModel):  # already a model: nothing to read
        return path
    if isinstance(path, dict):  # a report already read (json.load, read_report's data)
        return model_from_report(path)
    if not isinstance(path, (str, os.PathLike)):
        hint = (" (for a Characterization in memory: ImuErrorModel.from_characterization(char))"
                if hasattr(path, "channels") and hasattr(path, "source") else "")
        raise InputError(f"load_model(path): expected the path of a characterization report (str or "
                         f"os.PathLike), got {type(path).__name__}{hint}")
    data = read_document(path, "report", (REPORT_SCHEMA, FLEET_SCHEMA))
    return model_from_report(data, report_path=str(path))
