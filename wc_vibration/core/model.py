"""Parameters of the 8-DOF occupant-wheelchair model and its mass, damping and stiffness matrices.

Coordinates are the absolute vertical displacements z1..z8 (m) of :data:`SEGMENTS`, in that order.
The matrices are assembled from the coupling topology :data:`LINKS`, so they are symmetric by
construction. (The expanded matrix printed in Sec. 3.6 of the paper omits the z5-z7 and z7-z8
off-diagonal terms; it is not used.)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .config import load_yaml
from .errors import ModelError

#: Segment names, index i holds z_{i+1}.
SEGMENTS: tuple[str, ...] = (
    "front_tire",
    "rear_tire",
    "frame",
    "seat",
    "lower_torso",
    "viscera",
    "upper_torso",
    "head_neck",
)
GROUND = -1
#: (node a, node b, suffix of the spring/damper symbols); GROUND is the base.
LINKS: tuple[tuple[int, int, str], ...] = (
    (GROUND, 0, "1"),
    (GROUND, 1, "2"),
    (0, 2, "3f"),
    (1, 2, "3r"),
    (2, 3, "4"),
    (3, 4, "5"),
    (4, 5, "6"),
    (5, 6, "7"),
    (6, 7, "8"),
    (4, 6, "75"),
)
MASS_SYMBOLS: tuple[str, ...] = tuple(f"m{i}" for i in range(1, 9))
DAMPING_SYMBOLS: tuple[str, ...] = tuple(f"c{s}" for _, _, s in LINKS)
STIFFNESS_SYMBOLS: tuple[str, ...] = tuple(f"k{s}" for _, _, s in LINKS)
#: The cushion's own symbols (Table 2); all others are Table 1.
CUSHION_SYMBOLS: tuple[str, ...] = ("c4", "k4", "m4")
UNITS: dict[str, str] = {"m": "kg", "c": "N*s/m", "k": "N/m"}


@dataclass(frozen=True)
class Bounds:
    """Lower and upper bounds ``(low, high)`` of the parameters, per kind (from ``config/model.yaml``)."""

    mass_kg: tuple[float, float]
    damping_ns_per_m: tuple[float, float]
    stiffness_n_per_m: tuple[float, float]

    def for_symbol(self, symbol: str) -> tuple[float, float]:
        """``(low, high)`` of the parameter ``symbol`` (``m5``, ``c75``, ...) in its SI unit."""
        return {"m": self.mass_kg, "c": self.damping_ns_per_m, "k": self.stiffness_n_per_m}[symbol[0]]


def _pair(raw: Any) -> tuple[float, float]:
    low, high = (float(v) for v in raw)
    if not (math.isfinite(low) and math.isfinite(high) and 0.0 < low < high):
        raise ValueError(f"[{low}, {high}] is not 0 < low < high")
    return low, high


def bounds_from_config() -> Bounds:
    """The bounds of ``config/model.yaml``; ModelError if they are missing or not ``[low, high]`` pairs."""
    raw = load_yaml("model.yaml").get("bounds", {})
    try:
        return Bounds(**{f.name: _pair(raw[f.name]) for f in dataclasses.fields(Bounds)})
    except (KeyError, TypeError, ValueError) as err:
        raise ModelError(f"config/model.yaml: bounds must give [low, high] for "
                         f"{[f.name for f in dataclasses.fields(Bounds)]} ({err})") from err


def check_value(symbol: str, value: Any, bounds: Bounds) -> float:
    """Validate one parameter value and return it as ``float``.

    Raises
    ------
    ModelError
        If the value is not a finite number in [low, high]; the message names symbol, value and bound.
    """
    unit = UNITS[symbol[0]]
    if isinstance(value, bool):
        raise ModelError(f"{symbol} = {value!r} is not a number (expected {unit})")
    try:
        number = float(value)
    except (TypeError, ValueError) as err:
        raise ModelError(f"{symbol} = {value!r} is not a number (expected {unit})") from err
    low, high = bounds.for_symbol(symbol)
    if not math.isfinite(number):
        raise ModelError(f"{symbol} = {number} must be finite ({unit})")
    if number < low:
        raise ModelError(f"{symbol} = {number:g} {unit} is below the lower bound {low:g} {unit}"
                         + (" (must be > 0)" if number <= 0 else ""))
    if number > high:
        raise ModelError(f"{symbol} = {number:g} {unit} exceeds the bound {high:g} {unit}")
    return number


@dataclass(frozen=True)
class ModelParameters:
    """Every mass (kg), damping constant (N*s/m) and stiffness (N/m) of the model.

    Build with :meth:`from_config`; use :meth:`replace` for overrides. Both validate every value.
    """

    values: Mapping[str, float]
    bounds: Bounds

    def __post_init__(self) -> None:
        expected = set(MASS_SYMBOLS + DAMPING_SYMBOLS + STIFFNESS_SYMBOLS)
        missing = sorted(expected - set(self.values))
        unknown = sorted(set(self.values) - expected)
        if missing:
            raise ModelError(f"model parameters missing: {', '.join(missing)}")
        if unknown:
            raise ModelError(f"unknown model parameters: {', '.join(unknown)} (known: {', '.join(sorted(expected))})")
        checked = {s: check_value(s, v, self.bounds) for s, v in self.values.items()}
        object.__setattr__(self, "values", dict(sorted(checked.items())))

    def __getitem__(self, symbol: str) -> float:
        return self.values[symbol]

    @classmethod
    def from_config(
        cls, cushion: Mapping[str, float], overrides: Mapping[str, float] | None = None
    ) -> ModelParameters:
        """Table 1 from ``config/model.yaml`` plus a cushion (``damping``, ``stiffness``, ``mass``).

        Parameters
        ----------
        cushion
            Mapping with ``damping`` (N*s/m), ``stiffness`` (N/m) and ``mass`` (kg), e.g. a preset.
        overrides
            Optional ``{symbol: value}`` applied last (``m5``, ``k75``, ``c4``, ...).
        """
        raw = load_yaml("model.yaml")
        values: dict[str, float] = {}
        for section in ("masses", "damping", "stiffness"):
            values.update(raw.get(section) or {})
        try:
            values.update(c4=cushion["damping"], k4=cushion["stiffness"], m4=cushion["mass"])
        except KeyError as err:
            raise ModelError(f"cushion needs damping, stiffness and mass; missing {err}") from err
        values.update(overrides or {})
        return cls(values=values, bounds=bounds_from_config())

    def replace(self, **changes: float) -> ModelParameters:
        """Return a validated copy with some symbols changed (``params.replace(c4=600.0)``)."""
        return ModelParameters(values={**self.values, **changes}, bounds=self.bounds)

    @property
    def cushion(self) -> dict[str, float]:
        """The cushion's ``damping`` (N*s/m), ``stiffness`` (N/m) and ``mass`` (kg)."""
        return {"damping": self["c4"], "stiffness": self["k4"], "mass": self["m4"]}


def assemble(params: ModelParameters) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass, damping and stiffness matrices of the 8-DOF model.

    Returns
    -------
    M, C, K : ndarray, shape (8, 8)
        In kg, N*s/m and N/m, for absolute coordinates z1..z8 with the base (ground) held at rest.
        For a moving base z0 the right-hand side is ``C @ 1 * dz0/dt + K @ 1 * z0`` (the ground
        springs and dampers), see :mod:`wc_vibration.core.statespace`.
    """
    n = len(SEGMENTS)
    mass = np.diag([params[s] for s in MASS_SYMBOLS])
    damping = np.zeros((n, n))
    stiffness = np.zeros((n, n))
    for a, b, suffix in LINKS:
        for matrix, value in ((damping, params["c" + suffix]), (stiffness, params["k" + suffix])):
            add_link(matrix, a, b, value)
    return mass, damping, stiffness


def add_link(matrix: np.ndarray, a: int, b: int, value: float) -> None:
    """Add a spring or damper between nodes ``a`` and ``b`` (``GROUND`` for the base), in place."""
    matrix[b, b] += value
    if a != GROUND:
        matrix[a, a] += value
        matrix[a, b] -= value
        matrix[b, a] -= value
