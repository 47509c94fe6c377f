"""vibration_node on a real driver's clock, over DDS: a 200 Hz IMU stamped on receipt, in USB bursts, with jitter,
and on a loaded machine; the sample clock recovered (core/clock.py) against an independent integration on the
sensor's uniform grid.

The driver stand-in publishes in real time from this process: sample k is made at k / 200 s on the sensor's
clock and handed over when a USB adapter or a polling driver would hand it over (test/harness/instruments.py), stamped
with this host's clock as it is published, as receipt-stamping drivers do. The node's seat output is compared,
sample for sample, with scipy.signal.lsim of the same state space on the uniform grid.
"""

from __future__ import annotations

import os
import signal
import threading
import time

import numpy as np
import pytest
import rclpy
import scipy.signal
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import AccelStamped
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu
from std_msgs.msg import Float64, Float64MultiArray
from std_srvs.srv import Trigger

from harness.instruments import motion, receipt_jitter, usb_bursts
from harness import call, node_process, output, spin_until, wait_for_publisher, wait_for_subscriber
from wc_vibration.core import cushions
from wc_vibration.core.statespace import model_statespace
from wc_vibration.nodes.vibration.statuses import FIGURE_UNITS, figure_key

G = 9.80665
from harness import REPO
FS = 200.0
T_NS = 5_000_000
DURATION_S = 6.0  # 1 s to settle the clock, 5 s on it; the 0.1 % checks hold from 6 s on
RELIABLE = QoSProfile(depth=3000, reliability=ReliabilityPolicy.RELIABLE)
NODE_ARGS = ("-p", "input.type:=imu", "-p", "input.qos_reliability:=reliable", "-p", "input.qos_depth:=3000",
             "-p", "output.qos_depth:=3000", "-p", "cushion.preset:=roho_high_profile")


def excitation(n: int) -> np.ndarray:
    """A wheelchair frame's vertical acceleration [m/s^2] at 200 Hz (0.5-25 Hz, 0.6 m/s^2 r.m.s.)."""
    m = motion(duration_s=n / FS + 1.0, seed=21)
    return m.at(np.arange(n) / FS)[:, 2]


def uniform_seat(u: np.ndarray) -> np.ndarray:
    """The seat acceleration for ``u`` at the frame on the sensor's uniform 200 Hz grid, from rest: scipy's
    lsim (first-order hold), independent of the node's integrator."""
    ss = model_statespace(cushions.get("roho_high_profile").parameters(), "frame", "acceleration")
    row = ss.output_index("acceleration", "seat")
    _, y, _ = scipy.signal.lsim((ss.A, ss.B[:, None], ss.C[row:row + 1], ss.D[row:row + 1, None]), u,
                                np.arange(u.size) / FS, X0=np.zeros(ss.n_states))
    return np.asarray(y).ravel()


