"""Recordings as the field makes them, ROS-free: bag topics (through :mod:`wc_vibration.bags`) and text files of
loggers, vibration meters and phones, read into one :class:`Record` that every offline command takes.

:mod:`.source` (what a source goes through, what is refused), :mod:`.text` (text tables), :mod:`.clocks`
(time units, jitter, resampling), :mod:`.bag` (topic readings), :mod:`.checks` (plausibility), :mod:`.export`
(a course ride written as an instrument would) and :mod:`.record` (the record itself).
"""

from .record import Record, RecordError, pieces, sample_rate
from .source import Spec, is_bag_path, parse_columns, read, read_many, topic

__all__ = ["Record", "RecordError", "Spec", "is_bag_path", "parse_columns", "pieces", "read", "read_many",
           "sample_rate", "topic"]
