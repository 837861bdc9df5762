"""A CSV cut short at its end (a recorder killed, a disk full, a file still being written) keeps
every complete row and drops only the cut last line, with one warning; the reader closes its file
on every error.

The expected rows are counted from the bytes the test cuts (the line ends before the cut) and
their values are the ones written (shortest round-trip repr: exact) or numpy.loadtxt's parse of
the whole file (the peer parser), never the reader's own output.
"""

from __future__ import annotations

import gc
import io
import sys
import warnings

import numpy as np
import pytest

import inskit
from inskit.errors import ConfigError, FormatError, InskitError
from inskit.io.csv import CanonicalCsvWriter, read_csv, stream

RATE_HZ = 100.0


def recorder_rows(n: int = 120, seed: int = 3) -> np.ndarray:
    """Rows as the MPU6050 recorder writes them: t_s, gyro [rad/s], accel [m/s^2], temp [deg C]."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / RATE_HZ
    gyro = rng.normal(0.0, 2e-3, (n, 3))
    accel = rng.normal(0.0, 2e-2, (n, 3)) + [0.0, 0.0, 9.80665]
    temp = 24.0 + rng.integers(-200, 200, n) / 340.0  # the MPU6050's 1/340 deg C counts
    return np.column_stack([t, gyro, accel, temp])


def data_lines_before(raw: bytes) -> int:
    """Complete data rows in ``raw``: line ends after the header's."""
    return raw.count(b"\n") - 1


def last_two_rows(raw: bytes) -> range:
    """Every cut offset from the start of the second-to-last row to the end of the file."""
    start = raw.rindex(b"\n", 0, raw.rindex(b"\n", 0, len(raw) - 1)) + 1
    return range(start, len(raw) + 1)


def cut_warnings(log) -> list[str]:
    return [w for w in log.quality.warnings if "last line cut short" in w]


# ----------------------------------------------------------------------------- the recorder's CSV


#: the MPU6050 recorder's key,value lines above its header (its chip settings)
MPU_PREAMBLE = (("DLPF_CFG", 3), ("SMPLRT_DIV", 19), ("FS_SEL", 0), ("AFS_SEL", 0))


@pytest.mark.parametrize("preamble", [(), MPU_PREAMBLE])
def test_recorder_csv_cut_at_every_byte_of_the_last_two_rows_keeps_every_complete_row(tmp_path, preamble):
    full = tmp_path / "rec.csv"
    rows = recorder_rows()
    with CanonicalCsvWriter(full, preamble=preamble) as w:  # the writer the MPU6050 recorder uses
        w.write_rows(rows)
    raw = full.read_bytes()
    cut_path = tmp_path / "cut.csv"
    offsets = last_two_rows(raw)
    assert len(offsets) > 2 * 100  # two rows of 8 long reprs
    for cut in offsets:
        cut_path.write_bytes(raw[:cut])
        want = data_lines_before(raw[:cut]) - len(preamble)
        log = read_csv(cut_path)
        assert log.samples == want, cut
        # t_s is the log's fit of the sample clock to the stamps: equal to 1e-9 s (the fit's
        # rounding, far below the 10 ms period); the channels are the written values exactly
        np.testing.assert_allclose(log.t_s, rows[:want, 0], rtol=0, atol=1e-9)
        np.testing.assert_array_equal(log.gyro_rad_s, rows[:want, 1:4])
        np.testing.assert_array_equal(log.accel_m_s2, rows[:want, 4:7])
        np.testing.assert_array_equal(log.temp_c, rows[:want, 7])
        msgs = cut_warnings(log)
        if raw[cut - 1:cut] == b"\n":
            assert msgs == []  # cut between rows: nothing was cut short
        else:
            assert len(msgs) == 1 and msgs[0].startswith(f"{cut_path}: line {want + 2 + len(preamble)}: last line cut "
                                                         "short (no line end, ")
            assert msgs[0].endswith("): dropped; the rows before it are kept")


def test_recorder_csv_cut_reads_through_load_and_says_how_many_fields(tmp_path):
    rows = recorder_rows()
    p = tmp_path / "rec.csv"
    with CanonicalCsvWriter(p) as w:
        w.write_rows(rows)
    raw = p.read_bytes()
    at = raw.rindex(b"\n", 0, len(raw) - 1) + 1  # start of the last row
    cut = raw.index(b",", raw.index(b",", raw.index(b",", at) + 1) + 1)  # after 3 fields
    p.write_bytes(raw[:cut])
    log = inskit.load(p)  # the format sniffer and the reader
    assert log.samples == rows.shape[0] - 1
    n = rows.shape[0] + 1  # file line of the last row
    assert cut_warnings(log) == [f"{p}: line {n}: last line cut short (no line end, 3 of 8 fields): "
                                 "dropped; the rows before it are kept"]


