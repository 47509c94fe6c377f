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
    with pytest.raises(ValueError, match="unknown weighting 'wz'; valid: wk, wd, wb"):
        weighting.factor("wz", [1.0])
