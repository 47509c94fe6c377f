"""Helpers for tests that talk to nodes over real DDS (loopback only, own domain: see conftest)."""

from __future__ import annotations

import fcntl
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import rclpy
from rclpy.node import Node

VENV_BIN = Path(sys.executable).parent
REPO = Path(__file__).resolve().parents[1]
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


def wait_for_subscriber(node: Node, publisher, proc: subprocess.Popen, timeout: float = 20.0) -> None:
    assert spin_until(node, lambda: publisher.get_subscription_count() > 0, timeout, proc), "node never subscribed"


def wait_for_publisher(node: Node, subscription, proc: subprocess.Popen, timeout: float = 20.0) -> None:
    assert spin_until(node, lambda: subscription.get_publisher_count() > 0, timeout, proc), "node never published"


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