# ----------------------------------------------------------------------------- other writers

# (name, format of one value, the cut always visible in the last field)
WRITERS = [
    ("repr", repr, False),  # Python str/repr: numbers of varying length
    ("fixed-6", "{:.6f}".format, True),
    ("exp", "{:+.6e}".format, True),
    ("g9", "{:.9g}".format, False),  # the sunsided/sensor-fusion exports
]


def generic_file(fmt, n: int = 60, seed: int = 5, delim: str = ",", end: str = "\n") -> bytes:
    rng = np.random.default_rng(seed)
    head = delim.join(["t_s", "gyro_x_rad_s", "gyro_y_rad_s", "accel_z_m_s2", "temp_c"])
    lines = [head]
    for i in range(n):
        vals = [i / RATE_HZ, *rng.normal(0, 1e-3, 2), 9.81 + rng.normal(0, 1e-2), 25 + rng.normal(0, 0.3)]
        lines.append(delim.join(fmt(float(v)) for v in vals))
    return (end.join(lines) + end).encode()


@pytest.mark.parametrize("name,fmt,visible", WRITERS, ids=[w[0] for w in WRITERS])
def test_other_writers_cut_anywhere_in_the_last_two_rows(tmp_path, name, fmt, visible):
    """Every complete row is kept with loadtxt's values; the cut line is dropped with a warning,
    or, only where the cut cannot be seen (a number of varying length cut between two digits,
    or a whole row without its line end), kept with the value its text says."""
    raw = generic_file(fmt)
    peer = np.loadtxt(io.BytesIO(raw), delimiter=",", skiprows=1)
    p = tmp_path / "g.csv"
    kept_cut = 0
    for cut in last_two_rows(raw):
        p.write_bytes(raw[:cut])
        want = data_lines_before(raw[:cut])
        log = read_csv(p, sample_rate_hz=None)
        got = np.column_stack([log.t_s, log.gyro_rad_s[:, :2], log.accel_m_s2[:, 2], log.temp_c])
        np.testing.assert_allclose(got[:want, 0], peer[:want, 0], rtol=0, atol=1e-9)  # clock fit
        np.testing.assert_array_equal(got[:want, 1:], peer[:want, 1:])
        if raw[cut - 1:cut] == b"\n":
            assert log.samples == want and not cut_warnings(log)
            continue
        line = raw[raw.rindex(b"\n", 0, cut) + 1:cut].decode()
        whole = raw[cut:cut + 1] == b"\n"  # only the line end is missing
        if log.samples == want + 1:  # kept: the fields are complete and look whole
            assert not cut_warnings(log)
            np.testing.assert_array_equal(got[want, 1:], [float(f) for f in line.split(",")[1:]])
            assert whole or not visible, line
            kept_cut += not whole
        else:
            assert log.samples == want and len(cut_warnings(log)) == 1, line
            assert not whole, line  # a whole row is never dropped outside the recorder's layout
    if visible:
        assert kept_cut == 0


def test_a_whole_last_row_without_line_end_is_a_row(tmp_path):
    raw = generic_file(repr)
    p = tmp_path / "g.csv"
    p.write_bytes(raw[:-1])
    log = read_csv(p)
    assert log.samples == 60 and not cut_warnings(log)


@pytest.mark.parametrize("tail,why", [
    ("0.61,1.234567e-03,-2.5e-03,9.81,25.", "ends with a decimal point"),
    ("0.61,1.2e-03,-2.5e-03,9.81,2", "has no decimal point"),
    ("0.61,1.2e-03,-2.5e-03,9.81,2.5e-", "4 of 5 fields, then '2.5e-'"),
    ("0.61,1.2e-03,-2.5e-03,9.81,", "4 of 5 fields"),
    ("0.61,1.2e-03,-2.5e-03", "3 of 5 fields"),
])
def test_visible_cuts_of_the_last_field(tmp_path, tail, why):
    rows = "".join(f"{i / 100},1.5e-03,-2.5e-03,9.81,25.{i % 10}5\n" for i in range(61))
    p = tmp_path / "v.csv"
    p.write_text("t_s,gyro_x_rad_s,gyro_y_rad_s,accel_z_m_s2,temp_c\n" + rows + tail)
    log = read_csv(p)
    assert log.samples == 61
    (msg,) = cut_warnings(log)
    assert msg.startswith(f"{p}: line 63: last line cut short (no line end, ") and why in msg


