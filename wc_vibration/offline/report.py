"""A ride report to hand over: one person's recording in; what was read, their measured exposure, and what each
cushion would have done to their seat on that same ride, as one self-contained HTML page (and the same
figures as JSON).

:func:`ride` gathers the figures (no ROS; the offline modules only): the measured three-axis ISO 2631-1
assessment of the recording, the predicted seat exposure of every cushion for the occupant, driven as
``compare`` drives them (through the cushion the ride was recorded on, where it is named), and, with a seat
pad recorded beside the frame sensor, the measured transmissibility and the cushion calibrated to it.
The page itself is drawn by :mod:`wc_vibration.report.page` over these figures.
"""

from __future__ import annotations

import datetime as dt
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core import cushions, daily, occupants
from ..recordings.record import Record



@dataclass
class Settings:
    """What the report was asked: daily hours, the cushions, the one recorded on, the occupant, the input point,
    and the command line that made it."""

    hours: float | None = None
    cushions: Sequence[cushions.Cushion] = ()
    current: cushions.Cushion | None = None
    occupant: occupants.Occupant | None = None
    point: str = "auto"
    command: str = ""
    fit: tuple[str, ...] = ("damping", "stiffness")
    figures: dict = field(default_factory=dict)
    cushion_set: str = "simulation"  # cushions.DEFAULT_SET (the field `cushions` hides the module here)
    #: further values of a cushion (by name) its interval spans: the calibrated cushion's interval corners
    alternatives: dict = field(default_factory=dict)
    #: where a single record's sensor was: unknown (assumed at the frame, and said), frame or seat
    placement: str = "unknown"
    #: the running r.m.s. of the measured MTVV (core/exposure.py MTVV_METHODS)
    mtvv: str = "linear"


