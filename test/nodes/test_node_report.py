"""vibration_node's ~/report over DDS: the page of the record so far written into the read-only report.dir under
the node's own name, never over another file, while the samples keep flowing; a folder that cannot be written is
a failed Trigger with the reason, the node running on."""

from __future__ import annotations

import contextlib
import os
import shlex
import signal
import stat
from pathlib import Path

import numpy as np
import pytest
import rclpy
import scipy.signal
from geometry_msgs.msg import AccelStamped
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_srvs.srv import Trigger

from harness import run_cli
from harness.pages import PageNumbers
from harness import call as call_service, node_process, output, spin_until, wait_for_publisher, wait_for_subscriber

FS = 200.0
DT_NS = int(1e9 / FS)
RELIABLE = QoSProfile(depth=4000, reliability=ReliabilityPolicy.RELIABLE)
NODE_ARGS = ("-p", "input.type:=accel", "-p", "input.point:=frame", "-p", "input.qos_reliability:=reliable",
             "-p", "input.qos_depth:=4000", "-p", "output.qos_depth:=4000", "-p", "cushion.preset:=roho_high_profile",
             "-p", "report.cushions:=roho_high_profile,meridian_wave")


def accel(t_ns: int, value: float) -> AccelStamped:
    msg = AccelStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(t_ns), 1_000_000_000)
    msg.accel.linear.z = float(value)
    return msg


def frame_motion(seconds: float) -> np.ndarray:
    rng = np.random.default_rng(5)
    return scipy.signal.lfilter(*scipy.signal.butter(4, 20.0, fs=FS), rng.standard_normal(int(seconds * FS)))


def call(node, client, proc, timeout=120.0) -> Trigger.Response:
    future = client.call_async(Trigger.Request())
    assert spin_until(node, future.done, timeout, proc), output(proc)[-3000:]
    return future.result()


def probe(name: str, proc):
    """A probe node with the excitation publisher, the seat output subscription (its messages) and the report
    client, connected to the node."""
    node = rclpy.create_node(name)
    excitation = node.create_publisher(AccelStamped, "excitation", RELIABLE)
    outputs = []
    out_sub = node.create_subscription(AccelStamped, "wc_vibration/accel/seat", outputs.append, RELIABLE)
    report = node.create_client(Trigger, "/wc_vibration/report")
    assert report.wait_for_service(timeout_sec=20.0)
    wait_for_subscriber(node, excitation, proc)
    wait_for_publisher(node, out_sub, proc)
    return node, excitation, outputs, report


