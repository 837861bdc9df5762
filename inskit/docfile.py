"""Reading and writing inskit's self-describing documents (reports, EKF configs, drift files).

Every document is a JSON or YAML mapping whose ``schema`` key names its kind and version
(``inskit.characterization/1``, ``inskit.ekf_config/1``, ``inskit.drift/1``,
``inskit.validation/1``). The suffix picks the syntax. A document of another schema, or of a
newer major version, is refused with one line naming the file.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Sequence

import numpy as np
import yaml

from .errors import FormatError, InputError, MissingFileError, OutputError

__all__ = ["DOCUMENT_SUFFIXES", "check_output_path", "json_number", "quantity", "read_document",
           "write_document"]

DOCUMENT_SUFFIXES = (".json", ".yaml", ".yml")


def json_number(x) -> float | int | None:
    """A number as a document holds it: ints stay ints, finite floats are floats, and None, NaN
    or inf become None (JSON has no NaN; an absent value reads as null)."""
    if x is None:
        return None
    if isinstance(x, (int, np.integer)):
        return int(x)
    x = float(x)
    return x if math.isfinite(x) else None


def quantity(value, unit: str) -> dict:
    """``{"value": ..., "unit": ...}``: how every number with a unit sits in a document."""
    return {"value": json_number(value), "unit": unit}


def check_output_path(path, what: str, suffixes: Sequence[str] = DOCUMENT_SUFFIXES) -> Path:
    """``path`` as a Path if a ``what`` ("report", "plot", ...) can be written there.

    Raises
    ------
    InputError
        The suffix is not one of ``suffixes``.
    OutputError
        The directory does not exist, or ``path`` is a directory.
    """
    path = Path(path)
    if path.suffix.lower() not in suffixes:
        listed = ", ".join(suffixes[:-1]) + f" or {suffixes[-1]}" if len(suffixes) > 1 else suffixes[0]
        raise InputError(f"{what} {path}: unknown suffix {path.suffix!r}; use {listed}")
    if path.is_dir():
        raise OutputError(f"{what} {path}: is a directory")
    if not path.parent.is_dir():
        why = "is a file, not a directory" if path.parent.exists() else "does not exist"
        raise OutputError(f"{what} {path}: directory {path.parent} {why}")
    return path


def dumps(data: dict, suffix: str) -> str:
    """``data`` as JSON (suffix ``.json``) or YAML text; NaN is refused (JSON has none)."""
    if suffix.lower() == ".json":
        return json.dumps(data, indent=2, allow_nan=False) + "\n"
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


def write_text(text: str, path: Path, what: str) -> Path:
    """Write ``text`` to ``path``; an OS failure (permission, full disk) is an OutputError."""
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise OutputError(f"{what} {path}: cannot write it ({exc.strerror or exc})") from None
    return path


def write_document(data: dict, path, what: str) -> Path:
    """Write ``data`` as JSON or YAML by ``path``'s suffix; returns the path."""
    path = check_output_path(path, what)
    return write_text(dumps(data, path.suffix), path, what)


def read_document(path, what: str, schema: str) -> dict:
    """Read a JSON/YAML document and check that its ``schema`` is ``schema`` (e.g.
    ``"inskit.characterization/1"``). The same name with a newer version is refused as such."""
    path = Path(path)
    if not path.is_file():
        raise MissingFileError(f"{what} {path}: no such file")
    try:
        text = path.read_text(encoding="utf-8")
        data = json.loads(text) if path.suffix.lower() == ".json" else yaml.safe_load(text)
    except (ValueError, yaml.YAMLError, UnicodeDecodeError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise FormatError(f"{what} {path}: not valid JSON/YAML ({first})") from None
    except OSError as exc:
        raise MissingFileError(f"{what} {path}: cannot read it ({exc.strerror or exc})") from None
    if not isinstance(data, dict):  # a CSV log or an empty file read as YAML: no schema to name
        kind = {"str": "plain text", "list": "a list", "NoneType": "empty"}.get(
            type(data).__name__, f"a {type(data).__name__}")
        raise FormatError(f"{what} {path}: not an inskit document (its content is {kind}, not a "
                          f"mapping); expected schema {schema!r}")
    found = data.get("schema")
    if found != schema:
        name = schema.split("/")[0]
        if isinstance(found, str) and found.split("/")[0] == name:
            raise FormatError(f"{what} {path}: schema {found!r} is a version this inskit does not read "
                              f"(it reads {schema!r}); upgrade inskit or rewrite the file")
        shown = found if found is not None else "none"
        raise FormatError(f"{what} {path}: schema {shown!r}, expected {schema!r}")
    return data
