"""Every exception the package defines is a WcVibrationError and a ValueError (core/errors.py promises both:
callers that know only ValueError still catch it), and each lives in its package's errors.py (as rosbags keeps
them): found by reading every module and importing each errors.py."""

from __future__ import annotations

import ast
import importlib
from harness import REPO

PACKAGE = REPO / "wc_vibration"
#: Modules that need ROS to import are read but not imported here (none defines an exception today).
ROS = ("wc_vibration.nodes",)


def _defined() -> list[tuple[str, str]]:
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        module = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in tree.body:
            if isinstance(node, ast.ClassDef) and node.name.endswith("Error"):
                out.append((module, node.name))
    return out


def test_every_error_is_under_the_root_and_a_value_error():
    from wc_vibration.core.errors import WcVibrationError

    found = _defined()
    assert len(found) >= 14
    for module, name in found:
        if name == "WcVibrationError":  # the root itself
            continue
        assert not module.startswith(ROS), (module, name)
        assert module.endswith(".errors"), f"{name} is defined in {module}, not in its package's errors.py"
        cls = getattr(importlib.import_module(module), name)
        assert issubclass(cls, WcVibrationError) and issubclass(cls, ValueError), (module, name, cls.__mro__)


def test_calibration_error_has_its_home_in_core_errors():
    from wc_vibration.core import calibration, errors

    assert calibration.CalibrationError is errors.CalibrationError


def test_each_package_with_errors_has_them_in_one_errors_module():
    homes = {module for module, _ in _defined()}
    assert homes == {"wc_vibration.core.errors", "wc_vibration.bags.errors", "wc_vibration.recordings.errors",
                     "wc_vibration.offline.errors", "wc_vibration.report.errors", "wc_vibration.cli.errors"}
