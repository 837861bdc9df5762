"""Benchmark: reading a long canonical CSV with inskit against numpy.loadtxt and the stdlib csv.

The file is an 8 h, 200 Hz, 6-axis recording by default (5.76 M rows, about 530 MB: issue 10's
case), written once to a temporary directory. Each reader runs in its own process so that its
peak memory (``VmHWM`` of that child, Linux; ``ru_maxrss`` would include the parent it forked from) is its own; the values must agree with the peers
(bitwise: every reader parses the same shortest-repr decimal strings). Prints time, peak memory
and its ratio to the file size, the time to the first progress event, and inskit's time ratio
to each peer. Targets (issue 10): under 8 s and under 2x the file size.

Not a test: run ``python benchmarks/bench_csv_read.py [--hours 8] [--rate-hz 200] [--peers]``
(the peers take minutes at full size; ``--peers`` turns them on).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

HEADER = "t_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,accel_x_m_s2,accel_y_m_s2,accel_z_m_s2"

CHILD = r"""
import json, resource, sys, time
import numpy as np
kind, path, out = sys.argv[1], sys.argv[2], sys.argv[3]
first = [None]
t0 = time.perf_counter()
if kind == "inskit":
    import inskit.quality  # scipy and friends, outside the timing
    from inskit.io.csv import read_csv
    def progress(ev):
        if first[0] is None:
            first[0] = time.perf_counter() - t0
    t0 = time.perf_counter()
    log = read_csv(path, progress=progress)
    values = np.column_stack([log.host_t_s if log.host_t_s is not None else log.t_s,
                              log.gyro_rad_s, log.accel_m_s2])
elif kind == "loadtxt":
    values = np.loadtxt(path, delimiter=",", skiprows=1)
else:
    import csv
    with open(path, newline="") as f:
        r = csv.reader(f)
        next(r)
        values = np.array([[float(x) for x in row] for row in r])
dt = time.perf_counter() - t0
np.save(out, values[:: max(1, values.shape[0] // 100000)])  # a sample, to compare the readers
hwm = [int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM")][0]
print(json.dumps({"time_s": dt, "maxrss_kb": hwm,
                  "first_progress_s": first[0], "rows": int(values.shape[0])}))
"""


def write_csv(path: str, rows: int, rate_hz: float, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    step = 500_000
    with open(path, "w") as f:
        f.write(HEADER + "\n")
        for s in range(0, rows, step):
            n = min(step, rows - s)
            v = rng.normal(0.0, 0.01, (n, 6))
            v[:, 5] += 9.80665
            t = (s + np.arange(n)) / rate_hz
            block = np.column_stack([t, v])
            f.write("\n".join(",".join(map(repr, r)) for r in block.tolist()) + "\n")


def run(kind: str, path: str, tmp: str) -> dict:
    out = os.path.join(tmp, f"{kind}.npy")
    env = dict(os.environ, PYTHONPATH=os.path.join(os.path.dirname(__file__), ".."))
    r = subprocess.run([sys.executable, "-c", CHILD, kind, path, out], capture_output=True,
                       text=True, env=env, timeout=3600)
    if r.returncode:
        raise SystemExit(f"{kind} failed: {r.stderr.strip().splitlines()[-1]}")
    res = json.loads(r.stdout.strip().splitlines()[-1])
    res["values"] = np.load(out)
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--hours", type=float, default=8.0)
    ap.add_argument("--rate-hz", type=float, default=200.0)
    ap.add_argument("--peers", action="store_true", help="also time numpy.loadtxt and stdlib csv")
    args = ap.parse_args()
    rows = int(round(args.hours * 3600 * args.rate_hz))
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "long.csv")
        t0 = time.perf_counter()
        write_csv(path, rows, args.rate_hz)
        size = os.path.getsize(path)
        print(f"file: {rows} rows, {size / 1e6:.0f} MB (written in {time.perf_counter() - t0:.0f} s)")
        results = {"inskit": run("inskit", path, tmp)}
        if args.peers:
            results["numpy.loadtxt"] = run("loadtxt", path, tmp)
            results["stdlib csv"] = run("csv", path, tmp)
        for name, r in results.items():
            mem = r["maxrss_kb"] * 1024
            extra = (f", first progress after {r['first_progress_s']:.3f} s"
                     if r["first_progress_s"] is not None else "")
            print(f"{name:14s} {r['time_s']:7.2f} s  peak {mem / 1e6:6.0f} MB "
                  f"({mem / size:.2f}x the file){extra}")
        ref = results["inskit"]
        for name, r in results.items():
            if name == "inskit":
                continue
            same = np.array_equal(ref["values"], r["values"])
            print(f"inskit vs {name}: time ratio {ref['time_s'] / r['time_s']:.2f} "
                  f"(inskit {r['time_s'] / ref['time_s']:.1f}x faster), values identical: {same}")


if __name__ == "__main__":
    main()
