"""vibration_node's parameter services under abuse: random requests, integers, bounds, start-up values."""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import AccelStamped
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, GetParameters, SetParameters, SetParametersAtomically
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray

from harness import VENV_BIN, Call, call, node_process, output, spin_until, wait_for_publisher, wait_for_subscriber
from wc_vibration.core import cushions
from wc_vibration.core.config import load_yaml
from wc_vibration.core.frequency import seat_transmissibility
from wc_vibration.core.model import ModelParameters

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
FIELDS = {"cushion.damping": "damping", "cushion.stiffness": "stiffness", "cushion.mass": "mass"}
MODEL = load_yaml("model.yaml")
TABLE1 = {**MODEL["masses"], **MODEL["damping"], **MODEL["stiffness"]}
OWNED_DOUBLES = [*FIELDS, *(f"model.{s}" for s in TABLE1)]
BOUNDS = {"m": MODEL["bounds"]["mass_kg"], "c": MODEL["bounds"]["damping_ns_per_m"],
          "k": MODEL["bounds"]["stiffness_n_per_m"]}


def symbol_of(name: str) -> str:
    return {"cushion.damping": "c4", "cushion.stiffness": "k4", "cushion.mass": "m4"}.get(name, name[6:])


def value_msg(kind: int, value) -> ParameterValue:
    msg = ParameterValue(type=kind)
    field = {ParameterType.PARAMETER_BOOL: "bool_value", ParameterType.PARAMETER_INTEGER: "integer_value",
             ParameterType.PARAMETER_DOUBLE: "double_value", ParameterType.PARAMETER_STRING: "string_value",
             ParameterType.PARAMETER_DOUBLE_ARRAY: "double_array_value",
             ParameterType.PARAMETER_STRING_ARRAY: "string_array_value"}.get(kind)
    if field is not None:
        setattr(msg, field, value)
    return msg


def random_parameter(rng: np.random.Generator) -> tuple[str, int, object]:
    """(name, ParameterType, value): mostly the node's own names, with every kind of bad value."""
    names = OWNED_DOUBLES + ["cushion.preset"] * 6 + ["exposure.daily_hours", "input.max_gap_s", "input.type",
                                                      "use_sim_time", "no.such.parameter", ""]
    name = names[rng.integers(len(names))]
    if name == "cushion.preset":
        choices = list(cushions.preset_names()) + ["custom", "gel", "", "ROHO_HIGH_PROFILE"]
        return name, ParameterType.PARAMETER_STRING, choices[rng.integers(len(choices))]
    r = rng.random()
    if r < 0.08:
        return name, ParameterType.PARAMETER_STRING, "2e8"
    if r < 0.12:
        return name, ParameterType.PARAMETER_BOOL, True
    if r < 0.15:
        return name, ParameterType.PARAMETER_DOUBLE_ARRAY, [1.0, 2.0]
    if r < 0.17:
        return name, ParameterType.PARAMETER_NOT_SET, None
    if r < 0.30:
        return name, ParameterType.PARAMETER_INTEGER, int(rng.choice([0, -1, 50_000, 600, 2, 10**12]))
    specials = [math.nan, math.inf, -math.inf, 1e-300, 1e300, 0.0, -5.0, 5e-324]
    if r < 0.55:
        return name, ParameterType.PARAMETER_DOUBLE, float(specials[rng.integers(len(specials))])
    if name in OWNED_DOUBLES:  # a plausible value: within a decade of the paper's
        base = TABLE1.get(symbol_of(name)) or getattr(cushions.get(cushions.default_preset()), FIELDS[name])
        return name, ParameterType.PARAMETER_DOUBLE, float(base * 10 ** rng.uniform(-1, 1))
    return name, ParameterType.PARAMETER_DOUBLE, float(10 ** rng.uniform(-2, 2))


def apply_accepted(state: dict, changes: dict) -> None:
    """The documented rule (docs/node.md): a named preset brings its three values and wins over values given
    with it; a value that differs from the one in use makes the preset 'custom'."""
    preset = changes.get("cushion.preset")
    differs = preset is None and any(n in changes and changes[n] != state[n] for n in FIELDS)
    state.update(changes)
    if preset is not None and preset != "custom":
        c = cushions.get(preset)
        state.update({n: getattr(c, k) for n, k in FIELDS.items()})
    elif differs:
        state["cushion.preset"] = "custom"


