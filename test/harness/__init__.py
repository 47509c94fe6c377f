"""The tests' one harness: what tests of every package share.

- **Processes over DDS** (loopback only, each run its own domain: conftest.py): :func:`claim_domain`,
  :func:`node_process` (a node in its own process group, stopped by pid), :func:`stop`, :func:`spin_until`,
  :func:`call`, :func:`answer` and :class:`Call` (a service call, sent again where the node dropped its response),
  :func:`wait_for_subscriber`, :func:`wait_for_publisher`, :func:`wait_for_node_to_match`, :func:`first_where`
  (what a subscription collected, asked from where the test says, so none received while it spun for something
  else is missed),
  :func:`stamp` and :func:`make_msg`, :func:`analyzer_paths`.
- **The command line in the test process**: :func:`run_cli` (below), :func:`one_line_error`.
- **Bags**: :func:`accel_outputs` (what ``analyze --out`` wrote), :func:`bag_replay`,
  :func:`assert_live_equals_offline`.
- :mod:`.instruments` makes recordings as each instrument and app writes them; :mod:`.pages` reads report pages
  back.

The command line in the test process:
The command line run inside the test process: ``wc_vibration.cli.main`` with its output captured.

A subprocess per command costs ~2 s of interpreter start and imports (numpy, scipy.signal, rosbags) before the
command does anything; most tests check what a command computes and prints, which is the same in-process. The
console scripts themselves (start-up, Ctrl-C, a closed pipe, the config search from another directory, Dask
clusters, other BLAS kernels) are tested as subprocesses (test_cli, test_interrupt, test_config_cwd,
test_study).
"""

from __future__ import annotations

import contextlib
import fcntl
import io
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

import rclpy
from rclpy.node import Node

VENV_BIN = Path(sys.executable).parent
REPO = Path(__file__).resolve().parents[2]
_LOCK_DIR = Path(tempfile.gettempdir()) / "wc_vibration_domains"
_held_locks: list = []


def claim_domain() -> int:
    """Claim a free ROS_DOMAIN_ID in 10..99 for this process by an exclusive lock on a per-domain file.

    The lock is held until the process exits, so concurrent runs (tests, benchmarks) never share a domain.
    10..99 keeps clear of the default 0 and of Fast DDS's port range limit.
    """
    _LOCK_DIR.mkdir(exist_ok=True)
    start = os.getpid() % 90
    for offset in range(90):
        domain = 10 + (start + offset) % 90
        handle = open(_LOCK_DIR / f"{domain}.lock", "w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        _held_locks.append(handle)
        return domain
    raise RuntimeError(f"no free ROS_DOMAIN_ID in 10..99 (locks in {_LOCK_DIR})")


@contextmanager
def node_process(*ros_args: str, command: list[str] | None = None, cwd: Path | None = None,
                 env: dict[str, str] | None = None) -> Iterator[subprocess.Popen]:
    """Start ``vibration_node`` (or ``command``) in its own process group; stop it by pid afterwards.

    Its output goes to a temporary file, not a pipe: a node that logs a lot would otherwise block on a full
    pipe that nobody reads. :func:`output` reads it.
    """
    exe = str(VENV_BIN / "vibration_node")
    cmd = command or ([exe, "--ros-args", *ros_args] if ros_args else [exe])
    with tempfile.TemporaryFile(mode="w+") as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, text=True,
                                start_new_session=True, env=env, cwd=cwd)
        proc.log = log
        try:
            yield proc
        finally:
            stop(proc)


def output(proc: subprocess.Popen) -> str:
    """Everything a process started by :func:`node_process` printed so far."""
    log = getattr(proc, "log", None)
    if log is None:
        return proc.stdout.read() if proc.stdout else ""
    log.flush()
    log.seek(0)
    return log.read()


def stop(proc: subprocess.Popen, timeout: float = 10.0) -> None:
    """SIGINT the process group, then SIGKILL if it does not exit in ``timeout`` s."""
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=timeout)
        except ProcessLookupError:
            pass