class Driver:
    """This process as the IMU driver and the listener: publishes, collects the seat output and the statuses."""

    def __init__(self) -> None:
        self.node = rclpy.create_node(f"imu_driver_{time.monotonic_ns()}")
        self.pub = self.node.create_publisher(Imu, "excitation", RELIABLE)
        self.seat: list[tuple[int, float]] = []
        self.sub = self.node.create_subscription(
            AccelStamped, "wc_vibration/accel/seat",
            lambda m: self.seat.append((m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, m.accel.linear.z)),
            RELIABLE)
        self.exposure: dict = {}
        self.health: dict = {}
        self.levels: list[tuple[bytes, str]] = []  # (level, message) of every model status received
        self.node.create_subscription(DiagnosticArray, "wc_vibration/exposure/seat", self._on_exposure, 10)
        self.figures: dict[str, float] = {}  # ~/exposure/seat/<figure>, std_msgs/Float64
        for name in FIGURE_UNITS:
            self.node.create_subscription(Float64, f"wc_vibration/exposure/seat/{name}",
                                          lambda m, n=name: self.figures.__setitem__(n, m.data), 10)
        self.curves: dict[str, list[float]] = {}
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        for name in ("frequency_hz", "magnitude"):
            self.node.create_subscription(Float64MultiArray, f"wc_vibration/transmissibility/model/{name}",
                                          lambda m, n=name: self.curves.__setitem__(n, list(m.data)), latched)
        self.node.create_subscription(Float64MultiArray, "wc_vibration/transmissibility/model",
                                      lambda m: self.curves.__setitem__("flat", list(m.data)), latched)
        self.statuses: list[DiagnosticStatus] = []
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_health, 10)

    def _on_exposure(self, msg: DiagnosticArray) -> None:
        self.exposure = {kv.key: kv.value for kv in msg.status[0].values}
        self.statuses.extend(msg.status)

    def _on_health(self, msg: DiagnosticArray) -> None:
        self.statuses.extend(msg.status)
        for status in msg.status:
            if status.name.endswith(": model"):
                self.health = {kv.key: kv.value for kv in status.values}
                self.levels.append((status.level, status.message))

    def connect(self, proc) -> None:
        wait_for_subscriber(self.node, self.pub, proc)
        wait_for_publisher(self.node, self.sub, proc)

    def play(self, u: np.ndarray, arrivals_ns: np.ndarray, stamp_on_publish: bool = True,
             sensor_stamps: np.ndarray | None = None) -> None:
        """Publish sample k at ``arrivals_ns[k]`` (relative, on this host's steady clock), stamped with this
        host's clock when it goes out (``stamp_on_publish``) or left 0 for the node to stamp on receipt; or
        with ``sensor_stamps`` (relative [ns], on the sensor's own clock)."""
        start = time.monotonic_ns() + 200_000_000
        epoch = time.time_ns() + 200_000_000
        for k, value in enumerate(u):
            wait = (start + int(arrivals_ns[k]) - time.monotonic_ns()) / 1e9
            if wait > 0.002:
                rclpy.spin_once(self.node, timeout_sec=0.0)
                time.sleep(max((start + int(arrivals_ns[k]) - time.monotonic_ns()) / 1e9 - 0.0005, 0.0))
            while time.monotonic_ns() < start + int(arrivals_ns[k]):
                pass
            msg = Imu()
            msg.linear_acceleration.z = float(value) + G
            if sensor_stamps is not None:
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(epoch + int(sensor_stamps[k]), 10**9)
            elif stamp_on_publish:
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(time.time_ns(), 10**9)
            self.pub.publish(msg)

    def wait_for(self, n: int, proc) -> None:
        assert spin_until(self.node, lambda: len(self.seat) >= n, 60, proc), \
            (f"{len(self.seat)} of {n} outputs", self.health, output(proc)[-3000:])
        assert spin_until(self.node, lambda: self.exposure.get("samples") == str(n), 30, proc), self.exposure

    def call(self, name: str, proc) -> None:
        client = self.node.create_client(Trigger, f"wc_vibration/{name}")
        assert client.wait_for_service(timeout_sec=20.0)
        assert call(self.node, client, Trigger.Request(), proc).success
        self.node.destroy_client(client)


def check_stream(driver: Driver, u: np.ndarray, label: str) -> None:
    """The seat output within 1 % r.m.s. of the uniform-grid integration; the record spans the stream at 200 Hz
    within 0.1 %, with no change of rate and nothing missed."""
    seat = np.array([v for _, v in sorted(driver.seat)])
    stamps = np.array(sorted(t for t, _ in driver.seat))
    assert seat.size == u.size
    expected = uniform_seat(u)
    error = np.sqrt(np.mean((seat - expected) ** 2)) / np.sqrt(np.mean(expected ** 2))
    clock = {k: v for k, v in driver.health.items() if k.startswith(("clock", "samples", "gap", "time_jumps"))}
    assert error < 0.01, f"{label}: seat output {100 * error:.2f} % r.m.s. off the uniform grid; {clock}"
    assert np.diff(stamps).mean() == pytest.approx(T_NS, rel=1e-3)
    v, h = driver.exposure, driver.health
    assert float(v["duration_s"]) == pytest.approx(u.size / FS, rel=1e-3), (label, v)
    assert float(v["sample_rate_hz"]) == pytest.approx(FS, rel=1e-3), (label, v)
    assert v["rate_changes"] == "0" and v["samples_missed"] == "0", (label, v)
    assert h["samples_missed"] == "0" and float(h["clock_rate_hz"]) == pytest.approx(FS, rel=1e-3), (label, h)
    # the filter absorbs the stamps: the node's health stayed OK while the stream ran (stale after it stopped)
    running = [(level, message) for level, message in driver.levels if "input stale" not in message]
    assert running and all(level == DiagnosticStatus.OK for level, _ in running), (label, running)


