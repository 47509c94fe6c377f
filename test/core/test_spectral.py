"""StreamingH1 against scipy's Welch estimate of the same window, and its handling of odd streams."""

from __future__ import annotations

import numpy as np
import pytest

from wc_vibration.core.spectral import StreamingH1, h1_transmissibility

FS = 500.0
SEG = 4.0


def _signals(n: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=n)
    y = np.convolve(x, [0.5, 0.3, 0.2], mode="same") + 0.1 * rng.normal(size=n)
    return x, y


@pytest.mark.parametrize("blocks", [None, 333])
def test_equals_welch_over_the_same_window(blocks):
    n = int(47.3 * FS)
    x, y = _signals(n)
    t = (10**9 + np.arange(n) * (10**9 / FS)).astype(np.int64)
    est = StreamingH1(SEG, 0.5, 30.0, 20.0)
    if blocks is None:
        for a, b, c in zip(t.tolist(), x.tolist(), y.tolist()):
            est.push(a, b, c)
    else:
        for i in range(0, n, blocks):
            est.push_block(t[i:i + blocks], x[i:i + blocks], y[i:i + blocks])
    nper, step = int(SEG * FS), int(SEG * FS) // 2
    complete = (n - nper) // step + 1
    assert est.segments == 14  # segments starting within the last 30 s: (30 - 4) / 2 + 1
    first = (complete - est.segments) * step
    ref = h1_transmissibility(x[first:first + (est.segments - 1) * step + nper],
                              y[first:first + (est.segments - 1) * step + nper], FS, SEG, 0.5, 20.0)
    got = est.estimate()
    np.testing.assert_allclose(got.frequency_hz, ref.frequency_hz)
    np.testing.assert_allclose(got.magnitude, ref.magnitude, rtol=1e-10)
    np.testing.assert_allclose(got.coherence, ref.coherence, rtol=1e-10)


def test_jittered_stamps_still_give_the_known_gain():
    rng = np.random.default_rng(3)
    n = int(20 * FS)
    t = (10**9 + np.arange(n) * (10**9 / FS) + rng.integers(-200_000, 200_000, n)).astype(np.int64)
    ts = t / 1e9
    x = sum(np.sin(2 * np.pi * f * ts + p) for f, p in [(1.5, 0.1), (3.75, 1.0), (7.25, 2.0)])
    est = StreamingH1(SEG, 0.5, 30.0, 20.0)
    est.push_block(t, x, 2.5 * x)
    got = est.estimate()
    for f in (1.5, 3.75, 7.25):
        i = int(np.argmin(np.abs(got.frequency_hz - f)))
        assert got.magnitude[i] == pytest.approx(2.5, rel=1e-3)
        assert got.coherence[i] > 0.999


def test_a_rate_change_restarts_and_nothing_before_a_segment():
    est = StreamingH1(SEG, 0.5, 30.0)
    t = (np.arange(int(3 * FS)) * 2_000_000).astype(np.int64)
    est.push_block(t, np.ones(t.size), np.ones(t.size))
    assert est.estimate() is None
    x, y = _signals(int(10 * FS))
    t = (np.arange(x.size) * 2_000_000).astype(np.int64)
    est.reset()
    est.push_block(t, x, y)
    assert est.segments == 4 and est.estimate().frequency_hz[-1] == pytest.approx(250.0)
    faster = t[-1] + (1 + np.arange(8000)) * 1_000_000  # now 1 kHz for 8 s
    est.push_block(faster, np.resize(x, 8000), np.resize(y, 8000))
    # the segment straddling the change (8-12 s) restarts the estimate at 12 s: segments 12-16 and 14-18 s
    assert est.segments == 2
    assert est.estimate().frequency_hz[-1] == pytest.approx(500.0)


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="overlap"):
        StreamingH1(4.0, 1.0, 30.0)
    with pytest.raises(ValueError, match="window_s"):
        StreamingH1(4.0, 0.5, 2.0)


def test_estimated_peak_is_reported_only_for_sustained_broadband_excitation():
    """A constant input (a step, then nothing) and a sine give coherence ~1 but no transmissibility peak."""
    from wc_vibration.core import cushions
    from wc_vibration.core.frequency import find_peak
    from wc_vibration.core.spectral import estimated_peak
    from wc_vibration.core.statespace import model_statespace
    from wc_vibration.core.stepper import StreamingIntegrator

    params = cushions.get("roho_high_profile").parameters()
    ss = model_statespace(params, "ground", "acceleration")
    frame, seat = ss.output_index("acceleration", "frame"), ss.output_index("acceleration", "seat")
    t = np.arange(30000)
    inputs = {"constant": np.ones(t.size), "sine": np.sin(2 * np.pi * 3.0 * t / 1000.0),
              "noise": np.random.default_rng(1).standard_normal(t.size)}
    peaks = {}
    for name, u in inputs.items():
        out = StreamingIntegrator(ss).step_block(0, 1_000_000, u)
        window = StreamingH1(4.0, 0.5, 30.0, 20.0)
        window.push_block(t * 1_000_000, out[:, frame], out[:, seat])
        peaks[name] = estimated_peak(window.estimate())
    assert not peaks["constant"].valid and "not sustained" in peaks["constant"].reason
    assert not peaks["sine"].valid and "not broadband" in peaks["sine"].reason
    assert peaks["constant"].coherence > 0.99 and peaks["constant"].f_res_hz is None
    model = find_peak(params)
    assert peaks["noise"].valid
    assert abs(peaks["noise"].f_res_hz - model.f_res_hz) <= 0.25 and peaks["noise"].t_peak == pytest.approx(
        model.t_peak, rel=0.05)
    silent = StreamingH1(4.0, 0.5, 30.0, 20.0)
    silent.push_block(t * 1_000_000, np.zeros(t.size), np.zeros(t.size))
    assert "no excitation" in estimated_peak(silent.estimate()).reason
