"""vibration_node with a measured seat: live measured T_seat, ~/calibrate over DDS, and a library cushion."""

from __future__ import annotations

import numpy as np
import pytest
import rclpy
import scipy.signal
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import AccelStamped
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from harness import answer, node_process, spin_until, wait_for_publisher, wait_for_subscriber
from wc_vibration.core import cushions
from wc_vibration.core.frequency import seat_transmissibility
from wc_vibration.core.statespace import model_statespace
from wc_vibration.core.stepper import StreamingIntegrator

FS = 400.0
DT_NS = int(1e9 / FS)
RELIABLE = QoSProfile(depth=4000, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
TRUTH = {"c4": 1300.0, "k4": 70000.0}
START = "roho_high_profile"
NODE_ARGS = ("-p", "input.type:=accel", "-p", "input.point:=frame", "-p", "measurement.type:=accel",
             "-p", "input.qos_reliability:=reliable", "-p", "input.qos_depth:=4000", "-p", "output.qos_depth:=4000",
             "-p", "calibration.window_s:=40.0", "-p", f"cushion.preset:={START}")


def measured_pair(seconds: float):
    """A frame (seat-base) record and the seat-pad record of the truth cushion, each with sensor noise."""
    rng = np.random.default_rng(11)
    n = int(seconds * FS)
    frame = scipy.signal.lfilter(*scipy.signal.butter(4, 30.0, fs=FS), rng.standard_normal(n))
    truth = cushions.get(START).parameters(TRUTH)
    ss = model_statespace(truth, "frame", "acceleration")
    seat = StreamingIntegrator(ss, max_gap_s=1.0).step_block(0, DT_NS, frame)[:, ss.output_index("acceleration", "seat")]
    return frame + 0.01 * rng.standard_normal(n), seat + 0.01 * rng.standard_normal(n)


def accel(t_ns: int, value: float) -> AccelStamped:
    msg = AccelStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(t_ns), 1_000_000_000)
    msg.accel.linear.z = float(value)
    return msg


def test_calibrate_service_fits_the_measured_cushion_without_dropping_samples(rclpy_context):
    """~/calibrate on a measured frame/seat pair fits c4 and k4 within 3 %, applies them as a custom cushion and
    publishes the result and curves, while every excitation sample still gets its output."""
    frame, seat = measured_pair(45.0)
    with node_process(*NODE_ARGS, "-p", "calibration.apply:=true") as proc:
        node = rclpy.create_node("probe_live_calibration")
        excitation = node.create_publisher(AccelStamped, "excitation", RELIABLE)
        measured_seat = node.create_publisher(AccelStamped, "measured_seat", RELIABLE)
        outputs, curves, statuses, models = [], [], [], []
        out_sub = node.create_subscription(AccelStamped, "wc_vibration/accel/seat", outputs.append, RELIABLE)
        node.create_subscription(Float64MultiArray, "wc_vibration/transmissibility/measured", curves.append, 10)
        node.create_subscription(DiagnosticStatus, "wc_vibration/calibration", statuses.append, LATCHED)
        node.create_subscription(Float64MultiArray, "wc_vibration/transmissibility/model", models.append, LATCHED)
        calibrate = node.create_client(Trigger, "/wc_vibration/calibrate")
        params = AsyncParameterClient(node, "wc_vibration")
        try:
            assert calibrate.wait_for_service(timeout_sec=20.0) and params.wait_for_services(timeout_sec=20.0)
            wait_for_subscriber(node, excitation, proc)
            wait_for_subscriber(node, measured_seat, proc)
            wait_for_publisher(node, out_sub, proc)
            future = None
            t0 = 1_000_000_000
            for k in range(frame.size):
                t = t0 + k * DT_NS
                measured_seat.publish(accel(t, seat[k]))
                excitation.publish(accel(t, frame[k]))
                if k % 100 == 99:
                    assert spin_until(node, lambda: len(outputs) >= k - 300, 30, proc)
                if k == int(41 * FS):  # the fit runs while the last 4 s keep streaming
                    future = calibrate.call_async(Trigger.Request())
            assert spin_until(node, lambda: len(outputs) == frame.size, 30, proc), (len(outputs), frame.size)
            response = answer(node, lambda: calibrate.call_async(Trigger.Request()), proc, sent=future)
            assert response.success, response.message
            assert "fitted damping" in response.message and "applied" in response.message
            preset, damping, stiffness = answer(node, lambda: params.get_parameters(
                ["cushion.preset", "cushion.damping", "cushion.stiffness"]), proc).values
            assert preset.string_value == "custom"
            assert damping.double_value == pytest.approx(TRUTH["c4"], rel=0.03)
            assert stiffness.double_value == pytest.approx(TRUTH["k4"], rel=0.03)
            assert spin_until(node, lambda: bool(statuses), 10, proc)
            status = {kv.key: kv.value for kv in statuses[-1].values}
            assert float(status["damping [N*s/m]"]) == damping.double_value
            assert float(status["damping_ci95_low [N*s/m]"]) <= float(status["damping [N*s/m]"])
            assert status["damping_identifiable"] == "true"
            # the fitted model is republished and the measured curve agrees with it
            assert spin_until(node, lambda: len(models) >= 2, 10, proc)
            # A measured curve comes every transmissibility.period_s, one at a time, from the worker the fit ran in,
            # measured over the samples in at its start: one started before the stream ended may hold a part of the
            # window (on a machine where the worker came up late). The second after the fitted model began later.
            heard = len(curves)
            assert spin_until(node, lambda: len(curves) >= heard + 2, 30, proc), "no ~/transmissibility/measured"
            n_f = curves[-1].layout.dim[1].size
            f, magnitude, coherence = np.asarray(curves[-1].data).reshape(3, n_f)
            fitted = cushions.get(START).parameters({"c4": damping.double_value, "k4": stiffness.double_value})
            good = coherence > 0.9
            assert good.sum() > 40
            np.testing.assert_allclose(magnitude[good], seat_transmissibility(fitted, f[good]), rtol=0.05)
        finally:
            node.destroy_node()


