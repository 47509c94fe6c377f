"""The live node's ride report (``~/report``), ROS-free so that a worker process renders it: the input samples
of the record so far become a record (put on a uniform grid where the stream jittered), the page of
:mod:`.report` is made of it and written into the node's folder under a name nobody else chooses, never over
a file that is there."""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core import cushions
from ..core.errors import WcVibrationError
from ..core.files import follow_umask
from ..recordings import clocks
from ..recordings.record import Record


class ReportError(WcVibrationError):
    """A page that cannot be made or written: the reason, in one line."""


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
    hours: float = 8.0
    directory: str = ""
    name: str = "report"
    command: str = ""


def record_of(job: LivePage) -> Record:
    """The record of the node's samples: on a uniform grid at their median rate where they jittered (said)."""
    stamps, values, axes = job.stamps_ns, job.values, job.axes
    c = clocks.clock(stamps)
    notes = [f"the node's input since the record began: {stamps.size} samples", f"clock: {c.describe()}"]
    if clocks.needs_resampling(c):
        columns = values[:, None] if axes is None else np.column_stack([values, axes])
        stamps, columns = clocks.resample(stamps, columns, c.rate_hz)
        values, axes = columns[:, 0].copy(), None if axes is None else columns[:, 1:].copy()
        notes.append(f"resampled to {c.rate_hz:.6g} Hz (piecewise cubic) for the ISO figures")
    if axes is not None:
        notes.append("the three axes as the node aligned them to gravity (input.axis gravity)")
    return Record(stamps, values, axes=axes, source=job.source, notes=notes, input_type=job.input_type,
                  path=job.source, frame_id=job.frame_id)


def write_page(job: LivePage) -> str:
    """Render the page of ``job`` and write it as ``<directory>/<name>.html`` (``_2``, ``_3`` ... where that
    exists: no file is ever replaced); the path written. ReportError with the reason where it cannot be."""
    from . import report

    directory = Path(job.directory)
    try:  # the folder first: a request that cannot be written says so at once
        directory.mkdir(parents=True, exist_ok=True)
        partial = tempfile.NamedTemporaryFile("w", encoding="utf-8", dir=directory, prefix=f".{job.name}.",
                                              suffix=".partial", delete=False)
    except OSError as err:
        raise ReportError(f"{directory}: cannot write there ({err.strerror or err})") from None
    try:
        try:
            record = record_of(job)
            settings = report.Settings(hours=job.hours, cushions=job.cushions, current=job.current,
                                       point=job.point, command=job.command)
            data = report.ride(record, None, settings)
            text = report.render(data, report.figures(data))
        except WcVibrationError as err:
            raise ReportError(str(err)) from None
        with partial:
            partial.write(text)
            partial.flush()
            follow_umask(partial.fileno())  # the temporary file is 0600: the page reads as any file written
            os.fsync(partial.fileno())
        for k in range(1, 1000):
            target = directory / f"{job.name}{'' if k == 1 else f'_{k}'}.html"
            try:
                os.link(partial.name, target)  # fails where the name exists: nothing is overwritten
                return str(target)
            except FileExistsError:
                continue
        raise ReportError(f"{directory}: 999 pages named {job.name}* already")
    except OSError as err:
        raise ReportError(f"{directory}: cannot write the page ({err.strerror or err})") from None
    finally:
        partial.close()
        Path(partial.name).unlink(missing_ok=True)
