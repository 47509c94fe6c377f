"""A record source — a bag topic or columns of a text file — read into a :class:`Record`.

What every source goes through, in this order:

1. the raw readings: a bag topic's fields (:mod:`.bag`: Imu linear acceleration x, y, z and its orientation
   where the messages carry one; AccelStamped accel.linear x, y, z; PointStamped point.z), or the time and
   value columns of a text table (:mod:`.text`), the time converted to ns (:mod:`.clocks`: unit from
   ``time_unit``, the header or the values) and the values to m/s^2 (``accel_unit``: ``m/s2``, ``g``,
   ``mg``, or from the header, or from the size of gravity in them);
2. the clock: median rate, jitter and gaps (always said); ``resample`` ``auto`` puts a jittered record on a
   uniform grid at its median rate, a number on that rate, ``off`` leaves it (ISO figures then refuse it);
3. gravity: tri-axial readings that include it (Imu topics, text columns X,Y,Z) are turned into the
   basicentric axes (:mod:`wc_vibration.core.gravity`; ``forward`` names the sensor axis closest to the
   chair's forward); one text channel that carries gravity has its low-passed value removed; AccelStamped
   and PointStamped topics are taken as they are (gravity-free, in the chair's axes);
4. checks (:mod:`.checks`): the rate against the weighting's band, constant channels, a single channel off
   the vertical.

Refused (RecordError, one line naming the file, the line and the column): a missing file or column, a
cell that is no number, a ragged row, a time that does not increase, a non-finite value, a time unit that
gives no accelerometer's rate, an ambiguous choice of columns, a record under 4 samples.
"""

from __future__ import annotations

import re
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core import gravity as grav
from . import checks, clocks, text
from .bag import INPUTS, Readings, read_topics
from .record import ACCEL_UNITS, AXES, FORWARD_AXES, TIME_UNITS, Record, RecordError

ACCEL_SCALE = {"m/s2": 1.0, "g": checks.G, "mg": 1e-3 * checks.G}
TIME_NAMES = re.compile(r"^(t|time|times|timestamp|time ?stamp|zeit|date|datetime|date ?time|seconds_elapsed|"
                        r"elapsed|elapsed time|sec|seconds|clock)$", re.I)
_AXIS_NAME = re.compile(r"^(?P<prefix>.*?)[ _\-]?(?P<axis>[xyz])$", re.I)
RESAMPLE_CHOICES = ("auto", "off")


@dataclass(frozen=True)
class Spec:
    """How to read one record.

    ``path`` is a bag (directory, .mcap, .db3) with ``topic``, or a text file with ``columns`` (one name or
    1-based index for a vertical channel, three for a tri-axial sensor's x, y, z; None: choose, or refuse
    and list). ``time`` names the time column (None: the one named like time). ``resample``: ``auto``,
    ``off`` or a rate [Hz] as text.
    """

    path: str
    topic: str | None = None
    columns: tuple[str, ...] | None = None
    input_type: str | None = None
    time: str | None = None
    time_unit: str = "auto"
    accel_unit: str = "auto"
    resample: str = "auto"
    forward: str = "x"

    @property
    def is_bag(self) -> bool:
        return self.topic is not None

    def describe(self) -> str:
        if self.is_bag:
            return f"{self.path} {self.topic}"
        return f"{self.path} [{','.join(self.columns)}]" if self.columns else str(self.path)


def is_bag_path(path: str | Path) -> bool:
    """Whether ``path`` names a bag (a directory, a .mcap or a .db3 file) rather than a text table."""
    p = Path(path)
    return p.is_dir() or p.suffix in (".mcap", ".db3")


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


def read(spec: Spec) -> Record:
    """The :class:`Record` of one source."""
    return read_many([spec])[0]


def topic(path: str | Path, name: str, input_type: str | None = None, **options) -> Record:
    """The record of one bag topic (``options``: the other :class:`Spec` fields, e.g. ``resample="off"``)."""
    return read(Spec(path=str(path), topic=name, input_type=input_type, **options))


def read_many(specs: list[Spec]) -> list[Record]:
    """Records of several sources; topics of one bag and columns of one text file are read in one pass."""
    for spec in specs:
        check_spec(spec)
        if spec.is_bag != is_bag_path(spec.path) and Path(spec.path).exists():
            what = "a bag: name the topic with --topic" if is_bag_path(spec.path) else \
                "a text file, not a bag: name its columns with --columns (or drop --topic)"
            raise RecordError(f"{spec.path} is {what}")
    out: dict[int, Record] = {}
    by_bag: dict[tuple, list[int]] = {}
    by_file: dict[str, list[int]] = {}
    for i, spec in enumerate(specs):
        if spec.is_bag:
            by_bag.setdefault((spec.path, spec.input_type), []).append(i)
        else:
            by_file.setdefault(spec.path, []).append(i)
    for (path, input_type), idx in by_bag.items():
        readings = read_topics(path, [specs[i].topic for i in idx], input_type)
        for i in idx:
            out[i] = _from_readings(specs[i], readings[specs[i].topic])
    for path, idx in by_file.items():
        lay = text.layout(path)
        for i in idx:
            out[i] = _from_text(specs[i], lay)
    return [out[i] for i in range(len(specs))]


