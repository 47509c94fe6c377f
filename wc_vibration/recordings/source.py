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
from ..core.ends import turned
from . import apps, checks, clocks, text
from .bag import INPUTS, Readings, read_topics
from .record import ACCEL_UNITS, AXES, FORWARD_AXES, TIME_UNITS, VERTICAL_AXES, Record, RecordError

ACCEL_SCALE = {"m/s2": 1.0, "g": checks.G, "mg": 1e-3 * checks.G}
TIME_NAMES = re.compile(r"^(t|time|times|timestamp|time ?stamp|zeit|date|datetime|date ?time|seconds_elapsed|"
                        r"elapsed|elapsed time|sec|seconds|clock|epoc|epoch|x_value|sampletimefine)$", re.I)
_AXIS_NAME = re.compile(r"^(?P<prefix>.*?)[ _\-]?(?P<axis>[xyz])(?:[ _\-]?axis)?$", re.I)
_ACCEL_PREFIX = re.compile(r"^(a|acc|accel|acceleration|accelerometer)$|acc", re.I)
_AXIS_FIRST = re.compile(r"^(?P<prefix>.*?)(?:axis[ _\-]?)(?P<axis>[xyz])$", re.I)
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
    from .detect import kind

    return kind(path) == "bag"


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
        from .detect import kind

        what = kind(path)
        if what == "text":
            lay = text.layout(path)
        for i in idx:
            out[i] = _from_text(specs[i], lay) if what == "text" else _from_other(what, specs[i])
    return [out[i] for i in range(len(specs))]


# -- text files ------------------------------------------------------------------------------------------
def _time_column(spec: Spec, lay, plan: apps.Plan | None) -> int | None:
    """The clock's column, or None where the rows are samples at a rate (``--rate`` or the header's)."""
    if spec.time is not None:
        return lay.index(spec.time, "--time")
    if spec.rate is not None:
        return None
    if plan is not None and (plan.time is not None or plan.rate_hz is not None):
        return plan.time
    found = [k for k, name in enumerate(lay.names) if TIME_NAMES.match(text.split_name(name)[0])]
    if not found:
        raise RecordError(f"{lay.path}: no column is named like a time (time, timestamp, t, ...) and the header "
                          "states no rate: name the clock with --time COL, or give the rate with --rate HZ; columns: "
                          f"{', '.join(lay.names)}")
    return found[0]


def _value_columns(spec: Spec, lay, time_col: int | None, plan: apps.Plan | None, notes: list[str]) -> list[int]:
    if spec.columns:
        cols = [lay.index(c, "--columns") for c in spec.columns]
        if time_col in cols:
            raise RecordError(f"{lay.path}: column {lay.names[time_col]!r} is the time column, not a channel")
        return cols
    if plan is not None and plan.columns is not None:
        notes.append(f"channels: {', '.join(lay.names[k] for k in plan.columns)} as "
                     f"{'x, y, z' if len(plan.columns) == 3 else 'the vertical'} (the layout's; --columns to choose)")
        return plan.columns
    candidates = [k for k in range(len(lay.names)) if k != time_col
                  and not TIME_NAMES.match(text.split_name(lay.names[k])[0]) and not apps.is_counter(lay.names[k])]
    if len(candidates) == 1:
        notes.append(f"channel: {lay.names[candidates[0]]} (the only column beside the time)")
        return candidates
    triple = _xyz_triple(lay, candidates)
    if triple is not None:
        notes.append(f"channels: {', '.join(lay.names[k] for k in triple)} as x, y, z (the one x/y/z triple; "
                     "--columns to choose)")
        return triple
    example = ",".join(lay.names[k] for k in candidates[:3])
    raise RecordError(f"{lay.path}: {len(candidates)} candidate columns and no unmistakable x/y/z triple: choose "
                      f"with --columns A (vertical) or --columns X,Y,Z (e.g. --columns '{example}'); columns: "
                      f"{', '.join(lay.names[k] for k in candidates)}")


