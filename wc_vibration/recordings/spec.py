"""What to read and how: the :class:`Spec` of a source (a bag topic or a recording's columns) and its checks."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.inputs import TOPIC_INPUTS as INPUTS
from .record import ACCEL_UNITS, FORWARD_AXES, TIME_UNITS, VERTICAL_AXES
from .errors import RecordError

RESAMPLE_CHOICES = ("auto", "off")


@dataclass(frozen=True)
class Spec:
    """How to read one record.

    ``path`` is a bag (directory, .mcap, .db3) with ``topic``, or a recording: a text file, an app's export
    (folder or zip), a TDMS, WAV or Excel file, with ``columns`` (one name or 1-based index for a vertical
    channel, three for a tri-axial sensor's x, y, z; None: choose, or refuse and list). ``time`` names the
    time column (None: the one named like time); ``rate`` [Hz] puts rows without a clock on one. ``resample``:
    ``auto``, ``off`` or a rate [Hz] as text. ``forward``: the sensor axis closest to the chair's forward
    (``auto``: chosen from gravity); ``vertical``: the sensor axis that is up where the readings carry no
    gravity. ``scale``: raw value to ``accel_unit`` (a WAV's channels). ``sheet``: a workbook's sheet.
    ``start_s`` / ``end_s``: only the samples from / to that many seconds after the first are taken, before
    anything else is done with them (clock, resampling, gravity): the record of a file cut beforehand.
    """

    path: str
    topic: str | None = None
    columns: tuple[str, ...] | None = None
    input_type: str | None = None
    time: str | None = None
    time_unit: str = "auto"
    accel_unit: str = "auto"
    resample: str = "auto"
    forward: str = "auto"
    vertical: str = "z"
    rate: str | float | None = None
    scale: str | float | None = None
    sheet: str | None = None
    start_s: float | None = None
    end_s: float | None = None

    @property
    def is_bag(self) -> bool:
        return self.topic is not None

    @property
    def rate_hz(self) -> float | None:
        return None if self.rate is None else float(self.rate)

    @property
    def scale_factor(self) -> float | None:
        return None if self.scale is None else float(self.scale)

    def describe(self) -> str:
        if self.is_bag:
            return f"{self.path} {self.topic}"
        return f"{self.path} [{','.join(self.columns)}]" if self.columns else str(self.path)


def is_bag_path(path: str | Path) -> bool:
    """Whether ``path`` names a bag (a rosbag2 directory, an MCAP or SQLite file) rather than a recording."""
    from .probe import is_bag

    return is_bag(path)


def parse_columns(text_value: str | None) -> tuple[str, ...] | None:
    """``"ax,ay,az"`` -> ("ax", "ay", "az"); RecordError unless one or three names are given."""
    if text_value is None:
        return None
    names = tuple(n.strip() for n in text_value.split(",") if n.strip())
    if len(names) not in (1, 3):
        raise RecordError(f"columns {text_value!r}: give one column (a vertical channel) or three (x,y,z), got "
                          f"{len(names)}")
    return names


def check_spec(spec: Spec) -> Spec:
    """``spec`` with its options checked (RecordError naming the option)."""
    if spec.time_unit not in TIME_UNITS:
        raise RecordError(f"time unit {spec.time_unit!r} unknown; valid: {', '.join(TIME_UNITS)}")
    if spec.accel_unit not in ACCEL_UNITS:
        raise RecordError(f"acceleration unit {spec.accel_unit!r} unknown; valid: {', '.join(ACCEL_UNITS)}")
    if spec.forward not in FORWARD_AXES:
        raise RecordError(f"forward axis {spec.forward!r} unknown; valid: {', '.join(FORWARD_AXES)}")
    if spec.vertical not in VERTICAL_AXES:
        raise RecordError(f"vertical axis {spec.vertical!r} unknown; valid: {', '.join(VERTICAL_AXES)}")
    for name, value in (("rate", spec.rate), ("scale", spec.scale)):
        if value is None:
            continue
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise RecordError(f"{name} {value!r}: give a number") from None
        if not (np.isfinite(number) and number > 0 if name == "rate" else np.isfinite(number) and number != 0):
            raise RecordError(f"{name} {value!r}: " + ("a rate must be a finite number > 0 Hz" if name == "rate"
                                                       else "a scale must be a finite number other than 0"))
    if spec.resample not in RESAMPLE_CHOICES:
        try:
            rate = float(spec.resample)
        except ValueError:
            raise RecordError(f"resample {spec.resample!r}: give auto, off or a rate in Hz") from None
        if not (np.isfinite(rate) and rate > 0):
            raise RecordError(f"resample {spec.resample!r}: a rate must be a finite number > 0 Hz")
    if spec.is_bag and spec.columns:
        raise RecordError(f"{spec.path}: give --topic for a bag or --columns for a text file, not both")
    if spec.input_type is not None and spec.input_type not in INPUTS:
        raise RecordError(f"input type {spec.input_type!r} unknown; valid: {', '.join(INPUTS)}")
    return spec
