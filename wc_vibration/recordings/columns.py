"""Column inference of a recording: which column is the time, and which three are an accelerometer's x, y, z."""

from __future__ import annotations

import re

from . import text
from .record import AXES

TIME_NAMES = re.compile(r"^(t|time|times|timestamp|time ?stamp|zeit|date|datetime|date ?time|seconds_elapsed|"
                        r"elapsed|elapsed time|sec|seconds|clock|epoc|epoch|x_value|sampletimefine)$", re.I)


_AXIS_NAME = re.compile(r"^(?P<prefix>.*?)[ _\-]?(?P<axis>[xyz])(?:[ _\-]?axis)?$", re.I)


_ACCEL_PREFIX = re.compile(r"^(a|acc|accel|acceleration|accelerometer)$|acc", re.I)


_AXIS_FIRST = re.compile(r"^(?P<prefix>.*?)(?:axis[ _\-]?)(?P<axis>[xyz])$", re.I)


def xyz_triple(lay, candidates: list[int]) -> list[int] | None:
    groups: dict[str, dict[str, int]] = {}
    for k in candidates:
        base = text.split_name(lay.names[k])[0]
        m = _AXIS_NAME.match(base) or _AXIS_FIRST.match(base)
        if m:
            groups.setdefault(m.group("prefix").strip().lower(), {})[m.group("axis").lower()] = k
    full = {prefix: g for prefix, g in groups.items() if len(g) == 3}
    if len(full) > 1:  # an IMU's accelerometer beside its gyroscope and magnetometer: the acceleration's
        full = {prefix: g for prefix, g in full.items() if _ACCEL_PREFIX.search(prefix)}
    if len(full) == 1:
        return [next(iter(full.values()))[a] for a in AXES]
    return None
