"""NI TDMS files, through npTDMS (imported when a file is read).

The channels of every group; a waveform channel's ``wf_increment`` [s] is its clock and ``wf_start_time`` its
start, ``unit_string`` its unit; a channel named like a time in the same group, or ``--rate``, where there is no
``wf_increment``. Channels are chosen as columns of a text file are (``--columns`` by name, ``group/name`` or
1-based index; default the only channel or one x/y/z triple). A truncated or damaged file is refused.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import clocks, text
from ..channels import finish, is_time_name, open_with, pick
from ..probe import head
from ..record import Record
from ..errors import RecordError
from ..units import gravity_scale, stated_scale

NAME = "tdms"


def is_format(path: Path) -> bool:
    """A TDMS file (its lead-in's tag, of the file or of its index)."""
    return head(path, 4) in (b"TDSm", b"TDSh")


def read(spec) -> Record:
    """The record of a TDMS file's channels."""
    return finish(spec, *readings(spec))


def readings(spec) -> tuple:
    """(source, stamps (N,) [ns], readings (N, k) in the file's unit, channel names, notes, warnings, scale to
    m/s^2) of a TDMS file: what the record's common steps (:func:`~..channels.finish`) take."""
    import logging

    path = Path(spec.path)
    heard: list[str] = []

    class _Heard(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            heard.append(record.getMessage())

    logger = logging.getLogger("nptdms")
    handler, propagate = _Heard(logging.WARNING), logger.propagate
    logger.addHandler(handler)
    logger.propagate = False  # npTDMS's warnings become the record's, not lines on stderr
    try:
        tdms = open_with(path, "nptdms", "npTDMS", "TDMS file", lambda lib: lib.TdmsFile.read(path))
    finally:
        logger.removeHandler(handler)
        logger.propagate = propagate
    channels = [c for g in tdms.groups() for c in g.channels()
                if len(c) and c.data.dtype.kind in "fiu" and not is_time_name(c.name)]
    if not channels:
        raise RecordError(f"{path}: no numeric channel in the TDMS file")
    names = [c.name for c in channels]
    full = [f"{c.group_name}/{c.name}" for c in channels]
    picked = pick(spec, path, names, full)
    chosen = [channels[k] for k in picked]
    n = len(chosen[0])
    if any(len(c) != n for c in chosen):
        raise RecordError(f"{path}: the chosen channels differ in length ({', '.join(f'{c.name} {len(c)}' for c in chosen)})")
    if heard:  # npTDMS reads a cut file on as best it can: what it fills in is no measurement
        raise RecordError(f"{path}: a truncated or damaged TDMS file (npTDMS: {heard[0]})")
    notes = [f"TDMS: channels {', '.join(full[k] for k in picked)}"]
    warnings: list[str] = []
    props = chosen[0].properties
    increment = props.get("wf_increment")
    if spec.rate is not None:
        stamps = clocks.uniform_ns(n, spec.rate_hz)
        notes.append(f"time: samples at {spec.rate_hz:g} Hz (as given, --rate)")
    elif increment:
        step = float(increment)
        start = props.get("wf_start_time")
        offset = 0
        if start is not None:
            try:
                offset = int(np.datetime64(start, "ns").astype(np.int64))
            except (TypeError, ValueError):
                offset = 0
        stamps = clocks.uniform_ns(n, 1.0 / step, offset)
        notes.append(f"time: wf_increment {step:g} s ({1 / step:g} Hz)" + (", from wf_start_time" if offset else ""))
    else:
        group = tdms[chosen[0].group_name]
        times = [c for c in group.channels() if is_time_name(c.name) and len(c) == n]
        if not times:
            raise RecordError(f"{path}: channel {chosen[0].name!r} has no wf_increment and its group no time channel: "
                              "give the rate with --rate HZ")
        unit, how = clocks.time_unit(times[0].data, text.normal_unit(times[0].properties.get("unit_string")),
                                     f"{path}: channel {times[0].name!r}")
        stamps = clocks.to_ns(np.asarray(times[0].data), unit)
        notes.append(f"time: channel {times[0].name} in {unit} ({how})")
    readings = np.empty((n, len(chosen)), order="F")
    for j, c in enumerate(chosen):
        readings[:, j] = c.data
    source = f"{path} [{','.join(names[k] for k in picked)}]"
    if not np.isfinite(readings.sum()):
        row, col = (int(v) for v in np.argwhere(~np.isfinite(readings))[0])
        raise RecordError(f"{path}: channel {names[picked[col]]!r}, sample {row}: the value is not finite")
    units = [text.normal_unit(c.properties.get("unit_string")) for c in chosen]
    scale = stated_scale(spec, units, str(path), notes)
    if scale is None:
        scale = gravity_scale(readings, str(path), notes, warnings)
    return source, stamps, readings, [names[k] for k in picked], notes, warnings, scale
