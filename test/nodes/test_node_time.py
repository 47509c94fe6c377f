"""vibration_node on a robot's graph: sim time that ends, a clock that jumps back, stale input, recent rejections,
``~/reset`` and the standard QoS overrides, all across DDS with the node in its own process."""

from __future__ import annotations

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import AccelStamped
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from harness import call, first_where, node_process, output, spin_until, wait_for_publisher, wait_for_subscriber
from harness import make_msg, stamp

FS = 200.0  # Hz: below 999 Hz the node weights exactly, and its figures lag the input by 2 s
DT_NS = int(1e9 / FS)
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


class Graph:
    """The test's side: /clock and excitation out; the node's seat output, exposure and model status in."""

    def __init__(self) -> None:
        self.node = rclpy.create_node("probe_time")
        self.clock = self.node.create_publisher(Clock, "/clock", 10)
        self.pub = self.node.create_publisher(AccelStamped, "excitation", RELIABLE)
        self.seat: list[int] = []
        self.exposure: list[dict] = []
        self.model: list[tuple[int, str, dict]] = []
        self.subs = [
            self.node.create_subscription(AccelStamped, "wc_vibration/accel/seat", lambda m: self.seat.append(
                m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec), RELIABLE),
            self.node.create_subscription(DiagnosticArray, "wc_vibration/exposure/seat", lambda m: self.exposure.append(
                {kv.key: kv.value for kv in m.status[0].values}), 10),
            self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 10)]

    def _on_diagnostics(self, array: DiagnosticArray) -> None:
        for status in array.status:
            if status.name == "wc_vibration: model":
                self.model.append((status.level, status.message, {kv.key: kv.value for kv in status.values}))

    def record(self, proc, t0_s: float, seconds: float) -> None:
        """A 4 Hz, 1 m/s^2 sine from ``t0_s`` (sim time) at FS, each sample after the /clock tick of its stamp."""
        t0_ns = int(t0_s * 1e9)
        n = int(seconds * FS) + 1
        base = len(self.seat)
        for k in range(n):
            t_ns = t0_ns + k * DT_NS
            self.clock.publish(Clock(clock=stamp(t_ns)))
            self.pub.publish(make_msg("accel", t_ns, float(np.sin(2 * np.pi * 4.0 * k / FS))))
            if k % 50 == 49:  # paced: the node never more than a few hundred samples behind
                assert spin_until(self.node, lambda: len(self.seat) - base >= k - 100, 30, proc)
        assert spin_until(self.node, lambda: len(self.seat) - base == n, 30, proc), (len(self.seat) - base, n)

    def status_where(self, proc, condition, timeout: float = 15.0, since: int | None = None) -> tuple[int, str, dict]:
        """The first model status from ``since`` (default: those to come) that meets ``condition``."""
        return first_where(self.node, proc, self.model, condition, timeout, since)


def test_sim_time_that_ends_and_a_clock_that_jumps_back(rclpy_context):
    """With sim time over DDS: the QoS override is what the graph sees, a record's final figures come out after
    /clock stops, the input reads stale, a lone zero stamp is a recent rejection only, a /clock restart is one
    new record whose first sample is integrated, and a stamp 50 ms back is refused until ~/reset."""
    with node_process("-p", "input.type:=accel", "-p", "use_sim_time:=true", "-p", "diagnostics.window_s:=2.0",
                      "-p", "qos_overrides./excitation.subscription.reliability:=reliable",
                      "-p", "qos_overrides./excitation.subscription.depth:=1000",
                      "-p", "qos_overrides./wc_vibration/accel/seat.publisher.depth:=1000") as proc:
        graph = Graph()
        try:
            wait_for_subscriber(graph.node, graph.pub, proc)
            for sub in graph.subs:
                wait_for_publisher(graph.node, sub, proc)
            # The standard QoS override is what the graph sees (the node's own default is best effort; the depth
            # overrides, 1000 on both sides, keep every sample here; DDS does not tell it to the graph).
            def info():
                return [i for i in graph.node.get_subscriptions_info_by_topic("/excitation")
                        if i.node_name == "wc_vibration"]
            assert spin_until(graph.node, info, 10, proc)  # node names come with discovery, a little later
            assert [i.qos_profile.reliability for i in info()] == [ReliabilityPolicy.RELIABLE]

            # 4 s of sim time, then /clock stops: the record's last figures still come out (2 s after its end).
            graph.record(proc, 1000.0, 4.0)
            assert spin_until(graph.node, lambda: graph.exposure and float(graph.exposure[-1].get("duration_s", 0)) >= 4.0,
                              15, proc), graph.exposure[-1:]
            assert graph.exposure[-1]["samples"] == "801"  # every sample weighted, the 2 s tail too
            level, message, _ = graph.status_where(proc, lambda level, message, v: "input stale" in message)
            assert level == DiagnosticStatus.WARN and "expected every 5 ms" in message

            # One unstamped sample: reported as a recent rejection, not for the rest of the run.
            graph.pub.publish(make_msg("accel", 0, 0.0))
            _, _, values = graph.status_where(proc, lambda level, m, v: "1 rejected in the last 2 s (stamp_zero 1)" in m)
            assert values["rejected_per_s_recent"] == "0.5" and values["hint"].startswith("header.stamp is 0")
            _, message, values = graph.status_where(proc, lambda level, m, v: v["samples_rejected_recent"] == "0")
            assert values["samples_rejected"] == "1" and "rejected" not in message

            # /clock restarts at 10 s: a new record; the model runs again and the exposure is that record's alone.
            first_jump = len(graph.seat)
            graph.record(proc, 10.0, 2.0)
            assert graph.seat[first_jump] == 10_000_000_000  # the first sample after the jump is integrated
            level, message, values = graph.status_where(proc, lambda level, m, v: v["time_jumps"] == "1")
            assert "(-994.000 s)" in values["last_time_jump"]
            assert spin_until(graph.node, lambda: graph.exposure and graph.exposure[-1].get("samples") == "401", 15, proc)
            assert float(graph.exposure[-1]["duration_s"]) == pytest.approx(401 / 200.0)  # 401 samples at 200 Hz
            assert output(proc).count("time jumped back") == 1

            # A stamp 50 ms back (within input.max_gap_s) is refused until ~/reset, then integrated.
            graph.pub.publish(make_msg("accel", 11_950_000_000, 0.0))
            graph.status_where(proc, lambda level, m, v: v["samples_rejected"] == "2")
            reset = graph.node.create_client(Trigger, "/wc_vibration/reset")
            assert reset.wait_for_service(timeout_sec=10)
            assert call(graph.node, reset, Trigger.Request(), proc).success
            graph.pub.publish(make_msg("accel", 11_950_000_000, 0.0))
            assert spin_until(graph.node, lambda: graph.seat[-1] == 11_950_000_000, 10, proc)
            assert proc.poll() is None
        finally:
            graph.node.destroy_node()