def _xyz_triple(lay, candidates: list[int]) -> list[int] | None:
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


def stated_scale(spec: Spec, units: list[str | None], where: str, notes: list[str],
                 app: tuple[str, str] | None = None) -> float | None:
    """The factor to m/s^2 by ``--accel-unit``, the units the file states for the chosen channels, or the app's
    (``app``: its name and unit); None where none says (:func:`gravity_scale` then tells)."""
    if spec.accel_unit != "auto":
        notes.append(f"acceleration unit: {spec.accel_unit} (as given)")
        return ACCEL_SCALE[spec.accel_unit]
    declared = {u for u in units if u in ACCEL_SCALE}
    if len(declared) > 1:
        raise RecordError(f"{where}: the chosen channels are in different units ({', '.join(sorted(declared))}): "
                          "give --accel-unit")
    if declared:
        unit = declared.pop()
        notes.append(f"acceleration unit: {unit} (from the header)")
        return ACCEL_SCALE[unit]
    if app is not None:
        notes.append(f"acceleration unit: {app[1]} ({app[0]}'s)")
        return ACCEL_SCALE[app[1]]
    return None


def gravity_scale(values: np.ndarray, where: str, notes: list[str], warnings: list[str]) -> float:
    """The factor to m/s^2 told by the size of gravity in ``values`` (N, k), where no unit is stated."""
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


def _accel_scale(spec: Spec, lay, cols: list[int], values: np.ndarray, plan: apps.Plan | None,
                 notes: list[str], warnings: list[str]) -> float:
    app = (plan.app, plan.accel_unit) if plan is not None and plan.accel_unit is not None and spec.columns is None \
        else None
    scale = stated_scale(spec, [lay.units[k] for k in cols], str(lay.path), notes, app)
    return gravity_scale(values, str(lay.path), notes, warnings) if scale is None else scale


def _ticks_ns(raw: np.ndarray, tick_s: float, wrap: int) -> np.ndarray:
    """A wrapping tick counter (N,) as ns from its first value, unwrapped."""
    d = np.diff(raw.astype(np.int64))
    d[d < 0] += wrap
    out = np.empty(raw.size, dtype=np.int64)
    out[0] = 0
    np.cumsum(d, out=out[1:])
    return np.round(out * (tick_s * 1e9)).astype(np.int64)


@dataclass
class Companion:
    """What an export holds beside linear acceleration: the gravity vector [m/s^2] (``gravity``, (M, 3)) or
    the orientation quaternions (``orientation``, (M, 4) as x, y, z, w), on its own clock ``stamps_ns`` (M,),
    and the file it came from."""

    stamps_ns: np.ndarray
    gravity: np.ndarray | None = None
    orientation: np.ndarray | None = None
    source: str = ""


def _on_stamps(companion: Companion, stamps_ns: np.ndarray) -> np.ndarray:
    """The companion's vectors (gravity or quaternions) linearly interpolated at ``stamps_ns`` (held at the ends)."""
    values = companion.gravity if companion.gravity is not None else companion.orientation
    t = (companion.stamps_ns - stamps_ns[0]).astype(np.float64)
    at = (stamps_ns - stamps_ns[0]).astype(np.float64)
    out = np.column_stack([np.interp(at, t, values[:, j]) for j in range(values.shape[1])])
    if companion.orientation is not None:
        out /= np.linalg.norm(out, axis=1, keepdims=True)
    return out


