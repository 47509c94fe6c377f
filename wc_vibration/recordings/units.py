"""The acceleration unit of a recording: as given, as its header states, as its app writes, or by gravity."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..core.units import ACCEL_SCALE
from .errors import RecordError

if TYPE_CHECKING:
    from .spec import Spec



def stated_scale(spec: Spec, units: list[str | None], where: str, notes: list[str],
                 app: tuple[str, str] | None = None) -> float | None:
    """The factor to m/s^2 by ``--accel-unit``, the units the file states for the chosen channels, or the app's
    (``app``: its name and unit); None where none says (:func:`gravity_scale` then tells)."""
    if spec.accel_unit != "auto":
        notes.append(f"acceleration unit: {spec.accel_unit} (as given)")
        return ACCEL_SCALE[spec.accel_unit]
    declared = {u for u in units if u in ACCEL_SCALE}
    if len(declared) > 1:
        raise RecordError(f"{where}: the chosen channels are in different units ({', '.join(sorted(declared))}): "
                          "give --accel-unit")
    if declared:
        unit = declared.pop()
        notes.append(f"acceleration unit: {unit} (from the header)")
        return ACCEL_SCALE[unit]
    if app is not None:
        notes.append(f"acceleration unit: {app[1]} ({app[0]}'s)")
        return ACCEL_SCALE[app[1]]
    return None


def gravity_scale(values: np.ndarray, where: str, notes: list[str], warnings: list[str]) -> float:
    """The factor to m/s^2 told by the size of gravity in ``values`` (N, k), where no unit is stated."""
    some = values[::max(values.shape[0] // 10_000, 1)]  # the size of gravity needs a sample of the rows only
    level = float(np.median(np.linalg.norm(some, axis=1))) if values.shape[1] == 3 else abs(float(np.mean(some)))
    if 0.7 <= level <= 1.3:
        notes.append(f"acceleration unit: g (no unit in the header; gravity reads {level:.3g} in it)")
        return ACCEL_SCALE["g"]
    if 7.0 <= level <= 13.0:
        notes.append(f"acceleration unit: m/s2 (no unit in the header; gravity reads {level:.3g} in it)")
        return 1.0
    notes.append("acceleration unit: m/s2 (assumed: no unit in the header and no gravity to tell by; "
                 "--accel-unit to say)")
    warnings.append(f"{where}: the acceleration unit is assumed m/s^2 (the header names none and the values "
                    "carry no gravity to tell g from m/s^2): give --accel-unit")
    return 1.0
