"""The short cuts the readers take on clean data give what the full checks give.

Each check below has a fast path (two reductions instead of masks over every sample) that is
taken only when it cannot change the answer; these tests hold each function to its rule,
written out here sample by sample, on clean and on damaged inputs alike.
"""

from __future__ import annotations

import numpy as np
import pytest

from inskit.io.mavlink.sources import TEMP_JUMP_C, damaged_temperatures
from inskit.io.plausible import median_step, out_of_place, stamp_spikes
from inskit.io.quality import TEMP_RANGE_C
from inskit.io.timebase import GAP_FACTOR, _sample_clock


def _stamps(rng, n=5000, period=0.0025):
    return np.cumsum(np.full(n, period) + rng.normal(0, 1e-6, n))


def test_the_shared_median_step_gives_the_same_masks():
    rng = np.random.default_rng(1)
    for damage in range(4):
        t = _stamps(rng)
        idx = rng.integers(3, t.size - 3, size=5 * damage)
        t[idx] += rng.choice([-1.0, 1.0], idx.size) * rng.uniform(0.001, 1.0, idx.size)
        step = median_step(t)
        assert np.array_equal(stamp_spikes(t, step=step), stamp_spikes(t))
        assert np.array_equal(out_of_place(t, swaps=False, step=step), out_of_place(t, swaps=False))
    assert median_step(np.zeros(10)) is None


def _missing_by_the_rule(h):
    """Three refinements of the period over every step (the rule of timebase's docstring)."""
    dt = np.diff(h)
    period, span = float(np.median(dt)), float(h[-1] - h[0])
    miss = np.zeros(dt.size, dtype=np.int64)
    for _ in range(3):
        miss = np.array([max(int(np.rint(d / period)) - 1, 0) if d > GAP_FACTOR * period else 0 for d in dt])
        period = span / (dt.size + int(miss.sum()))
    return period, miss


@pytest.mark.parametrize("gaps", [0, 1, 7])
def test_sample_clock_gaps_are_the_rule_over_every_step(gaps):
    rng = np.random.default_rng(gaps)
    t = _stamps(rng, 3000)
    for i in rng.integers(10, t.size - 10, size=gaps):
        t[i:] += rng.integers(1, 50) * 0.0025
    _, period, miss, dropped = _sample_clock(t, (t,), 10)
    want_period, want_miss = _missing_by_the_rule(t)
    assert dropped == 0 and period == want_period and np.array_equal(miss, want_miss)


def _damaged_by_the_rule(t):
    lo, hi = TEMP_RANGE_C
    out = np.zeros(t.size, dtype=bool)
    for i, v in enumerate(t):
        if np.isfinite(v) and (v < lo or v > hi):
            out[i] = True
        elif 0 < i < t.size - 1 and abs(t[i + 1] - t[i - 1]) <= TEMP_JUMP_C \
                and abs(v - t[i - 1]) > TEMP_JUMP_C and abs(v - t[i + 1]) > TEMP_JUMP_C:
            out[i] = True
    return out


def test_damaged_temperatures_is_the_rule_on_clean_and_damaged_series():
    rng = np.random.default_rng(3)
    clean = 30.0 + np.cumsum(rng.normal(0, 0.01, 2000))  # within 20 degC of itself: the fast path
    assert not damaged_temperatures(clean).any()
    assert np.array_equal(damaged_temperatures(clean), _damaged_by_the_rule(clean))
    for t in (np.linspace(-20.0, 60.0, 2000),  # a wide but smooth sweep: the full test, nothing marked
              clean.copy(), clean.copy(), clean.copy()):
        if t[0] > 0:
            t[rng.integers(1, t.size - 1, 3)] += rng.choice([25.0, -40.0, 300.0])
        t[5] = np.nan if t[0] > 0 and t[1] > t[0] else t[5]
        assert np.array_equal(damaged_temperatures(t), _damaged_by_the_rule(t))