@pytest.mark.parametrize("layout", ["semicolon-decimal-comma", "tab", "whitespace", "crlf",
                                    "trailing-delimiter", "quoted", "fixed-width"])
def test_cut_is_seen_in_every_dialect(tmp_path, layout):
    """The last field cut to '25' of '25.37' (no decimal point, unlike every row before), and to
    two fields, in each dialect the reader takes."""
    d, end, q, pad = ",", "\n", "", ""
    if layout == "semicolon-decimal-comma":
        d = ";"
    elif layout == "tab":
        d = "\t"
    elif layout == "whitespace":
        d = " "
    elif layout == "crlf":
        end = "\r\n"
    elif layout == "quoted":
        q = '"'
    elif layout == "fixed-width":
        pad = "{:>12}"
    names = ["t_s", "gyro_x_rad_s", "temp_c"]

    def row(i: int) -> str:
        vals = [f"{i / 100:.2f}", f"{(-1) ** i * 1e-3 * (i % 7):.6f}", f"25.{10 + i % 80}"]
        if d == ";":
            vals = [v.replace(".", ",") for v in vals]
        vals = [pad.format(q + v + q) if pad else q + v + q for v in vals]
        return d.join(vals) + (d if layout == "trailing-delimiter" else "")

    lines = [d.join(names) + (d if layout == "trailing-delimiter" else "")] + [row(i) for i in range(50)]
    full = end.join(lines) + end
    last = row(50)
    p = tmp_path / "d.csv"
    for cut_to in ("25", "two fields"):
        if cut_to == "25":
            k = last.rindex("25")
            text = full + last[:k + 2]
        else:
            text = full + d.join(last.split(d)[:2])
        p.write_bytes(text.encode())
        log = read_csv(p)
        assert log.samples == 50, (layout, cut_to)
        assert len(cut_warnings(log)) == 1 and f"{p}: line 52: " in cut_warnings(log)[0]
    p.write_bytes((full + last).encode())  # the whole row without a line end is a row
    log = read_csv(p)
    assert log.samples == 51 and not cut_warnings(log)
    assert log.temp_c[-1] == float(f"25.{10 + 50 % 80}")


def test_the_rows_before_a_cut_in_the_next_piece_judge_its_form(tmp_path, monkeypatch):
    """The cut line alone in the file's last piece: its form is judged against the end of the
    piece before (a fixed 6-decimal writer, the last field cut to fewer decimals). The complete
    rows fill the reader's first 64 KiB block exactly (the header padded with spaces), so with
    small pieces the next and last piece holds the cut line only."""
    monkeypatch.setattr(stream, "CHUNK_BYTES", 4099)
    head_block = 1 << 16
    assert stream._HEAD_BLOCK == head_block
    rows = generic_file("{:.6f}".format, n=2000).decode().split("\n")[1:-1]
    header = "t_s,gyro_x_rad_s,gyro_y_rad_s,accel_z_m_s2,temp_c"
    total, k = len(header) + 1, 0
    while total + len(rows[k]) + 1 <= head_block:
        total += len(rows[k]) + 1
        k += 1
    body = header + " " * (head_block - total) + "\n" + "".join(r + "\n" for r in rows[:k])
    assert len(body) == head_block
    last = rows[k]
    p = tmp_path / "pieces.csv"
    pieces_of_the_cut = []
    mend = stream.TextLog._mend_last

    def spy(self, piece, line, head):
        pieces_of_the_cut.append(piece)
        return mend(self, piece, line, head)

    monkeypatch.setattr(stream.TextLog, "_mend_last", spy)
    for j in range(1, len(last)):  # every cut inside the last row
        p.write_text(body + last[:j])
        log = read_csv(p)
        assert log.samples == k and len(cut_warnings(log)) == 1, last[:j]
        assert pieces_of_the_cut[-1] == last[:j].encode()  # alone in its piece
    p.write_text(body + last)  # whole, without a line end: a row
    assert read_csv(p).samples == k + 1


