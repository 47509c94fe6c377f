"""vibration_node as a robot integrator meets it, over DDS with the node in its own process: stamps that glitch,
clocks that jump or interleave, two sensors on one topic, an IMU publisher the node cannot match, outputs in the
input's frame and a late subscriber that must learn the cushion and the last record."""

from __future__ import annotations

import math

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import AccelStamped
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu

from harness import (analyzer_paths, answer, first_where, node_process, output, spin_until, wait_for_publisher,
                     wait_for_subscriber)
from harness import stamp
from wc_vibration.core import cushions

FS = 200.0
DT_NS = 5_000_000
G = 9.80665
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
ARGS = ("-p", "input.type:=imu", "-p", "input.qos_reliability:=reliable", "-p", "input.qos_depth:=1000",
        "-p", "output.qos_depth:=1000", "-p", "diagnostics.window_s:=2.0")


def imu(t_ns: int, z: float, frame: str = "imu_link") -> Imu:
    msg = Imu()
    msg.header.stamp = stamp(t_ns)
    msg.header.frame_id = frame
    msg.linear_acceleration.z = z + G
    return msg


def values(status: DiagnosticStatus) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


class Robot:
    """The test's side: one or two IMU publishers; the seat output, the seat exposure and the model status."""

    def __init__(self, name: str) -> None:
        self.node = rclpy.create_node(name)
        self.pub = self.node.create_publisher(Imu, "excitation", RELIABLE)
        self.seat: list[AccelStamped] = []
        self.exposure: list[dict] = []
        self.model: list[tuple[int, str, dict]] = []
        self.subs = [
            self.node.create_subscription(AccelStamped, "wc_vibration/accel/seat", self.seat.append, RELIABLE),
            self.node.create_subscription(DiagnosticArray, "wc_vibration/exposure/seat",
                                          lambda a: self.exposure.append(values(a.status[0])), 10),
            self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 10)]

    def _on_diagnostics(self, array: DiagnosticArray) -> None:
        for status in array.status:
            assert status.name == "wc_vibration: model", status.name  # the node's health alone
            self.model.append((status.level, status.message, values(status)))

    def connect(self, proc) -> None:
        wait_for_subscriber(self.node, self.pub, proc)
        for sub in self.subs:
            wait_for_publisher(self.node, sub, proc)

    def send(self, proc, stamps_ns, expect: int, pub=None, frame: str = "imu_link") -> None:
        """A 4 Hz sine of 1 m/s^2 at the given stamps, paced; then until ``expect`` more seat outputs came."""
        base = len(self.seat)
        for k, t_ns in enumerate(stamps_ns):
            (pub or self.pub).publish(imu(int(t_ns), math.sin(2 * math.pi * 4.0 * t_ns * 1e-9), frame))
            if k % 50 == 49:
                spin_until(self.node, lambda: len(self.seat) - base >= min(k - 150, expect), 30, proc)
        assert spin_until(self.node, lambda: len(self.seat) - base >= expect, 30, proc), (len(self.seat) - base, expect)

    def status_where(self, proc, condition, timeout: float = 15.0, since: int | None = None) -> tuple[int, str, dict]:
        """The first model status from ``since`` (default: those to come) that meets ``condition``."""
        return first_where(self.node, proc, self.model, condition, timeout, since)

    def exposure_where(self, proc, condition, timeout: float = 15.0) -> dict:
        """The first exposure status of those to come that meets ``condition``."""
        start = len(self.exposure)
        assert spin_until(self.node, lambda: any(condition(v) for v in self.exposure[start:]), timeout, proc), \
            self.exposure[-1:]
        return next(v for v in self.exposure[start:] if condition(v))


def late_latched(topic: str, proc, timeout: float = 10.0) -> DiagnosticArray:
    """What a subscriber that joins now receives on a latched topic."""
    node = rclpy.create_node("probe_late")
    got: list[DiagnosticArray] = []
    node.create_subscription(DiagnosticArray, topic, got.append, LATCHED)
    try:
        assert spin_until(node, lambda: got, timeout, proc), f"nothing latched on {topic}"
        return got[-1]
    finally:
        node.destroy_node()


