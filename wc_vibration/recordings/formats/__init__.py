"""The formats a recording comes in: one module per format family, in one registry that
:func:`wc_vibration.recordings.read` walks (as ObsPy's ``read()`` walks its waveform plugins).

A format module has ``NAME`` (what :attr:`~wc_vibration.recordings.Record.reader` says when it read a record,
unless it names itself more closely: an export's app), ``is_format(path) -> bool`` (told by the content, cheap:
a few bytes, a folder's or a zip's names; :mod:`..probe`) and ``read(spec) -> Record``; optionally
``read_all(specs) -> list[Record]`` for several specs of one path read in one pass. The first module whose
``is_format`` says yes reads the path; ``text`` comes last and takes any path.

Add a format with :func:`register` (before ``text``, or before a named one); nothing else changes. A format
module imports its library inside ``read``, so that finding a format costs no library.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from types import ModuleType

#: The built-in formats, in the order they are asked.
BUILTIN = ("bag", "export", "tdms", "wav", "excel", "text")

_registry: list[ModuleType] = []


def registry() -> list[ModuleType]:
    """The format modules in the order they are asked (the built-in ones imported on first use)."""
    if not _registry:
        _registry.extend(importlib.import_module(f".{name}", __name__) for name in BUILTIN)
    return _registry


def register(module: ModuleType, before: str | None = "text") -> None:
    """Ask ``module`` before the format named ``before`` (None: after every one); a module already registered
    under its NAME is replaced. ValueError for a module without NAME, is_format or read."""
    missing = [a for a in ("NAME", "is_format", "read") if not hasattr(module, a)]
    if missing:
        raise ValueError(f"format module {getattr(module, '__name__', module)!r} has no {', '.join(missing)}")
    formats = registry()
    formats[:] = [m for m in formats if m.NAME != module.NAME]
    names = [m.NAME for m in formats]
    formats.insert(names.index(before) if before in names else len(formats), module)


def unregister(name: str) -> None:
    """Stop asking the format ``name`` (a test's, say); the built-in ones come back with :func:`reset`."""
    registry()[:] = [m for m in registry() if m.NAME != name]


def reset() -> None:
    """The built-in formats only."""
    _registry.clear()


def find(path: str | Path) -> ModuleType:
    """The format module that reads ``path``: the first whose ``is_format`` says yes."""
    p = Path(path)
    for module in registry():
        if module.is_format(p):
            return module
    from ..errors import RecordError

    raise RecordError(f"{path}: no format reads it")  # not reached while text is registered


def get(name: str) -> ModuleType:
    """The registered format ``name`` (KeyError naming the registered ones)."""
    for module in registry():
        if module.NAME == name:
            return module
    raise KeyError(f"no format {name!r}; registered: {', '.join(m.NAME for m in registry())}")


def kind(path: str | Path) -> str:
    """The NAME of the format that reads ``path``."""
    return find(path).NAME