def spin_until(node: Node, condition: Callable[[], bool], timeout: float, proc: subprocess.Popen | None = None) -> bool:
    """Spin ``node`` until ``condition()`` is true or ``timeout`` s pass; fail fast if ``proc`` died."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"node exited with {proc.returncode}: {output(proc)}")
        rclpy.spin_once(node, timeout_sec=0.01)
    return condition()


#: What rclpy warns (a RuntimeWarning from rclpy/service.py) when rmw_fastrtps dropped a service response (see
#: :class:`Call`; conftest.py has Python print every one, not only the first).
DROPPED_RESPONSE = "failed to send response (timeout)"


class Call:
    """A service call (``send()`` returns its future) sent again when ``proc`` logs that it dropped the response.

    rmw_fastrtps sends a response only once the server's response writer has matched the client's response
    reader, waiting at most the writer's max_blocking_time (100 ms); otherwise the response is lost and rclpy
    logs ``failed to send response (timeout): client will not receive response`` (ros2/rmw_fastrtps#842).
    ``wait_for_service`` sees the client's side of the match only, so on a busy machine a client's first call can
    be taken and its answer never heard. Here the request is sent again after such a line, as a user calls again;
    the requests the tests send twice this way (parameter values, Trigger) end in the same state. ``done`` is
    for :func:`spin_until`.
    """

    def __init__(self, send: Callable[[], object], proc: subprocess.Popen | None, sent=None) -> None:
        self.send, self.proc = send, proc
        self.dropped = self._dropped()
        self.futures = [sent if sent is not None else send()]
        self._checked = time.monotonic()

    def _dropped(self) -> int:
        return 0 if self.proc is None or getattr(self.proc, "log", None) is None else \
            output(self.proc).count(DROPPED_RESPONSE)

    def done(self) -> bool:
        if any(f.done() for f in self.futures):
            return True
        if time.monotonic() - self._checked > 0.5:  # the node's log, read twice a second
            self._checked = time.monotonic()
            dropped = self._dropped()
            if dropped > self.dropped:
                self.dropped = dropped
                self.futures.append(self.send())
        return False

    def result(self):
        return next(f for f in self.futures if f.done()).result()


def answer(node: Node, send: Callable[[], object], proc: subprocess.Popen | None = None, timeout: float = 60.0,
           sent=None, what: str = "the call"):
    """The result of the future ``send()`` returns (or of ``sent``, sent already), spinning ``node``; sent again
    where ``proc`` dropped the response (:class:`Call`). AssertionError with the node's last output when none came
    in ``timeout`` s (a guard against a hang, not a bound on how long an answer may take)."""
    pending = Call(send, proc, sent)
    said = f"; the node said: {output(proc)[-3000:]}" if getattr(proc, "log", None) is not None else ""
    assert spin_until(node, pending.done, timeout, proc), f"{what}: no response in {timeout:g} s{said}"
    return pending.result()


def call(node: Node, client, request, proc: subprocess.Popen | None = None, timeout: float = 60.0):
    """``client``'s response to ``request`` (:func:`answer`)."""
    return answer(node, lambda: client.call_async(request), proc, timeout, what=client.srv_name)


def wait_for_subscriber(node: Node, publisher, proc: subprocess.Popen, timeout: float = 20.0) -> None:
    assert spin_until(node, lambda: publisher.get_subscription_count() > 0, timeout, proc), "node never subscribed"


def wait_for_publisher(node: Node, subscription, proc: subprocess.Popen, timeout: float = 20.0) -> None:
    assert spin_until(node, lambda: subscription.get_publisher_count() > 0, timeout, proc), "node never published"


def wait_for_node_to_match(node: Node, proc: subprocess.Popen, timeout: float = 30.0,
                           topic: str = "/wc_vibration/cushion") -> None:
    """Wait until the node under test has matched every subscription ``node`` created before this call.

    ``get_publisher_count()`` tells that a subscription has matched the node's writer, not that the writer has
    matched it, and a volatile writer does not send what it published before then: a first output block can be
    lost that way. Fast DDS announces a participant's readers in the order they were created, on one reliable
    built-in writer, and the other side pairs them in that order. So once a latched reader created now has
    received the node's latched ``topic`` (``~/cushion``, published at start), the node has paired the earlier
    readers as well.
    """
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    got: list = []
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    sub = node.create_subscription(DiagnosticArray, topic, got.append, latched)
    try:
        assert spin_until(node, lambda: bool(got), timeout, proc), f"the node's latched {topic} never came"
    finally:
        node.destroy_subscription(sub)


def analyzer_paths(name: str) -> list[str]:
    """The paths of the shipped diagnostic_aggregator analyzers (config/diagnostic_aggregator.yaml) that take a
    status called ``name``, by GenericAnalyzer's rules: ``name`` equal, ``startswith``, ``contains``, ``regex``."""
    import re

    import yaml

    config = yaml.safe_load((REPO / "config" / "diagnostic_aggregator.yaml").read_text())["analyzers"]
    paths = []
    for key, analyzer in config["ros__parameters"].items():
        if not isinstance(analyzer, dict):
            continue
        assert analyzer["type"] == "diagnostic_aggregator/GenericAnalyzer", key
        if (name in analyzer.get("name", []) or any(name.startswith(p) for p in analyzer.get("startswith", []))
                or any(p in name for p in analyzer.get("contains", []))
                or any(re.search(p, name) for p in analyzer.get("regex", []))):
            paths.append(analyzer["path"])
    return paths


def run_cli(args: Iterable[object], cwd: str | Path | None = None) -> subprocess.CompletedProcess:
    """``wc-vibration ARGS`` in this process: exit code, stdout and stderr as a finished subprocess has them."""
    from wc_vibration import cli

    argv = [str(a) for a in args]
    out, err = io.StringIO(), io.StringIO()
    here = os.getcwd()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            if cwd is not None:
                os.chdir(cwd)
            code = cli.main(argv)
        except SystemExit as done:  # argparse: --help, a usage error
            code = done.code if isinstance(done.code, int) else (0 if done.code is None else 1)
        finally:
            os.chdir(here)
    return subprocess.CompletedProcess(["wc-vibration", *argv], code, out.getvalue(), err.getvalue())


def one_line_error(done: subprocess.CompletedProcess, *texts: str) -> str:
    """Assert a command refused with exit 2 and one line ``wc-vibration: error: ...`` holding each of ``texts``;
    the line."""
    assert done.returncode == 2, (done.returncode, done.stdout, done.stderr)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("wc-vibration: error: "), done.stderr
    for text in texts:
        assert text in lines[0], lines[0]
    return lines[0]


def stamp(t_ns: int):
    """builtin_interfaces/Time of a stamp [ns]."""
    from builtin_interfaces.msg import Time

    return Time(sec=int(t_ns // 1_000_000_000), nanosec=int(t_ns % 1_000_000_000))


#: Standard gravity [m/s^2], as an Imu at rest reads it.
G = 9.80665


def make_msg(kind: str, t_ns: int, value: float):
    """One excitation message of ``kind`` (imu: the vertical plus gravity; accel; displacement) at ``t_ns``."""
    from geometry_msgs.msg import AccelStamped, PointStamped
    from sensor_msgs.msg import Imu

    if kind == "imu":
        msg = Imu()
        msg.header.stamp = stamp(t_ns)
        msg.linear_acceleration.z = value + G
    elif kind == "accel":
        msg = AccelStamped()
        msg.header.stamp = stamp(t_ns)
        msg.accel.linear.z = value
    else:
        msg = PointStamped()
        msg.header.stamp = stamp(t_ns)
        msg.point.z = value
    return msg


def first_where(node: Node, proc, seen: list, condition: Callable[..., bool], timeout: float = 15.0,
                since: int | None = None):
    """The first item of ``seen`` (a list a subscription appends tuples to) from index ``since`` on that meets
    ``condition(*item)``, spinning ``node`` until one arrives. ``since`` is an index the test took before it acted
    (default: the items to come), so an item that arrived while the test spun for something else still counts
    where it is due, and none received before the test asked is taken for an answer."""
    start = len(seen) if since is None else since
    assert spin_until(node, lambda: any(condition(*m) for m in seen[start:]), timeout, proc), seen[-2:]
    return next(m for m in seen[start:] if condition(*m))


def accel_outputs(bag: str | Path, segments: Iterable[str], prefix: str = "/wc_vibration/accel/") -> dict:
    """{segment: (stamps [ns] (N,), values (N, 1))} of the AccelStamped z outputs ``analyze --out`` wrote."""
    from wc_vibration import bags
    from wc_vibration.bags import cdr

    out = {}
    for segment in segments:
        topic = f"{prefix}{segment}"
        data = bags.read_topics(bag, [topic])[topic]
        out[segment] = cdr.field_column(data.raw, "geometry_msgs/msg/AccelStamped", ["accel.linear.z"])
    return out


def bag_replay(args: Iterable[object]) -> subprocess.Popen:
    """``bag_replay ARGS`` started in its own process group (the caller stops it with :func:`stop`)."""
    return subprocess.Popen([str(VENV_BIN / "bag_replay"), *(str(a) for a in args)], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)


def assert_live_equals_offline(live: dict, offline: dict, rel: float = 1e-9) -> None:
    """Every segment's live outputs ({segment: {stamp: value}}) at the stamps of the offline ones
    (:func:`accel_outputs`), equal to ``rel`` of the offline output's largest magnitude."""
    import numpy as np

    for segment, (stamps, values) in offline.items():
        got = np.array([live[segment][t] for t in stamps.tolist()])
        scale = np.max(np.abs(values))
        assert np.max(np.abs(got - values[:, 0])) <= rel * scale, segment