def from_table(spec: Spec, lay, companion: Companion | None = None, label: str | None = None) -> Record:
    """The record of a table laid out by the text engine (a text :class:`~.text.Layout` or a workbook's sheet):
    the app's layout if one fits (:mod:`.apps`), else the engine's rules. ``companion``: an export's gravity or
    orientation for linear acceleration; ``label``: how the source is named (default its path)."""
    notes: list[str] = []
    warnings: list[str] = []
    plan = apps.recognise(lay)
    if plan is not None:
        notes.extend(plan.notes)
    time_col = _time_column(spec, lay, plan)
    cols = _value_columns(spec, lay, time_col, plan, notes)
    raw_t, raw_v, iso = lay.read_columns(time_col, cols)
    where = label or f"{lay.path}"
    if raw_v.shape[0] < 4:
        raise RecordError(f"{where}: {raw_v.shape[0]} data rows; a record needs at least 4")
    bad = None if np.isfinite(raw_v.sum()) else ~np.isfinite(raw_v)  # one pass; an overflow is checked cell by cell
    if bad is not None and np.any(bad):
        row, col = (int(v) for v in np.argwhere(bad)[0])
        raise RecordError(f"{where}: {lay.where(row)}, column {lay.names[cols[col]]!r}: the value is not finite")
    keep = None
    if plan is not None and plan.drop_zero_rows:
        zero = ~np.any(raw_v != 0.0, axis=1)
        lead = int(np.argmax(~zero)) if not zero.all() else zero.size
        if lead:
            keep = np.arange(lead, raw_v.shape[0])
            notes.append(f"dropped the first {lead} row(s): every channel exactly 0 (the app's start)")
    if plan is not None and plan.events:
        changed = np.ones(raw_v.shape[0], dtype=bool)
        changed[1:] = np.any(raw_v[1:] != raw_v[:-1], axis=1)
        if keep is not None:
            changed[:keep[0]] = False
        notes.append(f"the accelerometer's own rows: {int(changed.sum())} of {changed.size} (the others hold its "
                     "last values while another sensor reports)")
        keep = np.flatnonzero(changed)
    if keep is not None:
        raw_v = raw_v[keep]
        raw_t = None if raw_t is None else raw_t[keep]
        if raw_v.shape[0] < 4:
            raise RecordError(f"{where}: {raw_v.shape[0]} samples after dropping held and empty rows; a record "
                              "needs at least 4")
    rate = spec.rate_hz if spec.rate is not None else (plan.rate_hz if plan is not None and time_col is None else None)
    if time_col is None:
        stamps = clocks.uniform_ns(raw_v.shape[0], rate)
        notes.append(f"time: rows at {rate:g} Hz ({'as given, --rate' if spec.rate is not None else 'the header'}"
                     f"{'; the file has no clock' if spec.rate is None else ''})")
        tname = "row"
    else:
        tname = lay.names[time_col]
        if iso:
            stamps = raw_t
            notes.append(f"time: {tname}, ISO-8601 date-times (naive ones taken as UTC)")
        elif plan is not None and plan.tick_s is not None and spec.time is None and spec.time_unit == "auto":
            if raw_t.dtype.kind not in "iu":
                raise RecordError(f"{where}: column {tname!r}: a tick counter must hold whole numbers")
            stamps = _ticks_ns(raw_t, plan.tick_s, plan.wrap)
            wraps = int(np.count_nonzero(np.diff(raw_t.astype(np.int64)) < 0))
            notes.append(f"time: {tname} in ticks of {plan.tick_s:g} s" + (f", unwrapped {wraps} time(s)" if wraps else ""))
        else:
            if raw_t.dtype.kind == "f" and not np.all(np.isfinite(raw_t)):
                row = int(np.flatnonzero(~np.isfinite(raw_t))[0])
                raise RecordError(f"{where}: {lay.where(row)}, column {tname!r}: the time is not finite")
            declared = None if spec.time_unit == "auto" else spec.time_unit
            how = None
            if declared is None and lay.units[time_col] in clocks.SCALE_S:
                declared, how = lay.units[time_col], "from the header"
            elif declared is None and plan is not None and plan.time_unit is not None and plan.time == time_col:
                declared, how = plan.time_unit, f"{plan.app}'s"
            unit, found = clocks.time_unit(raw_t, declared, f"{where}: column {tname!r}")
            notes.append(f"time: {tname} in {unit} ({how or found})")
            stamps = clocks.to_ns(raw_t, unit, overwrite=True)  # the parsed column is this record's own
    d = np.diff(stamps)
    if d.min() <= 0:
        row = int(np.flatnonzero(d <= 0)[0]) + 1
        row_in_file = row if keep is None else int(keep[row])
        raise RecordError(f"{where}: {lay.where(row_in_file)}, column {tname!r}: the time "
                          f"{'repeats' if d[row - 1] == 0 else 'goes backwards'} (rows must be in time order)")
    scale = _accel_scale(spec, lay, cols, raw_v, plan, notes, warnings)
    names = [lay.names[k] for k in cols]
    source = f"{where} [{','.join(names)}]"
    warnings.extend(checks.recorded(raw_v, scale, names, source))
    gravity = None if plan is None else {"total": True, "linear": False}.get(plan.gravity)
    orientation = None
    if len(cols) == 3 and gravity is False and companion is not None:
        on = _on_stamps(companion, stamps)
        if companion.gravity is not None:
            raw_v = raw_v * scale + on
            scale = 1.0
            notes.append(f"linear acceleration + gravity from {companion.source} (interpolated onto its clock): "
                         "the readings with gravity, aligned as a sensor's")
        else:
            orientation = on
            notes.append(f"linear acceleration turned by the orientation of {companion.source} (interpolated onto "
                         "its clock)")
        gravity = True
    readings = raw_v if scale == 1.0 or len(cols) == 3 else raw_v * scale  # three axes: scaled as they are rotated
    if len(cols) == 1:
        others = {}
        for k, name in enumerate(lay.names):
            unit = lay.units[k]
            if k not in (time_col, *cols) and (unit in ACCEL_SCALE or unit is None) and \
                    not TIME_NAMES.match(text.split_name(name)[0]) and not apps.is_counter(name):
                others[name] = k
        means = {}
        if others and time_col is not None and keep is None:
            try:
                extra = lay.read_columns(time_col, list(others.values()))[1] * scale
                means = dict(zip(others, extra.mean(axis=0)))
            except RecordError:
                means = {}
        warnings.extend(checks.single_channel_gravity(float(np.mean(readings[:, 0])), means, names[0], where))
    vertical = plan.vertical if plan is not None and plan.vertical is not None else spec.vertical
    record = _finish(spec, source, stamps, readings, names, Counter(), [], orientation, notes, warnings, kind="text",
                     gravity=gravity, scale=scale if len(cols) == 3 else 1.0, intervals=d, vertical=vertical)
    return record


