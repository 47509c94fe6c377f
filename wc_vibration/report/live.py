"""The live node's ride report (``~/report``), ROS-free so that a worker process renders it: the input samples
of the record so far become a record (put on a uniform grid where the stream jittered), the page of
:mod:`.report` is made of it and written into the node's folder under a name nobody else chooses, never over
a file that is there. Beside the page, the samples it was made of are written as a bag, ``<page>_input`` (one
MCAP file: the node's input topic, as geometry_msgs/AccelStamped — the vertical, and the gravity-aligned
horizontal axes where the node has them — or PointStamped for displacement input, stamped as the node
integrated them), and the page's command is the ``wc-vibration report`` of that bag, which gives the page's
figures again."""

from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.errors import WcVibrationError
from ..core.files import follow_umask
from ..recordings import clocks
from ..recordings.record import Record
from .errors import ReportError


@dataclass
class LivePage:
    """What the node hands the worker: the record's stamps [ns] (N,), vertical input (N,) and three axes (N, 3)
    or None, how the input drives the model, the cushion it is on, the cushions to predict, the daily hours,
    the folder and the page's name (without ``.html``), and how the page was asked for."""

    stamps_ns: np.ndarray
    values: np.ndarray
    axes: np.ndarray | None
    input_type: str
    point: str
    source: str
    frame_id: str
    current: cushions.Cushion
    cushions: list = field(default_factory=list)
    hours: float | None = None
    directory: str = ""
    name: str = "report"
    command: str = ""
    topic: str = "/excitation"
    cushion_set: str = "simulation"


def record_of(job: LivePage) -> Record:
    """The record of the node's samples: on a uniform grid at their median rate where they jittered (said)."""
    stamps, values, axes = job.stamps_ns, job.values, job.axes
    c = clocks.clock(stamps)
    notes = [f"the node's input since the record began: {stamps.size} samples", f"clock: {c.describe()}"]
    if job.command:
        notes.append(f"asked for by {job.command}")
    if clocks.needs_resampling(c):
        columns = values[:, None] if axes is None else np.column_stack([values, axes])
        stamps, columns = clocks.resample(stamps, columns, c.rate_hz)
        values, axes = columns[:, 0].copy(), None if axes is None else columns[:, 1:].copy()
        notes.append(f"resampled to {c.rate_hz:.6g} Hz (piecewise cubic) for the ISO figures")
    if axes is not None:
        notes.append("the three axes as the node aligned them to gravity (input.axis gravity)")
    return Record(stamps, values, axes=axes, source=job.source, notes=notes, input_type=job.input_type,
                  path=job.source, frame_id=job.frame_id)


def free_stem(directory: Path, name: str) -> str:
    """``name``, or ``name_2``, ``name_3`` ...: the first for which neither the page nor its input bag exists."""
    for k in range(1, 1000):
        stem = name if k == 1 else f"{name}_{k}"
        if not (directory / f"{stem}.html").exists() and not (directory / f"{stem}_input").exists():
            return stem
    raise ReportError(f"{directory}: 999 pages named {name}* already")


def write_input_bag(job: LivePage, path: Path) -> None:
    """The samples of ``job`` as a bag at ``path`` (which must not exist): one topic, ``job.topic``, at the
    samples' stamps [ns]."""
    from ..bags.cdr import StampedEncoder
    from ..bags.io import BagWriter, qos_profile

    if job.input_type == "displacement":
        msgtype, columns = "geometry_msgs/msg/PointStamped", {"point.z": job.values}
    else:
        msgtype, columns = "geometry_msgs/msg/AccelStamped", {"accel.linear.z": job.values}
        if job.axes is not None:
            columns.update({"accel.linear.x": job.axes[:, 0], "accel.linear.y": job.axes[:, 1]})
    writer = BagWriter(path, "mcap")
    try:
        writer.add(job.topic, msgtype, qos_profile(reliable=False, depth=100))
        encoder = StampedEncoder(msgtype, job.frame_id)
        stamps = np.asarray(job.stamps_ns, dtype=np.int64)
        writer.write_block(job.topic, stamps, encoder.encode_block(stamps, columns))
        writer.close()
    except BaseException:
        writer.abort()
        raise


def reproduce_command(job: LivePage, bag: Path, page: Path) -> str:
    """The ``wc-vibration report`` command that makes the page of ``job`` again from its input bag."""
    import shlex

    names = [c.name for c in job.cushions]
    words = ["wc-vibration", "report", str(bag), "--topic", job.topic, "--input-type",
             "displacement" if job.input_type == "displacement" else "accel", "--point", job.point,
             "--cushions", *names, *([] if job.hours is None else ["--hours", f"{job.hours:g}"]),
             "--cushion-set", job.cushion_set]
    if job.current.name != "custom":
        words += ["--current", job.current.name]
    words += ["--out", str(page)]
    return " ".join(shlex.quote(w) for w in words)


def write_page(job: LivePage) -> str:
    """Render the page of ``job`` and write it as ``<directory>/<name>.html`` (``_2``, ``_3`` ... where that
    exists: no file is ever replaced), its input bag beside it (``<name>_input``); the page's path.
    ReportError with the reason where it cannot be."""
    from ..offline import report
    from .page import figures, render

    directory = Path(job.directory)
    try:  # the folder first: a request that cannot be written says so at once
        directory.mkdir(parents=True, exist_ok=True)
        partial = tempfile.NamedTemporaryFile("w", encoding="utf-8", dir=directory, prefix=f".{job.name}.",
                                              suffix=".partial", delete=False)
    except OSError as err:
        raise ReportError(f"{directory}: cannot write there ({err.strerror or err})") from None
    try:
        stem = free_stem(directory, job.name)
        bag, page = directory / f"{stem}_input", directory / f"{stem}.html"
        command = reproduce_command(job, bag, page)
        if job.current.name == "custom":
            command += "  # the node's custom cushion: save it to a library and give --current with it"
        try:
            record = record_of(job)
            settings = report.Settings(hours=job.hours, cushions=job.cushions, current=job.current,
                                       point=job.point, command=command, cushion_set=job.cushion_set)
            data = report.ride(record, None, settings)
            text = render(data, figures(data))
        except WcVibrationError as err:
            raise ReportError(str(err)) from None
        with partial:
            partial.write(text)
            partial.flush()
            follow_umask(partial.fileno())  # the temporary file is 0600: the page reads as any file written
            os.fsync(partial.fileno())
        try:  # the page's input once the page is made; neither is left without the other
            write_input_bag(job, bag)
        except WcVibrationError as err:
            raise ReportError(f"{bag}: the page's input cannot be written ({err})") from None
        try:
            os.link(partial.name, page)  # fails where the name exists: nothing is overwritten
        except OSError as err:
            shutil.rmtree(bag, ignore_errors=True)
            if isinstance(err, FileExistsError):
                raise ReportError(f"{page}: written by another process meanwhile; ask again") from None
            raise
        return str(page)
    except OSError as err:
        raise ReportError(f"{directory}: cannot write the page ({err.strerror or err})") from None
    finally:
        partial.close()
        Path(partial.name).unlink(missing_ok=True)
