"""The characterization report file (schema ``inskit.characterization/1``), JSON or YAML.

Every number in the report sits in an object that names its unit (or carries the unit in its key,
as ``tau_s`` does). The later commands (``export-ekf-config``, ``simulate``, ``validate``) read it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..errors import FormatError, InputError, MissingFileError
from ..allan.noise import TERM_UNITS
from ..units import QUOTED_UNITS

# a key that ends in one of these names its number's unit (tau_s, sample_rate_hz, temp_span_c ...)
UNIT_SUFFIXES = ("_s", "_hz", "_c", "_rad_s", "_m_s2", "_dps", "_g", "_us", "_ms")

__all__ = ["SCHEMA", "characterization_to_dict", "check_report_path", "read_report", "write_report"]

SCHEMA = "inskit.characterization/1"
_SUFFIXES = (".json", ".yaml", ".yml")


def _num(x: Any) -> float | int | None:
    if x is None:
        return None
    if isinstance(x, (int, np.integer)):
        return int(x)
    x = float(x)
    return x if math.isfinite(x) else None


def _q(value: Any, unit: str) -> dict:
    return {"value": _num(value), "unit": unit}


def _array(a) -> list:
    return [_num(v) for v in np.asarray(a).ravel()]


def _term(term, kind: str) -> dict:
    if term.value is None:
        return {"value": None, "unit": term.unit, "reason": term.reason}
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
    return out


def _details(node, key: str = ""):
    """Reader facts as found in the source. A number whose key does not name its unit (a raw
    header field such as ``Fs``) is kept as the text it was, so no bare number hides in the report."""
    if isinstance(node, dict):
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
    return {
        "samples": int(q.samples),
        "duration_s": _num(q.duration_s),
        "sample_rate_hz": _num(q.sample_rate_hz),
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


def _model(model) -> dict:
    rate = model.rate_unit
    units = TERM_UNITS[model.kind]
    return {
        "basis": model.basis,
        "white_density": _q(model.white_density, units["white"]),
        "gauss_markov": [
            {"sigma": _q(gm.sigma, rate), "correlation_time_s": _num(gm.correlation_time_s)}
            for gm in model.gauss_markov
        ],
        "random_walk_density": _q(model.random_walk_density, units["random_walk"]),
        "quantization": _q(model.quantization, units["quantization"]),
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
                "dropped": [{"term": t, "reason": r} for t, r in ch.fit.dropped],
            },
            "model": _model(ch.model),
            "model_check": {
                "worst_ratio": _num(ch.check.worst_ratio),
                "tau_at_worst_s": _num(ch.check.tau_at_worst_s),
                "fraction_within_interval": _num(ch.check.fraction_within),
                "within_intervals": bool(ch.check.within),
            },
            "guidance": list(ch.guidance),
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
        "options": char.options,
        "warnings": list(char.warnings),
        "channels": channels,
        # additive blocks (issue 9): the motion verdict and the bias-vs-temperature fits
        "stationarity": char.stationarity.to_dict() if getattr(char, "stationarity", None) else None,
        "temperature": getattr(char, "temperature", None),
    }


def check_report_path(path) -> Path:
    """``path`` as a Path if a report can be written there (known suffix, existing directory).

    The CLI calls it before the analysis, so that a mistyped ``-o`` fails at once, not after it.
    """
    return check_output_path(path, "report", _SUFFIXES)


def check_output_path(path, what: str, suffixes) -> Path:
    """``path`` as a Path if its suffix is one of ``suffixes`` and its directory exists; else the
    InputError / MissingFileError that names ``what`` (``"report"``, ``"plot"``) and the path."""
    path = Path(path)
    if path.suffix.lower() not in suffixes:
        raise InputError(f"{what} {path}: unknown suffix {path.suffix!r}; use {', '.join(suffixes[:-1])} "
                         f"or {suffixes[-1]}")
    if not path.parent.is_dir():
        raise MissingFileError(f"{what} {path}: directory {path.parent} does not exist")
    return path


def write_report(char, path) -> Path:
    """Write the report as JSON (``.json``) or YAML (``.yaml``/``.yml``), chosen by suffix."""
    path = check_report_path(path)
    data = characterization_to_dict(char)
    if path.suffix.lower() == ".json":
        text = json.dumps(data, indent=2, allow_nan=False) + "\n"
    else:
        text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise MissingFileError(f"report {path}: cannot write it ({exc.strerror or exc})") from None
    return path


def read_report(path) -> dict:
    """Read a report written by :func:`write_report` and check its schema."""
    path = Path(path)
    if not path.is_file():
        raise MissingFileError(f"report {path}: no such file")
    try:
        text = path.read_text(encoding="utf-8")
        data = json.loads(text) if path.suffix.lower() == ".json" else yaml.safe_load(text)
    except (ValueError, yaml.YAMLError, UnicodeDecodeError) as exc:
        raise FormatError(f"report {path}: not valid JSON/YAML ({str(exc).splitlines()[0]})") from None
    except OSError as exc:  # e.g. no read permission: the user's file, not an internal fault
        raise MissingFileError(f"report {path}: cannot read it ({exc.strerror or exc})") from None
    if not isinstance(data, dict) or data.get("schema") != SCHEMA:
        found = data.get("schema") if isinstance(data, dict) else type(data).__name__
        raise FormatError(f"report {path}: schema {found!r}, expected {SCHEMA!r}")
    return data
