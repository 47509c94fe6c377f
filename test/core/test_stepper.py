"""The streaming integrator against scipy.signal.lsim, closed forms and its own block path."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate
import scipy.signal

from wc_vibration.core import cushions
from wc_vibration.core.errors import InputError
from wc_vibration.core.frequency import seat_transmissibility
from wc_vibration.core.model import GROUND, add_link
from wc_vibration.core.spectral import h1_transmissibility
from wc_vibration.core.statespace import StateSpace, base_excited, model_statespace
from wc_vibration.core.stepper import StreamingIntegrator, discretize_foh

MS = 1_000_000


@pytest.fixture(scope="module")
def params():
    return cushions.get("jay_j2_deep_contour").parameters()


def lsim_outputs(ss: StateSpace, u: np.ndarray, t: np.ndarray, x0: np.ndarray) -> np.ndarray:
    _, y, _ = scipy.signal.lsim((ss.A, ss.B[:, None], ss.C, ss.D[:, None]), u, t, X0=x0)
    return y


@pytest.mark.parametrize("point", ["ground", "frame"])
@pytest.mark.parametrize("kind", ["acceleration", "displacement"])
def test_random_input_matches_lsim(params, point, kind):
    """Two minutes of random input through the streaming integrator match scipy.signal.lsim (first-order hold) to
    1e-6 of scale for each input kind and point (an hour against one block solution: the test below)."""
    ss = model_statespace(params, point, kind)
    rng = np.random.default_rng(7)
    fs, n = 1000.0, 120_000
    u = rng.standard_normal(n) * (1.0 if kind == "acceleration" else 1e-3)
    t = np.arange(n) / fs
    integrator = StreamingIntegrator(ss)
    y = integrator.step_block(0, MS, u)
    expected = lsim_outputs(ss, u, t, StreamingIntegrator(ss)._rest(u[0]))
    # lsim has no u' feed-through: compare the rows without it (all rows for acceleration input).
    rows = np.flatnonzero(ss.Ddot == 0)
    scale = np.abs(expected[:, rows]).max(axis=0)
    assert np.max(np.abs(y[:, rows] - expected[:, rows]) / scale) <= 1e-6


def test_sample_path_equals_block_path_and_lsim(params):
    ss = model_statespace(params, "ground", "acceleration")
    rng = np.random.default_rng(3)
    u = rng.standard_normal(30_000)
    stepped = StreamingIntegrator(ss)
    y_step = np.array([stepped.step(k * MS, v) for k, v in enumerate(u)])
    y_block = StreamingIntegrator(ss).step_block(0, MS, u)
    np.testing.assert_allclose(y_step, y_block, rtol=0, atol=1e-9 * np.abs(y_block).max())
    expected = lsim_outputs(ss, u, np.arange(u.size) * 1e-3, np.zeros(ss.n_states))
    np.testing.assert_allclose(y_step, expected, rtol=0, atol=1e-9 * np.abs(expected).max())


def test_variable_intervals_are_exact(params):
    """Jittered stamps: each interval is exact (checked against an adaptive ODE solver)."""
    ss = model_statespace(params, "ground", "acceleration")
    rng = np.random.default_rng(5)
    steps = rng.integers(700_000, 1_300_000, size=600)  # 0.7-1.3 ms in ns
    stamps = np.concatenate([[0], np.cumsum(steps)])
    u = np.sin(2 * np.pi * 3.0 * stamps * 1e-9) + 0.3 * rng.standard_normal(stamps.size)
    integrator = StreamingIntegrator(ss, cache_size=16)
    y = np.array([integrator.step(int(t), v) for t, v in zip(stamps, u)])
    t_s = stamps * 1e-9
    solution = scipy.integrate.solve_ivp(
        lambda t, x: ss.A @ x + ss.B * np.interp(t, t_s, u), (0.0, t_s[-1]), np.zeros(ss.n_states),
        method="DOP853", t_eval=t_s, rtol=1e-11, atol=1e-14, max_step=float(steps.min()) * 1e-9,
    )
    expected = solution.y.T @ ss.C.T + np.outer(u, ss.D)
    np.testing.assert_allclose(y, expected, rtol=0, atol=1e-7 * np.abs(expected).max())
    assert len(integrator._cache) <= 16


def test_hour_long_stream_does_not_drift(params):
    """One hour at 1 kHz, streamed in uneven blocks, equals one block solution of the whole hour."""
    ss = model_statespace(params, "ground", "acceleration")
    rng = np.random.default_rng(11)
    n = 3_600_000
    u = rng.standard_normal(n)
    whole = StreamingIntegrator(ss).step_block(0, MS, u)
    streamed = StreamingIntegrator(ss)
    seat = ss.output_index("acceleration", "seat")
    cuts = np.concatenate([[0], np.cumsum(rng.integers(50, 5000, size=2000))])
    cuts = cuts[cuts < n].tolist() + [n]
    pieces = [streamed.step_block(a * MS, MS, u[a:b])[:, seat] for a, b in zip(cuts[:-1], cuts[1:])]
    got = np.concatenate(pieces)
    error = np.abs(got - whole[:, seat])
    scale = np.abs(whole[:, seat]).max()
    assert error.max() <= 1e-9 * scale
    # No growth: the last ten minutes are no worse than the first ten.
    assert error[-600_000:].max() <= max(10 * error[:600_000].max(), 1e-12 * scale)
    # And the response to silence after the hour decays to rest (stable).
    tail = streamed.step_block(n * MS, MS, np.zeros(20_000))
    assert np.abs(tail[-1]).max() <= 1e-9 * np.abs(whole).max()


def test_single_dof_free_decay_closed_form():
    """1-DOF released from rest in relative coordinates by an acceleration step: closed form."""
    m, c, k, a0 = 2.0, 20.0, 8000.0, 1.0
    matrices = [np.zeros((1, 1)) for _ in range(3)]
    matrices[0][0, 0] = m
    add_link(matrices[1], GROUND, 0, c)
    add_link(matrices[2], GROUND, 0, k)
    a, b, cc, d, ddot = base_excited(*matrices, "acceleration")
    ss = StateSpace(a, b, cc, d, ddot, ("mass",), "ground", "acceleration")
    integrator = StreamingIntegrator(ss)
    integrator.step(0, 0.0)
    t = np.arange(1, 2001) * 1e-3
    y = np.array([integrator.step(int(round(ti * 1e9)), a0) for ti in t])
    wn, zeta = np.sqrt(k / m), c / (2 * np.sqrt(k * m))
    wd = wn * np.sqrt(1 - zeta**2)
    # Input ramps to a0 over the first ms (FOH) and then holds; compare after the ramp with the
    # step response shifted by half a sample (the ramp's centroid), which is exact to O(h^2).
    tau = t - 0.5e-3
    step = -(a0 / wn**2) * (1 - np.exp(-zeta * wn * tau) * (np.cos(wd * tau) + zeta * wn / wd * np.sin(wd * tau)))
    np.testing.assert_allclose(y[10:, 2], step[10:], atol=2e-4 * a0 / wn**2)


def test_foh_discretisation_matches_scipy_cont2discrete(params):
    ss = model_statespace(params, "frame", "acceleration")
    phi, g0, g1 = discretize_foh(ss.A, ss.B, 1e-3)
    ad, bd, cd, dd, _ = scipy.signal.cont2discrete((ss.A, ss.B[:, None], ss.C, ss.D[:, None]), 1e-3, method="foh")
    np.testing.assert_allclose(phi, ad, rtol=1e-12, atol=1e-14)
    # cont2discrete uses the state xi = x - G1 u: B_d = G0 + Phi G1, D_d = D + C G1.
    np.testing.assert_allclose(bd[:, 0], g0 + phi @ g1, rtol=1e-10, atol=1e-16)
    np.testing.assert_allclose(dd[:, 0], ss.D + ss.C @ g1, rtol=1e-10, atol=1e-14)


def test_model_switch_keeps_the_physical_state(params):
    ss = model_statespace(params, "ground", "displacement")
    other = model_statespace(cushions.get("comfort_mate_foam").parameters(), "ground", "displacement")
    integrator = StreamingIntegrator(ss)
    u = 0.004 * np.sin(2 * np.pi * 3.0 * np.arange(1000) * 1e-3)
    integrator.step_block(0, MS, u)
    before = integrator.physical_state()
    integrator.set_model(other)
    after = integrator.physical_state()
    np.testing.assert_allclose(after[0], before[0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(after[1], before[1], rtol=0, atol=1e-15)
    with pytest.raises(InputError, match="must keep the segments"):
        integrator.set_model(model_statespace(params, "frame", "displacement"))


def test_bad_samples_leave_the_state_untouched(params):
    integrator = StreamingIntegrator(model_statespace(params, "ground", "acceleration"), max_gap_s=0.05)
    integrator.step_block(0, MS, np.ones(100))
    state = integrator.physical_state(), integrator.last_stamp_ns
    with pytest.raises(InputError, match="not finite"):
        integrator.step(100 * MS, float("nan"))
    with pytest.raises(InputError, match="is not after the previous sample's 99000000 ns"):
        integrator.step(99 * MS, 1.0)
    with pytest.raises(InputError, match="2 non-finite samples"):
        integrator.step_block(100 * MS, MS, np.array([1.0, np.inf, np.nan]))
    np.testing.assert_array_equal(integrator.physical_state()[0], state[0][0])
    assert integrator.last_stamp_ns == state[1]
    # A gap longer than max_gap_s restarts from rest, counted.
    out = integrator.step(500 * MS, 2.0)
    assert integrator.restarts == 1
    np.testing.assert_array_equal(integrator.physical_state()[0], 0.0)
    assert out[0] == 0.0  # at rest relative to the base: absolute acceleration = 0 + (nothing)


def test_h1_estimate_converges_to_model(params):
    """Broadband frame excitation: H1(seat/frame) equals T_seat where coherence > 0.9."""
    ss = model_statespace(params, "ground", "acceleration")
    rng = np.random.default_rng(2)
    fs = 500.0
    u = scipy.signal.lfilter(*scipy.signal.butter(4, 40.0, fs=fs), rng.standard_normal(int(300 * fs)))
    y = StreamingIntegrator(ss).step_block(0, int(1e9 / fs), u)
    est = h1_transmissibility(y[:, ss.output_index("acceleration", "frame")],
                              y[:, ss.output_index("acceleration", "seat")], fs, 4.0, 0.5, 20.0)
    good = (est.coherence > 0.9) & (est.frequency_hz > 0.5)
    assert good.sum() > 50
    np.testing.assert_allclose(est.magnitude[good], seat_transmissibility(params, est.frequency_hz[good]), rtol=0.05)