def layout_fields() -> list[tuple[str, str]]:
    """(topic, field path) of every series in the shipped PlotJuggler and Foxglove layouts."""
    import json
    import xml.etree.ElementTree as ElementTree

    config = REPO / "config"
    plotjuggler = [c.get("name") for c in ElementTree.parse(config / "plotjuggler_live.xml").iter("curve")]
    foxglove = []
    for panel in json.loads((config / "foxglove_live.json").read_text())["configById"].values():
        foxglove += [p["value"] for p in panel["paths"]] + ([panel["xAxisPath"]["value"]] if "xAxisPath" in panel else [])
    fields = [(name, "") for name in plotjuggler]  # PlotJuggler: topic/field/field, split against the graph below
    fields += [(value.split(".", 1)[0], value.split(".", 1)[1].replace("[:]", "")) for value in foxglove]
    return fields


def check_layouts(driver: Driver) -> None:
    """Every series the shipped layouts plot is a topic the node publishes and a numeric field of its type."""
    import importlib

    topics = dict(driver.node.get_topic_names_and_types())
    for topic, field in layout_fields():
        if not field:  # a PlotJuggler name: the longest published topic it starts with, then the field
            name = topic
            topic = max((t for t in topics if name.startswith(t + "/")), key=len, default="")
            assert topic, f"{name}: no topic the node publishes (PlotJuggler layout)"
            path = name[len(topic) + 1:].split("/")
        else:
            assert topic in topics, f"{topic} is not published (Foxglove layout)"
            path = field.split(".")
        check_field(importlib, topics[topic][0], path)


def check_field(importlib, type_name: str, path: list[str]) -> None:
    package, _, name = type_name.split("/")
    value = getattr(importlib.import_module(f"{package}.msg"), name)()
    for part in path:
        value = getattr(value, part)
    assert isinstance(value, float) or (hasattr(value, "__len__") and all(isinstance(v, float) for v in value)), \
        (type_name, path)


def check_outputs_for_tools(driver: Driver, proc) -> None:
    """What plotting tools take: no '/' in any status key (PlotJuggler makes it a tree level); every exposure
    figure a number, also on its own std_msgs/Float64 topic; the times to the Directive's action and limit values
    at this level as computed here from a_w, VDV and the span; the model curve as two latched arrays."""
    v = driver.exposure
    for status in driver.statuses:
        assert all("/" not in kv.key for kv in status.values), [kv.key for kv in status.values if "/" in kv.key]
    numbers = {name: float(v[figure_key(name)]) for name in FIGURE_UNITS}  # every figure parses as a number

    def same() -> bool:  # each topic's last message, once the record's figures are steady (the input stopped)
        return all(name in driver.figures and (driver.figures[name] == pytest.approx(value, rel=1e-3, nan_ok=True))
                   for name, value in numbers.items())
    assert spin_until(driver.node, same, 10, proc), {n: (driver.figures.get(n), x) for n, x in numbers.items()}
    a_w, vdv, span_h = numbers["a_w"], numbers["vdv"], numbers["duration_s"] / 3600
    assert np.isnan(numbers["a8"])  # under a minute: no daily figure yet, NaN and not text
    for name, expected in (("time_to_eav_h", 8 * (0.5 / a_w) ** 2), ("time_to_elv_h", 8 * (1.15 / a_w) ** 2),
                           ("time_to_vdv_eav_h", span_h * (9.1 / vdv) ** 4),
                           ("time_to_vdv_elv_h", span_h * (21.0 / vdv) ** 4)):
        assert driver.figures[name] == pytest.approx(expected, rel=2e-3), name
    assert spin_until(driver.node, lambda: {"frequency_hz", "magnitude", "flat"} <= set(driver.curves), 10, proc)
    f, m = driver.curves["frequency_hz"], driver.curves["magnitude"]
    assert len(f) == len(m) > 100 and driver.curves["flat"] == f + m
    check_layouts(driver)


