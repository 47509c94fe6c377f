"""Structure of the 8-DOF model: symmetry, topology, statics, limits, and closed-form small systems."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from wc_vibration.core import cushions
from wc_vibration.core.config import load_yaml
from wc_vibration.core.errors import ModelError, UnknownCushionError
from wc_vibration.core.frequency import base_frequency_response, seat_transmissibility
from wc_vibration.core.model import GROUND, SEGMENTS, ModelParameters, add_link, assemble
from wc_vibration.core.statespace import base_excited, model_statespace, statespace_frequency_response

G = 9.80665


@pytest.fixture(scope="module")
def params() -> ModelParameters:
    return cushions.get("roho_high_profile").parameters()


def test_matrices_symmetric_and_positive_definite(params):
    mass, damping, stiffness = assemble(params)
    for matrix in (mass, damping, stiffness):
        np.testing.assert_array_equal(matrix, matrix.T)
        assert np.all(np.linalg.eigvalsh(matrix) > 0)


def test_topology_terms_the_printed_matrix_omits(params):
    _, damping, stiffness = assemble(params)
    lower, upper, head = SEGMENTS.index("lower_torso"), SEGMENTS.index("upper_torso"), SEGMENTS.index("head_neck")
    assert stiffness[lower, upper] == -params["k75"] and damping[lower, upper] == -params["c75"]
    assert stiffness[upper, head] == -params["k8"] and damping[upper, head] == -params["c8"]
    # Row sums are the springs/dampers to the ground: only the two tires touch it.
    raw = load_yaml("model.yaml")
    np.testing.assert_allclose(stiffness.sum(axis=1), [raw["stiffness"]["k1"], raw["stiffness"]["k2"], 0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(damping.sum(axis=1), [raw["damping"]["c1"], raw["damping"]["c2"], 0, 0, 0, 0, 0, 0])


def test_parameters_come_from_config(params):
    raw = load_yaml("model.yaml")
    for section in ("masses", "damping", "stiffness"):
        for symbol, value in raw[section].items():
            assert params[symbol] == value
    preset = load_yaml("cushions.yaml")["presets"]["roho_high_profile"]
    assert params.cushion == {"damping": preset["damping"], "stiffness": preset["stiffness"], "mass": preset["mass"]}


def test_static_deflection_under_gravity(params):
    """K^-1 M g g from the matrices, and the same from the settled time-domain response to gravity."""
    mass, _, stiffness = assemble(params)
    deflection = np.linalg.solve(stiffness, -mass @ np.ones(8) * G)
    # Global equilibrium: the two ground springs carry the whole weight.
    assert -(params["k1"] * deflection[0] + params["k2"] * deflection[1]) == pytest.approx(mass.trace() * G, rel=1e-12)
    # Gravity is a constant base acceleration of +g in relative coordinates; let it settle.
    ss = model_statespace(params, "ground", "acceleration")
    t = np.linspace(0.0, 20.0, 20001)
    _, y, _ = scipy.signal.lsim((ss.A, ss.B[:, None], ss.C, ss.D[:, None]), np.full_like(t, G), t)
    settled = y[-1, [ss.output_index("displacement", s) for s in SEGMENTS]]
    np.testing.assert_allclose(settled, deflection, rtol=1e-9, atol=1e-12)


def test_transmissibility_tends_to_one_at_low_frequency(params):
    assert seat_transmissibility(params, [1e-4])[0] == pytest.approx(1.0, abs=1e-8)
    response = base_frequency_response(*assemble(params), [1e-4])
    np.testing.assert_allclose(np.abs(response[0]), 1.0, atol=1e-7)


def test_one_dof_closed_form():
    m, c, k = 2.0, 30.0, 8000.0
    matrices = [np.zeros((1, 1)) for _ in range(3)]
    matrices[0][0, 0] = m
    add_link(matrices[1], GROUND, 0, c)
    add_link(matrices[2], GROUND, 0, k)
    f = np.linspace(0.1, 40.0, 400)
    w = 2 * np.pi * f
    expected = (k + 1j * w * c) / (k - m * w**2 + 1j * w * c)
    np.testing.assert_allclose(base_frequency_response(*matrices, f)[:, 0], expected, rtol=1e-12)
    # The state-space form gives the same transfer function (displacement input, displacement out).
    a, b, cc, d, ddot = base_excited(*matrices, "displacement")
    h = statespace_frequency_response(a, b, cc, d, ddot, f)
    np.testing.assert_allclose(h[:, 2], expected, rtol=1e-9)  # displacement
    np.testing.assert_allclose(h[:, 0], -(w**2) * expected, rtol=1e-9)  # acceleration, incl. the c*dz0/dt term


def test_two_dof_closed_form():
    """Quarter-car: m1 on (k1, c1) to the ground, m2 on (k2, c2) to m1."""
    m1, m2, k1, k2, c1, c2 = 3.0, 20.0, 9e4, 1.2e4, 200.0, 400.0
    mass = np.diag([m1, m2])
    damping, stiffness = np.zeros((2, 2)), np.zeros((2, 2))
    add_link(damping, GROUND, 0, c1), add_link(stiffness, GROUND, 0, k1)
    add_link(damping, 0, 1, c2), add_link(stiffness, 0, 1, k2)
    f = np.linspace(0.1, 30.0, 300)
    s = 2j * np.pi * f
    a1, a2 = k1 + c1 * s, k2 + c2 * s
    det = (m1 * s**2 + a1 + a2) * (m2 * s**2 + a2) - a2**2
    z1 = a1 * (m2 * s**2 + a2) / det
    z2 = a1 * a2 / det
    response = base_frequency_response(mass, damping, stiffness, f)
    np.testing.assert_allclose(response[:, 0], z1, rtol=1e-12)
    np.testing.assert_allclose(response[:, 1], z2, rtol=1e-12)


@pytest.mark.parametrize(
    "symbol, value, match",
    [
        ("m5", -1.0, r"m5 = -1 kg is below the lower bound 0.01 kg \(must be > 0\)"),
        ("k4", 1e-300, r"k4 = 1e-300 N/m is below the lower bound 60 N/m"),
        ("c75", 0.0, r"c75 = 0 N\*s/m is below the lower bound 2 N\*s/m \(must be > 0\)"),
        ("m4", True, r"m4 = True is not a number"),
        ("k75", float("nan"), r"k75 = nan must be finite"),
        ("c4", 1e9, r"c4 = 1e\+09 N\*s/m exceeds the bound 100000 N\*s/m"),
        ("k4", "soft", r"k4 = 'soft' is not a number"),
    ],
)
def test_bad_values_are_refused_with_name_value_and_bound(params, symbol, value, match):
    with pytest.raises(ModelError, match=match):
        params.replace(**{symbol: value})


def test_unknown_symbol_and_unknown_cushion(params):
    with pytest.raises(ModelError, match="unknown model parameters: k99"):
        params.replace(k99=1.0)
    with pytest.raises(UnknownCushionError, match="unknown cushion 'gel'; valid: jay_j2_deep_contour, meridian_wave"):
        cushions.get("gel")


def test_override_changes_only_that_value(params):
    changed = params.replace(k75=150000.0)
    assert changed["k75"] == 150000.0
    assert {k: v for k, v in changed.values.items() if k != "k75"} == {k: v for k, v in params.values.items() if k != "k75"}


def test_frame_input_statespace_is_the_seat_up_subsystem(params):
    ss = model_statespace(params, "frame", "displacement")
    assert ss.segments == ("seat", "lower_torso", "viscera", "upper_torso", "head_neck")
    f = np.array([1.0, 3.7, 9.0])
    h = ss.frequency_response(f)[:, ss.output_index("displacement", "seat")]
    # With z3 prescribed, Z4/Z3 is exactly T_seat of the full model.
    np.testing.assert_allclose(np.abs(h), seat_transmissibility(params, f), rtol=1e-9)


def test_undamped_frequencies_match_generalised_eigenproblem(params):
    from wc_vibration.core.frequency import undamped_modes

    mass, _, stiffness = assemble(params)
    expected = np.sqrt(scipy.linalg.eigvalsh(stiffness, mass)) / (2 * np.pi)
    modes = undamped_modes(params)
    np.testing.assert_allclose([m.frequency_hz for m in modes], expected, rtol=1e-12)
    for mode in modes:
        vector = np.array([mode.shape[s] for s in SEGMENTS])
        w2 = (2 * np.pi * mode.frequency_hz) ** 2
        np.testing.assert_allclose(stiffness @ vector, w2 * mass @ vector, atol=1e-6 * np.abs(stiffness @ vector).max())
        assert max(abs(v) for v in vector) == pytest.approx(1.0)
