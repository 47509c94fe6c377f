"""Test-run isolation: DDS stays on loopback and every run gets its own ROS_DOMAIN_ID.

The domain is chosen once per pytest process by taking an exclusive lock on a per-domain file, so
concurrent test runs on one machine never share a domain. Child processes inherit both variables.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

from harness import claim_domain

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("MPLBACKEND", "Agg")
# Every response a node drops is logged (by default Python warns once per place): harness.Call reads them.
os.environ["PYTHONWARNINGS"] = ",".join(filter(None, [os.environ.get("PYTHONWARNINGS"),
                                                      "always::RuntimeWarning:rclpy.service"]))

REPO = Path(__file__).resolve().parents[1]
os.environ["ROS_DOMAIN_ID"] = str(claim_domain())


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
