"""Locating and reading the YAML files in ``config/`` (the one source of truth for the paper's values)."""

from __future__ import annotations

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


def load_yaml(name: str | os.PathLike[str]) -> dict[str, Any]:
    """Load a YAML mapping, either a path or a file name inside :func:`config_dir`.

    Raises
    ------
    ConfigError
        If the file is missing, is not valid YAML or does not hold a mapping.
    """
    path = Path(name)
    if not path.is_absolute() and not path.exists():
        path = config_dir() / path
    try:
        with path.open(encoding="utf-8") as stream:
            data = yaml.safe_load(stream)
    except FileNotFoundError as err:
        raise ConfigError(f"config file not found: {path}") from err
    except yaml.YAMLError as err:
        raise ConfigError(f"config file {path} is not valid YAML: {err}") from err
    if not isinstance(data, dict):
        raise ConfigError(f"config file {path} must hold a mapping, got {type(data).__name__}")
    return data
