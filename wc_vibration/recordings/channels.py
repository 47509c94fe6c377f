"""A lab instrument's channels, chosen and finished as a text table's columns are: what the TDMS, WAV and Excel
readers (:mod:`.formats`) share. Each format library is imported by the reader that needs it, when it runs
(:func:`open_with`)."""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from types import SimpleNamespace

from . import checks, pipeline, text
from .columns import TIME_NAMES, xyz_triple
from .record import Record
from .errors import RecordError


def pick(spec, path: Path, names: list[str], aliases: list[str] | None = None) -> list[int]:
    """Channels by ``spec.columns`` (names, aliases or 1-based indices) or the engine's default rule."""
    if spec.columns:
        out = []
        for ref in spec.columns:
            if aliases is not None and ref in aliases:
                out.append(aliases.index(ref))
            else:
                out.append(text.column_index(path, names, ref, "--columns"))
        return out
    if len(names) == 1:
        return [0]
    triple = xyz_triple(SimpleNamespace(names=names), list(range(len(names))))
    if triple is not None:
        return triple
    raise RecordError(f"{path}: {len(names)} channels and no unmistakable x/y/z triple: choose with --columns A "
                      f"(vertical) or --columns X,Y,Z; channels: {', '.join(aliases or names)}")


def finish(spec, source, stamps, readings, names, notes, warnings, scale) -> Record:
    """The record of a lab file's readings (``readings`` (N, k) in the file's unit, ``scale`` to m/s^2): the checks
    of a recorded channel, then the steps every source goes through (:func:`~.pipeline.finish`)."""
    warnings.extend(checks.recorded(readings, scale, names, source))
    if readings.shape[1] == 1:
        readings = readings * scale
        scale = 1.0
    record = pipeline.finish(spec, source, stamps, readings, names, Counter(), [], None, notes, warnings,
                             kind="text", scale=scale, vertical=spec.vertical)
    record.read_as = f"channels {','.join(names)}"
    return record


def open_with(path: Path, module: str, name: str, what: str, opener):
    """``opener(module)`` with the library imported here; RecordError naming the install, or the damage."""
    import importlib

    try:
        lib = importlib.import_module(module)
    except ImportError:
        raise RecordError(f"{path}: reading a {what} needs {name}: pip install {module} (or the package's 'lab' "
                          "extra)") from None
    try:
        return opener(lib)
    except Exception as err:  # each library raises its own errors (ValueError, struct.error ...) on a damaged file
        raise RecordError(f"{path}: not a readable {what} ({type(err).__name__}: {err})") from None


def is_time_name(name: str) -> bool:
    """Whether a channel is named like a time (time, timestamp, t, ...)."""
    return bool(TIME_NAMES.match(text.split_name(name)[0]))
