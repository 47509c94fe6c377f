"""rosbag2 bags (a directory, an MCAP or SQLite 3 file): Imu, AccelStamped and PointStamped topics, read through
rosbags; the topics of one bag are read in one pass (:func:`read_all`).

The fields are decoded in bulk at fixed CDR offsets (:mod:`wc_vibration.bags.cdr`; MCAP chunks at the
storage's speed through :mod:`wc_vibration.bags.columns`) and cleaned exactly as the live node cleans its
input: non-finite samples and Imu messages that mark their linear acceleration absent (covariance[0] = -1) are
dropped and counted, and the stamps go through the node's stamp gate (core/timeline.py :func:`gate_record`).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ... import bags
from ...bags import cdr
from ...bags.columns import read_columns, read_raw
from ...core import inputs
from ...core.timeline import MAX_GAP_S, gate_record
from ...core.units import NS_PER_S
from ..pipeline import finish
from ..probe import is_bag
from ..record import AXES, Record
from ..errors import RecordError
from ..spec import Spec

NAME = "bag"

INPUTS = inputs.TOPIC_INPUTS
#: the input type each message type is read as when none is given
TYPE_OF = {types[0]: name for name, (types, _, _) in INPUTS.items()}
ORIENTATION = ("orientation.x", "orientation.y", "orientation.z", "orientation.w", "orientation_covariance[0]")
SEGMENT_TOPIC = "/wrc/segment"


@dataclass
class Readings:
    """One topic's clean samples: stamps [ns] (N,), fields (N, k) in the order of INPUTS, orientation
    quaternions (N, 4) as (x, y, z, w) where every kept Imu message carries one, drops by reason, markers."""

    stamps_ns: np.ndarray
    values: np.ndarray
    input_type: str
    orientation: np.ndarray | None = None
    rejected: Counter = field(default_factory=Counter)
    markers: list[tuple[int, str]] = field(default_factory=list)
    frame_id: str = ""
    jumps: list[int] = field(default_factory=list)  # the stamps [ns] each jump back went to


def input_type_of(path: str | Path, topic: str, available: dict | None = None) -> str:
    """The input type a topic is read as by default, from its message type."""
    available = available if available is not None else bags.topics(path)
    bags.check_topics(path, available, [topic], {topic: tuple(TYPE_OF)})
    return TYPE_OF[available[topic][0]]


def read_topics(path: str | Path, topics: list[str], input_type: str | None = None) -> dict[str, Readings]:
    """Clean readings of several topics of one bag, read in one pass; BagError / RecordError on bad input.

    ``input_type`` (``imu``, ``accel``, ``displacement``) applies to every topic; None reads each topic by its
    message type.
    """
    available = bags.topics(path)
    topics = list(dict.fromkeys(topics))
    if input_type is not None and input_type not in INPUTS:
        raise RecordError(f"input type {input_type!r} unknown; valid: {', '.join(INPUTS)}")
    kinds = {t: input_type or input_type_of(path, t, available) for t in topics}
    bags.check_topics(path, available, topics, {t: INPUTS[kinds[t]][0] for t in topics})
    fields = {t: list(INPUTS[kinds[t]][1]) + (["linear_acceleration_covariance[0]", *ORIENTATION]
                                               if kinds[t] == "imu" else []) for t in topics}
    columns = {}
    for topic in topics:  # MCAP at the storage's speed where it is sure to give the same numbers
        fast = read_columns(path, topic, available[topic][0], fields[topic], available[topic][1])
        if fast is not None and fast[0].size:
            columns[topic] = fast
    slow = [t for t in topics if t not in columns]
    marked = SEGMENT_TOPIC in available and SEGMENT_TOPIC not in topics
    marks = read_raw(path, SEGMENT_TOPIC, available[SEGMENT_TOPIC][1]) if marked else None
    wanted = slow + ([SEGMENT_TOPIC] if marked and marks is None else [])
    data = bags.read_topics(path, wanted, supported={t: INPUTS[kinds[t]][0] for t in slow}) if wanted else {}
    for topic in slow:
        try:
            columns[topic] = cdr.field_column(data[topic].raw, data[topic].msgtype, fields[topic])
        except cdr.CdrError as err:
            raise bags.BagError(f"{path}: topic {topic!r}: {err}") from None
    if marks is None and SEGMENT_TOPIC in data:
        marks = (data[SEGMENT_TOPIC].times_ns, data[SEGMENT_TOPIC].raw)
    markers = []
    if marks is not None:
        store = bags.typestore()
        for t, m in zip(*marks):
            markers.append((int(t), store.deserialize_cdr(m, "std_msgs/msg/String").data))
    frames = first_frame_ids(path, topics)
    return {topic: _clean(path, topic, *columns[topic], kinds[topic], markers, frames.get(topic, ""))
            for topic in topics}


def first_frame_ids(path: str | Path, topics: list[str]) -> dict[str, str]:
    """``header.frame_id`` of the first message of each of ``topics`` (one message each is read)."""
    store = bags.typestore()
    out: dict[str, str] = {}
    with bags.opened(path) as reader:
        for topic in topics:
            connections = [c for c in reader.connections if c.topic == topic]
            for connection, _, raw in reader.messages(connections=connections):
                out[topic] = str(store.deserialize_cdr(raw, connection.msgtype).header.frame_id)
                break
    return out


def _clean(path: str | Path, topic: str, stamps: np.ndarray, values: np.ndarray, input_type: str,
           markers: list[tuple[int, str]], frame_id: str = "", max_gap_s: float = MAX_GAP_S) -> Readings:
    k = len(INPUTS[input_type][1])
    u = values[:, :k]
    if input_type == "accel" and stamps.size and (np.all(np.isnan(u[:, :2])) or not np.any(u[:, :2])):
        # x and y not computed in any message (the node's and analyze's outputs: 0.0, NaN before): the vertical
        # alone; a sensor never reads exactly 0.0 on both horizontal axes throughout a record
        u = u[:, 2:3]
    rejected: Counter = Counter()
    finite = np.all(np.isfinite(u), axis=1)
    keep = finite.copy()
    orientation = None
    if input_type == "imu":
        absent = values[:, k] == inputs.NOT_GIVEN
        rejected["no_linear_acceleration"] = int(np.count_nonzero(absent))
        keep &= ~absent
        q = values[:, k + 1:k + 5]
        oriented = inputs.oriented(values[:, k + 5], q)
        if np.any(oriented & keep) and np.all(oriented[keep]):
            orientation = values[:, k + 1:k + 5]
    rejected["non_finite"] = int(np.count_nonzero(~finite))
    # the stamps through the stamp gate the live node uses (core/timeline.py): a lone stamp out of line is
    # refused, a jump back that goes on ends the record (the last timeline is kept, as the node's figures are of it)
    kept = np.flatnonzero(keep)
    gated = gate_record(stamps[kept], int(round(max_gap_s * NS_PER_S)))
    rejected.update(gated.refused)
    if gated.earlier:
        rejected["earlier_timeline"] = gated.earlier
    keep = np.zeros(stamps.size, dtype=bool)
    keep[kept[gated.keep]] = True
    if not np.any(keep):
        raise RecordError(f"{path}: topic {topic!r} has no usable samples ({dict(+rejected)})")
    return Readings(stamps[keep], u[keep], input_type, None if orientation is None else orientation[keep],
                    +rejected, markers, frame_id, list(gated.jumps))


def is_format(path: Path) -> bool:
    """A rosbag2 directory, an MCAP or SQLite 3 file (or a missing path named like one)."""
    return is_bag(path)


def read(spec: Spec) -> Record:
    """The record of one topic of a bag."""
    return read_all([spec])[0]


def read_all(specs: list[Spec]) -> list[Record]:
    """The records of several topics of one bag (``specs`` of one path), each input type's topics read in one
    pass."""
    out: dict[int, Record] = {}
    by_type: dict[str | None, list[int]] = {}
    for i, spec in enumerate(specs):
        by_type.setdefault(spec.input_type, []).append(i)
    for input_type, idx in by_type.items():
        readings = read_topics(specs[idx[0]].path, [specs[i].topic for i in idx], input_type)
        for i in idx:
            out[i] = _from_readings(specs[i], readings[specs[i].topic])
    return [out[i] for i in range(len(specs))]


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
    if r.rejected.get("earlier_timeline"):
        notes.append(f"the stamps jumped back {len(r.jumps)} time(s) and went on: the last timeline is read "
                     f"({r.rejected['earlier_timeline']} samples before it left out, as the node ends a record at a "
                     "jump back)")
    record = finish(spec, f"{spec.path} {spec.topic}", r.stamps_ns, r.values, names, r.rejected, r.markers,
                    r.orientation, notes, [], gravity=r.input_type == "imu", kind=r.input_type)
    record.frame_id, record.read_as = r.frame_id, f"topic {spec.topic}"
    return record
