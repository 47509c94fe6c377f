"""ISO 2631-1 weightings: analog factors against Table 3; digital sections against the analog response."""

from __future__ import annotations

import numpy as np
import pytest

from wc_vibration.core import weighting

TABLE3 = {  # ISO 2631-1 Table 3 (field notes / the issue)
    "wk": {1.0: 0.482, 4.0: 0.967, 8.0: 1.036, 16.0: 0.768},
    "wd": {1.0: 1.011, 4.0: 0.512, 8.0: 0.253, 16.0: 0.125},
}


@pytest.mark.parametrize("name", TABLE3)
def test_analog_factors_match_table_3(name):
    f = np.array(list(TABLE3[name]))
    np.testing.assert_allclose(weighting.factor(name, f), list(TABLE3[name].values()), atol=0.002)


def test_wk_peaks_near_6_hz():
    f = np.linspace(1, 20, 2000)
    w = weighting.factor("wk", f)
    assert w.max() == pytest.approx(1.054, abs=0.003) and 5.5 < f[np.argmax(w)] < 7.0


@pytest.mark.parametrize("fs, top, tolerance", [(1000.0, 80.0, 0.015), (5000.0, 80.0, 0.001), (100.0, 10.0, 0.035)])
def test_digital_sections_follow_the_analog_response(fs, top, tolerance):
    """Bounds as achieved now (prewarped bilinear per stage); near Nyquist at low rates it is worse."""
    f = np.geomspace(0.5, top, 200)
    for name in weighting.WEIGHTINGS:
        assert weighting.digital_error(name, fs, f) < tolerance


def test_exact_application_of_a_sine():
    fs, f0 = 1000.0, 4.0
    t = np.arange(int(40 * fs)) / fs
    x = np.sin(2 * np.pi * f0 * t)
    y = weighting.apply_exact("wk", x, fs)[int(10 * fs):int(30 * fs)]
    assert np.sqrt(np.mean(y ** 2)) == pytest.approx(weighting.factor("wk", f0) / np.sqrt(2), rel=1e-3)


def test_unknown_weighting_is_named():
    with pytest.raises(ValueError, match="unknown weighting 'wz'; valid: wk, wd, wc, wb"):
        weighting.factor("wz", [1.0])


@pytest.mark.parametrize("fs", [100.0, 1000.0])
def test_exact_streaming_weighting_equals_the_offline_exact_one(fs):
    """Block by block, with no frequency warping: equal to apply_exact on the whole record at 100 Hz too."""
    rng = np.random.default_rng(5)
    x = rng.standard_normal(int(120 * fs))
    offline = weighting.apply_exact("wk", x, fs)
    stream = weighting.ExactStreamingWeighting("wk", fs)
    parts = [stream.block(x[lo:lo + 777]) for lo in range(0, x.size, 777)]
    live = np.concatenate(parts)
    assert live.size == x.size - stream.delay
    scale = np.sqrt(np.mean(offline ** 2))
    # Sample by sample within a few % (the response reaches Nyquist, where Wk is not 0, so its band-limited
    # impulse response rings on beyond the 2 s lead as 1/n); the figures, within 1e-3.
    assert np.max(np.abs(live - offline[:live.size])) < 3e-2 * scale
    assert np.sqrt(np.mean(live ** 2)) == pytest.approx(np.sqrt(np.mean(offline[:live.size] ** 2)), rel=1e-3)
    assert np.sum(live ** 4) ** 0.25 == pytest.approx(np.sum(offline[:live.size] ** 4) ** 0.25, rel=1e-3)
    # a sine at 20 Hz sampled at 100 Hz: weighted by |Wk(20 Hz)|, where the sections are 8 % low
    t = np.arange(int(60 * fs)) / fs
    sine = np.sin(2 * np.pi * 20.0 * t)
    stream.reset()
    y = stream.block(sine)[int(10 * fs):]
    assert np.sqrt(np.mean(y ** 2)) == pytest.approx(weighting.factor("wk", 20.0) / np.sqrt(2), rel=1e-3)


@pytest.mark.parametrize("fs", [100.0, 1000.0, 5000.0])
def test_exact_streaming_filter_follows_the_analog_response_up_to_its_band(fs):
    """The live node's weighting below 1 kHz (and usable at any rate): within 0.25 % of the analog
    response at every nominal frequency from 0.5 Hz to min(80 Hz, 0.45 fs), at 100 Hz sampling too."""
    f = weighting.NOMINAL_HZ[weighting.NOMINAL_HZ <= min(80.0, 0.45 * fs)]
    for name in weighting.WEIGHTINGS:
        fir = weighting.ExactStreamingWeighting(name, fs)
        got = fir.response(f)
        assert np.max(np.abs(np.abs(got) / weighting.factor(name, f) - 1)) < 2.5e-3, name  # 0.2 % at 0.4 fs
        # and the phase of the analog filter, not a linear-phase approximation
        assert np.max(np.abs(np.angle(got / weighting.analog_response(name, f)))) < 1e-2, name


@pytest.mark.parametrize("n", [100_003, 120_001, 65_537])  # a prime, k * rate + 1, 2^16 + 1
def test_apply_exact_on_awkward_lengths_equals_the_plain_twice_padded_transform(n):
    """Padding on to a fast transform length changes the result only by what the two paddings wrap of the
    band-limited response's slow (~1/t) tails: < 1e-8 of the peak (measured ~5e-9)."""
    fs = 1000.0
    x = np.random.default_rng(n).standard_normal(n)
    m = 2 * n  # the plain reference: exactly twice the length, numpy's own FFT
    reference = np.fft.irfft(np.fft.rfft(x, m) * weighting.analog_response("wk", np.fft.rfftfreq(m, 1 / fs)), m)[:n]
    got = weighting.apply_exact("wk", x, fs)
    assert np.max(np.abs(got - reference)) <= 1e-8 * np.max(np.abs(reference))


def test_apply_exact_does_not_wrap_the_response_around():
    """Against a 16x padded transform: what a 50x louder end leaks into the record's start stays below 1e-4 of
    the start's level (measured 2.6e-5). It is not zero: the analog response sampled up to Nyquist has
    ~1/t tails (|Wk(fs/2)| ~ 1e-3 at 1 kHz), and a twice-length padding wraps what is left of them."""
    fs = 1000.0
    x = np.random.default_rng(3).standard_normal(100_003)
    x[-5000:] *= 50.0  # a loud end: wrapped around, it would show at the start
    m = 16 * x.size
    reference = np.fft.irfft(np.fft.rfft(x, m) * weighting.analog_response("wk", np.fft.rfftfreq(m, 1 / fs)),
                             m)[:x.size]
    got = weighting.apply_exact("wk", x, fs)
    assert np.max(np.abs(got[:50_000] - reference[:50_000])) <= 1e-4 * np.max(np.abs(reference[:50_000]))