# -- text files ------------------------------------------------------------------------------------------
def _time_column(spec: Spec, lay: text.Layout) -> int:
    if spec.time is not None:
        return lay.index(spec.time, "--time")
    found = [k for k, name in enumerate(lay.names) if TIME_NAMES.match(text.split_name(name)[0])]
    if not found:
        raise RecordError(f"{lay.path}: no column is named like a time (time, timestamp, t, ...): name it with "
                          f"--time; columns: {', '.join(lay.names)}")
    return found[0]


def _value_columns(spec: Spec, lay: text.Layout, time_col: int, notes: list[str]) -> list[int]:
    if spec.columns:
        cols = [lay.index(c, "--columns") for c in spec.columns]
        if time_col in cols:
            raise RecordError(f"{lay.path}: column {lay.names[time_col]!r} is the time column, not a channel")
        return cols
    candidates = [k for k in range(len(lay.names)) if k != time_col
                  and not TIME_NAMES.match(text.split_name(lay.names[k])[0])]
    if len(candidates) == 1:
        notes.append(f"channel: {lay.names[candidates[0]]} (the only column beside the time)")
        return candidates
    triple = _xyz_triple(lay, candidates)
    if triple is not None:
        notes.append(f"channels: {', '.join(lay.names[k] for k in triple)} as x, y, z (the one x/y/z triple; "
                     "--columns to choose)")
        return triple
    raise RecordError(f"{lay.path}: {len(candidates)} candidate columns and no unmistakable x/y/z triple: choose "
                      f"with --columns A (vertical) or --columns X,Y,Z; columns: "
                      f"{', '.join(lay.names[k] for k in candidates)}")


def _xyz_triple(lay: text.Layout, candidates: list[int]) -> list[int] | None:
    groups: dict[str, dict[str, int]] = {}
    for k in candidates:
        m = _AXIS_NAME.match(text.split_name(lay.names[k])[0])
        if m:
            groups.setdefault(m.group("prefix").strip().lower(), {})[m.group("axis").lower()] = k
    full = [g for g in groups.values() if len(g) == 3]
    if len(full) == 1:
        return [full[0][a] for a in AXES]
    return None


