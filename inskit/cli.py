"""The ``inskit`` console script: parse, call one library function, print or write.

Exit codes: 0 success, 2 bad usage or bad input (one clear line on stderr), 1 internal fault.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
import time
from pathlib import Path

from . import __version__
from .errors import ConfigError, InskitError

EXIT_OK, EXIT_FAULT, EXIT_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # bad usage: one line, exit 2 (argparse's own convention too)
        self.print_usage(sys.stderr)
        self.exit(EXIT_INPUT, f"inskit: error: {message}\n")


def _progress_bar(args, desc: str):
    """A tqdm bar on stderr, silent when stderr is not a terminal or with --quiet."""
    if getattr(args, "quiet", False) or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=0, desc=desc, unit="tau", file=sys.stderr, leave=False)

    def update(done: int, total: int) -> None:
        if bar.total != total:
            bar.total = total
        bar.n = done
        bar.refresh()

    return update, bar.close


def _column_map(text: str | None) -> dict | None:
    if not text:
        return None
    out = {}
    for item in text.split(","):
        if "=" not in item:
            raise ConfigError(f"--columns: expected NAME=COLUMN pairs like gyro_x=GyroX, got {item!r}")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip()
    return out


def _load_options(args) -> dict:
    opts = {}
    for name in ("sample_rate_hz", "sensor", "gyro_range_dps", "accel_range_g", "gyro_unit",
                 "accel_unit", "temp_unit", "time_unit", "timestamps", "delimiter", "imu", "message",
                 "raw_imu_units"):
        v = getattr(args, name, None)
        if v is not None:
            opts[name] = v
    cols = _column_map(getattr(args, "columns", None))
    if cols:
        opts["columns"] = cols
    return opts


# ------------------------------------------------------------------------------ characterize
def _cmd_characterize(args) -> int:
    from .io import bundled_log_path, load

    path = args.log
    if path is None:
        path = bundled_log_path()
        print(f"no LOG given: analysing the bundled real MPU6050 log {path.name} "
              f"(7.5 min at rest, 100 Hz; see {path.parent.parent / 'PROVENANCE.md'})", file=sys.stderr)
    t0 = time.perf_counter()
    log = load(path, **_load_options(args))
    t_read = time.perf_counter() - t0
    # the analysis modules load after the log so that bad input is reported at once
    from .characterize import characterize
    from .report.reportfile import check_report_path, write_report
    from .report.tables import format_paper_table, format_quality, format_terms_table

    # output paths are checked before the analysis, which can take minutes on a long log
    if args.output:
        check_report_path(args.output)
    if args.plot:
        from .report.plot import check_plot_path

        check_plot_path(args.plot)
    sensors = ("gyro", "accel") if args.sensors == "all" else (args.sensors,)
    update, close = _progress_bar(args, "Allan deviation")
    try:
        char = characterize(
            log, sensors=sensors, overlapping=not args.non_overlapping, tau_s=args.tau_s,
            grid=args.grid, points_per_decade=args.points_per_decade,
            min_clusters=args.min_clusters, confidence=args.confidence,
            allow_saturation=args.allow_saturation, progress=update,
        )
    finally:
        close()
    t_char = time.perf_counter() - t0 - t_read
    out = sys.stdout
    if not args.quiet:
        out.write(format_quality(char))
        out.write("\n")
    # warnings go to stderr even with --quiet: they change how to read the numbers
    for w in (*(char.quality.warnings if char.quality is not None else ()), *char.warnings):
        print(f"inskit: warning: {w}", file=sys.stderr)
    out.write(format_paper_table(char) if args.paper else format_terms_table(char))
    if args.output:
        write_report(char, args.output)
        print(f"report written to {args.output}", file=sys.stderr)
    if args.plot:
        from .report.plot import plot_characterization

        plot_characterization(char, args.plot)
        print(f"plot written to {args.plot}", file=sys.stderr)
    if args.timing:
        t_all = time.perf_counter() - t0
        print(f"timing: read {t_read:.2f} s, characterize {t_char:.2f} s, "
              f"write+plot {t_all - t_read - t_char:.2f} s, total {t_all:.2f} s", file=sys.stderr)
    return EXIT_OK


# ------------------------------------------------------------------------------ record
def _sigterm_as_interrupt() -> None:
    """SIGTERM ends a recording the way Ctrl-C does: the recorder closes its file and returns."""

    def handler(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, handler)


def _status_line(args, render):
    """A one-line live status on stderr, redrawn at most twice a second, only on a terminal."""
    if args.quiet or not sys.stderr.isatty():
        return (lambda stats: None), (lambda: None)
    last = [0.0, False]

    def update(stats: dict) -> None:
        now = time.monotonic()
        if now - last[0] >= 0.5:
            last[0], last[1] = now, True
            print("\r\033[K" + render(stats), end="", file=sys.stderr, flush=True)

    def done() -> None:
        if last[1]:
            print(file=sys.stderr)

    return update, done


def _cmd_record_mavlink(args) -> int:
    from .io.mavlink_live import record_mavlink

    _sigterm_as_interrupt()

    progress, done = _status_line(args, lambda st: f"{st.get('frames', 0)} frames, "
                                  f"{st.get('rate_hz', 0.0):.1f} Hz, lost {st.get('lost', 0)}")

    try:
        summary = record_mavlink(
            args.connect, args.out, baud=args.baud, duration_s=args.duration_s,
            imu_rate_hz=args.imu_rate_hz, heartbeat_timeout_s=args.heartbeat_timeout_s,
            progress=progress,
        )
    finally:
        done()
    how = "interrupted; kept" if summary.interrupted else "recorded"
    imu = ", ".join(f"{k} {v}" for k, v in summary.imu_messages.items()) or "no IMU messages"
    print(f"{how} {summary.frames} frames in {summary.duration_s:.1f} s to {summary.out_path} "
          f"({imu}; lost {summary.lost}, corrupted {summary.corrupted}; stream: {summary.stream_request})")
    return EXIT_OK


def _cmd_record_mpu6050(args) -> int:
    from .io.mpu6050 import record_mpu6050

    _sigterm_as_interrupt()

    progress, done = _status_line(args, lambda st: f"{st.get('samples', 0)} samples, "
                                  f"{st.get('elapsed_s', 0.0):.0f} s, gaps {st.get('gaps', 0)}, "
                                  f"overflows {st.get('overflows', 0)}")

    bus = int(args.bus) if args.bus.isdigit() else args.bus
    if args.emulate:
        from .io.mpu6050_emulator import EmulatedMpu6050

        if args.duration_s is None:
            raise ConfigError("--emulate runs on a virtual clock as fast as the CPU allows: give --duration-s")
        bus = EmulatedMpu6050(seed=0)
    try:
        summary = record_mpu6050(
            bus, args.out, address=args.address, sample_rate_hz=args.sample_rate_hz,
            gyro_range_dps=args.gyro_range_dps, accel_range_g=args.accel_range_g,
            dlpf_hz=args.dlpf_hz, duration_s=args.duration_s, progress=progress,
        )
    finally:
        done()
    how = "interrupted; kept" if summary.interrupted else "recorded"
    print(f"{how} {summary.samples} samples in {summary.duration_s:.1f} s to {summary.out_path} "
          f"(gaps {len(summary.gaps)}, FIFO overflows {summary.overflows}, I2C retries {summary.retries})")
    return EXIT_OK


# ------------------------------------------------------------------------------ parser
def _floats(text: str) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not vals or any(not (v > 0) for v in vals):
        raise argparse.ArgumentTypeError(f"averaging times must be positive numbers, got {text!r}")
    return vals


def _int_auto(text: str) -> int:
    return int(text, 0)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="inskit", description="From a raw MEMS IMU log to a Kalman-filter error model.")
    p.add_argument("--version", action="version", version=f"inskit {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    c = sub.add_parser("characterize", help="Allan-variance characterization of a static IMU log",
                       description="Allan deviation, noise terms (graphical IEEE 952 read-off and a "
                       "weighted fit), and the error model of every gyro and accelerometer axis.")
    c.add_argument("log", nargs="?", type=Path,
                   help="CSV, .tlog or DataFlash .bin log (default: the bundled real MPU6050 log)")
    c.add_argument("-o", "--output", type=Path, help="write the report to FILE.json or FILE.yaml")
    c.add_argument("--plot", type=Path, help="write the Allan deviation plot to FILE.png|.svg|.pdf")
    c.add_argument("--paper", action="store_true",
                   help="print the reference paper's table (slope and region, N, B with tau1, K)")
    c.add_argument("--sensors", choices=("all", "gyro", "accel"), default="all")
    c.add_argument("--non-overlapping", action="store_true",
                   help="use the paper's non-overlapping estimator (its eq. 6) instead of the overlapping one")
    c.add_argument("--grid", choices=("log", "octave", "all"), default="log", help="tau grid (default log)")
    c.add_argument("--points-per-decade", type=int, default=10)
    c.add_argument("--min-clusters", type=int, default=9,
                   help="largest tau keeps at least this many clusters (paper eq. 8: 9)")
    c.add_argument("--tau-s", type=_floats, help="comma-separated averaging times [s] instead of a grid")
    c.add_argument("--confidence", type=float, default=0.6826894921370859,
                   help="two-sided confidence level of the intervals (default 0.683, 1 sigma)")
    c.add_argument("--allow-saturation", action="store_true", help="analyse a log with saturated samples")
    g = c.add_argument_group("reading options")
    g.add_argument("--sample-rate-hz", type=float, help="sample rate when the log has no time column")
    g.add_argument("--sensor", help="sensor preset for raw counts (e.g. mpu6050)")
    g.add_argument("--gyro-range-dps", type=int, help="gyro full scale of raw counts (250/500/1000/2000)")
    g.add_argument("--accel-range-g", type=int, help="accel full scale of raw counts (2/4/8/16)")
    g.add_argument("--gyro-unit", choices=("rad/s", "deg/s", "lsb"))
    g.add_argument("--accel-unit", choices=("m/s^2", "g", "lsb"))
    g.add_argument("--temp-unit", help="temperature unit of a CSV column (e.g. degC)")
    g.add_argument("--time-unit", choices=("s", "ms", "us"))
    g.add_argument("--timestamps", choices=("host-arrival", "sample-clock", "ignore"),
                   help="what a CSV's time column is (default: detected; 'ignore' uses --sample-rate-hz)")
    g.add_argument("--delimiter", help="CSV delimiter (default: sniffed)")
    g.add_argument("--columns", help="column map, e.g. t_s=time,gyro_x=GyroX,accel_x=AccX")
    g.add_argument("--imu", type=int, help="IMU instance in a MAVLink/DataFlash log")
    g.add_argument("--message", help="IMU message in a MAVLink/DataFlash log (e.g. RAW_IMU, IMU, GYR)")
    g.add_argument("--raw-imu-units", choices=("ardupilot", "raw"),
                   help="what a tlog's RAW_IMU holds: ArduPilot's mG and mrad/s (its default), or "
                   "sensor counts (MPU6050 +-250 deg/s, +-2 g scales)")
    c.add_argument("--timing", action="store_true", help="print how long each stage took")
    c.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no source summary")
    c.set_defaults(func=_cmd_characterize)

    r = sub.add_parser("record", help="record a static log from a live source",
                       description="Record IMU samples from a live MAVLink link or an MPU6050 on I2C.")
    rsub = r.add_subparsers(dest="source", metavar="SOURCE", parser_class=_Parser)
    m = rsub.add_parser("mavlink", help="record a MAVLink IMU stream to a .tlog",
                        description="Wait for a heartbeat, ask for the IMU stream, write a standard "
                        "tlog incrementally; Ctrl-C or SIGTERM closes it with everything received.")
    m.add_argument("--connect", required=True,
                   help="udpin:0.0.0.0:14550, udpout:HOST:PORT, tcp:HOST:PORT, or a serial device")
    m.add_argument("--baud", type=int, default=57600, help="serial baud rate (default 57600)")
    m.add_argument("--duration-s", type=float, help="stop after this many seconds (default: until Ctrl-C)")
    m.add_argument("--imu-rate-hz", type=float, default=200.0, help="IMU message rate to ask for")
    m.add_argument("--heartbeat-timeout-s", type=float, default=10.0)
    m.add_argument("--out", required=True, type=Path, help="output FILE.tlog")
    m.add_argument("-q", "--quiet", action="store_true")
    m.set_defaults(func=_cmd_record_mavlink)
    i = rsub.add_parser("mpu6050", help="record an MPU6050 on I2C to the canonical CSV",
                        description="Configure the chip, read it through its FIFO, and write the "
                        "canonical CSV incrementally (a kill loses at most the last second).")
    i.add_argument("--bus", default="1", help="I2C bus number N (/dev/i2c-N) or device path (default 1)")
    i.add_argument("--address", type=_int_auto, default=0x68, help="I2C address (default 0x68)")
    i.add_argument("--sample-rate-hz", type=float, default=50.0)
    i.add_argument("--gyro-range-dps", type=int, default=250, choices=(250, 500, 1000, 2000))
    i.add_argument("--accel-range-g", type=int, default=2, choices=(2, 4, 8, 16))
    i.add_argument("--dlpf-hz", type=int, default=42, help="gyro digital low-pass bandwidth in Hz: 256 (DLPF off, 8 kHz), 188, 98, 42, 20, 10, 5 (default 42)")
    i.add_argument("--duration-s", type=float, help="stop after this many seconds (default: until Ctrl-C)")
    i.add_argument("--out", required=True, type=Path, help="output FILE.csv")
    i.add_argument("--emulate", action="store_true",
                   help="record from the built-in emulated MPU6050 on a virtual clock (a dry run; needs --duration-s)")
    i.add_argument("-q", "--quiet", action="store_true")
    i.set_defaults(func=_cmd_record_mpu6050)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        # `inskit` or `inskit record` alone: show what there is to do
        if args.command == "record":
            parser.parse_args(["record", "--help"])
        parser.print_help(sys.stderr)
        return EXIT_INPUT
    logging.basicConfig(level=logging.WARNING, format="inskit: %(levelname)s: %(message)s")
    try:
        return int(args.func(args) or 0)
    except InskitError as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        print(f"inskit: error: {msg}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("inskit: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return EXIT_OK
    except Exception as exc:  # an internal fault: one line unless asked for the traceback
        if os.environ.get("INSKIT_DEBUG"):
            raise
        print(f"inskit: internal error: {type(exc).__name__}: {exc} "
              "(please report it; set INSKIT_DEBUG=1 for the traceback)", file=sys.stderr)
        return EXIT_FAULT
