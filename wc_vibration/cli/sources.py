"""The record source options every offline command takes, defined once.

A source is a bag with ``--topic`` (``--frame-topic`` / ``--seat-topic`` for a pair) or a text file with
``--columns`` (``--frame-columns`` / ``--seat-columns``: frame and seat often sit in one logger file with one
clock); the clock, unit and gravity options apply to every text source of the command.
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from ..recordings.record import ACCEL_UNITS, FORWARD_AXES, TIME_UNITS, VERTICAL_AXES
from .errors import CliError

if TYPE_CHECKING:
    from ..recordings import Record, Spec


def add_source_options(parser: argparse.ArgumentParser, roles: tuple[str, ...] = ("",), *, input_type: bool = True,
                       what: str = "excitation") -> None:
    """``--topic``/``--columns`` for each role (``""``, or ``frame`` and ``seat``) and the shared text options."""
    for role in roles:
        flag = f"--{role}-" if role else "--"
        label = f"{role} " if role else ""
        parser.add_argument(f"{flag}topic", dest=f"{role}_topic" if role else "topic", metavar="TOPIC",
                            help=f"{label}{what} topic of a bag (Imu: all three axes, aligned to gravity; "
                            "AccelStamped; PointStamped)")
        parser.add_argument(f"{flag}columns", dest=f"{role}_columns" if role else "columns", metavar="COLS",
                            help=f"{label}columns of a text file: one (a vertical channel) or X,Y,Z of a tri-axial "
                            "sensor, by name or 1-based index (default: the only channel, or an x/y/z triple)")
    if input_type:
        parser.add_argument("--input-type", choices=["imu", "accel", "displacement"],
                            help="how to read a bag topic (default: by its message type)")
    text = parser.add_argument_group("text files (loggers, meters, phones) and clocks")
    text.add_argument("--time", metavar="COL", help="time column by name or 1-based index (default: the column "
                      "named like time / timestamp)")
    text.add_argument("--time-unit", choices=TIME_UNITS, default="auto",
                      help="unit of a numeric time column (default auto: from the header, else from the values)")
    text.add_argument("--accel-unit", choices=ACCEL_UNITS, default="auto",
                      help="unit of the acceleration columns (default auto: from the header, else from gravity)")
    text.add_argument("--resample", default="auto", metavar="auto|HZ|off",
                      help="put a jittered clock on a uniform grid: auto (at the median rate when the jitter "
                      "exceeds 1 %%), a rate in Hz, or off")
    text.add_argument("--rate", metavar="HZ", help="sampling rate of a file whose rows have no clock (default: the "
                      "rate its header states); with a time column, the rows are taken at HZ instead")
    text.add_argument("--forward", choices=FORWARD_AXES, default="auto",
                      help="the sensor axis closest to the chair's forward direction (tri-axial sources; default "
                      "auto: x, or the axis most perpendicular to gravity where x is far from horizontal)")
    text.add_argument("--vertical", choices=VERTICAL_AXES, default="z",
                      help="the sensor axis that is up, for linear acceleration without the export's gravity or "
                      "orientation (default z: a phone lying flat, a seat pad)")
    text.add_argument("--scale", metavar="FACTOR", help="raw value to --accel-unit (WAV channels of meters and DAQs: "
                      "the calibration factor)")
    trim = parser.add_argument_group("what of the record to take")
    trim.add_argument("--start", type=_seconds, metavar="S", help="drop what comes before S seconds after the "
                      "record's first sample (the sensor being placed, the ride not started)")
    trim.add_argument("--end", type=_seconds, metavar="S", help="drop what comes after S seconds after the first "
                      "sample (the sensor picked up at the end)")
    text.add_argument("--sheet", metavar="NAME", help="the sheet of a workbook (default: the one the app's layout "
                      "names, or the only one with a time column)")


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not value >= 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number of seconds >= 0")
    return value


def spec(args: argparse.Namespace, path: str, role: str = "") -> Spec:
    """The :class:`~wc_vibration.recordings.Spec` of ``path`` for ``role`` from the parsed options."""
    from ..recordings import Spec, parse_columns

    topic = getattr(args, f"{role}_topic" if role else "topic", None)
    columns = getattr(args, f"{role}_columns" if role else "columns", None)
    flag = f"--{role}-" if role else "--"
    if topic and columns:
        raise CliError(f"give {flag}topic (a bag) or {flag}columns (a text file), not both")
    return Spec(path=str(path), topic=topic, columns=parse_columns(columns), input_type=getattr(args, "input_type", None),
                time=args.time, time_unit=args.time_unit, accel_unit=args.accel_unit, resample=args.resample,
                forward=args.forward, vertical=args.vertical, rate=args.rate, scale=args.scale, sheet=args.sheet,
                start_s=getattr(args, "start", None), end_s=getattr(args, "end", None))


#: Warnings of the records read by the running command: printed when it has finished, so that a command
#: that fails says one line only.
PENDING: list[str] = []


def records(args: argparse.Namespace, path: str, roles: tuple[str, ...] = ("",)) -> list[Record]:
    """The records of ``path`` for ``roles`` (one pass per file); their warnings are kept for :func:`flush`."""
    from ..recordings import read_many

    out = read_many([spec(args, path, role) for role in roles])
    for record in out:
        PENDING.extend(line for line in record.warnings if line not in PENDING)
    return out


def flush(print_them: bool = True) -> None:
    """Print the pending warnings on stderr (``print_them`` False: drop them) and forget them."""
    if print_them:
        for line in PENDING:
            print(f"wc-vibration: warning: {line}", file=sys.stderr)
    PENDING.clear()


def notes(record: Record) -> list[str]:
    """The record's notes as indented lines for a report (what was taken or assumed)."""
    return [f"  {line}" for line in record.notes]
