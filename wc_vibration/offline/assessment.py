"""The measured ISO 2631-1 assessment of one record: the one rule the ``exposure`` command and the ride report
both follow.

The vertical channel weighted as the position weights it (Wk at the seat and the feet, Wd at the backrest), its
figures, the three axes of a tri-axial record, the record's ends checked for handling (on the health-weighted
axes), and at the seat surface the Directive's day of the health axes (Annex B gives health guidance for the
seat only). A frame sensor is weighted as the seat but is no support of the body (``at_support`` False): no
comfort band, no zone, no day.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core import daily, ends
from ..core import exposure as ex
from ..core import triaxial
from ..recordings.record import Record
from .comparison import weighted


@dataclass
class Assessment:
    """What :func:`assess` found.

    Attributes
    ----------
    record : Record
    position : str
        ``seat``, ``back`` or ``feet``.
    weighting : str
        The vertical channel's weighting (``wk``, ``wd``, ...).
    k : float
        The comfort factor k of the vertical channel (1 where a weighting was given instead).
    metrics : wc_vibration.core.exposure.Exposure
        The vertical channel's figures.
    note : str or None
        Why there is no comfort band or zone (a record under a minute, no support), None where there is.
    three : dict or None
        The three axes' assessment (:func:`wc_vibration.core.triaxial.assess`) of a tri-axial record.
    weighted_axes : ndarray, shape (N, 3), or None
        The three axes weighted [m/s^2].
    checks : list of str
        What the record's ends show (:func:`wc_vibration.core.ends.handling`).
    health_axes : dict or None
        ``{axis: (k a_w, k VDV)}`` the day is made of, at the seat surface with Wk.
    day : dict or None
        The Directive's day (:func:`wc_vibration.core.daily.day`) for ``hours`` (or the times to each value).
    """

    record: Record
    position: str
    weighting: str
    k: float
    metrics: ex.Exposure
    note: str | None
    three: dict | None
    weighted_axes: np.ndarray | None
    checks: list
    health_axes: dict | None
    day: dict | None


def health_k(position: str) -> np.ndarray:
    """The health factors k of x, y, z at ``position`` (1 where it has none), shape (3,)."""
    f = triaxial.factors(position)
    return np.array([f[a].k_health or 1.0 for a in "xyz"])


def assess(record: Record, position: str = "seat", hours: float | None = None, weighting: str | None = None,
           at_support: bool = True, mtvv: str = ex.DEFAULT_MTVV, hours_said: str | None = None) -> Assessment:
    """The measured assessment of ``record`` at ``position`` (module docstring).

    ``weighting`` None: the position's (with its comfort k), else the one given (k 1). ``hours`` the daily time
    [h] (None: not given; the day then gives the times to each value); ``hours_said`` how the day names where
    the hours come from (default ``--hours``).
    """
    fs = record.rate_hz
    z = triaxial.factors(position)["z"]
    chosen = weighting or z.weighting
    k = z.k_comfort if weighting is None else 1.0
    seat = position == "seat"
    vertical = weighted(record, chosen).values
    e = ex.metrics(vertical, fs, chosen, hours if seat and at_support else None, at_support=at_support,
                   mtvv_method=mtvv)
    note = ex.assessment(e.duration_s, fs, at_support)
    three = axes_weighted = None
    if record.axes is not None:
        axes_weighted = triaxial.weighted_axes(record.axes, fs, position, record.pieces())
        three = triaxial.assess(axes_weighted, fs, position, hours, at_support=at_support, mtvv_method=mtvv)
    checks = ends.handling(vertical if axes_weighted is None else axes_weighted * health_k(position), fs,
                           record.source)
    health_axes = day = None
    if seat and chosen == "wk" and at_support:  # the Directive's day for whoever sat on it; a frame is nobody's seat
        health_axes = ({a: (v["k_health"] * v["a_w"], v["k_health"] * v["vdv"]) for a, v in three["axes"].items()}
                       if three is not None else {"z": (e.a_w, e.vdv)})
        day = daily.day([{"axes": health_axes, "duration_s": e.duration_s, "hours": hours}],
                        hours_said or ("--hours" if hours is not None else "--hours H states the day"))
    return Assessment(record, position, chosen, k, e, note, three, axes_weighted, checks, health_axes, day)
