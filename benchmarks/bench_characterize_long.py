"""Benchmark: ``inskit characterize`` of an 8 h, 1 kHz, 6-axis DataFlash log, end to end.

    python benchmarks/bench_characterize_long.py                 # 8 h at 1 kHz (1.6 GB log)
    python benchmarks/bench_characterize_long.py --hours 1       # a quicker look

Generates the log once (seeded, ArduPilot IMU records, a BARO record every 40) under
benchmarks/_data/, then, each in a fresh child process so that its peak memory is its own:

1. the library stages timed one by one: read (``inskit.load``: parse, timebase, quality), rest
   and temperature checks, the Allan sweeps, the per-channel analysis (regions, read-off, fit,
   model), the sample statistics, the report and the plot;
2. the whole command, ``python -m inskit characterize LOG -q -o report.json --plot adev.png``.

Each prints its wall time and peak resident memory (``ru_maxrss``) against the targets of
issue 17 §3: under 60 s, and peak memory under 3x the samples' float64 size (n x 6 x 8 bytes).
The machine is shared: the load average is printed before and after. Not a test.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "tests" / "support"))


def load_text() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} / {five:.2f} / {fifteen:.2f} (1 / 5 / 15 min, {os.cpu_count()} cores)"


def make_log(path: Path, hours: float, rate_hz: float) -> int:
    """Write the log piece by piece (a few hundred MB of memory whatever its length); returns the
    number of IMU records. Each piece is a bulk DataFlash log of its own (independent seed) whose
    header (formats, a message) is written once."""
    import mavgen

    per, baro_every = 2_000_000, 40
    n = int(round(hours * 3600 * rate_hz)) // baro_every * baro_every
    small, _ = mavgen.make_dataflash_bulk(n=baro_every, rate_hz=rate_hz)
    record = 3 + 8 + 1 + 24 + 8 + 4 + 2 + 4  # IMU: header, TimeUS, I, 6 floats, EG, EA, T, GH..AHz
    header_len = len(small) - baro_every * record - (3 + 8 + 1 + 8)  # one IMU block + one BARO
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".part")
    start_us = 10_000_000
    with open(tmp, "wb") as f:
        f.write(small[:header_len])
        for k, a in enumerate(range(0, n, per)):
            m = min(per, n - a)
            t0 = start_us + int(round(a * 1e6 / rate_hz))
            data, _ = mavgen.make_dataflash_bulk(n=m, rate_hz=rate_hz, seed=1000 + k, start_us=t0)
            f.write(memoryview(data)[header_len:])
    os.replace(tmp, path)
    return n


def run_stages(path: Path, out: Path) -> dict:
    """The library stages one by one, in this (child) process."""
    import inskit
    import inskit.characterization.pipeline as pl
    from inskit.characterization.plot import plot_characterization
    from inskit.characterization.reportfile import write_report

    import threading

    import inskit.io.mavlink.dataflash as df

    spent: dict[str, float] = {}
    # the resident memory sampled every 5 ms (/proc/self/statm), its peak kept per stage: the
    # stage running when it was sampled (the innermost timed one)
    stage = ["load"]
    peaks: dict[str, int] = {}
    done = threading.Event()
    page = os.sysconf("SC_PAGE_SIZE")

    def sample() -> None:
        with open("/proc/self/statm", "rb") as f:
            while not done.is_set():
                f.seek(0)
                rss = int(f.read().split()[1]) * page
                peaks[stage[-1]] = max(peaks.get(stage[-1], 0), rss)
                time.sleep(0.005)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()

    def timed(name, fn):
        def wrapper(*args, **kwargs):
            t0 = time.perf_counter()
            stage.append(name)
            try:
                return fn(*args, **kwargs)
            finally:
                stage.pop()
                spent[name] = spent.get(name, 0.0) + time.perf_counter() - t0
        return wrapper

    # inside the read: the record walk, then the decode into columns, then the checks and the time base
    df.load_fast = timed("  read: record walk (scan)", df.load_fast)
    df.finish = timed("  read: checks, time base, quality", df.finish)

    # the pipeline's own steps, timed where characterize calls them (no step is run twice)
    pl._rest_and_temperature = timed("rest + temperature checks", pl._rest_and_temperature)
    pl.allan_deviation = timed("Allan sweeps (6 channels)", pl.allan_deviation)
    pl.characterize_channel = timed("regions, read-off, fit, model", pl.characterize_channel)
    pl.channel_statistics = timed("sample statistics", pl.channel_statistics)
    read_name = "read (parse, timebase, quality)"
    t0 = time.perf_counter()
    stage.append(read_name + ": decode")
    log = inskit.load(path)
    stage.pop()
    t_read = time.perf_counter() - t0
    read_parts = {k: spent.pop(k) for k in list(spent) if k.startswith("  read")}
    t0 = time.perf_counter()
    stage.append("rest of characterize")
    char = pl.characterize(log)
    t_char = time.perf_counter() - t0
    stage[-1] = "report"
    t0 = time.perf_counter()
    write_report(char, out / "report_stages.json")
    t_report = time.perf_counter() - t0
    stage[-1] = "plot"
    t0 = time.perf_counter()
    plot_characterization(char, out / "adev_stages.png")
    t_plot = time.perf_counter() - t0
    done.set()
    sampler.join()
    peaks[read_name] = peaks.pop(read_name + ": decode", 0)
    stages = {read_name: t_read, **read_parts, **spent}
    stages["rest of characterize"] = t_char - sum(spent.values())
    stages["report"], stages["plot"] = t_report, t_plot
    return {"samples": int(log.samples), "stages": stages, "peaks": peaks,
            "total_s": t_read + t_char + t_report + t_plot,
            "peak_rss_bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024}



def run_child(args: list[str], timeout_s: float) -> tuple[float, float, int]:
    """(wall s, peak RSS bytes, exit code) of one child process."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})
    deadline = time.monotonic() + timeout_s
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            break
        if time.monotonic() > deadline:
            proc.kill()
            os.wait4(proc.pid, 0)
            sys.exit(f"{' '.join(args[:4])}...: no result after {timeout_s:g} s")
        time.sleep(0.05)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    out, err = proc.communicate()
    if proc.returncode != 0:
        sys.exit(f"child failed (exit {proc.returncode}):\n{err.decode(errors='replace')[-2000:]}")
    run_child.stdout = out.decode()
    return wall, usage.ru_maxrss * 1024.0, proc.returncode


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=8.0)
    ap.add_argument("--rate-hz", type=float, default=1000.0)
    ap.add_argument("--timeout-s", type=float, default=900.0,
                    help="bound on each child run (a hung run ends the benchmark, not the machine)")
    ap.add_argument("--stages-child", type=Path, help=argparse.SUPPRESS)
    a = ap.parse_args()
    path = HERE / "_data" / f"static_{a.hours:g}h_{a.rate_hz:g}hz.bin"
    out = HERE / "_data"
    if a.stages_child is not None:
        print(json.dumps(run_stages(a.stages_child, out)))
        return
    print(load_text())
    if not path.exists():
        t = time.perf_counter()
        n = make_log(path, a.hours, a.rate_hz)
        print(f"generated {path.name}: {n} IMU records, {path.stat().st_size / 1e9:.2f} GB in "
              f"{time.perf_counter() - t:.0f} s")
    wall, rss, _ = run_child([sys.executable, __file__, "--hours", str(a.hours), "--rate-hz",
                              str(a.rate_hz), "--stages-child", str(path)], a.timeout_s)
    res = json.loads(run_child.stdout.strip().splitlines()[-1])
    n = res["samples"]
    budget = 3 * n * 6 * 8
    print(f"{n} samples x 6 channels ({a.hours:g} h at {a.rate_hz:g} Hz), log "
          f"{path.stat().st_size / 1e9:.2f} GB; the samples as float64: {n * 48 / 1e9:.2f} GB")
    print("library stages (one child process; peak resident memory while each ran, sampled every 5 ms):")
    read_name = "read (parse, timebase, quality)"
    for name, t in res["stages"].items():
        peak = res["peaks"].get(name)
        mem = f"   peak {peak / 1e9:5.2f} GB = {peak / (n * 48):.2f}x" if peak else ""
        print(f"  {name:34s} {t:7.2f} s{mem}{'  (decode: the rest of the read)' if name == read_name else ''}")
    print(f"  {'total':34s} {res['total_s']:7.2f} s   peak memory {res['peak_rss_bytes'] / 1e9:.2f} GB "
          f"= {res['peak_rss_bytes'] / (n * 48):.2f}x the samples")
    wall, rss, _ = run_child([sys.executable, "-m", "inskit", "characterize", str(path), "-q",
                              "-o", str(out / "report_cli.json"), "--plot", str(out / "adev_cli.png")],
                             a.timeout_s)
    print(f"whole CLI run: {wall:.1f} s (target under 60 s: {'met' if wall < 60 else 'NOT met'}), "
          f"peak memory {rss / 1e9:.2f} GB = {rss / (n * 48):.2f}x the samples (target under 3x, "
          f"{budget / 1e9:.2f} GB: {'met' if rss < budget else 'NOT met'})")
    print(f"at the end: {load_text()}")


if __name__ == "__main__":
    main()
