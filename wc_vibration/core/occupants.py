"""Occupants of other sizes: the paper's body model scaled to a seated mass (the rule is in config/model.yaml).

The paper models one occupant (Table 1, m5-m8 = 60.67 kg on the seat). An :class:`Occupant` scales that body
by ``s = seated mass / 60.67 kg``: its masses and every spring and damper that carries them (seat-lower torso
and inside the body) are multiplied by ``s``, so each body mode on a rigid seat keeps its natural frequency
and damping ratio and the apparent mass normalised by sitting weight is unchanged (Fairley & Griffin 1989).
The wheelchair and the cushion are not scaled.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from . import fields
from .config import load_yaml
from .errors import ConfigError
from .model import LINKS

#: First segment index of the body (lower torso); lower indices are the wheelchair and the cushion.
BODY_START = 4
#: Table 1 symbols scaled with the occupant: body masses, and every link with a body segment at one end.
BODY_SYMBOLS: tuple[str, ...] = (tuple(f"m{i + 1}" for i in range(BODY_START, 8))
                                 + tuple(f"{kind}{s}" for kind in "ck" for a, b, s in LINKS
                                         if max(a, b) >= BODY_START))
PAPER = "paper"
#: Standard gravity [m/s^2] (ISO 80000-3).
from .units import G


def _rule() -> tuple[float, tuple[float, float]]:
    raw = load_yaml("model.yaml").get("occupant") or {}
    try:
        fraction = float(raw["seated_fraction"])
        low, high = (float(v) for v in raw["seated_mass_bounds_kg"])
    except (KeyError, TypeError, ValueError) as err:
        raise ConfigError(f"config/model.yaml 'occupant' needs seated_fraction and seated_mass_bounds_kg ({err})") \
            from None
    if not 0.0 < fraction <= 1.0 or not 0.0 < low < high:
        raise ConfigError("config/model.yaml 'occupant': seated_fraction must be in (0, 1] and the bounds increasing")
    return fraction, (low, high)


def seated_mass_bounds() -> tuple[float, float]:
    """The seated masses [kg] the model takes (config/model.yaml ``occupant.seated_mass_bounds_kg``)."""
    return _rule()[1]


def reference_seated_mass() -> float:
    """m5 + m6 + m7 + m8 of Table 1 [kg]: the paper's occupant's mass on the seat."""
    masses = load_yaml("model.yaml")["masses"]
    return float(sum(masses[f"m{i + 1}"] for i in range(BODY_START, 8)))


@dataclass(frozen=True)
class Occupant:
    """An occupant: name, seated mass [kg] (the mass the model carries on the cushion) and the scale s [-]."""

    name: str
    seated_mass_kg: float
    scale: float

    @property
    def body_mass_kg(self) -> float:
        """Body mass [kg] by the seated fraction of config/model.yaml."""
        return self.seated_mass_kg / _rule()[0]

    def min_stiffness(self, max_deflection_m: float) -> float:
        """The cushion stiffness k4 [N/m] at which this occupant's seated weight compresses it by ``max_deflection_m``.

        The static deflection of the cushion is seated mass x g / k4 (the body's weight rests on the cushion in
        series); a softer cushion sinks further than the limit (it would bottom out, which the linear model
        does not show).
        """
        return min_stiffness(self.seated_mass_kg, max_deflection_m)

    def overrides(self) -> dict[str, float]:
        """Table 1 values of this occupant (``{}`` for the paper's occupant, so its model is Table 1 exactly)."""
        if self.scale == 1.0:
            return {}
        raw = load_yaml("model.yaml")
        table = {**raw["masses"], **raw["damping"], **raw["stiffness"]}
        return {symbol: float(table[symbol]) * self.scale for symbol in BODY_SYMBOLS}


def min_stiffness(seated_mass_kg: float, max_deflection_m: float) -> float:
    """Cushion stiffness k4 [N/m] that a seated mass [kg] compresses by ``max_deflection_m`` [m]: m g / d."""
    return seated_mass_kg * G / max_deflection_m


def paper() -> Occupant:
    """The paper's occupant (Table 1), s = 1."""
    return Occupant(PAPER, reference_seated_mass(), 1.0)


def occupant(name: str | None = None, body_mass_kg: float | None = None,
             seated_mass_kg: float | None = None) -> Occupant:
    """An occupant by body mass [kg] or by seated mass [kg] (exactly one of them).

    Raises
    ------
    ConfigError
        If neither or both masses are given, or the seated mass is not finite or outside the configured bounds.
    """
    fraction, (low, high) = _rule()
    if (body_mass_kg is None) == (seated_mass_kg is None):
        raise ConfigError("an occupant needs exactly one of body_mass_kg and seated_mass_kg")
    seated = float(seated_mass_kg) if seated_mass_kg is not None else float(body_mass_kg) * fraction
    given = "seated_mass_kg" if seated_mass_kg is not None else "body_mass_kg"
    value = seated_mass_kg if seated_mass_kg is not None else body_mass_kg
    if not math.isfinite(seated) or not low <= seated <= high:
        raise ConfigError(f"{given} = {value!r} gives a seated mass of {seated:g} kg, outside {low:g}-{high:g} kg")
    scale = seated / reference_seated_mass()
    if name is None:
        name = f"body_{value:g}kg" if given == "body_mass_kg" else f"seated_{value:g}kg"
    return Occupant(str(name), seated, scale)


def from_mapping(raw: str | Mapping, where: str) -> Occupant:
    """An occupant from a study file entry: ``paper`` or ``{name, body_mass_kg | seated_mass_kg}``."""
    if raw == PAPER:
        return paper()
    if not isinstance(raw, Mapping):
        raise ConfigError(f"{where}: expected 'paper' or a mapping with body_mass_kg or seated_mass_kg, got {raw!r}")
    fields.known_keys(raw, ("name", "body_mass_kg", "seated_mass_kg"), where)
    masses = {k: (None if raw.get(k) is None else fields.number(raw[k], f"{where}: {k}"))
              for k in ("body_mass_kg", "seated_mass_kg")}
    try:
        return occupant(raw.get("name"), **masses)
    except ConfigError as err:
        raise ConfigError(f"{where}: {err}") from None
