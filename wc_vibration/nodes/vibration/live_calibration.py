"""The node's measured transmissibility and calibration, free of rclpy so they test without DDS.

The node pushes the measured frame (its excitation, ``input.point: frame``) and seat-pad samples into two
:class:`~wc_vibration.core.calibration.SampleWindow`; a worker thread turns snapshots of them into the
measured T_seat and, on request, a fit. Nothing here runs on the executor thread except the snapshot.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...core import calibration as cal
from ...core import cushions
from ...core.model import ModelParameters

#: Node parameter of each fit name (``damping`` -> ``cushion.damping``, ``c5`` -> ``model.c5``).
CUSHION_PARAMETERS = {"damping": "cushion.damping", "stiffness": "cushion.stiffness", "mass": "cushion.mass"}


def parameter_name(fit_name: str) -> str:
    """The node parameter that holds a fit parameter."""
    cal.symbol(fit_name)
    return CUSHION_PARAMETERS.get(fit_name, f"model.{fit_name}")


def fit_names(text: str) -> list[str]:
    """``calibration.fit`` (comma-separated names) as a list; CalibrationError for an unknown name."""
    names = [n.strip() for n in str(text).split(",") if n.strip()]
    if not names:
        raise cal.CalibrationError("calibration.fit names no parameter (e.g. 'damping,stiffness')")
    for name in names:
        cal.symbol(name)
    return names


@dataclass(frozen=True)
class Settings:
    """What a measurement or fit job needs, copied from the node's parameters when the job starts."""

    segment_s: float
    overlap: float
    fmin_hz: float
    fmax_hz: float
    min_coherence: float
    max_gap_s: float


@dataclass(frozen=True)
class Snapshot:
    """Copies of both windows: stamps [ns] and accelerations [m/s^2], each shape (N,) / (M,)."""

    frame_t: np.ndarray
    frame: np.ndarray
    seat_t: np.ndarray
    seat: np.ndarray


def measure(snapshot: Snapshot, settings: Settings, params: ModelParameters) -> tuple[cal.MeasuredCurve, dict]:
    """The measured curve of a snapshot and what /diagnostics reports of it (peak, Deviation vs ``params``)."""
    measured = cal.measured_transmissibility(
        snapshot.frame_t, snapshot.frame, snapshot.seat_t, snapshot.seat, segment_s=settings.segment_s,
        overlap=settings.overlap, band_hz=(settings.fmin_hz, settings.fmax_hz), max_gap_s=settings.max_gap_s,
        source="live")
    summary: dict[str, Any] = {"segments": measured.segments}
    peak = measured.peak(settings.fmin_hz, settings.fmax_hz, settings.min_coherence)
    summary["peak"] = peak
    try:
        summary["deviation_percent"] = cal.deviation_percent(params, measured, settings.fmin_hz, settings.fmax_hz,
                                                             settings.min_coherence)
    except cal.CalibrationError as err:
        summary["deviation_percent"] = None
        summary["note"] = str(err)
    return measured, summary


def fit(snapshot: Snapshot, settings: Settings, params: ModelParameters, names: Sequence[str],
        table: Mapping[str, cushions.Cushion]) -> cal.FitResult:
    """Fit ``names`` to the snapshot's records (every DFT bin of the frame-driven model against the seat, as
    ``wc-vibration calibrate`` fits records: no Welch resolution bias), from the current model and from every
    cushion of ``table`` (with the current Table 1 values); Deviation against the snapshot's measured curve."""
    from ...core.transfer_fit import fit_records

    measured, _ = measure(snapshot, settings, params)
    others = [params.replace(c4=c.damping, k4=c.stiffness, m4=c.mass) for c in table.values()]
    return fit_records(snapshot.frame_t, snapshot.frame, snapshot.seat_t, snapshot.seat, params,
                       start_name="current model", fit=names, fmin=settings.fmin_hz, fmax=settings.fmax_hz,
                       other_starts=others, measured=measured, min_coherence=settings.min_coherence,
                       max_gap_s=settings.max_gap_s)


def warm_up() -> None:
    """Import what a fit needs, so that the first ~/calibrate does not pay for it."""
    import scipy.optimize  # noqa: F401
    import scipy.signal  # noqa: F401


def drift_percent(first: Mapping[str, float], now: Mapping[str, float]) -> dict[str, float]:
    """Change of each fitted value against the first fit, in per cent of the first."""
    return {k: 100.0 * (now[k] / first[k] - 1.0) for k in now if k in first and first[k]}