def test_measurement_needs_frame_input_and_a_library_cushion_is_a_preset(tmp_path, rclpy_context):
    """A measured seat with ground input, or a cushion library with a bad entry, is a one-line start-up error (exit
    2); a library cushion runs as a preset with its own model curve."""
    import subprocess

    from harness import VENV_BIN

    refused = subprocess.run([str(VENV_BIN / "vibration_node"), "--ros-args", "-p", "measurement.type:=imu",
                              "-p", "input.point:=ground"], capture_output=True, text=True, timeout=60)
    assert refused.returncode == 2
    assert "measurement.type imu needs input.point frame" in refused.stderr
    # a cushion saved by `calibrate --save` (from the peak of the truth cushion)
    import yaml

    from wc_vibration.core.frequency import find_peak

    library = tmp_path / "lib.yaml"
    peak = find_peak(cushions.get(START).parameters(TRUTH))
    saved = subprocess.run([str(VENV_BIN / "wc-vibration"), "calibrate", "--f-res", repr(peak.f_res_hz), "--t-peak",
                            repr(peak.t_peak), "--start-cushion", START, "--save", "clinic_gel", "--cushion-library",
                            str(library)], capture_output=True, text=True, timeout=120)
    assert saved.returncode == 0, saved.stderr
    entry = yaml.safe_load(library.read_text())["presets"]["clinic_gel"]
    bad = tmp_path / "bad.yaml"
    bad.write_text("presets:\n  gel: {damping: -1, stiffness: 1, mass: 1}\n")
    refused = subprocess.run([str(VENV_BIN / "vibration_node"), "--ros-args", "-p", f"cushion.library:={bad}"],
                             capture_output=True, text=True, timeout=60)
    assert refused.returncode == 2 and "cushion library" not in refused.stdout
    assert f"{bad}: cushion 'gel'" in refused.stderr.strip().splitlines()[-1]
    with node_process("-p", "input.type:=accel", "-p", f"cushion.library:={library}",
                      "-p", "cushion.preset:=clinic_gel") as proc:
        node = rclpy.create_node("probe_library")
        models = []
        node.create_subscription(Float64MultiArray, "wc_vibration/transmissibility/model", models.append, LATCHED)
        try:
            assert spin_until(node, lambda: bool(models), 20, proc)
        finally:
            node.destroy_node()
    n_f = models[-1].layout.dim[1].size
    f, magnitude = np.asarray(models[-1].data[:n_f]), np.asarray(models[-1].data[n_f:])
    expected = cushions.get(START).parameters({"c4": entry["damping"], "k4": entry["stiffness"], "m4": entry["mass"]})
    np.testing.assert_allclose(magnitude, seat_transmissibility(expected, f), rtol=1e-12)
    assert entry["damping"] == pytest.approx(TRUTH["c4"], rel=1e-3)


def test_automatic_refits_report_the_drift_against_the_first_fit(rclpy_context):
    """calibration.auto_period_s refits over the stream and reports the drift against the first fit: none for one
    cushion throughout, k4 within 5 % of the truth, not applied by default."""
    frame, seat = measured_pair(20.0)
    with node_process(*NODE_ARGS[:-4], "-p", "calibration.window_s:=8.0", "-p", "calibration.auto_period_s:=4.0",
                      "-p", f"cushion.preset:={START}") as proc:
        node = rclpy.create_node("probe_auto_calibration")
        excitation = node.create_publisher(AccelStamped, "excitation", RELIABLE)
        measured_seat = node.create_publisher(AccelStamped, "measured_seat", RELIABLE)
        statuses, outputs = [], []
        node.create_subscription(DiagnosticStatus, "wc_vibration/calibration", statuses.append, LATCHED)
        out_sub = node.create_subscription(AccelStamped, "wc_vibration/accel/seat", outputs.append, RELIABLE)
        try:
            wait_for_subscriber(node, excitation, proc)
            wait_for_subscriber(node, measured_seat, proc)
            wait_for_publisher(node, out_sub, proc)
            for k in range(frame.size):
                t = 1_000_000_000 + k * DT_NS
                measured_seat.publish(accel(t, seat[k]))
                excitation.publish(accel(t, frame[k]))
                if k % 100 == 99:
                    assert spin_until(node, lambda: len(outputs) >= k - 300, 30, proc)
            assert spin_until(node, lambda: len(statuses) >= 2, 20, proc), len(statuses)
        finally:
            node.destroy_node()
    first = {kv.key: kv.value for kv in statuses[0].values}
    later = {kv.key: kv.value for kv in statuses[-1].values}
    assert "damping_drift_percent" not in first or float(first["damping_drift_percent"]) == 0.0
    assert abs(float(later["stiffness_drift_percent"])) < 5.0  # the same cushion throughout: no drift
    assert float(later["stiffness [N/m]"]) == pytest.approx(TRUTH["k4"], rel=0.05)
    assert later["applied"].startswith("not applied")  # calibration.apply is false by default