def request_groups(batch: list, atomic: bool) -> list[list[int]]:
    """Indices of the parameters set together: the whole of an atomic request; else one by one, except the
    cushion parameters of a request naming more than one of them, set together at the first one's place."""
    if atomic:
        return [list(range(len(batch)))]
    cushion = [i for i, p in enumerate(batch) if p[0] in ("cushion.library", "cushion.preset", *FIELDS)]
    if len(cushion) < 2:
        return [[i] for i in range(len(batch))]
    return [cushion if i == cushion[0] else [i] for i in range(len(batch)) if i not in cushion[1:]]


def test_random_requests_never_end_the_node_and_the_model_is_the_last_accepted(rclpy_context):
    """500 random requests, one at a time or atomic, of valid, out-of-range, mistyped and unknown values (and,
    every 125th, a type code rclpy's own service raises on, which goes unanswered): the node never ends, every
    refusal has a reason, and afterwards its parameters, its published model and its seat output are those of
    the last accepted values, held against a model of the rules kept here."""
    rng = np.random.default_rng(20261214)
    preset = cushions.get("meridian_wave")
    state = {"cushion.preset": preset.name, **{n: getattr(preset, k) for n, k in FIELDS.items()},
             **{f"model.{s}": float(v) for s, v in TABLE1.items()}}
    with node_process("-p", "input.type:=accel", "-p", f"cushion.preset:={preset.name}",
                      "-p", "input.qos_reliability:=reliable") as proc:
        node = rclpy.create_node("probe_param_fuzz")
        set_one = node.create_client(SetParameters, "/wc_vibration/set_parameters")
        set_all = node.create_client(SetParametersAtomically, "/wc_vibration/set_parameters_atomically")
        get = node.create_client(GetParameters, "/wc_vibration/get_parameters")
        models = []
        node.create_subscription(Float64MultiArray, "wc_vibration/transmissibility/model", models.append, LATCHED)
        pub = node.create_publisher(AccelStamped, "excitation", RELIABLE)
        seat = []
        node.create_subscription(AccelStamped, "wc_vibration/accel/seat", seat.append, RELIABLE)
        try:
            for client in (set_one, set_all, get):
                assert client.wait_for_service(timeout_sec=20.0)
            accepted = refused = unanswered = 0
            for i in range(500):
                batch = [random_parameter(rng) for _ in range(int(rng.integers(1, 4)))]
                if i % 125 == 0:  # a type code that is no ParameterType at all: rclpy's own service raises
                    batch = [("cushion.damping", 42, None)]
                msgs = [ParameterMsg(name=n, value=value_msg(t, v)) for n, t, v in batch]
                atomic = bool(rng.random() < 0.5)
                if atomic:
                    pending = Call(lambda: set_all.call_async(SetParametersAtomically.Request(parameters=msgs)), proc)
                else:
                    pending = Call(lambda: set_one.call_async(SetParameters.Request(parameters=msgs)), proc)
                if not spin_until(node, pending.done, 1.0 if batch[0][1] == 42 else 60.0, proc):
                    assert batch[0][1] == 42, f"request {i} {batch} never answered: {output(proc)[-2000:]}"
                    unanswered += 1
                    continue
                results = [pending.result().result] if atomic else pending.result().results
                for indices in request_groups(batch, atomic):
                    result = results[0 if atomic else indices[0]]
                    group = [batch[i] for i in indices]
                    if not atomic:  # a group's parameters share its result
                        assert all(results[i].successful == result.successful for i in indices), (group, results)
                    if result.successful:
                        accepted += 1
                        changes = {n: (float(v) if t == ParameterType.PARAMETER_INTEGER else v)
                                   for n, t, v in group if n in state}
                        apply_accepted(state, changes)
                    else:
                        refused += 1
                        assert result.reason, f"refusal without a reason: {group}"
            assert proc.poll() is None, output(proc)
            assert accepted > 25 and refused > 125, (accepted, refused)
            assert unanswered == 4
            # The node still answers, with the last accepted values ...
            names = list(state)
            values = call(node, get, GetParameters.Request(names=names), proc).values
            got = {n: (v.string_value if v.type == ParameterType.PARAMETER_STRING else v.double_value)
                   for n, v in zip(names, values)}
            assert got == state
            # ... its published model curve is that model's ...
            params = ModelParameters.from_config({k: state[n] for n, k in FIELDS.items()},
                                                 {n[6:]: v for n, v in state.items() if n.startswith("model.")})
            assert spin_until(node, lambda: bool(models), 10, proc)
            n_f = models[-1].layout.dim[1].size
            f, magnitude = np.asarray(models[-1].data[:n_f]), np.asarray(models[-1].data[n_f:])
            np.testing.assert_allclose(magnitude, seat_transmissibility(params, f), rtol=1e-12)
            # ... and it still integrates samples.
            wait_for_subscriber(node, pub, proc)
            for k in range(20):
                msg = AccelStamped()
                msg.header.stamp.sec, msg.header.stamp.nanosec = 5, k * 1_000_000
                msg.accel.linear.z = 1.0
                pub.publish(msg)
            assert spin_until(node, lambda: len(seat) >= 20, 10, proc)
        finally:
            node.destroy_node()


