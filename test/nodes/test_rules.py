"""The vibration node's rclpy-free rules, tested directly (not only over DDS): what a parameter request sets of
the cushion (cushion_params), the live calibration's names and drift (live_calibration), the input point
(parameters.input_point over core/inputs.py), Imu validity and the up direction (core/inputs.py), and the
shared input-point rule offline against the node's."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wc_vibration.core import cushions, inputs
from wc_vibration.core.errors import CalibrationError, ConfigError, ModelError
from wc_vibration.core.gravity import up_from_quaternions
from wc_vibration.nodes.vibration import cushion_params as cp
from wc_vibration.nodes.vibration import live_calibration as lc
from wc_vibration.nodes.vibration import parameters

ROHO = cushions.get("roho_high_profile")
JAY = cushions.get("jay_j2_deep_contour")
JAY_VALUES = {"cushion.damping": JAY.damping, "cushion.stiffness": JAY.stiffness, "cushion.mass": JAY.mass}
IN_USE = {cp.PRESET: ROHO.name, "cushion.damping": ROHO.damping, "cushion.stiffness": ROHO.stiffness,
          "cushion.mass": ROHO.mass}


def test_a_preset_sets_its_three_values_and_wins_over_values_given_with_it():
    out, ignored = cp.resolve({cp.PRESET: JAY.name, "cushion.damping": 1.0}, IN_USE)
    assert out == {cp.PRESET: JAY.name, "cushion.damping": JAY.damping, "cushion.stiffness": JAY.stiffness,
                   "cushion.mass": JAY.mass}
    assert ignored == ["cushion.damping 1.0"]
    assert "wins" in cp.preset_note(JAY.name, ignored) and "cushion.damping 1.0" in cp.preset_note(JAY.name, ignored)


def test_a_value_without_a_preset_makes_it_custom_and_one_equal_to_the_value_in_use_changes_nothing():
    out, ignored = cp.resolve({"cushion.damping": ROHO.damping * 2}, IN_USE)
    assert out == {"cushion.damping": ROHO.damping * 2, cp.PRESET: cp.CUSTOM} and not ignored
    same, _ = cp.resolve({"cushion.damping": float(ROHO.damping), "cushion.mass": ROHO.mass}, IN_USE)
    assert cp.PRESET not in same  # a dump loaded again: no switch to custom


def test_custom_takes_the_values_given_and_an_unknown_preset_is_left_for_the_check_to_refuse():
    out, ignored = cp.resolve({cp.PRESET: cp.CUSTOM, "cushion.mass": 2.5}, IN_USE)
    assert out == {cp.PRESET: cp.CUSTOM, "cushion.mass": 2.5} and not ignored
    out, _ = cp.resolve({cp.PRESET: "no_such_cushion"}, IN_USE)
    assert out == {cp.PRESET: "no_such_cushion"}
    with pytest.raises(ConfigError, match="no_such_cushion"):
        cp.validate(IN_USE, {cp.PRESET: "no_such_cushion"})


def test_the_check_gives_the_model_or_refuses_conflicting_values_and_a_value_beyond_its_bound():
    table1 = ROHO.parameters()
    current = {**IN_USE, **{name: table1[symbol] for name, symbol in cp.MODEL_PARAMS.items()}}
    params = cp.validate(current, {cp.PRESET: JAY.name, **JAY_VALUES})
    assert params["c4"] == JAY.damping and params["k4"] == JAY.stiffness and params["m5"] == table1["m5"]
    with pytest.raises(ModelError, match="conflicts with cushion.damping"):
        cp.validate(current, {cp.PRESET: JAY.name, "cushion.damping": 1.0})
    with pytest.raises(ModelError, match="c1 = 1 N\\*s/m is below the lower bound"):
        cp.validate(current, {"model.c1": 1.0})


def test_a_library_value_is_a_path_or_a_list_of_paths():
    assert cp.library_paths("") == [] and cp.library_paths("a.yaml") == ["a.yaml"]
    assert cp.library_paths(["a.yaml", "", "b.yaml"]) == ["a.yaml", "b.yaml"]
    with pytest.raises(ConfigError, match="must be a path or a list of paths"):
        cp.library_paths(3)


def test_live_calibration_names_parameters_and_drift():
    assert lc.fit_names(" damping, stiffness ,") == ["damping", "stiffness"]
    assert [lc.parameter_name(n) for n in ("damping", "mass", "c5")] == ["cushion.damping", "cushion.mass",
                                                                        "model.c5"]
    with pytest.raises(CalibrationError):
        lc.fit_names("damping,elasticity")
    with pytest.raises(CalibrationError, match="names no parameter"):
        lc.fit_names(" , ")
    assert lc.drift_percent({"damping": 800.0, "stiffness": 0.0}, {"damping": 820.0, "stiffness": 5.0, "c5": 1.0}) \
        == {"damping": pytest.approx(2.5)}


@pytest.mark.parametrize("input_type, point", [("imu", "frame"), ("accel", "frame"), ("accel_array", "frame"),
                                               ("displacement", "ground")])
def test_the_nodes_auto_point_is_the_rule_every_command_follows(input_type, point):
    where, why = parameters.input_point("auto", input_type)
    offline, offline_why = inputs.resolve_point("auto", input_type)
    assert where == offline == point
    assert why.startswith("input.point auto: " + offline_why)
    assert parameters.input_point("ground", input_type) == ("ground", "input.point ground")


def test_a_recorded_ground_excitation_drives_the_ground_and_an_unknown_point_is_refused():
    assert inputs.auto_point("accel", "ground")[0] == "ground"
    assert inputs.auto_point("accel", "imu_link")[0] == "frame"
    with pytest.raises(ValueError, match="point 'seat' unknown; valid: auto, ground, frame"):
        inputs.resolve_point("seat", "accel")


def test_imu_validity_and_the_up_direction_of_one_message_equal_the_whole_records():
    rng = np.random.default_rng(3)
    q = rng.normal(size=(50, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    scaled = q * rng.uniform(0.92, 1.08, size=(50, 1))  # within the tolerance of a unit quaternion
    ups = np.array([inputs.up_of(*row) for row in scaled])
    np.testing.assert_allclose(ups, up_from_quaternions(scaled), rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(ups, axis=1), 1.0, atol=1e-12)
    cov = np.zeros(6)
    cov[1] = inputs.NOT_GIVEN
    cases = np.array([[0, 0, 0, 1], [0, 0, 0, 1], [0, 0, 0, 1.2], [0, 0, 0, 0.85], [0, 0, 0, 0], [0, 0, 0, 1.05]])
    many = inputs.oriented(cov, cases)
    one = [inputs.has_orientation(c, float(row @ row)) for c, row in zip(cov, cases)]
    assert list(many) == one == [True, False, False, False, False, True]
    # a sensor turned 90 deg about x (q = (sin 45, 0, 0, cos 45)): its y axis points up
    half = math.sqrt(0.5)
    assert inputs.up_of(half, 0.0, 0.0, half) == pytest.approx((0.0, 1.0, 0.0), abs=1e-12)
