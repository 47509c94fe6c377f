"""The *measured* cushion parameter set: each cushion's c4/k4 that reproduce the paper's measured Table 4 pair.

Table 2's c4/k4 (the *simulation* set, ``config/cushions.yaml``) give the paper's simulated Table 4 columns;
the measured columns (f_res 3.12-3.48 Hz, T_peak 0.99-1.18) are another matter, ranked almost oppositely.
The rule of the measured set (``config/cushions_measured.yaml``, written by :func:`derive`):

- The occupant is Table 1's, unchanged: a shared body adjustment was tried and none is plausible
  (docs/calibration.md gives each trial: a body scaled to a 23 kg seated mass, k5 at a quarter, ...).
- Each cushion's c4 and k4 minimise ``((f - f_meas) / 0.05 Hz)^2 + ((T - T_meas) / 0.02)^2 +
  REGULARISATION^2 |log(c4, k4) - log(Table 2)|^2``: the measured pair where it is reachable, with the least
  change from Table 2 (in log space) among the values that reach it.
- c4 and k4 stay in the plausible range: within :data:`~wc_vibration.core.calibration.PLAUSIBLE_FACTOR` of
  the range of the seven Table 2 cushions. A cushion whose measured pair is out of reach there carries the
  nearest reachable values and ``reproduces_measured: false`` with the reason: never a silent number.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import scipy.optimize

from .calibration import PLAUSIBLE_FACTOR, log_bounds
from .frequency import find_peak
from .model import ModelParameters

#: The measured pair counts as reproduced within these [Hz], [-] (the issue's acceptance: 0.05 Hz, 0.02).
TOLERANCE_F_HZ = 0.05
TOLERANCE_T = 0.02
#: Weight of the log-space distance from Table 2 against the peak residuals (in tolerances): small, so that it
#: only chooses among values that reach the pair equally well.
REGULARISATION = 0.01
#: The model's peak is searched over this band [Hz] with this grid step (refined below it).
PEAK_BAND_HZ = (0.5, 20.0)
PEAK_STEP_HZ = 0.02


def _peak(params: ModelParameters) -> tuple[float, float]:
    peak = find_peak(params, PEAK_BAND_HZ[0], PEAK_BAND_HZ[1], PEAK_STEP_HZ)
    return peak.f_res_hz, peak.t_peak


def plausible_bounds(table2: Mapping[str, ModelParameters]) -> tuple[np.ndarray, np.ndarray]:
    """log (c4, k4) bounds: :data:`PLAUSIBLE_FACTOR` beyond the range of ``table2`` (name -> parameters),
    clipped to the model's own bounds."""
    c = [p["c4"] for p in table2.values()]
    k = [p["k4"] for p in table2.values()]
    lo, hi = log_bounds(next(iter(table2.values())), ["c4", "k4"])
    low = np.maximum(np.log([min(c) / PLAUSIBLE_FACTOR, min(k) / PLAUSIBLE_FACTOR]), lo)
    high = np.minimum(np.log([max(c) * PLAUSIBLE_FACTOR, max(k) * PLAUSIBLE_FACTOR]), hi)
    return low, high


def fit_cushion(f_res_hz: float, t_peak: float, table2: ModelParameters,
                starts: Mapping[str, ModelParameters]) -> dict:
    """c4 [N*s/m] and k4 [N/m] of one cushion by the rule of the module docstring.

    Parameters
    ----------
    f_res_hz, t_peak
        The measured pair [Hz], [-].
    table2
        The cushion's Table 2 model (its other values are kept).
    starts
        Every Table 2 cushion (name -> parameters): the starts tried and the plausible range.

    Returns
    -------
    dict
        ``damping``, ``stiffness``, the model's ``f_res_hz`` and ``t_peak`` with them, ``reproduces_measured``
        and, where it does not, ``reason``.
    """
    lo, hi = plausible_bounds(starts)
    x_table2 = np.log([table2["c4"], table2["k4"]])
    target = np.array([f_res_hz, t_peak])
    scale = np.array([TOLERANCE_F_HZ, TOLERANCE_T])

    def residuals(x: np.ndarray) -> np.ndarray:
        peak = np.array(_peak(table2.replace(c4=float(math.exp(x[0])), k4=float(math.exp(x[1])))))
        return np.concatenate([(peak - target) / scale, REGULARISATION * (x - x_table2)])

    best = None
    for start in [table2, *starts.values()]:
        x0 = np.clip(np.log([start["c4"], start["k4"]]), lo + 1e-9, hi - 1e-9)
        result = scipy.optimize.least_squares(residuals, x0, bounds=(lo, hi), method="trf", diff_step=1e-4,
                                              xtol=1e-10, ftol=1e-12, gtol=1e-12)
        if best is None or result.cost < best.cost:
            best = result
    damping, stiffness = (float(v) for v in np.exp(best.x))
    f_fit, t_fit = _peak(table2.replace(c4=damping, k4=stiffness))
    out = {"damping": damping, "stiffness": stiffness, "f_res_hz": f_fit, "t_peak": t_fit}
    reached = abs(f_fit - f_res_hz) <= TOLERANCE_F_HZ and abs(t_fit - t_peak) <= TOLERANCE_T
    out["reproduces_measured"] = bool(reached)
    if not reached:
        if t_peak < 1.0:
            why = (f"the measured T_peak {t_peak:g} is below 1, which no cushion reaches (T_seat(0) = 1 for every "
                   "positive cushion, so the peak is never below 1)")
        else:
            why = "the measured pair needs c4 or k4 beyond the plausible range"
        at_bound = [f"{name} {value:.4g} at the plausible bound" for name, value, x, a, b in
                    (("c4", damping, best.x[0], lo[0], hi[0]), ("k4", stiffness, best.x[1], lo[1], hi[1]))
                    if abs(x - a) < 1e-3 or abs(x - b) < 1e-3]
        out["reason"] = (f"{why}; the nearest reachable values are carried (f_res {f_fit:.2f} Hz, T_peak "
                         f"{t_fit:.3f}" + (f"; {', '.join(at_bound)}" if at_bound else "") + ")")
    return out


def derive(table2: Mapping[str, ModelParameters], measured: Mapping[str, Mapping[str, float]]) -> dict[str, dict]:
    """The measured set: :func:`fit_cushion` for every cushion of ``measured`` (name -> ``f_res_hz``,
    ``t_peak``), each from its ``table2`` model."""
    return {name: fit_cushion(float(m["f_res_hz"]), float(m["t_peak"]), table2[name], table2)
            for name, m in measured.items()}
