"""Benchmark: inskit.allan_deviation against allantools.oadev on a long three-axis gyro log.

    python benchmarks/bench_allan.py                  # 8 h at 1 kHz, 3 axes, ~100 taus
    python benchmarks/bench_allan.py --quick          # 1 h
    python benchmarks/bench_allan.py --hours 2 --rate-hz 500 --taus 60

Prints, per channel, the worst relative difference of the deviations on identical taus and the
time ratio; and the peak extra memory of each (tracemalloc, the input excluded, measured in a
separate run because tracing slows the timed code).
"""

from __future__ import annotations

import argparse
import time
import tracemalloc

import numpy as np


def make_gyro(n: int, fs: float, seed: int = 20261214) -> np.ndarray:
    """White rate noise + rate random walk + a constant bias, three axes [rad/s] (MPU6050-like)."""
    rng = np.random.default_rng(seed)
    arw = np.deg2rad(0.005)  # rad/s/sqrt(Hz), the datasheet density
    rrw = 2e-5  # rad/s^2/sqrt(Hz)
    out = np.empty((n, 3))
    for c in range(3):
        w = rng.standard_normal(n) * (arw * np.sqrt(fs))
        rw = np.cumsum(rng.standard_normal(n)) * (rrw / np.sqrt(fs))
        out[:, c] = w + rw + 0.01 * (c + 1)
    return out


def taus_for(n: int, fs: float, count: int) -> np.ndarray:
    """About ``count`` log-spaced taus up to nine clusters, as whole samples."""
    m = np.unique(np.rint(np.logspace(0, np.log10(n // 9), count)).astype(np.int64))
    return m / fs


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def peak_memory(fn) -> float:
    """Peak traced allocation [bytes] while ``fn`` runs. Run apart from the timings: tracing
    every small allocation slows a chunked loop several-fold."""
    tracemalloc.start()
    tracemalloc.reset_peak()
    fn()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return float(peak)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=8.0)
    ap.add_argument("--rate-hz", type=float, default=1000.0)
    ap.add_argument("--taus", type=int, default=100)
    ap.add_argument("--quick", action="store_true", help="1 h instead of --hours")
    ap.add_argument("--skip-allantools", action="store_true", help="time inskit only")
    args = ap.parse_args()
    hours = 1.0 if args.quick else args.hours

    import allantools
    from inskit.allan.deviation import allan_deviation

    # import-time allocations (scipy.stats) must not count as the estimator's memory
    allan_deviation(np.random.default_rng(0).standard_normal(1000), 1.0)
    allantools.oadev(np.ones(100), rate=1.0, data_type="freq", taus=[1.0])

    fs = args.rate_hz
    n = int(round(hours * 3600 * fs))
    data = make_gyro(n, fs)
    taus = taus_for(n, fs, args.taus)
    print(f"data: {hours:g} h at {fs:g} Hz = {n} samples x 3 axes; {taus.size} taus "
          f"{taus[0]:g} .. {taus[-1]:g} s; one float64 channel = {n * 8 / 1e6:.0f} MB")

    _, t_all = timed(lambda: allan_deviation(data, fs, taus))
    print(f"inskit, 3 axes in one call (noise identification + edf included): {t_all:.2f} s")
    _, t_fixed = timed(lambda: allan_deviation(data[:, 0], fs, taus, alpha=0))
    _, t_id = timed(lambda: allan_deviation(data[:, 0], fs, taus))
    print(f"inskit, one axis: {t_id:.2f} s with noise identification, {t_fixed:.2f} s with alpha "
          "given")
    # the peak does not depend on how many taus are evaluated: a few spanning the range
    few = taus[:: max(1, taus.size // 6)]
    col0 = np.ascontiguousarray(data[:, 0])
    peak_in = peak_memory(lambda: allan_deviation(data, fs, few))
    peak_at = peak_memory(lambda: allantools.oadev(col0, rate=fs, data_type="freq", taus=few))
    print(f"peak extra memory (tracemalloc): inskit 3 axes {peak_in / 1e6:.0f} MB, allantools one "
          f"axis {peak_at / 1e6:.0f} MB")

    if args.skip_allantools:
        return
    worst_all, t_at_sum, t_in_sum = 0.0, 0.0, 0.0
    for c in range(3):
        col = np.ascontiguousarray(data[:, c])
        (t_at, d_at, _, n_at), t_a = timed(
            lambda: allantools.oadev(col, rate=fs, data_type="freq", taus=taus))
        mine, t_i = timed(lambda: allan_deviation(col, fs, taus, alpha=0))
        assert np.array_equal(np.rint(t_at * fs).astype(np.int64), mine.m)
        worst = float(np.max(np.abs(mine.adev / d_at - 1.0)))
        worst_all = max(worst_all, worst)
        t_at_sum += t_a
        t_in_sum += t_i
        print(f"axis {'xyz'[c]}: allantools {t_a:.2f} s | inskit {t_i:.2f} s | speed-up "
              f"{t_a / t_i:.1f}x | worst rel diff {worst:.2e} | n_terms equal "
              f"{np.array_equal(n_at, mine.n_terms)}")
    print(f"TOTAL: allantools {t_at_sum:.1f} s, inskit {t_in_sum:.1f} s, speed-up "
          f"{t_at_sum / t_in_sum:.1f}x, worst rel diff {worst_all:.2e}")


if __name__ == "__main__":
    main()
