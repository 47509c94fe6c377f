"""The model reproduces the paper: Table 4 (simulated) and Table 3 groups; time domain = frequency domain."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from wc_vibration.core import cushions
from wc_vibration.core.config import load_yaml
from wc_vibration.core.frequency import find_peak, frequency_response
from wc_vibration.core.model import SEGMENTS
from wc_vibration.core.statespace import model_statespace

REFERENCE = load_yaml("reference.yaml")
TOLERANCE = REFERENCE["tolerance"]


def test_reference_covers_every_preset():
    assert set(REFERENCE["table4_simulated"]) == set(cushions.preset_names())


@pytest.mark.parametrize("name", sorted(REFERENCE["table4_simulated"]))
def test_table4_resonance_and_peak(name):
    expected = REFERENCE["table4_simulated"][name]
    peak = find_peak(cushions.get(name).parameters(), fmin=0.0, fmax=20.0, df=0.01)
    assert abs(peak.f_res_hz - expected["f_res_hz"]) <= TOLERANCE["f_res_hz"]
    assert abs(peak.t_peak - expected["t_peak"]) <= TOLERANCE["t_peak"]


@pytest.mark.parametrize("name", sorted(REFERENCE["table3_groups"]))
def test_table3_group(name):
    cushion = cushions.get(name)
    assert cushions.group(cushion.damping, cushion.stiffness) == REFERENCE["table3_groups"][name]


def test_peak_refined_below_grid_step():
    params = cushions.get("meridian_wave").parameters()
    fine = find_peak(params, 0.1, 20.0, 0.0005)
    coarse = find_peak(params, 0.1, 20.0, 0.1)
    assert coarse.f_res_hz == pytest.approx(fine.f_res_hz, abs=1e-4)
    assert coarse.t_peak == pytest.approx(fine.t_peak, abs=1e-8)


def _amplitude(signal: np.ndarray, t: np.ndarray, f: float) -> float:
    basis = np.column_stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(basis, signal, rcond=None)
    return float(np.hypot(coef[0], coef[1]))


@pytest.mark.parametrize("f", [1.0, 3.7, 8.0, 15.0])
def test_steady_state_sine_matches_frequency_response(f):
    """scipy.signal.lsim of a base sine: settled amplitude ratios = |Z_i/Z0| and T_seat to 0.1 %."""
    params = cushions.get("jay_j2_deep_contour").parameters()
    ss = model_statespace(params, "ground", "displacement")
    fs = 4000.0
    periods = max(int(round(3.0 * f)), 3)
    t = np.arange(0.0, 6.0 + periods / f, 1.0 / fs)
    u = 0.005 * np.sin(2 * np.pi * f * t)  # A = 5 mm as in the paper
    rows = [ss.output_index("displacement", s) for s in SEGMENTS]
    _, y, _ = scipy.signal.lsim((ss.A, ss.B[:, None], ss.C[rows], ss.D[rows, None]), u, t)
    window = t >= 6.0
    measured = np.array([_amplitude(y[window, i], t[window], f) for i in range(len(SEGMENTS))]) / 0.005
    expected = np.abs(frequency_response(params, [f])[0])
    np.testing.assert_allclose(measured, expected, rtol=1e-3)
    assert measured[3] / measured[2] == pytest.approx(expected[3] / expected[2], rel=1e-3)
