"""The validation report file, schema ``inskit.validation/1`` (JSON or YAML; docs/report-schema.md).

Every number sits in an object naming its unit or carries the unit in its key (``horizon_s``).
"""

from __future__ import annotations

import math

from .. import __version__
from ..docfile import write_document

__all__ = ["SCHEMA", "validation_to_dict", "write_validation"]

SCHEMA = "inskit.validation/1"


def _num(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _q(value, unit: str) -> dict:
    return {"value": _num(value), "unit": unit}


def _per_axis(axes, values, unit: str) -> dict:
    return {a: _q(v, unit) for a, v in zip(axes, values)}


def validation_to_dict(result) -> dict:
    """The ``inskit.validation/1`` document of a :class:`~inskit.validate.drift.DriftValidation`."""
    axes = result.axes
    horizons = []
    for h in result.horizons:
        t = h.test
        horizons.append({
            "horizon_s": _num(h.horizon_s),
            "windows": int(h.windows),
            "degrees_of_freedom": int(t.dof),
            "variance_ratio": _q(t.ratio, "1"),
            "variance_ratio_interval": {"low": _num(t.low), "high": _num(t.high), "unit": "1",
                                        "confidence": _num(t.confidence)},
            "p_value": _q(t.p_value, "1"),
            "accepted": bool(h.accepted),
            "predicted_sigma": _per_axis(axes, h.predicted_sigma_rad, "rad"),
            "measured_rms": _per_axis(axes, h.measured_rms_rad, "rad"),
        })
    return {
        "schema": SCHEMA,
        "inskit_version": __version__,
        "kind": "static drift",
        "verdict": result.verdict,
        "statistic": {
            "name": "variance ratio per horizon, Bonferroni over horizons",
            "description": ("R(h) = mean over windows and axes of (theta / sigma_predicted(h))^2; "
                            "nu R ~ chi^2_nu under the model, nu = axes x independent windows; the "
                            "family p-value is min(1, J min_j p_j) over the J horizons"),
            "p_value": _q(result.p_value, "1"),
            "significance": _q(result.significance, "1"),
        },
        "log": {"path": result.log_path, "sample_rate_hz": _num(result.sample_rate_hz),
                "duration_s": _num(result.duration_s)},
        "model": {"path": result.model_path},
        "calibration_s": _num(result.calibration_s),
        "axes": list(axes),
        "horizons": horizons,
        "predicted_curve": {
            "time_s": [_num(t) for t in result.curve_time_s],
            "sigma": {a: {"values": [_num(v) for v in result.curve_sigma_rad[:, i]], "unit": "rad"}
                      for i, a in enumerate(axes)},
        },
        "warnings": list(result.warnings),
    }


def write_validation(result, path):
    """Write the report of ``result`` to ``path`` (.json, .yaml, .yml); returns the path."""
    return write_document(validation_to_dict(result), path, "validation report")