def test_glitches_jumps_interleaved_clocks_and_what_a_late_subscriber_learns(rclpy_context):
    """One node process for the stamp rules of docs/node.md, in order: outputs in the input's frame with the
    axes the model does not compute 0.0 (no NaN for tf2); a lone stamp 1 s back refused and counted with the record continuous;
    a real jump back (the stream goes on from it) ending the record, whose final figures a subscriber that
    joins afterwards receives on ~/exposure/previous/seat; a second clock interleaved on the topic (sensor time
    from 0 beside ROS time) refused sample by sample with one warning line, not hundreds, the record's length
    its own; two frame_ids on one topic a WARN naming both; the cushion in use latched on ~/cushion."""
    with node_process(*ARGS, "-p", "input.jump_confirm_samples:=10") as proc:
        robot = Robot("probe_graph")
        try:
            robot.connect(proc)
            t0 = 1_000_000_000_000
            first = t0 + DT_NS * np.arange(1003)  # 5 s, three samples of which are lost on the way
            first = np.delete(first, [300, 301, 302])
            robot.send(proc, first[:500], 500)
            out = robot.seat[-1]
            assert out.header.frame_id == "imu_link"  # the input's frame, the segment is in the topic's name
            # no NaN anywhere: the components the model does not compute are 0.0, so tf2 keeps z finite
            assert all(getattr(getattr(m.accel, part), axis) == 0.0 for m in robot.seat
                       for part, axis in (("linear", "x"), ("linear", "y"), ("angular", "x"), ("angular", "y"),
                                          ("angular", "z")))
            assert all(math.isfinite(m.accel.linear.z) for m in robot.seat)

            # a lone glitch 1 s back between two samples of the stream: refused, the record goes on
            robot.pub.publish(imu(int(first[499]) - 1_000_000_000, 0.0))
            robot.send(proc, first[500:], 500)
            stamps = [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in robot.seat]
            assert stamps == first.tolist()  # every sample once, in order, the glitch not among them
            level, message, v = robot.status_where(proc, lambda lv, m, v: v["samples_rejected"] == "1")
            assert v["rejected_stamp_out_of_line"] == "1" and v["time_jumps"] == "0" and v["gap_restarts"] == "0"
            assert v["samples_missed"] == "3" and v["intervals_with_missed_samples"] == "1"
            seat = robot.exposure_where(proc, lambda v: v.get("samples") == "1000", 15)  # after 2 s idle: all
            assert float(seat["duration_s"]) == pytest.approx(5.0, abs=0.03) and seat["rate_changes"] == "0"
            a_w_before = float(seat["a_w [m*s^-2]"])

            # a real jump back: the stream goes on from 10 s; the first record's figures go to the latched topic
            second = 10_000_000_000 + DT_NS * np.arange(400)  # 2 s
            robot.send(proc, second, 400)
            assert [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in robot.seat[1000:]] \
                == second.tolist()  # the samples that confirmed the jump were integrated, none lost
            robot.status_where(proc, lambda lv, m, v: v["time_jumps"] == "1" and "(-995.010 s)" in v["last_time_jump"])
            previous = late_latched("/wc_vibration/exposure/previous/seat", proc)
            pv = values(previous.status[0])
            assert pv["samples"] == "1000" and float(pv["a_w [m*s^-2]"]) == pytest.approx(a_w_before, rel=1e-6)
            assert pv["record_ended"].startswith("time jumped back") and previous.header.stamp.sec == 1005
            assert previous.header.frame_id == "imu_link"
            seat = robot.exposure_where(proc, lambda v: v.get("samples") == "400", 15)
            assert float(seat["duration_s"]) == pytest.approx(2.0, abs=0.01)

            # a second publisher on another clock interleaved with the stream: its samples refused, one by one
            sensor = robot.node.create_publisher(Imu, "excitation", RELIABLE)
            wait_for_subscriber(robot.node, sensor, proc)
            third = int(second[-1]) + DT_NS * np.arange(1, 601)  # 3 s more of the stream
            base = len(robot.seat)
            mark = len(robot.model)  # the statuses from here on may show the second sensor
            for k, t_ns in enumerate(third):
                robot.pub.publish(imu(int(t_ns), 0.1))
                sensor.publish(imu(k * DT_NS + 1, 0.1, frame="imu_1"))  # a sensor clock from 0
                if k % 50 == 49:
                    spin_until(robot.node, lambda: len(robot.seat) - base >= k - 150, 30, proc)
            assert spin_until(robot.node, lambda: len(robot.seat) - base >= 600, 30, proc)
            level, message, v = robot.status_where(
                proc, lambda lv, m, v: "imu_1" in v["input_frame_ids_recent"] and "2 publishers" in m, since=mark)
            assert level == DiagnosticStatus.WARN and "imu_link" in message and "imu_1" in message
            assert "two sensors on one topic" in message
            robot.status_where(proc, lambda lv, m, v: int(v["rejected_stamp_out_of_line"]) >= 590)
            seat = robot.exposure_where(proc, lambda v: v.get("samples") == "1000", 15)
            assert float(seat["duration_s"]) == pytest.approx(5.0, abs=0.01)  # 2 s + 3 s: its own span
            assert v["time_jumps"] == "1"  # the other clock never made a timeline
            log = output(proc)
            assert log.count("time jumped back") == 1 and log.count("sample rejected (stamp_out_of_line)") <= 3

            # the cushion in use, for a subscriber that joins at any time
            cushion = values(late_latched("/wc_vibration/cushion", proc).status[0])
            default = cushions.default_preset()
            assert cushion["cushion"] == default and float(cushion["c4 [N*s*m^-1]"]) == cushions.get(default).damping
            assert 3.0 < float(cushion["model_f_res_hz"]) < 6.0 and float(cushion["model_t_peak"]) > 1.0
            client = AsyncParameterClient(robot.node, "wc_vibration")
            assert client.wait_for_services(timeout_sec=10)
            assert answer(robot.node, lambda: client.set_parameters([Parameter("cushion.preset",
                                                                            value="jay_j2_deep_contour")]),
                          proc).results[0].successful
            cushion = values(late_latched("/wc_vibration/cushion", proc).status[0])
            assert cushion["cushion"] == "jay_j2_deep_contour"
            switched = [line for line in output(proc).splitlines() if "model switched" in line]
            assert switched and f"f_res {float(cushion['model_f_res_hz']):.2f} Hz" in switched[-1]
        finally:
            robot.node.destroy_node()


