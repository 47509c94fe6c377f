"""The seven commercial cushion presets of Table 2, user cushion libraries, and the groups of Table 3.

A cushion library is a YAML file of the same form as ``config/cushions.yaml`` (a ``presets`` mapping of
name -> label, damping [N*s/m], stiffness [N/m], mass [kg]), each entry optionally with a ``provenance``
mapping (``wc-vibration calibrate --save`` writes one). :func:`catalog` puts the presets and any libraries
side by side; a library may not reuse a preset's name.

Two parameter sets of the seven presets (:data:`SETS`): *simulation*, Table 2 (``config/cushions.yaml``, the
paper's model as published, the default), and *measured*, the c4/k4 that reproduce Table 4's measured f_res and
T_peak (``config/cushions_measured.yaml``, the rule in :mod:`wc_vibration.core.cushion_sets`). A library's
cushions are the same in both.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from . import fields
from .config import load_yaml, read_mapping
from .files import atomic_file
from .errors import ConfigError, UnknownCushionError
from .model import ModelParameters, bounds_from_config, check_value


@dataclass(frozen=True)
class Cushion:
    """One cushion: name, label and its c4 (N*s/m), k4 (N/m) and m4 (kg)."""

    name: str
    label: str
    damping: float
    stiffness: float
    mass: float
    source: str = "config/cushions.yaml"
    provenance: Mapping[str, Any] = field(default_factory=dict, compare=False)

    def as_mapping(self) -> dict[str, float]:
        """``{"damping", "stiffness", "mass"}`` as taken by :meth:`ModelParameters.from_config`."""
        return {"damping": self.damping, "stiffness": self.stiffness, "mass": self.mass}

    def parameters(self, overrides: Mapping[str, float] | None = None) -> ModelParameters:
        """Full validated model parameters with this cushion (and optional Table 1 overrides)."""
        return ModelParameters.from_config(self.as_mapping(), overrides)


#: The cushion parameter sets, the default first: name -> the config file of its presets.
SETS = {"simulation": "cushions.yaml", "measured": "cushions_measured.yaml"}
DEFAULT_SET = "simulation"


def check_set(name: str) -> str:
    """``name`` if it is a parameter set; ConfigError listing the sets otherwise."""
    if name not in SETS:
        raise ConfigError(f"unknown cushion set {name!r}; valid: {', '.join(SETS)}")
    return name


def _raw() -> dict:
    data = load_yaml("cushions.yaml")
    if not isinstance(data.get("presets"), dict) or not data["presets"]:
        raise ConfigError("config/cushions.yaml must hold a non-empty 'presets' mapping")
    return data


def _entries(raw: Mapping, source: str) -> dict[str, Cushion]:
    out: dict[str, Cushion] = {}
    bounds = bounds_from_config()
    for name, entry in raw.items():
        try:
            values = {k: check_value(s, entry[k], bounds) for k, s in
                      (("damping", "c4"), ("stiffness", "k4"), ("mass", "m4"))}
            out[str(name)] = Cushion(name=str(name), label=str(entry.get("label", name)), source=source,
                                     provenance=dict(entry.get("provenance") or {}), **values)
        except (KeyError, TypeError, ValueError, AttributeError) as err:
            raise ConfigError(f"{source}: cushion {name!r} needs damping, stiffness and mass within the model's "
                              f"bounds ({err})") from None
    return out


def _set_source(cushion_set: str) -> str:
    """The ``source`` of the presets of ``cushion_set``: the config file they are read from."""
    return f"config/{SETS[cushion_set]}"


def set_of(cushion: Cushion) -> str | None:
    """The parameter set (:data:`SETS`) a preset comes from; None for a library's (or a calibrated) cushion."""
    return next((name for name in SETS if cushion.source == _set_source(name)), None)


def presets(cushion_set: str = DEFAULT_SET) -> dict[str, Cushion]:
    """All presets of a parameter set (:data:`SETS`), in Table 2's order."""
    table2 = _entries(_raw()["presets"], _set_source(DEFAULT_SET))
    if check_set(cushion_set) == DEFAULT_SET:
        return table2
    name = SETS[cushion_set]
    data = load_yaml(name)
    entries = _entries(data.get("presets") or {}, _set_source(cushion_set))
    missing = sorted(set(table2) - set(entries))
    if missing:
        raise ConfigError(f"config/{name} lacks cushion {missing[0]!r} of config/cushions.yaml")
    return {key: entries[key] for key in table2}


def load_library(path: str | os.PathLike[str]) -> dict[str, Cushion]:
    """The cushions of a user library file, in file order.

    Raises
    ------
    ConfigError
        For a missing or unreadable file, a file without a ``presets`` mapping, a bad entry, or a name that
        is a built-in preset.
    """
    label = f"cushion library {path}"
    data = read_mapping(path, ConfigError, label)
    entries = data.get("presets")
    if entries is None:
        entries = {}
    if not isinstance(entries, dict):
        raise ConfigError(f"{label}: 'presets' must be a mapping of cushion names")
    fields.known_keys(data, ("presets",), label)
    out = _entries(entries, str(path))
    clash = sorted(set(out) & set(presets()))
    if clash:
        raise ConfigError(f"{label}: {clash[0]!r} is a built-in preset; give the cushion another name")
    return out


