"""The seven commercial cushion presets of Table 2 and the stiffness-damping groups of Table 3."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from .config import load_yaml
from .errors import ConfigError, UnknownCushionError
from .model import ModelParameters


@dataclass(frozen=True)
class Cushion:
    """One cushion: name, label and its c4 (N*s/m), k4 (N/m) and m4 (kg)."""

    name: str
    label: str
    damping: float
    stiffness: float
    mass: float

    def as_mapping(self) -> dict[str, float]:
        """``{"damping", "stiffness", "mass"}`` as taken by :meth:`ModelParameters.from_config`."""
        return {"damping": self.damping, "stiffness": self.stiffness, "mass": self.mass}

    def parameters(self, overrides: Mapping[str, float] | None = None) -> ModelParameters:
        """Full validated model parameters with this cushion (and optional Table 1 overrides)."""
        return ModelParameters.from_config(self.as_mapping(), overrides)


def _raw() -> dict:
    data = load_yaml("cushions.yaml")
    if not isinstance(data.get("presets"), dict) or not data["presets"]:
        raise ConfigError("config/cushions.yaml must hold a non-empty 'presets' mapping")
    return data


def presets() -> dict[str, Cushion]:
    """All presets of ``config/cushions.yaml``, in file order (Table 2)."""
    out: dict[str, Cushion] = {}
    for name, entry in _raw()["presets"].items():
        try:
            out[name] = Cushion(
                name=name,
                label=str(entry.get("label", name)),
                damping=float(entry["damping"]),
                stiffness=float(entry["stiffness"]),
                mass=float(entry["mass"]),
            )
        except (KeyError, TypeError, ValueError, AttributeError) as err:
            raise ConfigError(f"cushion preset {name!r} needs numeric damping, stiffness and mass") from err
    return out


def preset_names() -> list[str]:
    """Names of the presets, in file order."""
    return list(presets())


def default_preset() -> str:
    """The preset used when none is named."""
    return str(_raw().get("default", preset_names()[0]))


def get(name: str) -> Cushion:
    """Look up a preset by name.

    Raises
    ------
    UnknownCushionError
        If ``name`` is not a preset; the message lists the valid names.
    """
    table = presets()
    try:
        return table[name]
    except KeyError:
        raise UnknownCushionError(
            f"unknown cushion {name!r}; valid: {', '.join(table)}"
        ) from None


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
