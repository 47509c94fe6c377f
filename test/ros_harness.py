"""Helpers for tests that talk to nodes over real DDS (loopback only, own domain: see conftest)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import rclpy
from rclpy.node import Node

VENV_BIN = Path(sys.executable).parent


@contextmanager
def node_process(*ros_args: str, command: list[str] | None = None, cwd: Path | None = None,
                 env: dict[str, str] | None = None) -> Iterator[subprocess.Popen]:
    """Start ``vibration_node`` (or ``command``) in its own process group; stop it by pid afterwards."""
    exe = str(VENV_BIN / "vibration_node")
    cmd = command or ([exe, "--ros-args", *ros_args] if ros_args else [exe])
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True, env=env, cwd=cwd)
    try:
        yield proc
    finally:
        stop(proc)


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
            out = proc.stdout.read() if proc.stdout else ""
            raise AssertionError(f"node exited with {proc.returncode}: {out}")
        rclpy.spin_once(node, timeout_sec=0.01)
    return condition()


def wait_for_subscriber(node: Node, publisher, proc: subprocess.Popen, timeout: float = 20.0) -> None:
    assert spin_until(node, lambda: publisher.get_subscription_count() > 0, timeout, proc), "node never subscribed"


def wait_for_publisher(node: Node, subscription, proc: subprocess.Popen, timeout: float = 20.0) -> None:
    assert spin_until(node, lambda: subscription.get_publisher_count() > 0, timeout, proc), "node never published"