def test_report_writes_the_record_so_far_under_its_own_name_and_never_over_a_file(tmp_path, rclpy_context):
    """Two requests while the ride streams: two pages in report.dir named wc_vibration_<UTC time>, the first left
    as it was, both 0644 under umask 022 (as any file written); both predict the two cushions of report.cushions
    through roho_high_profile; every sample sent got its output; report.dir cannot be set at run time. Ctrl-C of
    the node's group afterwards (the page's worker process in it too) is no traceback, exit 0."""
    folder = tmp_path / "reports"
    motion = frame_motion(8.0)
    umask = os.umask(0o022)  # the node inherits it
    try:
        proc_context = node_process(*NODE_ARGS, "-p", f"report.dir:={folder}")
        proc = proc_context.__enter__()
    finally:
        os.umask(umask)
    with contextlib.ExitStack() as stack:
        stack.push(proc_context)
        node, excitation, outputs, report = probe("probe_report", proc)
        setter = node.create_client(SetParameters, "/wc_vibration/set_parameters")
        try:
            assert setter.wait_for_service(timeout_sec=20.0)
            early = call(node, report, proc)
            assert not early.success and "no record yet" in early.message
            t0 = 1_000_000_000
            first = None
            for k in range(motion.size):
                excitation.publish(accel(t0 + k * DT_NS, motion[k]))
                if k % 100 == 99:
                    assert spin_until(node, lambda: len(outputs) >= k - 300, 30, proc)
                if k == int(4 * FS):
                    first = report.call_async(Trigger.Request())  # rendered while the ride streams on
            assert spin_until(node, lambda: len(outputs) == motion.size, 60, proc), (len(outputs), motion.size)
            assert spin_until(node, first.done, 120, proc), output(proc)[-3000:]
            one = first.result()
            assert one.success, one.message
            page = Path(one.message)
            assert page.parent == folder and page.name.startswith("wc_vibration_") and page.suffix == ".html"
            kept = page.read_bytes()
            two = call(node, report, proc)
            assert two.success, two.message
            second = Path(two.message)
            assert second != page and second.parent == folder and page.read_bytes() == kept
            assert not [p for p in folder.iterdir() if p.name.startswith(".")]  # no partial left
            cells = PageNumbers()
            cells.feed(second.read_text(encoding="utf-8"))
            assert sorted(cells.cushions) == ["meridian_wave", "roho_high_profile"]
            text = second.read_text(encoding="utf-8")
            assert "through roho_high_profile, the cushion it was recorded on" in text
            assert "asked for by ros2 service call /wc_vibration/report" in text
            # the page's input is kept beside it, and the page's own command makes the same page from it
            bag = second.with_name(second.stem + "_input")
            assert bag.is_dir() and sorted(p.name for p in folder.iterdir()) == sorted(
                [page.name, page.stem + "_input", second.name, bag.name])
            command = next(c for c in cells.codes if c.startswith("wc-vibration report "))
            words = shlex.split(command)[1:]
            words[words.index("--out") + 1] = str(tmp_path / "again.html")
            again = run_cli(words)
            assert again.returncode == 0, again.stderr
            replay = PageNumbers()
            replay.feed((tmp_path / "again.html").read_text(encoding="utf-8"))
            assert replay.cushions == cells.cushions and len(replay.values) == len(cells.values) > 20
            for live_value, offline_value in zip(cells.values, replay.values):
                if live_value and offline_value:
                    assert float(offline_value) == pytest.approx(float(live_value), rel=1e-9, abs=1e-12)
                else:
                    assert live_value == offline_value
            value = ParameterMsg(name="report.dir", value=ParameterValue(type=ParameterType.PARAMETER_STRING,
                                                                        string_value=str(tmp_path / "elsewhere")))
            assert not call_service(node, setter, SetParameters.Request(parameters=[value]), proc).results[0].successful
            assert [stat.S_IMODE(p.stat().st_mode) for p in (page, second)] == [0o644, 0o644]
            os.killpg(proc.pid, signal.SIGINT)  # a terminal's Ctrl-C: the node and its report worker
            assert proc.wait(timeout=30) == 0
            log = output(proc)
            assert "Traceback" not in log and "KeyboardInterrupt" not in log, log[-3000:]
        finally:
            node.destroy_node()


def test_a_folder_that_cannot_be_written_is_a_failed_trigger_and_the_node_runs_on(tmp_path, rclpy_context):
    """report.dir under a regular file (no folder can be made there; the tests run as root, for whom a read-only
    folder is writable): the request fails with the reason; the node still answers and takes samples."""
    blocker = tmp_path / "a file"
    blocker.write_text("not a folder\n")
    with node_process(*NODE_ARGS, "-p", f"report.dir:={blocker / 'reports'}") as proc:
        node, excitation, outputs, report = probe("probe_report_unwritable", proc)
        reset = node.create_client(Trigger, "/wc_vibration/reset_exposure")
        try:
            motion = frame_motion(3.0)
            for k in range(motion.size):
                excitation.publish(accel(1_000_000_000 + k * DT_NS, motion[k]))
            assert spin_until(node, lambda: len(outputs) == motion.size, 30, proc)
            failed = call(node, report, proc)
            assert not failed.success and "cannot write there" in failed.message, failed.message
            assert str(blocker) in failed.message
            assert reset.wait_for_service(timeout_sec=10.0) and call(node, reset, proc).success
            excitation.publish(accel(1_000_000_000 + motion.size * DT_NS, 0.0))
            assert spin_until(node, lambda: len(outputs) == motion.size + 1, 30, proc)
        finally:
            node.destroy_node()
