"""Rules of the node's cushion and model parameters, free of rclpy so they test without DDS.

Parameter names: ``cushion.preset`` (a preset name or ``custom``), ``cushion.damping`` [N*s/m],
``cushion.stiffness`` [N/m], ``cushion.mass`` [kg], and ``model.<symbol>`` for every Table 1 value.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core import cushions
from ..core.errors import ConfigError, ModelError
from ..core.frequency import Peak, find_peak, seat_transmissibility
from ..core.model import CUSHION_SYMBOLS, DAMPING_SYMBOLS, MASS_SYMBOLS, STIFFNESS_SYMBOLS, ModelParameters
from ..core.statespace import StateSpace, checked_statespace

CUSTOM = "custom"
PRESET = "cushion.preset"
CUSHION_FIELDS = {"cushion.damping": "c4", "cushion.stiffness": "k4", "cushion.mass": "m4"}
_FIELD_KEYS = {"cushion.damping": "damping", "cushion.stiffness": "stiffness", "cushion.mass": "mass"}
MODEL_SYMBOLS = tuple(s for s in MASS_SYMBOLS + DAMPING_SYMBOLS + STIFFNESS_SYMBOLS if s not in CUSHION_SYMBOLS)
MODEL_PARAMS = {f"model.{s}": s for s in MODEL_SYMBOLS}
OWNED = {PRESET, *CUSHION_FIELDS, *MODEL_PARAMS}


def expand_changes(changes: Mapping[str, Any], table: Mapping[str, cushions.Cushion] | None = None) -> dict[str, Any]:
    """What a request really sets: a named preset brings its three values; a value makes it ``custom``.

    Parameters
    ----------
    changes
        ``{parameter name: new value}`` of one request (names the node does not own pass through).
    table
        The cushions by name (:func:`~wc_vibration.core.cushions.catalog`; default the presets).
    """
    out = dict(changes)
    preset = changes.get(PRESET)
    given = [name for name in CUSHION_FIELDS if name in changes]
    if preset is not None and preset != CUSTOM and not given:
        try:
            cushion = cushions.get(str(preset), table)
        except ConfigError:
            return out  # refused with the list of names by validate()
        out.update({name: getattr(cushion, key) for name, key in _FIELD_KEYS.items()})
    elif given and preset is None:
        out[PRESET] = CUSTOM
    return out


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

