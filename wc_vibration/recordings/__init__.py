"""Recordings as the field makes them, ROS-free: bag topics (through :mod:`wc_vibration.bags`) and text files of
loggers, vibration meters and phones, read into one :class:`Record` that every offline command takes.

:mod:`.source` (reading a source: dispatch and the text table reader), :mod:`.spec` (what to read, checked),
:mod:`.columns` (which columns), :mod:`.units` (which unit), :mod:`.pipeline` (what every source goes through
after its readings, what is refused), :mod:`.text` (text tables), :mod:`.clocks`
(time units, jitter, resampling), :mod:`.bag` (topic readings), :mod:`.checks` (plausibility), :mod:`.export`
(a course ride written as an instrument would) and :mod:`.record` (the record itself).

The names below are imported when first used (PEP 562), so that ``import wc_vibration.recordings.record`` (the
command line's start-up) does not pay for the readers and scipy.
"""

from __future__ import annotations

import importlib
from typing import Any

_HOMES = {"Record": "record", "RecordError": "record", "pieces": "record", "sample_rate": "record",
          "Spec": "spec", "is_bag_path": "spec", "parse_columns": "spec", "read": "source",
          "read_many": "source", "topic": "source"}

__all__ = sorted(_HOMES)


def __getattr__(name: str) -> Any:
    if name in _HOMES:
        return getattr(importlib.import_module(f".{_HOMES[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