def _from_text(spec: Spec, lay: text.Layout) -> Record:
    return from_table(spec, lay)


def _from_other(what: str, spec: Spec) -> Record:
    """An export (folder or zip), a TDMS, WAV or Excel file."""
    if what == "export":
        from . import exports

        return exports.read(spec, from_table)
    from . import lab

    if what == "tdms":
        return lab.read_tdms(spec)
    if what == "wav":
        return lab.read_wav(spec)
    return lab.read_excel(spec, from_table)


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
def _trim(spec: Spec, source: str, stamps: np.ndarray, readings: np.ndarray, orientation: np.ndarray | None,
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


def _finish(spec: Spec, source: str, stamps: np.ndarray, readings: np.ndarray, names: list[str], rejected: Counter,
            markers: list, orientation: np.ndarray | None, notes: list[str], warnings: list[str],
            gravity: bool | None = None, kind: str = "accel", scale: float = 1.0,
            intervals: np.ndarray | None = None, vertical: str = "z") -> Record:
    """Clock, resampling, gravity and checks: the steps every source shares (``intervals``: ``np.diff(stamps)``
    when the source has computed it; ``gravity``: whether tri-axial readings carry it, None: they tell;
    ``vertical``: the sensor axis taken as up for readings without gravity)."""
    if spec.start_s is not None or spec.end_s is not None:
        stamps, readings, orientation, markers = _trim(spec, source, stamps, readings, orientation, markers, notes)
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
