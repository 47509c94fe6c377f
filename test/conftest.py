"""Test-run isolation: DDS stays on loopback and every run gets its own ROS_DOMAIN_ID.

The domain is chosen once per pytest process by taking an exclusive lock on a per-domain file, so
concurrent test runs on one machine never share a domain. Child processes inherit both variables.
"""

from __future__ import annotations

import fcntl
import os
import sys
import tempfile
from pathlib import Path

import pytest

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("MPLBACKEND", "Agg")

REPO = Path(__file__).resolve().parents[1]
_LOCK_DIR = Path(tempfile.gettempdir()) / "wc_vibration_domains"
_held_lock = None


def _claim_domain() -> int:
    global _held_lock
    _LOCK_DIR.mkdir(exist_ok=True)
    start = os.getpid() % 90
    for offset in range(90):
        domain = 10 + (start + offset) % 90  # 10..99: clear of the default 0 and of Fast DDS's port limit
        handle = open(_LOCK_DIR / f"{domain}.lock", "w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        _held_lock = handle
        return domain
    raise RuntimeError(f"no free ROS_DOMAIN_ID in 10..99 (locks in {_LOCK_DIR})")


os.environ["ROS_DOMAIN_ID"] = str(_claim_domain())


@pytest.fixture(scope="session")
def python() -> str:
    """The interpreter running the tests (the venv's), for subprocesses."""
    return sys.executable


@pytest.fixture(scope="session")
def rclpy_context():
    """rclpy initialised once for the test process (after the domain is set above)."""
    import rclpy

    rclpy.init()
    yield
    rclpy.try_shutdown()
