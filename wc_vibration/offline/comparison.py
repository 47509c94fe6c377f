"""ISO 2631-1 figures per cushion on one excitation (``wc-vibration compare``, ``analyze``, ``exposure``).

Every cushion is driven by the same excitation through the same integrator as ``analyze``; the seat, head
and frame (seat base) accelerations are weighted exactly (the analog weighting in the frequency domain) and
summarised. Cushions are ranked by seat VDV, then seat a_w: VDV, being fourth-power, keeps the shocks of
obstacles that r.m.s. averages away (the crest factors of obstacle courses, 3.4-6.1, are where ISO 2631-1
asks for it).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass
import weakref

import numpy as np

from .analysis import GROUND_FRAME_ID, INPUTS, integrate, resolve_point
from ..core import cushions, profiles
from ..core import exposure as ex
from ..core import weighting as wt
from ..core.errors import InputError, WcVibrationError
from ..core.frequency import find_peak
from ..core.ground_estimate import ground_from_frame
from ..recordings import Record, sample_rate

#: Daily exposure for the health guidance zone when none is given: none (no daily verdict, the times to the values).
DEFAULT_DAILY_HOURS = None


def course_excitation(course: profiles.Course) -> Record:
    """Ground acceleration of a generated course as a :class:`~wc_vibration.recordings.Record`."""
    profile = profiles.generate(course)
    stamps = np.round(profile.t * 1e9).astype(np.int64)
    markers = [(int(round(t0 * 1e9)), name) for name, t0 in profile.segment_starts]
    return Record(stamps, profile.a, Counter(), markers, source=f"course {course.name}", frame_id=GROUND_FRAME_ID)


#: Said beside a ranking whose cushions were all driven at the frame with one recorded motion ({option}: the
#: command's option that names the cushion the ride was recorded on).
FRAME_DRIVEN_NOTE = ("every cushion is driven at the frame with the one recorded frame motion, but the frame's "
                     "motion depends on the cushion on it: the figures are exact for the cushion the ride was "
                     "recorded on and off for the others (-4 % to +14 % of seat a_w on the default ride); give "
                     "{option} CUSHION to drive each at the ground with the excitation the recording implies")
#: Where a sensor's record was taken, as ``--placement`` names it (unknown: assumed by the source and said so).
PLACEMENTS = ("unknown", "frame", "seat")


@dataclass(frozen=True)
class Drive:
    """What drives the cushions: the excitation, where it acts, how it is read, and why (lines to print)."""

    excitation: Record
    point: str
    input_type: str
    notes: tuple[str, ...]
    recorded_on: str | None = None


def drive(exc: Record, point: str | None, input_type: str, recorded_on: cushions.Cushion | None = None,
          overrides: Mapping[str, float] | None = None, placement: str = "unknown",
          option: str = "--recorded-on") -> Drive:
    """Where ``exc`` drives the model (``point`` as given, or by the source when ``auto``/None), and, with
    ``recorded_on``, the ground excitation its frame motion (a seat record's, ``placement`` seat: the seat
    motion) implies for that cushion (and ``overrides``' body). ``option`` names the option that gives
    ``recorded_on`` in the notes (``--recorded-on``; the report's ``--current``).

    Raises
    ------
    WcVibrationError
        ``recorded_on`` with a source that does not drive the frame, or that is not an acceleration; a seat
        record without ``recorded_on``.
    """
    if placement not in PLACEMENTS:
        raise WcVibrationError(f"--placement {placement!r}: valid: {', '.join(PLACEMENTS)}")
    accel = INPUTS[input_type][2] == "acceleration"
    if placement == "seat":
        if recorded_on is None or not accel:
            raise WcVibrationError(f"--placement seat: a seat record is turned into the ground excitation through "
                                   f"the cushion it was recorded on: give {option} CUSHION (and an acceleration)")
        where, why = "frame", "as given"
    else:
        where, why = resolve_point(exc, point)
    notes = [f"input at the {where}" + ("" if why == "as given" else f" (by the source: {why}; --point to "
                                                                       "choose)")]
    if placement == "unknown" and where == "frame" and accel and why != "as given":
        notes[0] += "; the sensor assumed at the frame (under the cushion): give --placement frame|seat"
    if recorded_on is None:
        if where == "frame" and accel:
            notes.append(FRAME_DRIVEN_NOTE.format(option=option))
        return Drive(exc, where, input_type, tuple(notes))
    if where != "frame" or not accel:
        raise WcVibrationError(f"{option} {recorded_on.name}: takes an acceleration recorded on the frame; "
                               f"this source drives the {where} as {input_type}")
    fs = sample_rate(exc.stamps_ns, exc.source or "excitation")
    pieces = exc.pieces()
    accel = np.empty_like(exc.values, dtype=float)
    params = recorded_on.parameters(overrides)
    estimates = []
    segment = "seat" if placement == "seat" else "frame"
    for part in pieces:  # a gap ends a piece: nothing is inverted across it
        est = ground_from_frame(exc.values[part], fs, params, segment=segment)
        accel[part] = est.accel
        estimates.append(est)
    assumed = [notes[0]] if "sensor assumed" in notes[0] else []
    notes = [*assumed, f"recorded on {recorded_on.name}: every cushion is driven at the ground with the tire-contact "
             f"excitation that the {segment} motion implies for {recorded_on.name} (its {segment} response inverted)",
             f"  {min(estimates, key=lambda e: e.min_gain).describe()}"]
    ground = Record(exc.stamps_ns, accel, exc.rejected, exc.segments, source=exc.source, input_type="accel",
                    path=exc.path, frame_id=GROUND_FRAME_ID)
    return Drive(ground, "ground", "accel", tuple(notes), recorded_on.name)


#: The weighted values of the records alive, by the record's id: {id: (a weak reference to it, {weighting: values})}.
#: Weighing an hour at 1 kHz costs about a second; a command weighs one record for every cushion and figure.
_WEIGHTED: dict[int, tuple[weakref.ref, dict[str, np.ndarray]]] = {}


def weighings(exc: Record) -> dict[str, np.ndarray]:
    """The weighted values of ``exc`` computed so far, by weighting name (gone with the record)."""
    entry = _WEIGHTED.get(id(exc))
    if entry is None or entry[0]() is not exc:
        key = id(exc)
        entry = (weakref.ref(exc, lambda _ref, key=key: _WEIGHTED.pop(key, None)), {})
        _WEIGHTED[key] = entry
    return entry[1]


def weighted(exc: Record, weighting: str = "wk") -> Record:
    """``exc`` with its values weighted exactly (mean removed first), computed once per record.

    A record in pieces (gaps in its clock) is weighted piece by piece: nothing is filtered across a gap.
    """
    done = weighings(exc)
    if weighting not in done:
        fs = sample_rate(exc.stamps_ns, exc.source or "excitation")
        out = np.empty_like(exc.values, dtype=float)
        for part in exc.pieces():
            x = exc.values[part]
            out[part] = wt.apply_exact(weighting, x - np.mean(x), fs) if x.size > 1 else 0.0
        done[weighting] = out
    return Record(exc.stamps_ns, done[weighting], exc.rejected, exc.segments, source=exc.source,
                  input_type=exc.input_type, frame_id=exc.frame_id)


def figures(exc: Record, cushion: str | cushions.Cushion, point: str = "ground", input_type: str = "accel",
            daily_hours: float = DEFAULT_DAILY_HOURS, weighting: str = "wk",
            overrides: Mapping[str, float] | None = None) -> dict:
    """ISO 2631-1 figures of one cushion on ``exc``: seat, head and seat-base exposure, SEAT %, model peak.

    ``overrides``: Table 1 values to use instead (an occupant's); the model peak is that model's too.
    For an acceleration input the excitation is weighted once (:func:`weighted`) and that is integrated: the
    model and the weighting are linear and time-invariant, so the outputs come out weighted, and every
    cushion after the first costs one integration instead of an integration and two long transforms. Only
    the record's edges tell the two orders apart (docs/exposure.md: 5e-8 of a_w on the 60 s course). A
    displacement input weights the outputs (its initial displacement is no step for the model).
    """
    fs = sample_rate(exc.stamps_ns, "excitation")
    only = ("frame", "seat", "head_neck")
    order = ("seat", "head_neck", "frame")
    if INPUTS[input_type][2] == "acceleration":
        segments, accel, restarts = integrate(weighted(exc, weighting), cushion, point, input_type, only=only,
                                              overrides=overrides)
        seat, head, base = (ex.metrics(np.ascontiguousarray(accel[:, segments.index(s)]), fs, weighting,
                                       daily_hours, at_support=s == "seat") for s in order)
    else:
        segments, accel, restarts = integrate(exc, cushion, point, input_type, only=only, overrides=overrides)
        seat, head, base = ex.exposures(accel[:, [segments.index(s) for s in order]], fs, weighting, daily_hours,
                                        at_support=[True, False, False])
    if not base.a_w > 0:  # a constant input (the README's first `ros2 topic pub`): no cushion to tell apart
        raise InputError(f"the excitation has no vibration in the {weighting.upper()} band: its weighted r.m.s. "
                         f"at the seat base is {base.a_w:g} m/s^2 over {base.duration_s:.1f} s (a constant "
                         "input?), so there is no exposure to compare cushions on")
    preset = cushions.resolve(cushion)
    peak = find_peak(preset.parameters(overrides))
    return {
        "cushion": preset.name, "label": preset.label, "seat_a_w": seat.a_w, "seat_vdv": seat.vdv,
        "seat_mtvv": seat.mtvv, "seat_crest_factor": seat.crest_factor, "head_a_w": head.a_w,
        "head_vdv": head.vdv, "base_a_w": base.a_w, "seat_percent": ex.seat_percent(seat.a_w, base.a_w),
        "t_peak": peak.t_peak, "f_res_hz": peak.f_res_hz, "group": cushions.group(preset.damping, preset.stiffness),
        "comfort": seat.comfort, "health_zone": seat.health_zone["zone"] if seat.health_zone else None,
        "assessment_note": seat.note, "daily_vdv": seat.daily_vdv,
        "rms_sufficient": seat.rms_sufficient, "duration_s": seat.duration_s, "daily_hours": daily_hours,
        **_day_of(seat, daily_hours),
        "gap_restarts": restarts, "seat": seat.to_dict(), "head": head.to_dict(),
    }


def _day_of(seat: ex.Exposure, daily_hours: float | None) -> dict:
    """The seat's (vertical) daily figures and the times at its level to the Directive's values."""
    from ..core import daily

    day = daily.day([{"axes": {"z": (seat.a_w, seat.vdv)}, "duration_s": seat.duration_s, "hours": daily_hours}])
    return {key: day[key] for key in ("a8", "vdv_day", "exposure_points", "time_to_eav_h", "time_to_elv_h",
                                      "time_to_vdv_eav_h", "time_to_vdv_elv_h")}


def iso_summary(exc: Record, cushion: str | cushions.Cushion, point: str, input_type: str,
                daily_hours: float) -> dict:
    """The ISO 2631-1 columns of ``analyze`` (the figures of :func:`figures`); ``exposure_note`` says why
    they are missing when the record is not evenly sampled or too short."""
    try:
        f = figures(exc, cushion, point, input_type, daily_hours)
    except WcVibrationError as err:
        return {"seat_a_w": None, "exposure_note": str(err)}
    return {"seat_a_w": f["seat_a_w"], "seat_mtvv": f["seat_mtvv"], "seat_vdv": f["seat_vdv"],
            "seat_crest_factor": f["seat_crest_factor"], "head_a_w": f["head_a_w"], "head_vdv": f["head_vdv"],
            "seat_comfort": f["comfort"], "health_zone": f["health_zone"], "assessment_note": f["assessment_note"],
            "daily_hours": daily_hours}


def compare(exc: Record, names: list[str | cushions.Cushion], point: str = "ground", input_type: str = "accel",
            daily_hours: float = DEFAULT_DAILY_HOURS) -> list[dict]:
    """:func:`figures` for each cushion, ranked (1 = lowest seat VDV, ties by seat a_w)."""
    rows = [figures(exc, name, point, input_type, daily_hours) for name in names]
    rows.sort(key=lambda r: (r["seat_vdv"], r["seat_a_w"]))
    for rank, row in enumerate(rows, start=1):
        row["rank"] = rank
    return rows
