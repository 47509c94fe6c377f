"""The layouts of apps' and instruments' text exports, each described to the one text engine (:mod:`.text`).

A :class:`Plan` says how to read a table the engine has laid out (:class:`~.text.Layout`): which column is
the clock and in what unit (or the rate a header states where there is no clock), which columns are the
acceleration's x, y, z and in what unit, whether the readings carry gravity, and which rows are the
sensor's own. :func:`recognise` tries each known layout on the header (and the file's name, where the app
names its files by sensor) and returns the first that fits, or a plan from the rate a header block states,
or None: the engine's general rules (a column named like a time, the only channel or one x/y/z triple).

Layouts, from the makers' documentation and published files (docs/recordings.md has the table):

- **Sensor Logger**: ``time`` (ns since the epoch), ``seconds_elapsed``, ``z, y, x`` [m/s^2];
  ``Accelerometer.csv`` is linear acceleration, ``TotalAcceleration.csv`` carries gravity, ``Gravity.csv`` is
  gravity alone; a first row of zeros is dropped.
- **phyphox**: ``Time (s)`` and ``Acceleration x (m/s^2)`` (or ``Linear Acceleration x``, or newer ``X (m/s^2)``)
  with ``Absolute acceleration``; "Linear Acceleration" and "without g" files carry no gravity.
- **Physics Toolbox Sensor Suite**: ``time, gFx, gFy, gFz`` (g-force [g], gravity included) among other
  sensors' columns; a multi-record file writes a row per sensor event, holding the other sensors' last
  values: the accelerometer's own rows are those where its values change.
- **MbientLab MetaWear / MetaBase**: ``epoc (ms)``, ``timestamp (-0500)`` (a wall-clock string), ``elapsed (s)``,
  ``x-axis (g)`` ...: the epoch clock is read, the other two are not.
- **Shimmer Consensys**: ``sep=`` line, names like ``Shimmer_XXXX_Accel_LN_X_CAL``, a ``CAL``/``RAW`` row and
  a unit row; the Unix timestamp [ms] and the low-noise accelerometer (else the wide-range one).
- **Xsens MT Manager**: ``//`` header lines with the update rate, ``PacketCounter``, ``SampleTimeFine``
  (ticks of 1e-4 s, wrapping at 2^32), ``Acc_X`` ... [m/s^2, gravity included]; ``FreeAcc_*`` (gravity
  removed, in the earth frame, z up) where no ``Acc_*`` is exported.
- **A rate in the header**, no clock: ``data_rate = 2000.0 Hz``, ``Sample rate: 1000 Hz``, ``Update Rate:
  100Hz``, LabVIEW LVM's ``Delta_X``; a counter column (``count``, ``index``, ``sample``) is no channel.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from .errors import RecordError
from .text import Layout, split_name

#: Columns that count samples: no clock (unless a rate makes them one) and never a channel.
COUNTER_NAMES = re.compile(r"^(count|counter|index|idx|sample|samples|sample ?no|sample ?number|n|no|nr|#|"
                           r"packetcounter|packet ?counter|seq|sequence)$", re.I)
_RATE = re.compile(r"(?:data[ _]?rate|sample[ _]?rate|sampling[ _]?(?:rate|frequency)|update[ _]?rate|"
                   r"output[ _]?data[ _]?rate|odr|fs)\s*[:=]?\s*([0-9]+(?:\.[0-9]*)?(?:e[+-]?\d+)?)\s*(k?hz)",
                   re.I)
_DELTA_X = re.compile(r"^delta_x\s+([0-9.]+(?:e[+-]?\d+)?)", re.I)
XSENS_TICK_S = 1e-4
XSENS_WRAP = 2 ** 32
XSENS_COUNTER_WRAP = 2 ** 16


@dataclass
class Plan:
    """How to read one text table (see the module's docstring); fields left None are the engine's to decide.

    ``time``: the clock's column; ``time_unit``: its unit; ``tick_s`` / ``wrap``: a counter of ticks of
    ``tick_s`` seconds that wraps at ``wrap``; ``rate_hz``: the rate a header states (rows are samples at it);
    ``columns``: the acceleration's x, y, z (or one vertical) columns; ``accel_unit``; ``gravity``: ``total``
    (the readings carry it), ``linear`` (they do not) or None (the readings tell); ``events``: keep only the
    rows where the channels change (held values of a multi-record file); ``drop_zero_rows``: drop leading
    rows whose channels are all exactly zero; ``vertical``: the sensor axis that is up where the layout
    knows it (``FreeAcc`` is in the earth frame).
    """

    app: str
    time: int | None = None
    time_unit: str | None = None
    tick_s: float | None = None
    wrap: int | None = None
    rate_hz: float | None = None
    columns: list[int] | None = None
    accel_unit: str | None = None
    gravity: str | None = None
    events: bool = False
    drop_zero_rows: bool = False
    vertical: str | None = None
    notes: list[str] = field(default_factory=list)


def _find(lay: Layout, pattern: str) -> int | None:
    rx = re.compile(pattern, re.I)
    found = [k for k, name in enumerate(lay.names) if rx.search(name)]
    return found[0] if found else None


def _triple(lay: Layout, pattern: str) -> list[int] | None:
    """The x, y, z columns whose names match ``pattern`` with ``{a}`` standing for the axis letter."""
    cols = [_find(lay, pattern.format(a=a)) for a in "xyz"]
    return None if None in cols else cols  # type: ignore[return-value]


def stated_rate(lay: Layout) -> tuple[float, str] | None:
    """(rate [Hz], the line stating it) from the header block, or None."""
    for line in lay.preamble:
        m = _DELTA_X.match(line)
        if m and float(m.group(1)) > 0:
            return 1.0 / float(m.group(1)), line
        m = _RATE.search(line)
        if m and float(m.group(1)) > 0:
            return float(m.group(1)) * (1e3 if m.group(2).lower() == "khz" else 1.0), line
    return None


def _sensor_logger(lay: Layout) -> Plan | None:
    names = [n.lower() for n in lay.names]
    if names[:2] != ["time", "seconds_elapsed"] or not {"x", "y", "z"} <= set(names):
        return None
    stem = lay.stem.lower()
    if stem == "gravity":
        raise RecordError(f"{lay.path}: Sensor Logger's gravity vector, no vibration: read TotalAcceleration.csv, "
                          "or Accelerometer.csv (linear), or the whole export's folder or zip")
    gravity = {"accelerometer": "linear", "totalacceleration": "total"}.get(stem)
    plan = Plan("Sensor Logger", time=0, columns=[names.index(a) for a in "xyz"],
                accel_unit="m/s2", gravity=gravity, drop_zero_rows=True)
    plan.notes.append("layout: Sensor Logger (time in ns since the epoch; axes in the order z, y, x"
                      + ("; Accelerometer.csv is linear acceleration" if gravity == "linear" else "") + ")")
    return plan


def _phyphox(lay: Layout) -> Plan | None:
    base0, unit0 = split_name(lay.names[0])
    if base0.lower() != "time" or unit0 != "s" or "(m/s^2)" not in " ".join(lay.names):
        return None
    cols = (_triple(lay, r"^linear acceleration {a}\b") or _triple(lay, r"^acceleration {a}\b")
            or _triple(lay, r"^{a} \(m/s\^2\)"))
    if cols is None:
        return None
    linear = (lay.names[cols[0]].lower().startswith("linear")
              or any(w in lay.stem.lower() for w in ("linear", "without g")))
    plan = Plan("phyphox", time=0, time_unit="s", columns=cols, accel_unit="m/s2",
                gravity="linear" if linear else None)
    plan.notes.append("layout: phyphox" + (" (linear acceleration: no gravity in it)" if linear else ""))
    return plan


def _physics_toolbox(lay: Layout) -> Plan | None:
    cols = [lay.names.index(n) for n in ("gFx", "gFy", "gFz") if n in lay.names]
    t = _find(lay, r"^time$")
    if len(cols) != 3 or t is None:
        return None
    multi = len(lay.names) > 4
    plan = Plan("Physics Toolbox Sensor Suite", time=t, columns=cols, accel_unit="g", gravity="total", events=multi)
    plan.notes.append("layout: Physics Toolbox Sensor Suite (g-force gFx, gFy, gFz in g, gravity included"
                      + ("; multi-record: the accelerometer's own rows, where its values change" if multi else "")
                      + ")")
    return plan


def _metawear(lay: Layout) -> Plan | None:
    t = _find(lay, r"^epoc(h)? \(ms\)$")
    cols = _triple(lay, r"^{a}-axis")
    if t is None or cols is None:
        return None
    plan = Plan("MetaWear", time=t, time_unit="ms", columns=cols)
    others = [lay.names[k] for k in range(len(lay.names)) if k != t and k not in cols]
    plan.notes.append(f"layout: MbientLab MetaWear/MetaBase (clock {lay.names[t]}, the sensor's time since the epoch"
                      + (f"; not read: {', '.join(others)}" if others else "") + ")")
    return plan


def _shimmer(lay: Layout) -> Plan | None:
    if not any("shimmer" in n.lower() or n.endswith("_CAL") for n in lay.names):
        return None
    cols = None
    for kind in ("Accel_LN_", "Accel_WR_", "Accel_"):
        cols = _triple(lay, kind + r"{a}(_CAL)?$")
        if cols is not None:
            break
    if cols is None:
        return None
    t = _find(lay, r"Timestamp(Sync)?_Unix_CAL$")
    if t is None:
        t = _find(lay, r"Timestamp(Sync)?_CAL$")
    plan = Plan("Shimmer Consensys", time=t, columns=cols, gravity="total")
    plan.notes.append(f"layout: Shimmer Consensys (accelerometer {lay.names[cols[0]].rsplit('_', 2)[0]}_*"
                      + (f", clock {lay.names[t]}" if t is not None else "") + ")")
    return plan


def _xsens(lay: Layout) -> Plan | None:
    cols = _triple(lay, r"^Acc_{a}$")
    free = cols is None
    if free:
        cols = _triple(lay, r"^FreeAcc_{a}$")
    if cols is None:
        return None
    plan = Plan("Xsens MT Manager", columns=cols, accel_unit="m/s2", gravity="linear" if free else "total",
                vertical="z" if free else None)
    fine = _find(lay, r"^SampleTimeFine$")
    counter = _find(lay, r"^PacketCounter$")
    rate = stated_rate(lay)
    if fine is not None:
        plan.time, plan.tick_s, plan.wrap = fine, XSENS_TICK_S, XSENS_WRAP
        clock = "SampleTimeFine (ticks of 1e-4 s)"
    elif counter is not None and rate is not None:
        plan.time, plan.tick_s, plan.wrap = counter, 1.0 / rate[0], XSENS_COUNTER_WRAP
        clock = f"PacketCounter at the stated {rate[0]:g} Hz"
    elif rate is not None:
        plan.rate_hz = rate[0]
        clock = f"rows at the stated {rate[0]:g} Hz"
    else:
        clock = "the engine's"
    plan.notes.append(f"layout: Xsens MT Manager (clock {clock}; "
                      + ("FreeAcc: gravity removed, earth frame, z up)" if free else "Acc_X, Acc_Y, Acc_Z, gravity included)"))
    return plan


_LAYOUTS = (_shimmer, _xsens, _physics_toolbox, _metawear, _sensor_logger, _phyphox)


def recognise(lay: Layout) -> Plan | None:
    """The :class:`Plan` of the first known layout ``lay`` fits, or of a rate its header states; else None."""
    for describe in _LAYOUTS:
        plan = describe(lay)
        if plan is not None:
            return plan
    rate = stated_rate(lay)
    if rate is not None:
        plan = Plan("stated rate", rate_hz=rate[0])
        plan.notes.append(f"rate {rate[0]:g} Hz as the header states it ({rate[1][:60]!r})")
        return plan
    return None


def is_counter(name: str) -> bool:
    """Whether a column named ``name`` counts samples (no channel)."""
    return bool(COUNTER_NAMES.match(split_name(name)[0].strip()))