def test_no_input_and_an_incompatible_publisher_turn_the_status_error(rclpy_context):
    """Before any input the status is OK ('waiting for input') for diagnostics.no_input_after_s, then ERROR (nothing
    can arrive, as diagnostic_updater's FrequencyStatus says for no events) naming the publishers seen and the
    incompatible-QoS events (a best-effort IMU driver against a reliable subscription); the exposure verdict is
    never on /diagnostics. The status's name is diagnostic_updater's default form, which the shipped aggregator
    file's analyzer matches."""
    with node_process(*ARGS, "-p", "diagnostics.no_input_after_s:=3.0") as proc:
        node = rclpy.create_node("imu_driver")
        models: list[tuple[int, str]] = []
        names: set[str] = set()
        node.create_subscription(DiagnosticArray, "/diagnostics",
                                 lambda a: (models.extend((s.level, s.message) for s in a.status),
                                            names.update(s.name for s in a.status)), 10)
        best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
        node.create_publisher(Imu, "excitation", best_effort)  # the driver: it never publishes
        try:
            assert spin_until(node, lambda: models and models[-1][0] == DiagnosticStatus.ERROR, 30, proc), models[-1:]
            assert spin_until(node, lambda: "incompatible QoS" in models[-1][1], 10, proc), models[-1]
            # OK and waiting until the grace period is over (discovery may hide the first statuses), then ERROR
            for level, message in models:
                if "no input" in message:
                    waited = int(message.split("no input on '/excitation' for ")[1].split(" s")[0])
                    assert level == DiagnosticStatus.ERROR and waited >= 3, message
                elif "incompatible QoS" in message:  # the publisher's QoS is known as soon as it is discovered
                    assert level == DiagnosticStatus.ERROR and "nothing can arrive" in message, message
                else:
                    assert level == DiagnosticStatus.OK and "waiting for input" in message, message
            assert spin_until(node, lambda: "no input" in models[-1][1], 10, proc), models[-1]
            message = models[-1][1]
            assert "1 publisher(s) (/imu_driver)" in message and "(reliability" in message
            assert "can never arrive" in message
            assert "incompatible QoS (reliability)" in output(proc)  # said once in the log too
        finally:
            node.destroy_node()
    assert names == {"wc_vibration: model"}
    assert {name: analyzer_paths(name) for name in names} == {"wc_vibration: model": ["Vibration model"]}
