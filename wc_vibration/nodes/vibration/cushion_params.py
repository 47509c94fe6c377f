"""Rules of the node's cushion and model parameters, free of rclpy so they test without DDS.

Parameter names: ``cushion.set`` (the presets' parameter set: ``simulation``, Table 2, or ``measured``),
``cushion.preset`` (a preset name or ``custom``), ``cushion.damping`` [N*s/m],
``cushion.stiffness`` [N/m], ``cushion.mass`` [kg], and ``model.<symbol>`` for every Table 1 value.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...core import cushions
from ...core.errors import ConfigError, ModelError
from ...core.frequency import Peak, find_peak, seat_transmissibility
from ...core.model import CUSHION_SYMBOLS, DAMPING_SYMBOLS, MASS_SYMBOLS, STIFFNESS_SYMBOLS, ModelParameters
from ...core.statespace import StateSpace, checked_statespace

CUSTOM = "custom"
PRESET = "cushion.preset"
LIBRARY = "cushion.library"
SET = "cushion.set"
CUSHION_FIELDS = {"cushion.damping": "c4", "cushion.stiffness": "k4", "cushion.mass": "m4"}
_FIELD_KEYS = {"cushion.damping": "damping", "cushion.stiffness": "stiffness", "cushion.mass": "mass"}
MODEL_SYMBOLS = tuple(s for s in MASS_SYMBOLS + DAMPING_SYMBOLS + STIFFNESS_SYMBOLS if s not in CUSHION_SYMBOLS)
MODEL_PARAMS = {f"model.{s}": s for s in MODEL_SYMBOLS}
OWNED = {PRESET, *CUSHION_FIELDS, *MODEL_PARAMS}
#: The parameters one request sets together (see :func:`resolve`), whichever service it came by.
CUSHION_GROUP = (LIBRARY, SET, PRESET, *CUSHION_FIELDS)


def library_paths(value: Any) -> list[str]:
    """The files of a ``cushion.library`` value: a path, a list of paths, or empty (none).

    Raises
    ------
    ConfigError
        If the value is neither text nor a list of text.
    """
    paths = [value] if isinstance(value, str) else list(value) if isinstance(value, (list, tuple)) else None
    if paths is None or not all(isinstance(p, str) for p in paths):
        raise ConfigError(f"{LIBRARY} {value!r} must be a path or a list of paths")
    return [p for p in paths if p]


def resolve(given: Mapping[str, Any], current: Mapping[str, Any],
            table: Mapping[str, cushions.Cushion] | None = None) -> tuple[dict[str, Any], list[str]]:
    """What one request, or a params file at start-up, sets of the cushion: the node's one rule for both.

    - A named preset sets its three values. Values given with it that differ from the preset's are ignored:
      **the preset wins** (an edited ``ros2 param dump`` that changes only the preset name gets that preset),
      and the ignored values are returned so the node can say so.
    - ``custom`` takes the values given (the others stay).
    - Values without a preset: if one differs from the value in use, the preset becomes ``custom``; values
      equal to those in use change nothing (a file just dumped, loaded again).

    Parameters
    ----------
    given
        ``{parameter name: value}`` of the request (other names pass through unchanged).
    current
        The values in use (``cushion.preset`` and the three cushion values).
    table
        The cushions by name (:func:`~wc_vibration.core.cushions.catalog`; default the presets).

    Returns
    -------
    dict, list of str
        What the request sets, and ``"name value"`` for each value the preset overrode.
    """
    out = dict(given)
    preset = given.get(PRESET)
    ignored: list[str] = []
    if isinstance(preset, str) and preset != CUSTOM:
        try:
            cushion = cushions.get(preset, table)
        except ConfigError:
            return out, ignored  # refused with the list of names by validate()
        for name, key in _FIELD_KEYS.items():
            value = getattr(cushion, key)
            if name in given and not _same(given[name], value):
                ignored.append(f"{name} {given[name]!r}")
            out[name] = value
    elif preset is None and any(name in given and not _same(given[name], current[name]) for name in CUSHION_FIELDS):
        out[PRESET] = CUSTOM
    return out, ignored


def _same(a: Any, b: Any) -> bool:
    try:
        return float(a) == float(b)
    except (TypeError, ValueError):
        return False


def preset_note(preset: str, ignored: list[str]) -> str:
    """The line that says the preset won over values given with it."""
    return (f"{PRESET} {preset!r} wins: its cushion values replace {', '.join(ignored)} given with it "
            f"(set {PRESET}: {CUSTOM} to use values of your own)")


def validate(current: Mapping[str, Any], changes: Mapping[str, Any],
             table: Mapping[str, cushions.Cushion] | None = None) -> ModelParameters:
    """The model the node would run after ``changes`` (already expanded) on top of ``current``.

    Raises
    ------
    ModelError, ConfigError
        With the reason to return to the client: an unknown preset (valid names listed), a preset
        set together with conflicting cushion values, or a value out of range (bound named).
    """
    merged = {**current, **changes}
    preset = str(merged[PRESET])
    if preset != CUSTOM:
        cushion = cushions.get(preset, table)  # UnknownCushionError lists the valid names
        for name, key in _FIELD_KEYS.items():
            if name in changes and float(changes[name]) != getattr(cushion, key):
                raise ModelError(
                    f"{PRESET} = {preset!r} conflicts with {name} = {changes[name]} "
                    f"(the preset has {getattr(cushion, key)}); set either the preset or the values"
                )
    cushion_values = {_FIELD_KEYS[name]: merged[name] for name in CUSHION_FIELDS}
    overrides = {symbol: merged[name] for name, symbol in MODEL_PARAMS.items()}
    return ModelParameters.from_config(cushion_values, overrides)


@dataclass(frozen=True)
class Candidate:
    """A model ready to be switched to: everything the switch needs, computed and checked beforehand.

    ``curve`` is T_seat (-) on ``curve_hz`` (Hz), both shape (nf,).
    """

    params: ModelParameters
    ss: StateSpace
    peak: Peak
    curve_hz: np.ndarray
    curve: np.ndarray


def build_candidate(current: Mapping[str, Any], changes: Mapping[str, Any], point: str, kind: str,
                    curve_hz: np.ndarray, table: Mapping[str, cushions.Cushion] | None = None) -> Candidate:
    """:func:`validate` the request, then build and check the model it asks for.

    Raises
    ------
    ModelError, ConfigError
        For a refused value (see :func:`validate`), a model that fails
        :func:`~wc_vibration.core.statespace.checked_statespace`, or a T_seat curve that is not finite.
    """
    params = validate(current, changes, table)
    ss = checked_statespace(params, point, kind)
    curve = seat_transmissibility(params, curve_hz)
    if not np.all(np.isfinite(curve)):
        bad = float(curve_hz[np.flatnonzero(~np.isfinite(curve))[0]])
        raise ModelError(f"the model's T_seat is not finite at {bad:g} Hz")
    peak = find_peak(params)
    if not (np.isfinite(peak.f_res_hz) and np.isfinite(peak.t_peak)):
        raise ModelError("the model's T_seat peak is not finite")
    return Candidate(params, ss, peak, curve_hz, curve)