def _describe(node, name: str):
    client = node.create_client(DescribeParameters, "/wc_vibration/describe_parameters")
    assert client.wait_for_service(timeout_sec=20.0)
    return call(node, client, DescribeParameters.Request(names=[name])).descriptors[0]


def test_integers_are_accepted_and_descriptors_state_the_real_bounds(rclpy_context):
    # A start-up integer (as a params file or `-p cushion.stiffness:=50000` gives it) is taken as a double.
    with node_process("-p", "input.type:=accel", "-p", "cushion.preset:=custom",
                      "-p", "cushion.stiffness:=50000", "-p", "exposure.daily_hours:=12") as proc:
        node = rclpy.create_node("probe_param_ints")
        set_one = node.create_client(SetParameters, "/wc_vibration/set_parameters")
        get = node.create_client(GetParameters, "/wc_vibration/get_parameters")
        try:
            assert set_one.wait_for_service(timeout_sec=20.0) and get.wait_for_service(timeout_sec=20.0)
            got = call(node, get, GetParameters.Request(names=["cushion.stiffness", "exposure.daily_hours"]), proc)
            assert [v.double_value for v in got.values] == [50000.0, 12.0]
            # what `ros2 param set /wc_vibration cushion.stiffness 60000` sends: an INTEGER
            request = SetParameters.Request(parameters=[
                ParameterMsg(name="cushion.stiffness", value=value_msg(ParameterType.PARAMETER_INTEGER, 60000)),
                ParameterMsg(name="exposure.daily_hours", value=value_msg(ParameterType.PARAMETER_INTEGER, 4)),
                # what `ros2 param set ... cushion.damping 1.2e3` sends: YAML 1.1 reads it as a STRING
                ParameterMsg(name="cushion.damping", value=value_msg(ParameterType.PARAMETER_STRING, "1.2e3"))])
            results = call(node, set_one, request, proc).results
            assert all(r.successful for r in results), results
            values = call(node, get, GetParameters.Request(names=["cushion.stiffness", "exposure.daily_hours",
                                                                  "cushion.damping"]), proc).values
            assert [v.type for v in values] == [ParameterType.PARAMETER_DOUBLE] * 3
            assert [v.double_value for v in values] == [60000.0, 4.0, 1200.0]
            # `ros2 param describe` shows the bounds the node enforces, not a 0 it refuses
            for name, kind in (("cushion.stiffness", "k"), ("cushion.damping", "c"), ("model.m5", "m")):
                descriptor = _describe(node, name)
                limits = descriptor.floating_point_range[0]
                assert (limits.from_value, limits.to_value) == tuple(BOUNDS[kind])
                assert limits.from_value > 0
            # ... and the presets as constraints, not only in the prose
            constraints = _describe(node, "cushion.preset").additional_constraints
            assert constraints == "one of: " + ", ".join([*cushions.catalog(), "custom"]), constraints
            assert _describe(node, "input.clock").additional_constraints == "one of: recovered, stamps"
        finally:
            node.destroy_node()


