"""The one record every offline command reads: stamps, the vertical channel, the three axes, and what was
assumed to get there.

A :class:`Record` is what a bag topic or the columns of a text file become after units, clock, resampling
and gravity have been dealt with: SI units, stamps in integer nanoseconds (since the epoch where the source
had one, from zero otherwise), the vertical channel the model and the calibration take (``values``) and,
for a tri-axial source, the standard's basicentric axes (x fore-aft, y lateral, z vertical: ``axes``, whose
z column is ``values``). ``notes`` say what was taken or assumed (every command prints them), ``warnings``
what makes a figure less certain.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import InputError

#: Largest deviation of a sample interval from the median that still counts as uniform sampling.
UNIFORM_TOLERANCE = 0.05
#: An interval this many times the median is a gap: the record is split there, never interpolated across.
GAP_FACTOR = 5.0
AXES = ("x", "y", "z")
#: What a source's options may say (``Spec``; the command line's choices): the time column's unit, the
#: acceleration columns' unit, and the sensor axis closest to the chair's forward direction.
TIME_UNITS = ("auto", "s", "ms", "us", "ns")
ACCEL_UNITS = ("auto", "m/s2", "g", "mg")
FORWARD_AXES = ("auto", "x", "y", "z", "-x", "-y", "-z")
#: The sensor axis that is up for readings without gravity (linear acceleration): nothing tells it otherwise.
VERTICAL_AXES = ("x", "y", "z", "-x", "-y", "-z")


@dataclass
class Record:
    """Clean samples of one source.

    Attributes
    ----------
    stamps_ns : ndarray of int64, shape (N,)
        Sample times [ns], strictly increasing.
    values : ndarray of float, shape (N,)
        The vertical channel [m/s^2] (a displacement topic: [m]), gravity removed.
    rejected : Counter
        Samples dropped by reason (non-finite values, stamps not after the previous one, ...).
    segments : list of (int, str)
        Course markers (stamp [ns], segment name) where the source has them.
    axes : ndarray of float, shape (N, 3), optional
        Basicentric x (fore-aft), y (lateral), z (vertical) [m/s^2] of a tri-axial source, gravity removed.
    source : str
        Where the samples come from (file and columns, or bag and topic).
    notes : list of str
        What was taken or assumed (time unit, acceleration unit, columns, resampling, tilt).
    warnings : list of str
        What makes the figures of this record less certain (a low rate, a constant axis, ...).
    tilt_deg : float, optional
        Mean angle between the sensor's z axis and the vertical [deg] (tri-axial sources).
    path : str
        The bag or file the samples come from (``source`` names the topic or columns too).
    input_type : str
        How the model takes ``values``: ``accel`` or ``imu`` (an acceleration) or ``displacement``.
    frame_id : str
        The ``header.frame_id`` of a bag topic's first message (REP 103: the frame the samples are in;
        ``ground`` for a course's ground excitation), empty for text files.
    read_as : str
        What of the source was read, in a few words: the topic, the columns or channels, the app's layout, the
        export's file, the workbook's sheet (a table's "read" column).
    reader : str
        Which format read it (:mod:`.formats`): ``bag``, ``text``, ``sensor_logger``, ``phyphox``, ``export``,
        ``tdms``, ``wav``, ``excel`` or a registered format's NAME; empty for a record made in code.
    """

    stamps_ns: np.ndarray
    values: np.ndarray
    rejected: Counter = field(default_factory=Counter)
    segments: list[tuple[int, str]] = field(default_factory=list)
    axes: np.ndarray | None = None
    source: str = ""
    notes: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    tilt_deg: float | None = None
    input_type: str = "accel"
    path: str = ""
    frame_id: str = ""
    reader: str = ""
    read_as: str = ""

    @property
    def rate_hz(self) -> float:
        """The sampling rate [Hz] (uniform between gaps; InputError where it is not)."""
        return sample_rate(self.stamps_ns, self.source or "record")

    def pieces(self) -> list[slice]:
        """The runs between gaps (intervals above ``GAP_FACTOR`` x the median), as slices of the samples."""
        return pieces(self.stamps_ns)


def pieces(stamps_ns: np.ndarray) -> list[slice]:
    """Slices of ``stamps_ns`` (N,) between gaps longer than ``GAP_FACTOR`` median intervals."""
    if stamps_ns.size < 2:
        return [slice(0, stamps_ns.size)]
    d = np.diff(stamps_ns)
    cuts = np.flatnonzero(d > GAP_FACTOR * np.median(d)) + 1
    bounds = [0, *cuts.tolist(), stamps_ns.size]
    return [slice(lo, hi) for lo, hi in zip(bounds[:-1], bounds[1:])]


def sample_rate(stamps_ns: np.ndarray, what: str) -> float:
    """The sampling rate [Hz] of uniformly spaced stamps [ns] (or [s], floats), gaps allowed.

    Intervals longer than ``GAP_FACTOR`` x the median are gaps (the record is in pieces there); every other
    one must lie within ``UNIFORM_TOLERANCE`` of the median. InputError naming the first bad interval.
    """
    if stamps_ns.size < 2:
        raise InputError(f"{what}: needs at least 2 samples, got {stamps_ns.size}")
    d = np.diff(stamps_ns.astype(np.int64) if stamps_ns.dtype.kind == "i" else stamps_ns)
    if np.any(d <= 0):
        i = int(np.flatnonzero(d <= 0)[0])
        raise InputError(f"{what}: time does not increase at sample {i + 1}")
    median = float(np.median(d))
    bad = np.flatnonzero((np.abs(d - median) > UNIFORM_TOLERANCE * median) & (d <= GAP_FACTOR * median))
    if bad.size:
        i = int(bad[0])
        raise InputError(f"{what}: not uniformly sampled (interval {d[i] / median:.3g}x the median at sample "
                         f"{i + 1}, {bad.size} such); ISO 2631-1 figures need an even rate: --resample auto "
                         "puts it on one")
    scale = 1e9 if stamps_ns.dtype.kind == "i" else 1.0
    return scale / median
