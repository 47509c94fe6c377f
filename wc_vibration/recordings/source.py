"""A record source — a bag topic, a text table's columns, an app's export, a lab file — read into a
:class:`Record`: each path by the format that claims it (:mod:`.formats`, a registry walked in order), several
sources of one path in one pass.

What every source goes through, in this order:

1. the raw readings, by its format: a bag topic's fields (:mod:`.formats.bag`: Imu linear acceleration x, y, z
   and its orientation where the messages carry one; AccelStamped accel.linear x, y, z; PointStamped point.z,
   the stamps through the node's stamp gate), the time and value columns of a table (:mod:`.table`, laid out
   by :mod:`.text`, an export's or a workbook's), a TDMS or WAV file's channels; the time converted to ns
   (:mod:`.clocks`) and the values to m/s^2 (:mod:`.units`);
2. the clock: median rate, jitter and gaps (always said); ``resample`` ``auto`` puts a jittered record on a
   uniform grid at its median rate, a number on that rate, ``off`` leaves it (ISO figures then refuse it);
3. gravity: tri-axial readings that include it (Imu topics, text columns X,Y,Z) are turned into the
   basicentric axes (:mod:`wc_vibration.core.gravity`; ``forward`` names the sensor axis closest to the
   chair's forward); one text channel that carries gravity has its low-passed value removed; AccelStamped
   and PointStamped topics are taken as they are (gravity-free, in the chair's axes);
4. checks (:mod:`.checks`): the rate against the weighting's band, constant channels, a single channel off
   the vertical.

Steps 2 to 4 are :func:`~.pipeline.finish`. Refused (RecordError, one line naming the file, the line and the
column): a missing file or column, a cell that is no number, a ragged row, a time that does not increase, a
non-finite value, a time unit that gives no accelerometer's rate, an ambiguous choice of columns, a record
under 4 samples.
"""

from __future__ import annotations

from pathlib import Path

from . import formats
from .record import Record
from .errors import RecordError
from .spec import Spec, check_spec


def read(spec: Spec) -> Record:
    """The :class:`Record` of one source."""
    return read_many([spec])[0]


def topic(path: str | Path, name: str, input_type: str | None = None, **options) -> Record:
    """The record of one bag topic (``options``: the other :class:`Spec` fields, e.g. ``resample="off"``)."""
    return read(Spec(path=str(path), topic=name, input_type=input_type, **options))


def read_many(specs: list[Spec]) -> list[Record]:
    """Records of several sources; the sources of one path are read together by its format (topics of one bag and
    columns of one text file in one pass)."""
    by_path: dict[str, list[int]] = {}
    found = {}
    for i, spec in enumerate(specs):
        check_spec(spec)
        if spec.path not in found:  # a topic names a bag, whose reader says when the path is missing
            found[spec.path] = formats.find(spec.path) if Path(spec.path).exists() or not spec.is_bag else \
                formats.get("bag")
        bag = found[spec.path].NAME == "bag"
        if spec.is_bag != bag and Path(spec.path).exists():
            what = "a bag: name the topic with --topic" if bag else \
                "a text file, not a bag: name its columns with --columns (or drop --topic)"
            raise RecordError(f"{spec.path} is {what}")
        by_path.setdefault(spec.path, []).append(i)
    out: dict[int, Record] = {}
    for path, idx in by_path.items():
        module = found[path]
        group = [specs[i] for i in idx]
        records = module.read_all(group) if hasattr(module, "read_all") else [module.read(s) for s in group]
        for i, record in zip(idx, records):
            record.reader = record.reader or module.NAME
            out[i] = record
    return [out[i] for i in range(len(specs))]