@pytest.mark.parametrize("value, message", [
    ("1e-300", "cushion.stiffness out of range Min: 60.0"),
    ("soft", "'soft' of type 'STRING', expecting type 'DOUBLE'"),
])
def test_a_bad_start_up_value_is_one_line_and_exit_2(value, message):
    proc = subprocess.run([str(VENV_BIN / "vibration_node"), "--ros-args", "-p", f"cushion.stiffness:={value}"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vibration_node: error: ") and message in lines[0], proc.stderr


def test_unstamped_samples_are_refused_with_the_fix_or_stamped_on_receipt(rclpy_context):
    """Samples stamped 0 are refused with the hint that fixes it (`header: auto` or input.stamp_source receipt); with
    receipt stamping the same samples are all integrated."""
    from diagnostic_msgs.msg import DiagnosticArray

    def run(*args: str) -> tuple[int, dict]:
        with node_process("-p", "input.type:=accel", "-p", "input.qos_reliability:=reliable", *args) as proc:
            node = rclpy.create_node("probe_unstamped")
            pub = node.create_publisher(AccelStamped, "excitation", RELIABLE)
            seat, diagnostics = [], []
            sub = node.create_subscription(AccelStamped, "wc_vibration/accel/seat", seat.append, RELIABLE)
            node.create_subscription(DiagnosticArray, "/diagnostics", diagnostics.append, 10)
            try:
                wait_for_subscriber(node, pub, proc)
                wait_for_publisher(node, sub, proc)
                for _ in range(50):  # what `ros2 topic pub` publishes without `header: auto`
                    msg = AccelStamped()
                    msg.accel.linear.z = 1.0
                    pub.publish(msg)
                    spin_until(node, lambda: False, 0.002)

                def reported() -> bool:
                    if not diagnostics:
                        return False
                    v = {kv.key: kv.value for kv in diagnostics[-1].status[0].values}
                    return int(v["samples_processed"]) + int(v["samples_rejected"]) == 50 and len(seat) == \
                        int(v["samples_processed"])

                assert spin_until(node, reported, 10, proc)
                return len(seat), {kv.key: kv.value for kv in diagnostics[-1].status[0].values}
            finally:
                node.destroy_node()

    received, values = run()
    assert received == 0
    assert values["rejected_stamp_zero"] == "50"
    assert "header: auto" in values["hint"] and "input.stamp_source: receipt" in values["hint"]
    received, values = run("-p", "input.stamp_source:=receipt")
    assert received == 50 and "rejected_stamp_zero" not in values


def test_setting_values_to_what_they_are_is_a_no_op(rclpy_context):
    """`ros2 param dump` then `ros2 param load` of the unchanged file sets every parameter again: no model
    rebuild, and the preset stays a preset (it became 'custom' before)."""
    default = cushions.get(cushions.default_preset())
    with node_process("-p", "input.type:=accel") as proc:
        node = rclpy.create_node("probe_param_noop")
        set_one = node.create_client(SetParameters, "/wc_vibration/set_parameters")
        get = node.create_client(GetParameters, "/wc_vibration/get_parameters")
        try:
            assert set_one.wait_for_service(timeout_sec=20.0) and get.wait_for_service(timeout_sec=20.0)
            dumped = [ParameterMsg(name=name, value=value_msg(kind, value)) for name, kind, value in (
                ("cushion.damping", ParameterType.PARAMETER_DOUBLE, default.damping),
                ("cushion.mass", ParameterType.PARAMETER_DOUBLE, default.mass),
                ("cushion.preset", ParameterType.PARAMETER_STRING, default.name),
                ("cushion.stiffness", ParameterType.PARAMETER_DOUBLE, default.stiffness),
                ("input.type", ParameterType.PARAMETER_STRING, "accel"),  # read-only, as it is
                ("model.k5", ParameterType.PARAMETER_DOUBLE, MODEL["stiffness"]["k5"]))]  # the order a dump has
            for _ in range(3):  # three loads
                results = call(node, set_one, SetParameters.Request(parameters=dumped), proc).results
                assert all(r.successful for r in results), results
            # a read-only parameter given another value is refused, as rclpy refuses it
            (result,) = call(node, set_one, SetParameters.Request(parameters=[ParameterMsg(
                name="input.type", value=value_msg(ParameterType.PARAMETER_STRING, "imu"))]), proc).results
            assert not result.successful and "read-only" in result.reason
            preset, stiffness = call(node, get, GetParameters.Request(names=["cushion.preset", "cushion.stiffness"]),
                                     proc).values
            assert preset.string_value == default.name and stiffness.double_value == default.stiffness
            assert "model switched" not in output(proc)
        finally:
            node.destroy_node()


def _probe(name: str, proc, names: list[str]):
    """A node of the test's with the node's set_parameters client (its service up) and ``values()``, the
    values of ``names`` as get_parameters gives them (text or number)."""
    node = rclpy.create_node(name)
    set_one = node.create_client(SetParameters, "/wc_vibration/set_parameters")
    get = node.create_client(GetParameters, "/wc_vibration/get_parameters")

    def values() -> list:
        return [v.string_value or v.double_value for v in call(node, get, GetParameters.Request(names=names),
                                                                proc).values]

    assert set_one.wait_for_service(timeout_sec=20.0) and get.wait_for_service(timeout_sec=20.0)
    return node, set_one, values


def _set_request(node, client, proc, parameters: list[tuple[str, int, object]]):
    return call(node, client, SetParameters.Request(
        parameters=[ParameterMsg(name=n, value=value_msg(kind, v)) for n, kind, v in parameters]), proc).results


def test_a_preset_wins_over_the_values_given_with_it_at_start_up_and_at_run_time(tmp_path, rclpy_context):
    """A `ros2 param dump` edited to another preset (its old cushion values left in) gets that preset, from a
    --params-file at start-up and from `ros2 param load` at run time, and both say that the preset won. A
    cushion library loaded while the node runs makes its cushions presets; one that drops the cushion in use is
    refused with the reason."""
    roho, foam = cushions.get("roho_high_profile"), cushions.get("comfort_mate_foam")
    D, S = ParameterType.PARAMETER_DOUBLE, ParameterType.PARAMETER_STRING

    def dump(preset: str, values: cushions.Cushion) -> list[tuple[str, int, object]]:  # a dump's order
        return [("cushion.damping", D, values.damping), ("cushion.mass", D, values.mass),
                ("cushion.preset", S, preset), ("cushion.stiffness", D, values.stiffness)]

    params_file = tmp_path / "edited_dump.yaml"
    params_file.write_text("/wc_vibration:\n  ros__parameters:\n    cushion:\n" + "".join(
        f"      {name.split('.')[1]}: {value!r}\n" for name, _, value in dump("comfort_mate_foam", roho)))
    library = tmp_path / "calibrated.yaml"
    pad = cushions.Cushion("calibrated_pad", "fitted a minute ago", 1300.0, 70000.0, 1.2)
    cushions.save_to_library(library, pad)
    names = ["cushion.preset", "cushion.damping", "cushion.stiffness", "cushion.mass"]
    with node_process("-p", "input.type:=accel", "--params-file", str(params_file)) as proc:
        node, set_one, values = _probe("probe_param_files", proc, names)
        try:
            assert values() == ["comfort_mate_foam", foam.damping, foam.stiffness, foam.mass]
            assert "'comfort_mate_foam' wins: its cushion values replace cushion.damping 834.0, " \
                   "cushion.stiffness 94220.0 given with it" in output(proc)
            # the same edit at run time, the other way round: a dump of the foam edited to roho_high_profile
            results = _set_request(node, set_one, proc, dump("roho_high_profile", foam))
            assert all(r.successful for r in results), results
            assert "'roho_high_profile' wins" in results[0].reason and results[2].reason == ""
            assert values() == ["roho_high_profile", roho.damping, roho.stiffness, roho.mass]
            assert output(proc).count("model switched") == 1
            # a library while the node runs: its cushion becomes a preset, and the model switches to it
            results = _set_request(node, set_one, proc, [("cushion.library", S, str(library)),
                                                         ("cushion.preset", S, "calibrated_pad")])
            assert all(r.successful for r in results), results
            assert values() == ["calibrated_pad", 1300.0, 70000.0, 1.2]
            (result,) = _set_request(node, set_one, proc, [("cushion.library", S, "")])
            assert not result.successful and "the cushion in use, 'calibrated_pad', is not a preset" in result.reason
            assert values()[0] == "calibrated_pad" and proc.poll() is None
        finally:
            node.destroy_node()


def test_the_cushion_set_chooses_the_presets_values_at_start_up_and_at_run_time(rclpy_context):
    """cushion.set measured gives the preset in use the values that reproduce Table 4's measured peaks; set back to
    simulation while the node runs, the same preset has Table 2's again (one model switch each); an unknown set is
    refused with the sets listed, and the model kept."""
    measured = cushions.presets("measured")["roho_high_profile"]
    roho = cushions.get("roho_high_profile")
    S = ParameterType.PARAMETER_STRING
    names = ["cushion.set", "cushion.preset", "cushion.damping", "cushion.stiffness"]
    with node_process("-p", "input.type:=accel", "-p", "cushion.set:=measured") as proc:
        node, set_one, values = _probe("probe_cushion_set", proc, names)
        try:
            assert values() == ["measured", "roho_high_profile", measured.damping, measured.stiffness]
            (result,) = _set_request(node, set_one, proc, [("cushion.set", S, "simulation")])
            assert result.successful, result.reason
            assert values() == ["simulation", "roho_high_profile", roho.damping, roho.stiffness]
            assert output(proc).count("model switched") == 1
            (result,) = _set_request(node, set_one, proc, [("cushion.set", S, "table9")])
            assert not result.successful and "unknown cushion set 'table9'; valid: simulation, measured" in result.reason
            assert values() == ["simulation", "roho_high_profile", roho.damping, roho.stiffness]
            assert proc.poll() is None
        finally:
            node.destroy_node()
