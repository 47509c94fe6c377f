"""Locating and reading the YAML files in ``config/`` (the one source of truth for the paper's values)."""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any

import yaml

from .errors import ConfigError

PACKAGE = "wc_vibration"
ENV_CONFIG_DIR = "WC_VIBRATION_CONFIG_DIR"
_MARKER = "model.yaml"


def _candidates() -> list[Path]:
    here = Path(__file__).resolve()
    found: list[Path] = []
    env = os.environ.get(ENV_CONFIG_DIR)
    if env:
        found.append(Path(env))
    # Source tree or editable install: <repo>/wc_vibration/core/config.py -> <repo>/config.
    # colcon/pip install: <prefix>/lib/pythonX.Y/site-packages/wc_vibration/core/config.py
    # -> <prefix>/share/wc_vibration/config (data_files in setup.py).
    for parent in here.parents:
        found.append(parent / "config")
        found.append(parent / "share" / PACKAGE / "config")
    return found


def config_dir() -> Path:
    """Return the directory holding ``model.yaml`` and ``cushions.yaml``.

    Looks at ``$WC_VIBRATION_CONFIG_DIR`` first, then the source tree, then every installation
    prefix above this module (``share/wc_vibration/config``).

    Raises
    ------
    ConfigError
        If no candidate directory holds ``model.yaml``.
    """
    candidates = _candidates()
    for candidate in candidates:
        if (candidate / _MARKER).is_file():
            return candidate
    raise ConfigError(
        f"cannot find the wc_vibration config directory (no {_MARKER} in "
        f"${ENV_CONFIG_DIR} or in {candidates[0] if candidates else 'any prefix'} and its parents)"
    )


def read_mapping(path: str | os.PathLike[str], error: type[Exception] = ConfigError,
                 label: str | None = None, holds: str = "a mapping") -> dict[str, Any]:
    """Read a YAML file that must hold a mapping; every failure is one ``error`` naming the file.

    Parameters
    ----------
    error : exception class
        Raised for a missing or unreadable file, invalid YAML, or a document that is not a mapping.
    label : str, optional
        How the message names the file (default: ``config file <path>``).
    holds : str
        What the mapping should be, for the message (e.g. "a mapping of topic names to QoS settings").
    """
    path = Path(path)
    label = label or f"config file {path}"
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise error(f"{label}: not found") from None
    except OSError as err:
        raise error(f"{label}: {err.strerror or err}") from None
    except yaml.YAMLError as err:
        raise error(f"{label}: not valid YAML ({str(err).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise error(f"{label}: expected {holds}, got {type(data).__name__}")
    return data


def load_yaml(name: str) -> dict[str, Any]:
    """Load one of the package's own YAML files (``model.yaml``, ``cushions.yaml``, ...) from :func:`config_dir`.

    Only the config directory is searched, never the working directory: a user's ``cushions.yaml`` in the
    folder a command runs from must not replace the package's presets. A user's file is read where a user
    names it, with :func:`read_yaml`.

    Raises
    ------
    ConfigError
        If ``name`` is not a bare file name, or the file is missing, is not valid YAML or holds no mapping.
    """
    if Path(name).name != str(name):
        raise ConfigError(f"config file name {name!r}: expected a bare file name inside the config directory "
                          "(a user's file is read with read_yaml)")
    return read_yaml(config_dir() / name)


def read_yaml(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Load a YAML mapping from ``path`` (a user's file, relative to the working directory), parsed once per
    (path, modification time, size).

    Raises
    ------
    ConfigError
        If the file is missing, is not valid YAML or does not hold a mapping.
    """
    path = Path(path)
    try:
        stat = path.stat()
    except OSError:
        return read_mapping(path)  # says what is wrong with it
    key = (str(path.resolve()), stat.st_mtime_ns, stat.st_size)
    if key not in _PARSED:
        _PARSED[key] = read_mapping(path)
    return copy.deepcopy(_PARSED[key])


#: Parsed config files by (path, modification time, size): the model's parameters are built per case in a
#: study (12 ms of YAML parsing each time, more than half of a case); a changed file is read again.
_PARSED: dict[tuple[str, int, int], dict[str, Any]] = {}