def catalog(libraries: Sequence[str | os.PathLike[str]] = (), cushion_set: str = DEFAULT_SET) -> dict[str, Cushion]:
    """The presets (of ``cushion_set``) followed by the cushions of each library file; a name defined twice is
    refused."""
    out = presets(cushion_set)
    for path in libraries:
        for name, cushion in load_library(path).items():
            if name in out:
                raise ConfigError(f"cushion {name!r} of {path} is also defined in {out[name].source}")
            out[name] = cushion
    return out


def save_to_library(path: str | os.PathLike[str], cushion: Cushion, force: bool = False) -> bool:
    """Add ``cushion`` (with its provenance) to a library file, creating it; atomic. Returns True if it
    replaced an entry.

    Raises
    ------
    ConfigError
        If the name is a built-in preset, or the library already holds it and ``force`` is false.
    """
    path = Path(path)
    if cushion.name in presets():
        raise ConfigError(f"{cushion.name!r} is a built-in preset; save the cushion under another name")
    data = read_mapping(path, ConfigError, f"cushion library {path}") if path.exists() else {}
    entries = dict(data.get("presets") or {})
    if path.exists():
        load_library(path)  # refuse to extend a file that is not a valid library
    replaced = cushion.name in entries
    if replaced and not force:
        raise ConfigError(f"cushion library {path} already holds {cushion.name!r}; --force replaces it")
    entry: dict[str, Any] = {"label": cushion.label, "damping": float(cushion.damping),
                             "stiffness": float(cushion.stiffness), "mass": float(cushion.mass)}
    if cushion.provenance:
        entry["provenance"] = {k: _plain(v) for k, v in cushion.provenance.items()}
    entries[cushion.name] = entry
    text = ("# wc_vibration cushion library (the form of config/cushions.yaml); written by wc-vibration calibrate\n"
            + yaml.safe_dump({"presets": entries}, sort_keys=False))
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_file(path) as partial, open(partial, "w", encoding="utf-8") as stream:
        stream.write(text)
    return replaced


def _plain(value: Any) -> Any:
    """YAML-safe form of provenance values (numpy numbers, tuples)."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


def preset_names() -> list[str]:
    """Names of the presets, in file order."""
    return list(presets())


def default_preset() -> str:
    """The preset used when none is named."""
    return str(_raw().get("default", preset_names()[0]))


def get(name: str, table: Mapping[str, Cushion] | None = None) -> Cushion:
    """Look up a cushion by name among the presets (or in ``table``, e.g. a :func:`catalog`).

    Raises
    ------
    UnknownCushionError
        If ``name`` is not there; the message lists the valid names.
    """
    table = presets() if table is None else table
    try:
        return table[name]
    except KeyError:
        raise UnknownCushionError(
            f"unknown cushion {name!r}; valid: {', '.join(table)}"
        ) from None


def resolve(cushion: str | Cushion) -> Cushion:
    """A :class:`Cushion` as given, or the preset of that name."""
    return cushion if isinstance(cushion, Cushion) else get(cushion)


def group(damping: float, stiffness: float) -> str:
    """Table 3 dynamic group (``"i"`` .. ``"iv"``) of a cushion with c4 (N*s/m) and k4 (N/m).

    The rule is a 2x2 split on the two thresholds in ``config/cushions.yaml``: stiffness below the
    stiffness threshold is *low*, damping below the damping threshold is *low* (or *moderate* for the
    stiffer cushions, as the paper names group iii).
    """
    rule = _raw().get("groups") or {}
    try:
        k_split = float(rule["stiffness_threshold_n_per_m"])
        c_split = float(rule["damping_threshold_ns_per_m"])
        names = rule["names"]
        stiff = "high_stiffness" if stiffness >= k_split else "low_stiffness"
        if stiffness >= k_split:
            damp = "high_damping" if damping >= c_split else "moderate_damping"
        else:
            damp = "high_damping" if damping >= c_split else "low_damping"
        return str(names[f"{stiff}_{damp}"])
    except (KeyError, TypeError, ValueError) as err:
        raise ConfigError(f"config/cushions.yaml 'groups' is incomplete: {err}") from err


def in_every_set(cushion: Cushion) -> list[Cushion]:
    """The cushion as each parameter set has it: a preset (of either set) once per set, any other cushion (a
    library's, a calibrated one) as it is."""
    sources = {f"config/{file}" for file in SETS.values()}
    if cushion.source not in sources or cushion.name not in presets():
        return [cushion]
    return [presets(name)[cushion.name] for name in SETS]
