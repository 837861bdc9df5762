"""Every command that reads a file, every format it may be given in, every way the file can be
wrong: one line on stderr naming the file and what is wrong with it, exit 2, no traceback
(issue 19, class 4: "a missing file through one path, a format refusal through another"); and
every output option sent where no file can be written (no such folder, a folder, under a file).

The table is built from the commands' own vocabularies (the log suffixes ``inskit.load``
dispatches on, the document suffixes, every ``export-ekf-config --format``), so a new format or
command slot is covered by adding it here. What each line must say is fixed by the kind of
damage, not by the reader: a missing file says so, an empty one says it is empty, a folder says
it is a directory.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from inskit.cli import main
from inskit.export import FORMATS, target

pytestmark = pytest.mark.timeout(120)

ROOT = Path(__file__).resolve().parents[2]
LOG = ROOT / "tests" / "data" / "tomisuarez2-ImuCalibration" / "static-100s-100hz-raw.csv"
BIN = ROOT / "tests" / "data" / "pymavlink" / "test.BIN"

#: every suffix inskit.load dispatches on, the sniffed .log and no suffix at all
LOG_SUFFIXES = (".csv", ".tsv", ".txt", ".tlog", ".bin", ".ulg", ".bag", ".db3", ".mcap", ".log", "")
DOC_SUFFIXES = (".json", ".yaml", ".yml")
KINDS = ("missing", "empty", "directory", "garbage", "other-format")
#: what the one line must contain for each kind (besides the file's path)
SAYS = {"missing": ("no such file",), "empty": ("empty",), "directory": ("directory",)}


def _bad(tmp_path: Path, kind: str, suffix: str, doc: bool) -> Path:
    p = tmp_path / f"input{suffix}"
    if kind == "empty":
        p.write_bytes(b"")
    elif kind == "directory":
        p.mkdir()
    elif kind == "garbage":  # seeded bytes of no format, a NUL among them
        p.write_bytes(np.random.default_rng(19).integers(0, 256, 4000, dtype=np.uint8).tobytes())
    elif kind == "other-format":  # a real file of another kind: a log where a document goes
        p.write_bytes(LOG.read_bytes()[:4000] if doc else BIN.read_bytes()[:4000])
        if suffix == ".bin" and not doc:
            p.write_bytes(LOG.read_bytes()[:4000])
    return p


def _log_slots(report: Path):
    """(command id, argv with FILE where the log goes)"""
    yield "characterize", ["characterize", "FILE", "-q"]
    yield "validate", ["validate", "FILE", "--model", str(report), "-q"]
    yield "simulate --log", ["simulate", str(report), "--trajectory", "log", "--log", "FILE",
                             "--analytic-only", "-q"]


def _doc_slots(report: Path):
    for fmt in FORMATS:
        yield f"export-ekf-config --format {fmt}", ["export-ekf-config", "FILE", "--format", fmt]
    yield "export-ekf-config --config", ["export-ekf-config", str(report), "--config", "FILE"]
    yield "validate --model", ["validate", str(LOG), "--model", "FILE", "-q"]
    yield "validate --ekf-config", ["validate", str(LOG), "--model", str(report), "--ekf-config", "FILE", "-q"]
    yield "simulate", ["simulate", "FILE", "--analytic-only", "-q"]
    yield "html", ["html", "FILE", "-q"]
    yield "record mpu6050 --model", ["record", "mpu6050", "--emulate", "--model", "FILE", "--duration-s", "1",
                                     "--out", "OUT", "-q"]


def _check(capsys, tmp_path, argv, path: Path, kind: str) -> str:
    argv = [str(path) if a == "FILE" else str(tmp_path / "out.csv") if a == "OUT" else a for a in argv]
    code = main(argv)
    out, err = capsys.readouterr()
    lines = [ln for ln in err.splitlines() if ln.strip()]
    where = f"{' '.join(argv)}\n{err}"
    assert code == 2, where
    assert len(lines) == 1 and lines[0].startswith("inskit: error: "), where
    assert "Traceback" not in err and "internal error" not in err, where
    line = lines[0]
    assert str(path) in line, where
    said = line.replace(str(path), "FILE")  # the words, not the file's name
    for word in SAYS.get(kind, ()):
        assert word in said, where
    if kind not in ("missing",):
        assert "no such file" not in said, where  # it is there: never blamed on its absence
    assert not (tmp_path / "out.csv").exists()
    return line


@pytest.mark.parametrize("kind", KINDS)
def test_every_log_slot_and_format(tmp_path, capsys, report, kind):
    for suffix in LOG_SUFFIXES:
        path = _bad(tmp_path, kind, suffix, doc=False)
        for _, argv in _log_slots(report):
            _check(capsys, tmp_path, argv, path, kind)


@pytest.mark.parametrize("kind", KINDS)
def test_every_document_slot_and_format(tmp_path, capsys, report, kind):
    for suffix in DOC_SUFFIXES:
        path = _bad(tmp_path, kind, suffix, doc=True)
        for _, argv in _doc_slots(report):
            _check(capsys, tmp_path, argv, path, kind)


@pytest.mark.parametrize("kind", ["missing", "directory"])
def test_characterize_many_names_the_pattern(tmp_path, capsys, kind):
    # a fleet skips a bad log and says so in its index; a name that matches no log is refused
    path = _bad(tmp_path, kind, ".csv", doc=False)
    line = _check(capsys, tmp_path, ["characterize-many", "FILE", "-o", str(tmp_path / "fleet"), "-q"], path,
                  "other-format")
    assert "no log file matches" in line


# ----------------------------------------------------------------------------------- outputs

def _out_slots(report: Path):
    """(argv with OUT where the output goes, the suffix it takes)"""
    log = ["characterize", str(LOG), "--sensors", "gyro", "-q"]
    yield [*log, "-o", "OUT"], ".json"
    yield [*log, "--plot", "OUT"], ".png"
    yield [*log, "--html", "OUT"], ".html"
    yield [*log, "--curve-csv", "OUT"], ".csv"
    for fmt in FORMATS:
        yield ["export-ekf-config", str(report), "--format", fmt, "-o", "OUT"], target(fmt).SUFFIXES[0]
    sim = ["simulate", str(report), "--analytic-only", "-q"]
    yield [*sim, "-o", "OUT"], ".json"
    yield [*sim, "--plot", "OUT"], ".png"
    yield [*sim, "--html", "OUT"], ".html"
    val = ["validate", str(LOG), "--model", str(report), "-q"]
    yield [*val, "-o", "OUT"], ".json"
    yield [*val, "--plot", "OUT"], ".png"
    yield ["html", str(report), "-o", "OUT"], ".html"
    yield ["record", "mpu6050", "--emulate", "--duration-s", "1", "--out", "OUT", "-q"], ".csv"
    yield ["record", "mavlink", "--connect", "udpin:127.0.0.1:0", "--duration-s", "1", "--out", "OUT", "-q"], ".tlog"


#: where the output is sent, and the words that must say what is wrong with it
OUT_KINDS = {"no-directory": ("does not exist",), "a-directory": ("directory",),
             "under-a-file": ("not a directory",)}


@pytest.mark.parametrize("kind", sorted(OUT_KINDS))
def test_every_output_slot(tmp_path, capsys, report, kind):
    (tmp_path / "plain").write_text("x")
    for argv, suffix in _out_slots(report):
        if kind == "no-directory":
            out = tmp_path / "missing" / f"out{suffix}"
        elif kind == "a-directory":
            out = tmp_path / f"folder{suffix}"
            out.mkdir(exist_ok=True)
        else:
            out = tmp_path / "plain" / f"out{suffix}"
        argv = [str(out) if a == "OUT" else a for a in argv]
        code = main(argv)
        err = capsys.readouterr().err
        lines = [ln for ln in err.splitlines() if ln.strip()]
        where = f"{' '.join(argv)}\n{err}"
        assert code == 2 and len(lines) == 1 and "Traceback" not in err, where
        assert str(out) in lines[0], where
        said = lines[0].replace(str(out), "OUT")
        assert any(w in said for w in OUT_KINDS[kind]), where
        assert not (tmp_path / "missing").exists()
