"""Recordings as the field makes them, ROS-free: bag topics (through :mod:`wc_vibration.bags`) and text files of
loggers, vibration meters and phones, read into one :class:`Record` that every offline command takes.

:mod:`.source` (``read``: each path by the format that claims it), :mod:`.formats` (the registry: bag,
export, tdms, wav, excel, text; ``register`` adds one), and below them what the formats share: :mod:`.spec`
(what to read, checked), :mod:`.probe` (what a path holds, by its content), :mod:`.table` (the table reader),
:mod:`.text` (the text engine), :mod:`.apps` (apps' layouts), :mod:`.channels` (a lab file's channels),
:mod:`.columns` (which columns), :mod:`.units` (which unit), :mod:`.clocks` (time units, jitter, resampling),
:mod:`.pipeline` (what every source goes through after its readings), :mod:`.checks` (plausibility) and
:mod:`.record` (the record itself).

The names below are imported when first used (PEP 562), so that ``import wc_vibration.recordings.record`` (the
command line's start-up) does not pay for the readers and scipy.
"""

from __future__ import annotations

import importlib
from typing import Any

_HOMES = {"Record": "record", "RecordError": "errors", "pieces": "record", "sample_rate": "record",
          "Spec": "spec", "is_bag_path": "spec", "parse_columns": "spec", "read": "source",
          "read_many": "source", "topic": "source"}

__all__ = sorted(_HOMES)


def __getattr__(name: str) -> Any:
    if name in _HOMES:
        return getattr(importlib.import_module(f".{_HOMES[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
