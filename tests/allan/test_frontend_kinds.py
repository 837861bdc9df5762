"""Which front end governs the short taus (issue 14 §1): sample-and-hold, moving average,
quantization and a rate output's LSB, each on a synthetic log made with numpy alone whose
front end and parameters are known, named by :func:`inskit.allan.frontend.find_front_end`.

The truths are the construction of each log and the closed forms of docs/theory.md §11.4
(IEEE 952 C.1: AVAR = 3Q^2/tau^2 with Q = S/sqrt(12) for a uniform rounding error of step S; a
hold of H samples leaves c = H tau0/2; rounding each sample to an LSB adds LSB^2 tau0/12 to N^2).
Seeds are fixed; each tolerance says why it is what it is."""

from __future__ import annotations

import math

import numpy as np
import pytest

import synth
from inskit.allan.frontend import find_front_end
from inskit.allan.frontforms import hold_white_avar, quantization_step
from inskit.characterization.fidelity import repeat_fraction
from inskit.characterization.pipeline import characterize_channel

FS_HZ = 100.0
N_TRUE = 1e-3  # rad/s/sqrt(Hz)


def held_white(seed: int, hold: int, hours: float = 2.0) -> np.ndarray:
    """White noise of density N from a sensor updating every ``hold`` samples, each value logged
    ``hold`` times (per-update std N sqrt(fs/hold), so the long-tau density is N)."""
    rng = np.random.default_rng(seed)
    n = int(hours * 3600 * FS_HZ) // hold
    return np.repeat(rng.normal(0.0, N_TRUE * math.sqrt(FS_HZ / hold), n), hold)


def front(rate, **kw):
    return find_front_end(synth.curve(rate, FS_HZ), "gyro", **kw)


@pytest.mark.parametrize("hold,seed", [(3, 1), (4, 2), (5, 3)])
def test_sample_and_hold_is_named_with_its_hold(hold, seed):
    rate = held_white(seed, hold)
    reps = repeat_fraction(rate, [(0, len(rate))])
    assert reps == pytest.approx((hold - 1) / hold, abs=1e-3)  # the construction, counted
    fe = front(rate, repeat_fraction=reps)
    assert fe.kind == "sample_and_hold" and fe.found_by == "curve"
    assert fe.hold_samples == hold and fe.hold_time_s == pytest.approx(hold / FS_HZ)
    assert fe.tau_from_s == pytest.approx(1 / FS_HZ) and fe.analysed_from_s > fe.tau_to_s
    # c = (H - 1/H) tau0/2 on the sample clock (theory.md §11.4); the fitted tail carries the
    # scatter of a 2-h record (15 %)
    assert fe.tail_s == pytest.approx((hold - 1 / hold) / FS_HZ / 2, rel=0.15)


def test_hold_terms_above_it_and_a_physical_model():
    rate = held_white(4, 4, hours=3.0)
    ch = characterize_channel(synth.curve(rate, FS_HZ), "gyro_x", "gyro",
                              repeat_fraction=repeat_fraction(rate, [(0, len(rate))]))
    assert ch.front_end.kind == "sample_and_hold"
    assert ch.model.white_si_per_sqrt_hz == pytest.approx(N_TRUE, rel=0.05)  # issue 14: N within 5 %
    assert not ch.model.gauss_markov  # no bias state from the hold's correlation
    assert ch.check.follows


def test_moving_average_has_the_holds_shape_but_no_repeats():
    """A running mean of 4 samples has a hold's autocovariance (theory.md §11.4), but repeats no
    sample: with the samples' evidence it stays a low-pass, and the words say why."""
    rng = np.random.default_rng(5)
    x = rng.normal(0.0, N_TRUE * math.sqrt(FS_HZ), int(2 * 3600 * FS_HZ) + 3)
    rate = np.convolve(x, np.ones(4) / 4, mode="valid")
    reps = repeat_fraction(rate, [(0, len(rate))])
    assert reps == 0.0
    fe = front(rate, repeat_fraction=reps)
    assert fe.kind == "low_pass" and fe.hold_samples == 4 and "moving average of 4 samples" in fe.found
    assert front(rate).kind == "sample_and_hold"  # the curve alone cannot tell them apart


def test_a_low_pass_is_not_taken_for_a_hold():
    """White noise through a second-order Butterworth read every fourth sample (synth.dlpf, the
    filter of PX4's and ArduPilot's gyro paths) is no hold: no repeated samples, and its shape
    matches no held white noise."""
    rate = synth.front_end_log(6, fs_hz=50.0, hours=2.0, cutoff_hz=10.0)
    assert repeat_fraction(rate, [(0, len(rate))]) == 0.0
    for reps in (None, 0.0):
        fe = find_front_end(synth.curve(rate, 50.0), "gyro", repeat_fraction=reps)
        assert fe.kind == "low_pass" and fe.hold_samples is None


