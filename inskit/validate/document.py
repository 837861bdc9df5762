"""The validation report file, schema ``inskit.validation/1`` (JSON or YAML; docs/report-schema.md).

Every number sits in an object naming its unit or carries the unit in its key (``horizon_s``).
"""

from __future__ import annotations

import math

from .. import __version__
from ..docfile import write_document

__all__ = ["SCHEMA", "ekf_to_dict", "gravity_to_dict", "noise_to_dict", "overall_verdict",
           "validation_to_dict", "write_validation"]

SCHEMA = "inskit.validation/1"


def _num(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _q(value, unit: str) -> dict:
    return {"value": _num(value), "unit": unit}


def _per_axis(axes, values, unit: str) -> dict:
    return {a: _q(v, unit) for a, v in zip(axes, values)}


def ekf_to_dict(ekf) -> dict:
    """The ``ekf`` block: NIS (and NEES) consistency of :func:`inskit.validate.ekf.ekf_consistency`."""
    out = {
        "updates": int(ekf.updates),
        "nis_mean": _q(ekf.nis_mean, "1"),
        "nis_acceptance": {"low": _num(ekf.nis_bounds[0]), "high": _num(ekf.nis_bounds[1]), "unit": "1"},
        "nis_consistent": bool(ekf.nis_consistent),
        "tilt_sigma": {"roll": _q(ekf.tilt_sigma_rad[0], "rad"), "pitch": _q(ekf.tilt_sigma_rad[1], "rad")},
    }
    if ekf.nees_mean is not None:
        out.update({"nees_mean": _q(ekf.nees_mean, "1"),
                    "nees_independent_samples": _q(ekf.nees_independent, "1"),
                    "nees_acceptance": {"low": _num(ekf.nees_bounds[0]), "high": _num(ekf.nees_bounds[1]),
                                        "unit": "1"},
                    "nees_consistent": bool(ekf.nees_consistent)})
    return out


def noise_to_dict(noise) -> dict | None:
    """The ``noise`` block: the log's own ADEV against the model's (:mod:`inskit.validate.noise`)."""
    if noise is None:
        return None
    return {
        "tau_s": [_num(t) for t in noise.tau_s],
        "confidence": _num(noise.confidence),
        "axes": {a: {"measured_adev": {"values": [_num(v) for v in noise.measured_adev_rad_s[:, j]], "unit": "rad/s"},
                     "measured_low": {"values": [_num(v) for v in noise.low_rad_s[:, j]], "unit": "rad/s"},
                     "measured_high": {"values": [_num(v) for v in noise.high_rad_s[:, j]], "unit": "rad/s"},
                     "model_adev": {"values": [_num(v) for v in noise.model_adev_rad_s[:, j]], "unit": "rad/s"},
                     "departs": [bool(d) for d in noise.departs[:, j]]}
                 for j, a in enumerate(noise.axes)},
        "findings": list(noise.findings()),
    }


def validation_to_dict(result, ekf=None) -> dict:
    """The ``inskit.validation/1`` document of a :class:`~inskit.validate.replay.DriftValidation`,
    with the EKF consistency block when ``ekf`` is given. ``verdict`` is ``pass`` only when the
    drift passes and, with an EKF run, its NIS (and NEES) are consistent."""
    axes = result.axes
    horizons = []
    for h in result.horizons:
        t = h.test
        horizons.append({
            "horizon_s": _num(h.horizon_s),
            "windows": int(h.windows),
            "degrees_of_freedom": int(t.dof),
            "effective_degrees_of_freedom": _q(t.effective_dof, "1"),
            "variance_ratio": _q(t.ratio, "1"),
            "variance_ratio_interval": {"low": _num(t.low), "high": _num(t.high), "unit": "1",
                                        "confidence": _num(t.confidence)},
            "p_value": _q(t.p_value, "1"),
            "accepted": bool(h.accepted),
            "predicted_sigma": _per_axis(axes, h.predicted_sigma_rad, "rad"),
            "measured_rms": _per_axis(axes, h.measured_rms_rad, "rad"),
            "prediction_relative_sd": _per_axis(axes, h.prediction_rel_sd or (0.0,) * len(axes), "1"),
        })
    return {
        "schema": SCHEMA,
        "inskit_version": __version__,
        "kind": "static drift",
        "verdict": overall_verdict(result, ekf),
        "drift_verdict": result.verdict,
        "statistic": {
            "name": "variance ratio per horizon, Bonferroni over horizons",
            "description": ("R(h) = mean over windows and axes of (theta / sigma_predicted(h))^2; "
                            "nu R ~ chi^2_nu under the model, nu = axes x independent windows; with "
                            "the prediction's own relative variance delta^2 per axis, nu_eff R ~ "
                            "chi^2_nu_eff, nu_eff = 2 / Var R (Satterthwaite); the family p-value is "
                            "min(1, J min_j p_j) over the J horizons"),
            "prediction_uncertainty": getattr(result, "prediction_uncertainty", ""),
            "p_value": _q(result.p_value, "1"),
            "significance": _q(result.significance, "1"),
        },
        "log": {"path": result.log_path, "sample_rate_hz": _num(result.sample_rate_hz),
                "duration_s": _num(result.duration_s),
                **({"time_range": {k: _num(v) for k, v in result.time_range.items()}}
                   if getattr(result, "time_range", None) else {})},
        "model": {"path": result.model_path},
        "calibration_s": _num(result.calibration_s),
        "axes": list(axes),
        "horizons": horizons,
        "predicted_curve": {
            "time_s": [_num(t) for t in result.curve_time_s],
            "sigma": {a: {"values": [_num(v) for v in result.curve_sigma_rad[:, i]], "unit": "rad"}
                      for i, a in enumerate(axes)},
        },
        "noise": noise_to_dict(getattr(result, "noise", None)),
        "warnings": list(result.warnings),
        **({"ekf": ekf_to_dict(ekf)} if ekf is not None else {}),
    }


def overall_verdict(result, ekf=None) -> str:
    """``pass`` when the drift passes and the EKF run (if any) is consistent."""
    ok = result.passed and (ekf is None or (ekf.nis_consistent and ekf.nees_consistent is not False))
    return "pass" if ok else "fail"


def gravity_to_dict(check) -> dict:
    """The ``inskit.validation/1`` document of a :class:`~inskit.validate.gravity.GravityCheck`."""
    rad = lambda v: _q(v, "rad")  # noqa: E731
    return {
        "schema": SCHEMA,
        "inskit_version": __version__,
        "kind": "rest-rotation-rest gravity",
        "verdict": check.verdict,
        "mismatch": rad(check.mismatch_rad),
        "bound": rad(check.bound_rad),
        "bound_parts": {"drift": rad(check.drift_rad), "gyro_scale": rad(check.gyro_scale_rad),
                        "accel_offset": rad(check.accel_offset_rad), "accel_scale": rad(check.accel_scale_rad)},
        "rotation_angle": rad(check.rotation_angle_rad),
        "first_rest_s": [_num(v) for v in check.first_rest_s],
        "last_rest_s": [_num(v) for v in check.last_rest_s],
        "integration_s": _num(check.integration_s),
    }


def write_validation(result, path, ekf=None):
    """Write the report of ``result`` (a DriftValidation, and ``ekf``; or a GravityCheck) to
    ``path`` (.json, .yaml, .yml); returns it."""
    doc = gravity_to_dict(result) if hasattr(result, "mismatch_rad") else validation_to_dict(result, ekf)
    return write_document(doc, path, "validation report")