def test_a_receipt_stamped_imu_in_usb_bursts_and_with_jitter_runs_on_the_sensors_clock(rclpy_context):
    """Bursts of 3 every 15 ms, then (after ~/reset and ~/reset_exposure) +-0.5 ms of jitter: 6 s each. The
    stamps alone would squeeze the input in time within each burst (the seat output was 10 % r.m.s. off, the
    rate read 6,712 Hz); on the recovered clock the seat is within 1 % of the uniform grid's."""
    n = int(DURATION_S * FS)
    u = excitation(n)
    sampled = np.arange(n, dtype=np.int64) * T_NS
    with node_process(*NODE_ARGS) as proc:
        driver = Driver()
        try:
            driver.connect(proc)
            driver.play(u, usb_bursts(sampled))
            driver.wait_for(n, proc)
            check_stream(driver, u, "usb bursts")
            assert "bursty" in driver.health["clock_stamps"]
            check_outputs_for_tools(driver, proc)
            for stream in ("jitter", "lost"):
                driver.call("reset", proc)
                driver.call("reset_exposure", proc)
                driver.seat.clear()
                driver.levels.clear()
                if stream == "jitter":
                    driver.play(u, receipt_jitter(sampled) - receipt_jitter(sampled)[0])
                    driver.wait_for(n, proc)
                    check_stream(driver, u, "jitter")
            # a sensor clock's stamps with every 20th sample lost on the way (5 %): counted, and WARN
            keep = np.arange(1000) % 20 != 10
            driver.play(u[:1000][keep], sampled[:1000][keep], sensor_stamps=sampled[:1000][keep])
            assert spin_until(driver.node, lambda: len(driver.seat) >= keep.sum(), 30, proc)
            assert spin_until(driver.node, lambda: driver.health.get("samples_missed") == "50", 10, proc), driver.health
            # the share is over the last diagnostics.window_s (10 s), which may still hold the jitter stream's end
            assert any(level == DiagnosticStatus.WARN and "lost on the way in the last 10 s" in message
                       for level, message in driver.levels), driver.levels[-3:]
        finally:
            driver.node.destroy_node()


class Stalls:
    """Stops the node's process for 20-150 ms about twice a second (SIGSTOP, SIGCONT) while a stream plays: what a
    loaded machine does to a receipt-stamping callback, to this process alone (a CPU load would slow every other
    test of the run too). Samples queue meanwhile and arrive at once when it goes on; some stalls are longer than
    input.max_gap_s (0.1 s)."""

    def __init__(self, pid: int, seed: int = 9) -> None:
        self.pid, self.rng = pid, np.random.default_rng(seed)
        self.stop = threading.Event()
        self.count = 0
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self.stop.wait(float(self.rng.uniform(0.2, 0.8))):
            os.kill(self.pid, signal.SIGSTOP)
            try:
                time.sleep(float(self.rng.uniform(0.02, 0.15)))
            finally:
                os.kill(self.pid, signal.SIGCONT)
            self.count += 1

    def __enter__(self) -> "Stalls":
        self.thread.start()
        return self

    def __exit__(self, *_exc) -> None:
        self.stop.set()
        self.thread.join()
        os.kill(self.pid, signal.SIGCONT)


def test_receipt_stamps_taken_by_the_node_on_a_loaded_machine_keep_the_sensors_clock(rclpy_context):
    """The node stamps on receipt (input.stamp_source receipt) while its process is stalled for 20-150 ms twice a
    second, so its callbacks are delayed and take the queued samples in runs, some after a silence longer than
    input.max_gap_s: the clock, the seat output and the record hold as above (a stall is no gap: the model is not
    restarted)."""
    n = int(DURATION_S * FS)
    u = excitation(n)
    with node_process(*NODE_ARGS, "-p", "input.stamp_source:=receipt") as proc:
        driver = Driver()
        try:
            driver.connect(proc)
            with Stalls(proc.pid) as stalls:
                driver.play(u, np.arange(n, dtype=np.int64) * T_NS, stamp_on_publish=False)
            assert stalls.count >= 5
            driver.wait_for(n, proc)
            check_stream(driver, u, "loaded machine")
            assert driver.health["samples_processed"] == str(n) and driver.health["gap_restarts"] == "0"
        finally:
            driver.node.destroy_node()