def recording_date(record: Record) -> str | None:
    """The UTC date and time of the record's first sample where its stamps are since the epoch (after 1973)."""
    first = int(record.stamps_ns[0])
    if first < 10 ** 17:
        return None
    return dt.datetime.fromtimestamp(first / 1e9, dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")


def _finite(value):
    """JSON-safe: NaN and infinities as None, numpy scalars as Python numbers, containers walked."""
    if isinstance(value, Mapping):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def measured(record: Record, hours: float | None, at_support: bool, mtvv: str = "linear") -> dict:
    """The three-axis ISO 2631-1 assessment of a tri-axial record at the seat position (``at_support`` False for
    a frame sensor: the seat base, weighted as the seat, no band or zone), or of its vertical alone: the rule of
    the exposure command (:func:`~wc_vibration.offline.assessment.assess`)."""
    from .assessment import assess

    a = assess(record, "seat", hours, "wk", at_support=at_support, mtvv=mtvv)
    out = {"vertical": a.metrics.to_dict(), "three": a.three, "daily": a.day, "horizontal_dominates": False,
           "checks": a.checks}
    if a.day is not None:
        out["daily"]["described"] = daily.describe(a.day)
    if a.three is not None:  # the model is vertical: a horizontal axis above it is said beside its figures
        axes = a.three["axes"]
        out["horizontal_dominates"] = max(1.4 * axes["x"]["a_w"], 1.4 * axes["y"]["a_w"]) > axes["z"]["a_w"]
    return out


def predicted(record: Record, settings: Settings) -> dict:
    """Every cushion's seat exposure on the ride for the occupant, with its interval and rank group
    (:func:`~wc_vibration.offline.predictions.predict`) and the change of seat VDV and a_w from the current
    cushion where it is outside the intervals; driven through the current cushion where it is named."""
    from . import comparison, predictions

    where, _ = comparison.resolve_point(record, settings.point)
    # a frame recording goes through the cushion it was recorded on; a ground excitation drives every cushion as is
    through = settings.current if where == "frame" and record.input_type != "displacement" else None
    if settings.placement == "seat":
        through = settings.current
    names = [c for c in settings.cushions if settings.current is None or c.name != settings.current.name]
    if settings.current is not None:  # the cushion it was recorded on once (calibrated to the pad, where it was)
        names.append(settings.current)
    return predictions.predict(record, names, settings.point, record.input_type, settings.hours, recorded_on=through,
                               occupant=settings.occupant, cushion_set=settings.cushion_set,
                               current=settings.current.name if settings.current is not None else None,
                               alternatives=settings.alternatives, placement=settings.placement, option="--current")


def seat_pad(frame: Record, seat: Record, settings: Settings) -> dict:
    """The measured transmissibility (seat pad over frame), the current (or default) cushion calibrated to it
    for the stated occupant, with its 95 % intervals, Deviation, adequacy and held-out check, the measured peak,
    and where it sits among the presets (model f_res, T_peak for that occupant)."""
    from ..core.calibration import CalibrationError
    from ..core.frequency import find_peak
    from ..core.transfer_fit import fit_records, held_out
    from . import calibration as offline

    body = settings.occupant.overrides() if settings.occupant is not None else {}
    start = settings.current or cushions.get(cushions.default_preset())
    measured_curve = offline.measured_from_records(frame, seat)
    others = [c.parameters(body) for c in cushions.presets().values() if c.name != start.name]
    result = fit_records(frame.stamps_ns, frame.values, seat.stamps_ns, seat.values, start.parameters(body),
                         start_name=start.name, fit=list(settings.fit), other_starts=others, measured=measured_curve)
    try:
        check = held_out(frame.stamps_ns, frame.values, seat.stamps_ns, seat.values, start.parameters(body),
                         list(settings.fit), other_starts=others)
    except CalibrationError as err:
        check = {"error": str(err)}
    fitted = {**start.as_mapping(), **result.fitted}
    peak = find_peak(result.params)
    presets = sorted(({"cushion": c.name, "f_res_hz": c.f_res_hz, "t_peak": c.t_peak, "damping": c.damping,
                       "stiffness": c.stiffness} for c in (_with_peak(p, body) for p in cushions.presets().values())),
                     key=lambda r: r["t_peak"])
    occupant = ("the paper's occupant (Table 1)" if settings.occupant is None else
                f"an occupant of {settings.occupant.body_mass_kg:.0f} kg (the paper's body scaled by "
                f"{settings.occupant.scale:.3f})")
    return {"start": start.name, "fit": result.to_dict(), "damping": fitted["damping"],
            "stiffness": fitted["stiffness"], "f_res_hz": peak.f_res_hz, "t_peak": peak.t_peak,
            "measured_peak": (None if result.measured_peak is None else
                              {"f_res_hz": result.measured_peak[0], "t_peak": result.measured_peak[1]}),
            "model_adequate": result.extra.get("model_adequate"), "held_out": check, "occupant": occupant,
            "presets": presets, "_curve": measured_curve, "_result": result, "_start": start, "_body": body}


@dataclass
class _Peaked:
    name: str
    damping: float
    stiffness: float
    f_res_hz: float
    t_peak: float


def _with_peak(cushion: cushions.Cushion, body: dict | None = None) -> _Peaked:
    from ..core.frequency import find_peak

    peak = find_peak(cushion.parameters(body or None))
    return _Peaked(cushion.name, cushion.damping, cushion.stiffness, peak.f_res_hz, peak.t_peak)


def said(data: dict) -> list[str]:
    """What the measured section says beside its tables: the sensor's place where it was assumed, the MTVV's
    method, ISO 2631-1 6.3.3 where r.m.s. underestimates, a horizontal health axis, the record's ends."""
    from ..core import exposure as ex

    m, settings = data["measured"], data["settings"]
    v = m["vertical"]
    out = []
    if settings["placement"] == "unknown":
        out.append("The sensor's place was not given: it is assumed at the frame (under the cushion); give "
                   "--placement frame|seat.")
    method = ("linear integration over the last second (ISO 2631-1 eq. 2)" if settings["mtvv"] == "linear" else
              "exponential averaging, 1 s time constant (ISO 2631-1 eq. 3, a meter's slow detector)")
    out.append(f"MTVV: the highest running r.m.s., by {method}; --mtvv chooses.")
    over = [f"{name} {value:.2f} > {limit:g}" for name, value, limit in (
        ("crest factor", v["crest_factor"], ex.CREST_FACTOR_LIMIT), ("MTVV/a_w", v["mtvv_ratio"], ex.MTVV_RATIO_LIMIT),
        ("VDV/(a_w T^1/4)", v["vdv_ratio"], ex.VDV_RATIO_LIMIT)) if value > limit]
    if over:
        out.append(f"The r.m.s. underestimates this record's shocks (ISO 2631-1 6.3.3: {', '.join(over)}): the VDV "
                   "is the figure to use.")
    if m["horizontal_dominates"]:
        a = m["three"]["axes"]
        axis = "x" if a["x"]["a_w"] >= a["y"]["a_w"] else "y"
        out.append(f"The measured {'fore-aft' if axis == 'x' else 'lateral'} ({axis}) k·a_w {1.4 * a[axis]['a_w']:.3f} "
                   f"m/s² exceeds the vertical {a['z']['a_w']:.3f}: {axis} is the health axis (ISO 2631-1 7.2.3); "
                   "the cushion predictions are vertical and do not cover it.")
    out.extend(m["checks"])
    return out


def limits(record: Record, data: dict) -> list[str]:
    """What the reader of the page must know, where it applies."""
    from ..core import exposure as ex
    from ..recordings import checks

    out = ["The model is vertical: its predicted seat and head figures are of the vertical (z) alone; the fore-aft "
           "and lateral figures come from the measurement only.",
           "The comfort bands (Annex C) and the health guidance zones (Annex B) of ISO 2631-1 are for healthy seated "
           "adults; they are not established for wheelchair users."]
    duration = record.values.size / record.rate_hz
    if not ex.assessable(duration, record.rate_hz):
        out.append(f"The record is {duration:.0f} s long: under the 60 s that a comfort band or a health zone "
                   "needs here, so none is given (docs/exposure.md).")
    if record.rate_hz < checks.FULL_BAND_RATE_HZ:
        top, lost = checks.band_lost(record.rate_hz)
        out.append(f"The rate {record.rate_hz:.4g} Hz keeps content to ~{top:.0f} Hz of the 0.5-80 Hz band: a "
                   f"broadband record's Wk-weighted r.m.s. would read {100 * lost:.1f} % low.")
    if data["settings"]["measured_at"] == "frame":
        out.append("The measurement is of the frame under the cushion (the seat base): weighted as the seat for "
                   "comparison, with no band or zone, since nobody sits on it; the seat's exposure is predicted "
                   "per cushion.")
    return out


def ride(frame: Record, seat: Record | None, settings: Settings) -> dict:
    """The figures of one report (JSON-able but for the ``_`` keys, which carry what the figures are drawn from)."""
    from .. import __version__

    import dataclasses

    alone_on_seat = seat is None and settings.placement == "seat"
    at = "seat pad" if seat is not None else "seat" if alone_on_seat else "frame"
    shown = seat if seat is not None else frame
    pad = seat_pad(frame, seat, settings) if seat is not None else None
    if pad is not None and pad["model_adequate"] is not False:  # the calibrated cushion predicted with the others
        start = pad["_start"]
        # calibrating the cushion it was recorded on gives that cushion's best model: it takes its row (and drives
        # the others); calibrating the default preset, for a pad on an unnamed cushion, is a cushion of its own
        name = start.name if settings.current is not None else "calibrated"
        calibrated = cushions.Cushion(name=name, label=f"{start.label}, calibrated to this seat pad",
                                      damping=pad["damping"], stiffness=pad["stiffness"], mass=start.mass,
                                      source="this ride's seat pad")
        ci = pad["fit"]["ci95"]
        corners = [dataclasses.replace(calibrated, damping=c, stiffness=k) for c in ci.get("damping", [pad["damping"]])
                   for k in ci.get("stiffness", [pad["stiffness"]])]
        settings = dataclasses.replace(
            settings, cushions=[c for c in settings.cushions if c.name != name] + [calibrated],
            current=calibrated if settings.current is not None else None,
            alternatives={**settings.alternatives, name: corners})
    data = {
        "title": f"Ride report: {record_name(frame)}",
        "generated": dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "package": {"name": "wc_vibration", "version": __version__},
        "command": settings.command,
        "settings": {"hours": settings.hours, "cushions": [c.name for c in settings.cushions],
                     "current": settings.current.name if settings.current is not None else None,
                     "occupant": None if settings.occupant is None else
                     {"name": settings.occupant.name, "seated_mass_kg": settings.occupant.seated_mass_kg,
                      "body_mass_kg": settings.occupant.body_mass_kg, "scale": settings.occupant.scale},
                     "point": settings.point, "measured_at": "seat" if seat is not None or alone_on_seat else "frame",
                     "placement": "seat pad and frame" if seat is not None else settings.placement,
                     "mtvv": settings.mtvv},
        "read": [_read(r, role) for r, role in ((frame, "seat" if alone_on_seat else "frame"), (seat, "seat pad"))
                 if r is not None],
        "measured": {"at": at, **measured(shown, settings.hours, at_support=seat is not None or alone_on_seat,
                                          mtvv=settings.mtvv)},
        "predicted": predicted(frame, settings),
        "seat_pad": pad,
        "day": None,
    }
    from .predictions import describe

    data["predicted"]["described"] = describe(data["predicted"])
    data["measured"]["said"] = said(data)
    data["limits"] = limits(shown, data)
    data["_records"] = (frame, seat)
    data["_occupant"] = settings.occupant
    data["_cushions"] = {c.name: c for c in [*settings.cushions, *([settings.current] if settings.current else [])]}
    return data


def record_name(record: Record) -> str:
    """A record's name for the title: its file's name, or the whole source where it is no file (a topic)."""
    return Path(record.path).name if record.path and Path(record.path).exists() else record.source


def _read(record: Record, role: str) -> dict:
    return {"role": role, "source": record.source, "path": record.path, "notes": list(record.notes),
            "warnings": list(record.warnings), "samples": int(record.values.size), "rate_hz": record.rate_hz,
            "duration_s": record.values.size / record.rate_hz, "tilt_deg": record.tilt_deg,
            "date": recording_date(record), "tri_axial": record.axes is not None}


def public(data: dict) -> dict:
    """The report's figures without what is only there to draw them (the ``--json`` output)."""
    def strip(value):
        if isinstance(value, Mapping):
            return {k: strip(v) for k, v in value.items() if not str(k).startswith("_") and k not in ("seat", "head")}
        if isinstance(value, list):
            return [strip(v) for v in value]
        return value

    return _finite(strip(data))
