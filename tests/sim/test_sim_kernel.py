"""The compiled strapdown loop against the numpy path, and the same attitudes on any thread count."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inskit.model.errormodel import ErrorModel, GaussMarkov
from inskit.sim.mcchunks import chunked_monte_carlo, serial_map, thread_map
from inskit.sim._kernel import fill_standard_normal
from inskit.sim.montecarlo import monte_carlo_errors
from inskit.sim.noise import NoiseGenerator
from inskit.sim.strapdown import Strapdown
from inskit.sim.trajectory import Coning

pytest.importorskip("numba")


def _models():
    m = ErrorModel(kind="gyro", rate_unit="rad/s", white_si_per_sqrt_hz=math.radians(0.01),
                   gauss_markov=(GaussMarkov(sigma_si=math.radians(0.01), correlation_time_s=50.0),),
                   random_walk_si_per_s_per_sqrt_hz=1e-6, quantization_si_s=1e-5)
    return [m, m, m]


def test_compiled_loop_equals_the_numpy_path_to_rounding():
    rng = np.random.default_rng(3)
    # large steps too (0.3 rad: the closed form, not the series) and coning
    d = rng.standard_normal((3, 130, 400)) * np.array([1e-3, 0.3, 1e-6])[:, None, None]
    for coning in (True, False):
        a, b = Strapdown(130, coning=coning), Strapdown(130, coning=coning, compiled=True, threads=2)
        for k in range(4):  # streaming: the coning memory crosses calls
            qa = a.update_axes(*d[:, :, k * 100:(k + 1) * 100], stride=20)
            qb = b.update_axes(*d[:, :, k * 100:(k + 1) * 100], stride=20)
            # 400 steps of unit quaternions in another order: a few hundred ulp at most
            np.testing.assert_allclose(qb, qa, rtol=0, atol=1e-13)
        np.testing.assert_allclose(b.q, a.q, rtol=0, atol=1e-13)


def test_monte_carlo_compiled_is_the_same_draws():
    kw = dict(duration_s=30.0, runs=40, seed=9, times=10)
    t, ea, ta = monte_carlo_errors(_models(), 100.0, compiled=False, **kw)
    _, eb, tb = monte_carlo_errors(_models(), 100.0, compiled=True, threads=2, **kw)
    np.testing.assert_allclose(eb, ea, rtol=0, atol=1e-12 * np.abs(ea).max())
    assert all(np.array_equal(ta[k], tb[k]) for k in ta)  # the term angles do not go through it


def test_threads_give_the_same_bits():
    kw = dict(duration_s=10.0, runs=300, seed=2, times=5, chunk_runs=70, percentiles=(50.0,), compiled=True)
    one = chunked_monte_carlo(_models(), 100.0, map_chunks=serial_map, **kw)
    assert chunked_monte_carlo(_models(), 100.0, map_chunks=thread_map(2), **kw) == one
    a = Strapdown(300, compiled=True, threads=1)
    b = Strapdown(300, compiled=True, threads=2)
    d = np.random.default_rng(1).standard_normal((3, 300, 50)) * 1e-3
    assert np.array_equal(a.update_axes(*d, stride=5), b.update_axes(*d, stride=5))


@pytest.mark.parametrize("bias_step", [1, 25])
def test_increment_pieces_summed_in_their_order_are_the_increments_bit_for_bit(bias_step):
    """The pieces the fused loop adds itself are the same draws: summed in numpy in the documented
    order (white, pairs, quantization, turn-on bias) they are ``increments`` exactly, and the
    generator ends in the same state (the next call draws the same)."""
    kw = dict(runs=30, turn_on_bias_si=[1e-3, 0.0, 2e-3], bias_step=bias_step)
    a, b = NoiseGenerator(_models(), 100.0, rng=5, **kw), NoiseGenerator(_models(), 100.0, rng=5, **kw)
    for _ in range(3):
        want = a.increments(100)
        p = b.increment_pieces(100)
        got = np.empty_like(want)
        for c in range(3):
            v = p.z[c] * p.scale[c] if p.has_white[c] else np.zeros_like(want[c])
            for i in range(p.pairs[c]):
                v = v + np.repeat(p.blocks[c, i], p.bias_step, axis=-1)
            if p.has_full[c]:
                v = v + p.full[c]
            if p.has_turn_on[c]:
                v = v + p.turn_on[c][:, None]
            got[c] = v
        assert np.array_equal(got, want)


def test_compiled_normals_are_numpys_draws():
    a, b = np.random.default_rng(11), np.random.default_rng(11)
    out = np.empty((7, 20001))  # ~1 % of ziggurat draws take the slow path: several hundred here
    fill_standard_normal(b, out)
    assert np.array_equal(out, a.standard_normal((7, 20001)))
    assert a.bit_generator.state == b.bit_generator.state


@pytest.mark.parametrize("case", ["static", "coning+calibration+turn-on"])
def test_fused_monte_carlo_is_the_previous_arithmetic_bit_for_bit(case):
    """Without the terms' shares the compiled loop sums the noise itself; with them the increments
    are summed in numpy and then integrated (the previous path): the errors are the same bits,
    on one thread or two."""
    kw = dict(duration_s=20.0, runs=150, seed=4, times=8, compiled=True)
    if case != "static":
        kw.update(trajectory=Coning(half_angle_rad=0.2, cone_rate_hz=2.0), calibration_s=3.0,
                  turn_on_bias_si=[1e-3, 2e-3, 0.0])
    _, before, terms = monte_carlo_errors(_models(), 100.0, contributions=True, threads=1, **kw)
    assert terms  # the numpy sums were taken
    for threads in (1, 2):
        _, fused, none = monte_carlo_errors(_models(), 100.0, contributions=False, threads=threads, **kw)
        assert not none and np.array_equal(fused, before)


def test_bias_recursion_without_scipy_signal_is_lfilter_bit_for_bit():
    from scipy.signal import lfilter

    from inskit.sim.noise import _LOOP_STEPS, _first_order

    rng = np.random.default_rng(4)
    for n in (1, 7, _LOOP_STEPS, _LOOP_STEPS + 1):
        x, b0, phi = rng.standard_normal((50, n)), rng.standard_normal(50), 0.99871
        assert np.array_equal(_first_order(x, phi, b0),
                              lfilter([1.0], [1.0, -phi], x, axis=-1, zi=(phi * b0)[:, None])[0])


def test_a_short_simulate_imports_none_of_the_heavy_libraries(tmp_path):
    """The start-up of `inskit simulate` (issue 17 §3): a 1-run simulate in a fresh interpreter
    loads neither matplotlib, scipy.optimize/signal/stats, pymavlink, dask nor numba."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    repo = Path(__file__).resolve().parents[2]
    report = tmp_path / "r.json"
    code = (
        "import sys, json\n"
        "from inskit.cli import main\n"
        f"main(['characterize', {str(repo / 'tests/data/tomisuarez2-ImuCalibration/static-100s-100hz-raw.csv')!r},"
        f" '-q', '-o', {str(report)!r}])\n"
    )
    # characterize in one process, simulate in another: what simulate alone loads
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120, capture_output=True,
                   env={"PYTHONPATH": str(repo), "PATH": "/usr/bin:/bin"})
    probe = ("import sys, json\nfrom inskit.cli import main\n"
             f"main(['simulate', {str(report)!r}, '--runs', '1', '--duration-s', '10', '-q'])\n"
             "print(json.dumps(sorted(sys.modules)))\n")
    out = subprocess.run([sys.executable, "-c", probe], check=True, timeout=120, capture_output=True, text=True,
                         env={"PYTHONPATH": str(repo), "PATH": "/usr/bin:/bin"})
    mods = set(json.loads(out.stdout.strip().splitlines()[-1]))
    # (pyarrow is not listed: load_model lives in the characterization stage, whose package
    # imports the pipeline and with it the CSV reader)
    heavy = {"matplotlib", "scipy.optimize", "scipy.signal", "scipy.stats", "pymavlink", "dask", "distributed",
             "numba"}
    assert not heavy & mods, sorted(heavy & mods)


def test_chunks_without_a_scheduler_run_on_threads_and_give_the_serial_result(monkeypatch):
    """simulate_drift with chunk_runs and no map runs its chunks on a thread per core: the
    document is the one the chunks give one by one."""
    from inskit.model.imu import ImuErrorModel
    from inskit.sim import mcchunks, predict

    gyro = {f"gyro_{a}": m for a, m in zip("xyz", _models())}
    model = ImuErrorModel(channels=gyro, statistics={}, sample_rate_hz=100.0)
    used = []
    real = mcchunks.thread_map
    monkeypatch.setattr(predict, "thread_map", lambda n: used.append(n) or real(n))
    monkeypatch.setattr("inskit.sim._kernel.threads_available", lambda: 2)
    kw = dict(duration_s=5.0, runs=90, seed=3, times=5, chunk_runs=40)
    threaded = predict.simulate_drift(model, **kw)
    assert used == [2]
    assert predict.simulate_drift(model, map_chunks=serial_map, **kw).monte_carlo == threaded.monte_carlo
