"""ISO 2631-1 on three axes, as a human-vibration meter reports it: per-axis figures, the point vibration total
value, the total VDV and the health assessment on the dominant axis.

The weightings and multiplying factors of each axis at each position (``seat``, ``back``, ``feet``) come from
``config/iso2631.yaml``, with the clauses they come from. Per axis: the acceleration weighted exactly
(:func:`wc_vibration.core.weighting.apply_exact`, mean removed), then a_w, VDV, MTVV, crest factor and peak
(:func:`wc_vibration.core.exposure.metrics`). Totals:

- comfort: a_v = sqrt(sum (k_comfort a_w)^2), compared with the Annex C bands; total VDV = (sum (k VDV)^4)^1/4;
- health (seat only): the axis of the highest k_health a_w is assessed by the Annex B rules on k a_w and
  k VDV; when another axis is comparable (``comparable_fraction`` of it) the vector sum of the k-weighted
  axes is assessed too, as the standard allows.

Axes are the basicentric x (fore-aft), y (lateral), z (vertical) of a record aligned to gravity
(:mod:`wc_vibration.core.gravity`), not a sensor's. numpy/scipy only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from . import exposure as ex
from . import exposure_live as live
from . import weighting as wt
from .config import load_yaml
from .errors import ConfigError, InputError

AXES = ("x", "y", "z")
POSITIONS = ("seat", "back", "feet")


@dataclass(frozen=True)
class AxisFactors:
    """One axis at one position: its weighting and multiplying factors (None: no health factor there)."""

    weighting: str
    k_health: float | None
    k_comfort: float


def factors(position: str = "seat") -> dict[str, AxisFactors]:
    """The weighting and k factors of x, y, z at ``position`` (config/iso2631.yaml)."""
    raw = load_yaml("iso2631.yaml")["positions"]
    if position not in raw:
        raise InputError(f"position {position!r} unknown; valid: {', '.join(raw)}")
    out = {}
    for axis in AXES:
        entry = raw[position][axis]
        wt.get(entry["weighting"])
        if entry["k_comfort"] is None or entry["k_comfort"] <= 0:
            raise ConfigError(f"config/iso2631.yaml: positions.{position}.{axis}.k_comfort must be > 0")
        out[axis] = AxisFactors(entry["weighting"], entry["k_health"], float(entry["k_comfort"]))
    return out


def comparable_fraction() -> float:
    """Fraction of the dominant k a_w from which another axis counts as comparable (config/iso2631.yaml)."""
    return float(load_yaml("iso2631.yaml")["comparable_fraction"])


def weighted_axes(axes: np.ndarray, fs_hz: float, position: str = "seat",
                  pieces: Sequence[slice] | None = None) -> np.ndarray:
    """Each axis of ``axes`` (N, 3) weighted exactly with its position's weighting, mean removed per piece
    (``pieces``: runs between gaps, default the whole record); shape (N, 3)."""
    a = np.asarray(axes, dtype=float)
    if a.ndim != 2 or a.shape[1] != 3:
        raise InputError(f"three axes must have shape (N, 3), got {a.shape}")
    out = np.empty_like(a)
    for j, axis in enumerate(AXES):
        w = factors(position)[axis].weighting
        for part in pieces or [slice(0, a.shape[0])]:
            x = a[part, j]
            out[part, j] = wt.apply_exact(w, x - np.mean(x), fs_hz) if x.size > 1 else 0.0
    return out


def assess(weighted: np.ndarray, fs_hz: float, position: str = "seat", daily_hours: float | None = None,
           at_support: bool = True, mtvv_method: str = ex.DEFAULT_MTVV) -> dict:
    """Per-axis figures and totals of already weighted axes ``weighted`` (N, 3) at ``position``.

    Returns a dict: ``axes`` {x|y|z: {weighting, k_health, k_comfort, a_w, vdv, mtvv, crest_factor, peak}},
    ``vector_sum`` {a_v, vdv, comfort}, and for the seat with ``daily_hours`` ``health`` {axis, k_a_w, k_vdv,
    zone, comparable, ...}, with ``vector_sum_health`` when two or more axes are comparable. The comfort band
    and the health assessment follow the 60 s rule (:func:`~wc_vibration.core.exposure.assessable`) and only
    apply ``at_support`` (a seat base is weighted as the seat but is no support): else ``comfort`` is None
    and ``note`` says why.
    """
    f = factors(position)
    per_axis = {}
    for j, axis in enumerate(AXES):
        m = ex.metrics(np.ascontiguousarray(weighted[:, j]), fs_hz, f[axis].weighting, mtvv_method=mtvv_method)
        per_axis[axis] = {"weighting": f[axis].weighting, "k_health": f[axis].k_health,
                          "k_comfort": f[axis].k_comfort, "a_w": m.a_w, "vdv": m.vdv, "mtvv": m.mtvv,
                          "crest_factor": m.crest_factor, "peak": m.peak}
    return totals(per_axis, weighted.shape[0] / fs_hz, position, daily_hours, fs_hz, at_support)


def totals(per_axis: dict, duration_s: float, position: str, daily_hours: float | None, fs_hz: float,
           at_support: bool = True) -> dict:
    """The assessment of per-axis figures ``per_axis`` {x|y|z: {k_comfort, k_health, a_w, vdv, ...}}: the vector
    sum (comfort factors) and, at a position with health factors and given ``daily_hours``, the health; both
    where :func:`~wc_vibration.core.exposure.assessment` allows (``note`` says why not)."""
    k_a = [per_axis[a]["k_comfort"] * per_axis[a]["a_w"] for a in AXES]
    k_v = [per_axis[a]["k_comfort"] * per_axis[a]["vdv"] for a in AXES]
    a_v = math.sqrt(sum(v * v for v in k_a))
    note = ex.assessment(duration_s, fs_hz, at_support)
    out = {"position": position, "duration_s": duration_s, "axes": per_axis, "note": note,
           "vector_sum": {"a_v": a_v, "vdv": sum(v ** 4 for v in k_v) ** 0.25,
                          "comfort": None if note else ex.comfort_band(a_v)}}
    if (daily_hours is not None and note is None and duration_s
            and all(per_axis[a]["k_health"] is not None for a in AXES)):
        out.update(health(per_axis, duration_s, daily_hours))
    return out


def health(per_axis: dict, duration_s: float, daily_hours: float) -> dict:
    """The Annex B assessment on the dominant axis (highest k_health a_w) and, when another axis is comparable,
    on the vector sum of the k-weighted axes."""
    scores = {a: per_axis[a]["k_health"] * per_axis[a]["a_w"] for a in AXES}
    axis = max(AXES, key=lambda a: scores[a])
    k = per_axis[axis]["k_health"]
    k_a_w, k_vdv = k * per_axis[axis]["a_w"], k * per_axis[axis]["vdv"]
    zone = ex.health_zone(k_a_w, k_vdv, duration_s, daily_hours)
    ranked = sorted(scores.values(), reverse=True)
    comparable = [a for a in AXES if a != axis and scores[a] >= comparable_fraction() * scores[axis] > 0]
    out = {"health": {"axis": axis, "k_a_w": k_a_w, "k_vdv": k_vdv, "zone": zone["zone"], "rms_rule": zone["rms_rule"],
                      "vdv_rule": zone["vdv_rule"], "daily_vdv": zone["daily_vdv"], "rms_limits": zone["rms_limits"],
                      "comparable": comparable, "second_fraction": ranked[1] / ranked[0] if ranked[0] > 0 else 0.0}}
    if comparable:
        a_v = math.sqrt(sum(s * s for s in scores.values()))
        vdv = sum((per_axis[a]["k_health"] * per_axis[a]["vdv"]) ** 4 for a in AXES) ** 0.25
        both = ex.health_zone(a_v, vdv, duration_s, daily_hours)
        out["vector_sum_health"] = {"a_v": a_v, "vdv": vdv, "zone": both["zone"], "daily_vdv": both["daily_vdv"]}
    return out


def exposure(axes: np.ndarray, fs_hz: float, position: str = "seat", daily_hours: float | None = None,
             pieces: Sequence[slice] | None = None, at_support: bool = True,
             mtvv_method: str = ex.DEFAULT_MTVV) -> dict:
    """:func:`assess` of unweighted basicentric axes ``axes`` (N, 3) [m/s^2] sampled at ``fs_hz``."""
    return assess(weighted_axes(axes, fs_hz, position, pieces), fs_hz, position, daily_hours, at_support,
                  mtvv_method)


class LiveTriaxial:
    """The live counterpart of :func:`exposure` for one tri-axial channel: one
    :class:`~wc_vibration.core.exposure_live.ExposureTracker` per weighting of the position's axes (the node's
    streaming weighting, buffered per sample and weighted in blocks), read out as :func:`assess` reports.

    Parameters
    ----------
    position : str
        ``seat``, ``back`` or ``feet``.
    max_gap_s : float
        A longer interval between samples ends a record (as the node's other exposure figures).
    """

    def __init__(self, position: str = "seat", max_gap_s: float = 0.1) -> None:
        self.position = position
        self.factors = factors(position)
        groups: dict[str, list[str]] = {}
        for axis in AXES:
            groups.setdefault(self.factors[axis].weighting, []).append(axis)
        self.trackers = {w: live.ExposureTracker(tuple(axes), w, max_gap_s) for w, axes in groups.items()}
        for tracker in self.trackers.values():
            tracker.set_cushion("measured")

    def push(self, t_ns: int, x: float, y: float, z: float) -> None:
        """One tri-axial sample [m/s^2] at ``t_ns``."""
        values = {"x": x, "y": y, "z": z}
        for tracker in self.trackers.values():
            tracker.push(t_ns, tuple(values[a] for a in tracker.segments))

    def flush(self, end: bool = False) -> None:
        for tracker in self.trackers.values():
            tracker.flush(end=end)

    def reset(self) -> None:
        for tracker in self.trackers.values():
            tracker.flush()
            tracker.reset()

    def end_record(self) -> None:
        """See :meth:`~wc_vibration.core.exposure_live.ExposureTracker.end_record`."""
        for tracker in self.trackers.values():
            tracker.end_record()

    def new_record(self) -> None:
        """See :meth:`~wc_vibration.core.exposure_live.ExposureTracker.new_record`."""
        for tracker in self.trackers.values():
            tracker.new_record()

    @property
    def held(self) -> int:
        return max(t.held for t in self.trackers.values())

    @property
    def fs_hz(self) -> float | None:
        return next(iter(self.trackers.values())).fs_hz

    def figures(self, daily_hours: float | None = None, at_support: bool = True) -> dict | None:
        """Per-axis figures, vector sum and (seat) health as :func:`assess` gives them; None before any."""
        per_axis = {}
        duration = None
        for tracker in self.trackers.values():
            for axis in tracker.segments:
                fig = tracker.figures(axis)
                if not fig.get("samples"):
                    return None
                f = self.factors[axis]
                per_axis[axis] = {"weighting": f.weighting, "k_health": f.k_health, "k_comfort": f.k_comfort,
                                  "a_w": fig["a_w"], "vdv": fig["vdv"], "mtvv": fig["mtvv"],
                                  "crest_factor": fig["crest_factor"]}
                duration = fig["duration_s"] if duration is None else min(duration, fig["duration_s"])
        return totals({a: per_axis[a] for a in AXES}, duration, self.position, daily_hours, self.fs_hz, at_support)