def test_held_white_closed_form_matches_a_simulation():
    """hold_white_avar against the ADEV of held white noise at the taus known to about 1 %
    (over 5000 clusters: percent error 1/sqrt(2(K - 1)) < 1 %, 4 % is four of them)."""
    for hold in (1, 3, 5):
        rate = held_white(7 + hold, hold, hours=1.0)
        c = synth.curve(rate, FS_HZ)
        ok = c.n_clusters >= 5000
        model = np.sqrt(hold_white_avar(c.m[ok], N_TRUE, 1 / FS_HZ, hold))
        np.testing.assert_allclose(c.adev[ok], model, rtol=0.04)
    # at and above the hold: (N^2/(m tau0))(1 - (H - 1/H)/(2m)), from the triangle's sums
    # sum R = N^2/tau0 and sum |k| R = (N^2/tau0)(H^2 - 1)/(3H) (theory.md §11.4)
    m = np.array([4, 8, 20, 100])
    np.testing.assert_allclose(hold_white_avar(m, 2.0, 0.01, 4),
                               4.0 / (m * 0.01) * (1 - (4 - 1 / 4) / (2 * m)), rtol=1e-12)
    # below it, at one sample: the difference of two held values, R0 - R1 = N^2/(H^2 tau0)
    assert hold_white_avar([1], 2.0, 0.01, 4)[0] == pytest.approx(4.0 / (16 * 0.01))


def test_quantization_of_white_angle_errors():
    """IEEE 952's quantization: independent uniform angle errors of step S (rate = their
    difference over tau0) on top of white rate noise. S = 2e-3 rad gives Q = S/sqrt(12) =
    5.77e-4 rad, governing up to 3Q^2/N^2 = 1 s. Q and N within 5 % (a 2-h record: both known to
    about 1 % from thousands of clusters at the taus they govern)."""
    rng = np.random.default_rng(11)
    n, step = int(2 * 3600 * FS_HZ), 2e-3
    angle_err = rng.uniform(-step / 2, step / 2, n + 1)
    rate = rng.normal(0.0, N_TRUE * math.sqrt(FS_HZ), n) + np.diff(angle_err) * FS_HZ
    ch = characterize_channel(synth.curve(rate, FS_HZ), "gyro_x", "gyro")
    fe = ch.front_end
    q = step / math.sqrt(12)
    assert fe.kind == "quantization" and fe.found_by == "curve"
    assert fe.quantization == pytest.approx(q, rel=0.05)
    assert fe.quantization_step == pytest.approx(step, rel=0.05)
    assert fe.analysed_from_s == pytest.approx(1 / FS_HZ)  # Q is one of the terms, fitted from tau0
    assert 0.5 <= fe.tau_to_s <= 2.0  # the -1 and -1/2 lines cross at 3Q^2/N^2 = 1 s
    assert ch.fit.terms.white.value == pytest.approx(N_TRUE, rel=0.05)  # N not bent by Q
    assert ch.model.white_si_per_sqrt_hz == pytest.approx(N_TRUE, rel=0.05)


def test_quantization_of_an_integrating_output_matches_its_lsb():
    """A gyro that integrates its rate and rounds the angle to S = 1 mrad before differencing
    (a delta-angle counter): the logged rate lies on a grid of S/tau0 = 0.1 rad/s, its LSB. A
    bias of (sqrt(5) - 1)/2 steps per sample and noise of 0.35 steps per sample keep the rounding
    errors nearly independent (lag-one correlation at most exp(-2 pi^2 0.35^2) = 0.09), so Q =
    S/sqrt(12) holds: the step found is the LSB, within 5 %."""
    rng = np.random.default_rng(12)
    n, step = int(2 * 3600 * FS_HZ), 1e-3
    noise = 0.35 * step * math.sqrt(FS_HZ)  # N [rad/s/sqrt(Hz)]: 0.35 S of angle per sample
    true_rate = (math.sqrt(5) - 1) / 2 * step * FS_HZ + rng.normal(0.0, noise * math.sqrt(FS_HZ), n)
    counts = np.round(np.cumsum(true_rate) / FS_HZ / step)
    rate = np.diff(np.concatenate(([0.0], counts))) * step * FS_HZ
    lsb = float(np.min(np.diff(np.unique(rate))))  # the grid of the log itself
    assert lsb == pytest.approx(step * FS_HZ)
    fe = front(rate - rate.mean(), lsb=lsb, lsb_source="the log's value grid")
    assert fe.kind == "quantization"
    assert fe.quantization_step == pytest.approx(step, rel=0.05)
    assert fe.quantization_step * FS_HZ / fe.lsb == pytest.approx(1.0, rel=0.05)
    assert "times the converter's LSB" in fe.found and "integrates before it rounds" in fe.found


def test_rate_lsb_rounding_is_white_and_no_front_end():
    """An MPU6050-like output: white noise of 10 LSB per sample rounded to the LSB. Rounding adds
    LSB^2 tau0/12 to N^2 (1/1200 of it here); the curve stays -1/2 and no front end is named.
    The share is checked to 5 % (N^2 of the fit is known to about 2 %)."""
    rng = np.random.default_rng(13)
    lsb = math.radians(1 / 131)  # MPU6050 at +-250 deg/s (PS-MPU-6000A-00 §6.1)
    rate = np.round(rng.normal(0.0, 10 * lsb, int(2 * 3600 * FS_HZ)) / lsb) * lsb
    fe = front(rate, lsb=lsb, lsb_source="datasheet")
    assert fe.kind == "none" and fe.found_by == "curve"
    n2 = (10 * lsb) ** 2 / FS_HZ + lsb**2 / FS_HZ / 12  # the construction's white AVAR x tau
    assert fe.lsb_white_fraction == pytest.approx(lsb**2 / FS_HZ / 12 / n2, rel=0.05)
    assert fe.to_dict()["lsb"] == {"value": lsb, "unit": "rad/s"}


def test_quantization_step_is_sqrt12_q():
    assert quantization_step(1.0) == pytest.approx(math.sqrt(12))