def _accel_scale(spec: Spec, lay: text.Layout, cols: list[int], values: np.ndarray,
                 notes: list[str], warnings: list[str]) -> float:
    where = f"{lay.path}"
    if spec.accel_unit != "auto":
        notes.append(f"acceleration unit: {spec.accel_unit} (as given)")
        return ACCEL_SCALE[spec.accel_unit]
    declared = {lay.units[k] for k in cols} - {None}
    declared = {u for u in declared if u in ACCEL_SCALE}
    if len(declared) > 1:
        raise RecordError(f"{where}: the chosen columns are in different units ({', '.join(sorted(declared))}): "
                          "give --accel-unit")
    if declared:
        unit = declared.pop()
        notes.append(f"acceleration unit: {unit} (from the header)")
        return ACCEL_SCALE[unit]
    some = values[::max(values.shape[0] // 10_000, 1)]  # the size of gravity needs a sample of the rows only
    level = float(np.median(np.linalg.norm(some, axis=1))) if values.shape[1] == 3 else abs(float(np.mean(some)))
    if 0.7 <= level <= 1.3:
        notes.append(f"acceleration unit: g (no unit in the header; gravity reads {level:.3g} in it)")
        return ACCEL_SCALE["g"]
    if 7.0 <= level <= 13.0:
        notes.append(f"acceleration unit: m/s2 (no unit in the header; gravity reads {level:.3g} in it)")
        return 1.0
    notes.append("acceleration unit: m/s2 (assumed: no unit in the header and no gravity to tell by; "
                 "--accel-unit to say)")
    warnings.append(f"{where}: the acceleration unit is assumed m/s^2 (the header names none and the values "
                    "carry no gravity to tell g from m/s^2): give --accel-unit")
    return 1.0


def _from_text(spec: Spec, lay: text.Layout) -> Record:
    notes: list[str] = []
    warnings: list[str] = []
    time_col = _time_column(spec, lay)
    cols = _value_columns(spec, lay, time_col, notes)
    raw_t, raw_v, iso = text.read_columns(lay, time_col, cols)
    where = f"{lay.path}"
    if raw_t.size < 4:
        raise RecordError(f"{where}: {raw_t.size} data rows; a record needs at least 4")
    bad = None if np.isfinite(raw_v.sum()) else ~np.isfinite(raw_v)  # one pass; an overflow is checked cell by cell
    if bad is not None and np.any(bad):
        row, col = (int(v) for v in np.argwhere(bad)[0])
        raise RecordError(f"{where}: line {text.data_line(lay, row)}, column {lay.names[cols[col]]!r}: the value "
                          "is not finite")
    tname = lay.names[time_col]
    if iso:
        stamps = raw_t
        notes.append(f"time: {tname}, ISO-8601 date-times (naive ones taken as UTC)")
    else:
        if raw_t.dtype.kind == "f" and not np.all(np.isfinite(raw_t)):
            row = int(np.flatnonzero(~np.isfinite(raw_t))[0])
            raise RecordError(f"{where}: line {text.data_line(lay, row)}, column {tname!r}: the time is not finite")
        declared = None if spec.time_unit == "auto" else spec.time_unit
        if declared is None and lay.units[time_col] in clocks.SCALE_S:
            declared, how = lay.units[time_col], "from the header"
        else:
            how = None
        unit, found = clocks.time_unit(raw_t, declared, f"{where}: column {tname!r}")
        notes.append(f"time: {tname} in {unit} ({how or found})")
        stamps = clocks.to_ns(raw_t, unit, overwrite=True)  # the parsed column is this record's own
    d = np.diff(stamps)
    if d.min() <= 0:
        row = int(np.flatnonzero(d <= 0)[0]) + 1
        raise RecordError(f"{where}: line {text.data_line(lay, row)}, column {tname!r}: the time "
                          f"{'repeats' if d[row - 1] == 0 else 'goes backwards'} (rows must be in time order)")
    scale = _accel_scale(spec, lay, cols, raw_v, notes, warnings)
    readings = raw_v if scale == 1.0 or len(cols) == 3 else raw_v * scale  # three axes: scaled as they are rotated
    names = [lay.names[k] for k in cols]
    source = f"{lay.path} [{','.join(names)}]"
    others = {}
    if len(cols) == 1:
        for k, name in enumerate(lay.names):
            unit = lay.units[k]
            if k not in (time_col, *cols) and (unit in ACCEL_SCALE or unit is None) and \
                    not TIME_NAMES.match(text.split_name(name)[0]):
                others[name] = k
    if len(cols) == 1:
        means = {}
        if others:
            extra = text.read_columns(lay, time_col, list(others.values()))[1] * scale
            means = dict(zip(others, extra.mean(axis=0)))
        warnings.extend(checks.single_channel_gravity(float(np.mean(readings[:, 0])), means, names[0], where))
    return _finish(spec, source, stamps, readings, names, Counter(), [], None, notes, warnings, kind="text",
                   scale=scale if len(cols) == 3 else 1.0, intervals=d)


# -- bags ------------------------------------------------------------------------------------------------
def _from_readings(spec: Spec, r: Readings) -> Record:
    notes = [f"topic {spec.topic} read as {r.input_type}"]
    if r.input_type == "imu":
        names = [f"linear_acceleration.{a}" for a in AXES]
    elif r.input_type == "accel":
        names = [f"accel.linear.{a}" for a in AXES][-r.values.shape[1]:]
        notes.append("AccelStamped: taken as gravity-free, in the chair's axes"
                     + ("; x and y are NaN (unknown) in every message: the vertical alone"
                        if r.values.shape[1] == 1 else ""))
    else:
        names = ["point.z"]
        notes.append("PointStamped: a displacement [m]")
    record = _finish(spec, f"{spec.path} {spec.topic}", r.stamps_ns, r.values, names, r.rejected, r.markers,
                     r.orientation, notes, [], gravity=r.input_type == "imu", kind=r.input_type)
    record.frame_id = r.frame_id
    return record


# -- common ----------------------------------------------------------------------------------------------
def _finish(spec: Spec, source: str, stamps: np.ndarray, readings: np.ndarray, names: list[str], rejected: Counter,
            markers: list, orientation: np.ndarray | None, notes: list[str], warnings: list[str],
            gravity: bool | None = None, kind: str = "accel", scale: float = 1.0,
            intervals: np.ndarray | None = None) -> Record:
    """Clock, resampling, gravity and checks: the steps every source shares (``intervals``: ``np.diff(stamps)``
    when the source has computed it)."""
    if stamps.size < 4:
        raise RecordError(f"{source}: {stamps.size} samples; a record needs at least 4")
    c = clocks.clock(stamps, intervals)
    notes.append(f"clock: {c.describe()}")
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
    if gravity is None:  # text columns: tri-axial readings include gravity; one channel may
        gravity = tri or abs(float(np.mean(readings[:, 0]))) > 0.5 * checks.G
    if tri and not gravity and scale != 1.0:
        readings = readings * scale
    if tri:
        if gravity:  # a sensor's readings: a dead axis is worth a word (an AccelStamped often carries z alone)
            warnings.extend(checks.constant(readings, names, source, [False, False, False]))
            up = None if orientation is None else grav.up_from_quaternions(orientation)
            axes, up = grav.align(readings, rate_hz, spec.forward, up, scale,
                                  overwrite=kind == "text")  # a text file's readings are this record's own
            tilt = grav.tilt_deg(up)
            u = np.mean(up, axis=0)
            u /= np.linalg.norm(u)
            how = "from the IMU's orientation" if orientation is not None else "estimated from the readings"
            notes.append(f"gravity {how}: up = ({u[0]:+.3f}, {u[1]:+.3f}, {u[2]:+.3f}) in the sensor's axes, "
                         f"z tilted {tilt:.1f} deg; forward = sensor {spec.forward}; gravity removed")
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
