"""The steps every source goes through once its raw readings are read (:func:`finish`): the trim, the clock and
resampling, gravity and the basicentric axes, and the checks; and an export's companion vectors."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np

from ..core import gravity as grav
from ..core.ends import turned
from . import checks, clocks
from .record import Record
from .errors import RecordError
from .spec import RESAMPLE_CHOICES, Spec

@dataclass
class Companion:
    """What an export holds beside linear acceleration: the gravity vector [m/s^2] (``gravity``, (M, 3)) or
    the orientation quaternions (``orientation``, (M, 4) as x, y, z, w), on its own clock ``stamps_ns`` (M,),
    and the file it came from."""

    stamps_ns: np.ndarray
    gravity: np.ndarray | None = None
    orientation: np.ndarray | None = None
    source: str = ""


def trim(spec: Spec, source: str, stamps: np.ndarray, readings: np.ndarray, orientation: np.ndarray | None,
          markers: list, notes: list[str]):
    """The samples between ``spec.start_s`` and ``spec.end_s`` after the first (RecordError where none is left)."""
    span = (int(stamps[-1]) - int(stamps[0])) / 1e9
    lo, hi = spec.start_s or 0.0, span if spec.end_s is None else spec.end_s
    if hi <= lo:
        raise RecordError(f"{source}: --end {hi:g} s must come after --start {lo:g} s")
    t = (stamps - stamps[0]) / 1e9
    keep = (t >= lo - 1e-9) & (t <= hi + 1e-9)
    if np.count_nonzero(keep) < 4:
        raise RecordError(f"{source}: --start {lo:g} s / --end {hi:g} s leave {np.count_nonzero(keep)} samples of its "
                          f"{span:.3f} s; a record needs at least 4")
    kept = stamps[keep]
    notes.append(f"trimmed to {lo:g}-{min(hi, span):g} s of its {span:.3f} s (--start / --end)")
    return (kept, readings[keep], None if orientation is None else orientation[keep],
            [(t_ns, name) for t_ns, name in markers if kept[0] <= t_ns <= kept[-1]])


def finish(spec: Spec, source: str, stamps: np.ndarray, readings: np.ndarray, names: list[str], rejected: Counter,
            markers: list, orientation: np.ndarray | None, notes: list[str], warnings: list[str],
            gravity: bool | None = None, kind: str = "accel", scale: float = 1.0,
            intervals: np.ndarray | None = None, vertical: str = "z") -> Record:
    """Clock, resampling, gravity and checks: the steps every source shares (``intervals``: ``np.diff(stamps)``
    when the source has computed it; ``gravity``: whether tri-axial readings carry it, None: they tell;
    ``vertical``: the sensor axis taken as up for readings without gravity)."""
    if spec.start_s is not None or spec.end_s is not None:
        stamps, readings, orientation, markers = trim(spec, source, stamps, readings, orientation, markers, notes)
        intervals = None
    if stamps.size < 4:
        raise RecordError(f"{source}: {stamps.size} samples; a record needs at least 4")
    intervals = np.diff(stamps) if intervals is None else intervals
    c = clocks.clock(stamps, intervals)
    notes.append(f"clock: {c.describe()}")
    if kind != "displacement":
        warnings.extend(checks.rate_changes(stamps, c.rate_hz, source, intervals))
    target = None
    if spec.resample == "auto" and clocks.needs_resampling(c):
        target = c.rate_hz
    elif spec.resample not in RESAMPLE_CHOICES:
        target = float(spec.resample)
    if target is not None:
        columns = readings if orientation is None else np.column_stack([readings, orientation])
        stamps, columns = clocks.resample(stamps, columns, target)
        readings, orientation = (columns, None) if orientation is None else (columns[:, :-4], columns[:, -4:])
        notes.append(f"resampled to {1e9 / round(1e9 / target):.6g} Hz (piecewise cubic; each piece between gaps "
                     "on its own grid)")
    rate_hz = c.rate_hz if target is None else 1e9 / float(np.median(np.diff(stamps)))
    warnings.extend(checks.rate(rate_hz, source))
    if c.gaps:
        warnings.append(f"{source}: {len(c.gaps)} gap(s) in the clock (first at sample {c.gaps[0][0]}, "
                        f"{c.gaps[0][1]:.3g} s): the record is in pieces there; nothing is interpolated across")
    axes = None
    tilt = None
    tri = readings.shape[1] == 3
    if gravity is None and tri:  # the readings tell: a sensor's carry g along up; linear acceleration none
        some = readings[::max(readings.shape[0] // 10_000, 1)]
        level = scale * float(np.linalg.norm(np.mean(some, axis=0)))
        gravity = level > 0.5 * checks.G
        if not gravity and orientation is None:
            notes.append(f"the readings carry no gravity (their mean is {level:.3g} m/s^2): linear acceleration")
    elif gravity is None:  # one channel may carry gravity
        gravity = abs(float(np.mean(readings[:, 0]))) > 0.5 * checks.G
    if tri and not gravity and scale != 1.0:
        readings = readings * scale
    if tri:
        if gravity:  # a sensor's readings: a dead axis is worth a word (an AccelStamped often carries z alone)
            warnings.extend(checks.constant(readings, names, source, [False, False, False]))
            up = None if orientation is None else grav.up_from_quaternions(orientation)
            forward, chosen = spec.forward, ""
            if forward == "auto":
                forward, chosen = grav.auto_forward(np.mean(readings[::max(readings.shape[0] // 10_000, 1)], axis=0)
                                                    if up is None else np.mean(up, axis=0))
            axes, up = grav.align(readings, rate_hz, forward, up, scale,
                                  overwrite=kind == "text")  # a text file's readings are this record's own
            tilt = grav.tilt_deg(up)
            warnings.extend(turned(up, up.shape[0] * rate_hz / readings.shape[0], source))  # up: blocks or samples
            u = np.mean(up, axis=0)
            u /= np.linalg.norm(u)
            how = "from the IMU's orientation" if orientation is not None else "estimated from the readings"
            notes.append(f"gravity {how}: up = ({u[0]:+.3f}, {u[1]:+.3f}, {u[2]:+.3f}) in the sensor's axes, "
                         f"z tilted {tilt:.1f} deg; forward = sensor {forward}"
                         f"{f' ({chosen}; --forward to name it)' if chosen else ''}; gravity removed")
        elif kind == "text":  # a file's linear acceleration: the sensor's axes, up as named
            forward = None if spec.forward == "auto" else spec.forward
            axes, forward = grav.sensor_axes(readings, vertical, forward)
            notes.append(f"linear acceleration in the sensor's axes taken as the body's: vertical = sensor {vertical} "
                         f"(--vertical), forward = sensor {forward}; no gravity to find the tilt by, so a sensor that "
                         "was not level mixes its horizontal axes into the vertical")
        else:
            axes = readings.astype(float, copy=True)
        checks.constant(axes[:, 2:], ["the vertical axis"], source, [True])
        values = np.ascontiguousarray(axes[:, 2])
    else:
        values = readings[:, 0].astype(float, copy=True)
        if gravity and kind != "displacement":
            level = float(np.mean(values))
            values = values - grav.low_pass(values[:, None], rate_hz)[:, 0]
            notes.append(f"gravity removed from {names[0]} (mean {level:.4g} m/s^2)")
        checks.constant(values[:, None], [names[0]], source, [True])
    return Record(stamps, values, +rejected, list(markers), axes, source, notes, warnings, tilt,
                  "accel" if kind in ("accel", "text") else kind, str(spec.path))