@pytest.mark.parametrize("rows", [50, 5000])  # in the head block, and past it
def test_a_multibyte_character_cut_in_two(tmp_path, rows):
    """A row ending in a unit with a non-ASCII sign, cut inside the character's bytes."""
    body = "t_s,gyro_x_rad_s,temp_c\n" + "".join(f"{i / 100},{1e-3 * (i % 7)},25.{i % 9}1\n"
                                                 for i in range(rows))
    p = tmp_path / "u.csv"
    p.write_bytes(body.encode() + "0.5,0.001,°".encode()[:-1])  # '°' is two bytes in UTF-8
    log = read_csv(p)
    assert log.samples == rows
    assert cut_warnings(log) == [f"{p}: line {rows + 2}: last line cut short (no line end, a "
                                 "character cut in two): dropped; the rows before it are kept"]
    p.write_bytes(body.encode() + "# end of the run at 25 °".encode()[:-1])  # a comment
    log = read_csv(p)
    assert log.samples == rows and not cut_warnings(log)
    p.write_bytes(body.encode() + "0.5,0.0\xff1".encode("latin-1"))  # a bad byte is no cut
    with pytest.raises(FormatError, match=rf"^{p}: line {rows + 2}: not UTF-8 text"):
        read_csv(p)


# ----------------------------------------------------------------------------- still refused


def test_only_the_last_line_gets_the_grace(tmp_path):
    raw = generic_file(repr).decode().split("\n")
    p = tmp_path / "mid.csv"
    short = ",".join(raw[30].split(",")[:3])
    p.write_text("\n".join(raw[:30] + [short] + raw[31:]))
    with pytest.raises(FormatError, match=rf"^{p}: line 31: expected 5 fields, found 3: "):
        read_csv(p)
    p.write_text("\n".join(raw[:-2] + [short]) + "\n")  # short, but with a line end: not a cut
    with pytest.raises(FormatError, match=rf"^{p}: line 61: expected 5 fields, found 3: "):
        read_csv(p)
    p.write_text("\n".join(raw[:-1] + ["END OF LOG"]))  # a trailer, not a row cut short
    with pytest.raises(FormatError, match=rf"^{p}: line 62: expected 5 fields, found 1: "):
        read_csv(p)
    p.write_text("\n".join(raw[:-1] + ["0.5,n/a,3"]))  # a word before the cut: no row's start
    with pytest.raises(FormatError, match=rf"^{p}: line 62: expected 5 fields, found 3: "):
        read_csv(p)


def test_a_file_whose_only_row_is_cut_says_so(tmp_path):
    p = tmp_path / "one.csv"
    p.write_text("t_s,gyro_x_rad_s,temp_c\n0.0,0.001")
    with pytest.raises(FormatError, match=rf"^{p}: header but no complete data row: line 2, the "
                                          "only one, is cut short"):
        read_csv(p)


# ----------------------------------------------------------------------------- the file is closed


def unclosed_file_warnings(call) -> list[str]:
    """ResourceWarnings (made errors) of files left open by ``call``, seen when collected."""
    seen = []
    hook = sys.unraisablehook
    sys.unraisablehook = lambda u: seen.append(u)  # an error in a destructor arrives here
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("error", ResourceWarning)
            try:
                call()
            except InskitError:
                pass
            gc.collect()
    finally:
        sys.unraisablehook = hook
    return ([str(u.exc_value) for u in seen if isinstance(u.exc_value, ResourceWarning)]
            + [str(w.message) for w in caught if issubclass(w.category, ResourceWarning)])


def _raising_progress(event):
    raise ConfigError("progress callback refused the event")


@pytest.mark.parametrize("kwargs,error", [
    (dict(columns={"gyro_x": "gyro_y_rad_s"}), "column map gives gyro_x but no gyro_unit option"),
    (dict(columns={"t_s": "nope"}), "no column 'nope' for t_s"),
    (dict(columns={"gyro_x": "gyro_y_rad_s", "bogus": "t_s"}, gyro_unit="rad/s"), "unknown column role"),
    (dict(time_unit="ms"), "says s but time_unit='ms'"),
    (dict(progress=_raising_progress), "progress callback refused"),
])
def test_errors_after_opening_close_the_file(tmp_path, kwargs, error):
    p = tmp_path / "ok.csv"
    with CanonicalCsvWriter(p) as w:
        w.write_rows(recorder_rows())
    with pytest.raises(InskitError, match=error):  # the error this case is about
        read_csv(p, **kwargs)
    gc.collect()  # what the pytest.raises above left behind is not this check's
    assert unclosed_file_warnings(lambda: read_csv(p, **kwargs)) == []
