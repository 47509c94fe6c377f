"""The vibration node's statuses as messages: ISO 2631-1 figures as diagnostic_msgs/DiagnosticStatus (one segment's,
``~/exposure/<segment>``; a measured channel's on three axes) and the numbers published beside them.

Pure functions of the figures (no node): what each key holds is documented in docs/node.md.
"""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

from ...core.daily import said_hours, times_to_values
from ...core.exposure_live import ExposureTracker
from ...recordings import checks
from ...recordings.errors import RecordError

#: Segments whose ISO 2631-1 exposure the node reports (seat surface, pelvis, head). Only the seat surface is a
#: support of the body, where ISO 2631-1 defines the comfort bands and the health guidance: the pelvis and the
#: head get their weighted figures, labelled so, with no band, zone or WARN.
EXPOSURE_SEGMENTS = ("seat", "lower_torso", "head_neck")
SUPPORTS = ("seat",)
ZONE_LEVEL = {"below caution zone": DiagnosticStatus.OK, "caution zone": DiagnosticStatus.WARN,
              "above caution zone": DiagnosticStatus.WARN}


def low_rate_hint(rate_hz: float, weighting: str) -> str:
    """What a stream sampled below 200 Hz misses of ISO 2631-1's 0.5-80 Hz, in the offline reader's words
    (:func:`wc_vibration.recordings.checks.rate`); '' at a full-band rate."""
    try:
        notes = checks.rate(rate_hz, "input", weighting)
    except RecordError as err:
        return str(err)
    return notes[0] if notes else ""


def node_name(namespace: str, name: str) -> str:
    return f"{namespace.rstrip('/')}/{name}"


def fmt(value: float) -> str:
    """A figure as the text of a KeyValue: a number, ``nan`` where it does not exist (never other text)."""
    return f"{value:.4g}" if np.isfinite(value) else ("inf" if value == np.inf else "nan")


def key_unit(unit: str) -> str:
    """A unit for a KeyValue key without '/' (PlotJuggler turns every '/' of a name into a tree level):
    ``m/s^2`` -> ``m*s^-2``, ``N*s/m`` -> ``N*s*m^-1``."""
    numerator, _, denominator = unit.partition("/")
    if not denominator:
        return unit
    terms = []
    for term in denominator.split("*"):
        base, _, exponent = term.partition("^")
        terms.append(f"{base}^-{exponent or '1'}")
    return "*".join([numerator, *terms])


#: The live exposure figures published as numbers: ``~/exposure/<segment>/<name>`` (std_msgs/Float64) and the
#: status's ``<name> [<unit>]`` key; NaN where a figure does not exist yet (or at all for the segment).
FIGURE_UNITS: dict[str, str] = {
    "samples": "", "samples_missed": "", "duration_s": "s", "sample_rate_hz": "Hz", "a_w": "m/s^2",
    "running_a_w_1s": "m/s^2", "mtvv": "m/s^2", "vdv": "m/s^1.75", "crest_factor": "", "a8": "m/s^2",
    "daily_vdv": "m/s^1.75", "time_to_eav_h": "h", "time_to_elv_h": "h", "time_to_vdv_eav_h": "h",
    "time_to_vdv_elv_h": "h",
}


def figure_key(name: str) -> str:
    """The status key of a figure: its name and, where it has one, its unit (without '/')."""
    unit = FIGURE_UNITS[name]
    return f"{name} [{key_unit(unit)}]" if unit and not name.endswith(("_s", "_h", "_hz")) else name


def figure_numbers(figures: dict, rate_hz: float | None, at_support: bool) -> dict[str, float]:
    """Every figure of :data:`FIGURE_UNITS` as a float (NaN where there is none): the segment's ISO 2631-1
    figures so far, and at a support (the seat, vertical: k = 1) the daily figures and the times to the
    Directive's action and limit values at this level (:func:`~wc_vibration.core.daily.times_to_values`)."""
    nan = float("nan")
    out = {name: nan for name in FIGURE_UNITS}
    out["sample_rate_hz"] = float(rate_hz) if rate_hz else nan
    if not figures.get("samples"):
        out["samples"], out["samples_missed"] = 0.0, 0.0
        return out
    out.update(samples=float(figures["samples"]), samples_missed=float(figures["samples_missed"]),
               duration_s=float(figures["duration_s"]), a_w=float(figures["a_w"]),
               running_a_w_1s=float(figures["running_a_w"]), mtvv=float(figures["mtvv"]),
               vdv=float(figures["vdv"]), crest_factor=float(figures["crest_factor"]))
    zone = figures.get("health_zone")
    if zone:
        out.update(a8=float(zone["a8"]), daily_vdv=float(zone["daily_vdv"]))
    if at_support:
        out.update(times_to_values(out["a_w"], out["vdv"], out["duration_s"]))
    return out


def exposure_status(name: str, segment: str, figures: dict, tracker: ExposureTracker, cushion: str,
                    hardware: str, numbers: dict[str, float] | None = None) -> DiagnosticStatus:
    """The ``~/exposure/<segment>`` message: ISO 2631-1 figures as a diagnostic_msgs/DiagnosticStatus.

    ``name`` is the node's status prefix (its name, or with ``diagnostics.use_fqn`` its fully qualified name);
    ``hardware`` its fully qualified name: two chairs on one graph (``/chair1/wc_vibration``,
    ``/chair2/wc_vibration``) publish statuses with hardware_ids of their own.

    ``message`` is the comfort band and the health guidance zone, or why there are none yet (a record under a
    minute: the 60 s rule of every command) or at all (a segment that is no support of the body); ``level``
    WARN inside or above the caution zone, OK otherwise; ``values`` hold every figure of :data:`FIGURE_UNITS`
    as a number (``nan`` where there is none yet), units in the keys without '/', then the texts.
    """
    status = DiagnosticStatus(name=f"{name}: exposure {segment}", hardware_id=f"{hardware}/{segment}")
    at_support = segment in SUPPORTS
    numbers = numbers if numbers is not None else figure_numbers(figures, tracker.fs_hz, at_support)
    values = {figure_key(k): (f"{v:.0f}" if k in ("samples", "samples_missed") else f"{v:.6f}" if k in
                              ("duration_s", "sample_rate_hz") and np.isfinite(v) else fmt(v))
              for k, v in numbers.items()}
    if not figures.get("samples"):
        status.level, status.message = DiagnosticStatus.OK, "no samples yet"
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        return status
    zone = figures.get("health_zone")
    status.level = ZONE_LEVEL[zone["zone"]] if zone else DiagnosticStatus.OK
    if zone:
        status.message = f"{figures['comfort']}; health guidance: {zone['zone']}"
    elif figures["note"]:
        status.message = f"a_w {fmt(figures['a_w'])} m/s^2 ({tracker.weighting.upper()}); {figures['note']}"
    else:  # assessed, with no daily time: the times at this level instead of a verdict
        status.message = (f"{figures['comfort']}; no daily time given (exposure.daily_hours): at this level the VDV "
                          f"action value is reached in {said_hours(numbers['time_to_vdv_eav_h'])}, the A(8) action "
                          f"value in {said_hours(numbers['time_to_eav_h'])}")
    none = "none"
    values.update({
        "weighting": tracker.weighting, "cushion": cushion, "comfort": figures["comfort"] or none,
        "health_zone": zone["zone"] if zone else none, "health_zone_rms_rule": zone["rms_rule"] if zone else none,
        "health_zone_vdv_rule": zone["vdv_rule"] if zone else none, "assessment_note": figures["note"] or none,
        "weighting_method": ("exact FIR of the analog response (figures lag 2 s)" if tracker.method == "exact"
                             else "second-order sections"),
        "weighting_max_error_percent": fmt(100 * tracker.weighting_error),
        "rate_changes": str(tracker.rate_changes), "last_rate_change": tracker.rate_change or none,
    })
    unit_a, unit_v = key_unit("m/s^2"), key_unit("m/s^1.75")
    for other, fig in figures["per_cushion"].items():
        values[f"a_w [{unit_a}] {other}"] = fmt(fig["a_w"])
        values[f"vdv [{unit_v}] {other}"] = fmt(fig["vdv"])
        values[f"duration_s {other}"] = f"{fig['duration_s']:.6f}"
    status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
    return status


def triaxial_status(node: str, name: str, live, daily_hours: float, hardware: str) -> DiagnosticStatus:
    """``~/exposure/measured_<input|seat>``: a measured channel's ISO 2631-1 figures on three axes (seat surface:
    Wd, Wd, Wk; x fore-aft, y lateral, z vertical after the gravity alignment), its totals and the health
    assessment on the dominant axis; ``level`` WARN in or above the caution zone."""
    seat_base = name == "input"
    what = "the seat base (frame IMU, weighted as the seat for SEAT %)" if seat_base else "the measured seat pad"
    status = DiagnosticStatus(name=f"{node}: exposure {name.replace('_', ' ')} (3 axes)",
                              hardware_id=f"{hardware}/{name}")
    fig = live.figures(daily_hours, at_support=not seat_base)
    if fig is None:
        status.level, status.message = DiagnosticStatus.OK, "no samples yet"
        return status
    health = fig.get("health")
    status.level = ZONE_LEVEL[health["zone"]] if health else DiagnosticStatus.OK
    status.message = (f"{what}: a_v {fig['vector_sum']['a_v']:.3f} m/s^2, {fig['note'] or fig['vector_sum']['comfort']}"
                      + (f"; health guidance on axis {health['axis']}: {health['zone']}" if health else ""))
    values = {"position": "seat base" if seat_base else fig["position"], "duration_s": f"{fig['duration_s']:.1f}",
              "assessment_note": fig["note"] or "none"}
    for axis, a in fig["axes"].items():
        values.update({f"a_w_{axis} [m*s^-2]": fmt(a["a_w"]), f"vdv_{axis} [m*s^-1.75]": fmt(a["vdv"]),
                       f"mtvv_{axis} [m*s^-2]": fmt(a["mtvv"]), f"crest_factor_{axis}": fmt(a["crest_factor"]),
                       f"weighting_{axis}": a["weighting"]})
    values.update({"a_v [m*s^-2]": fmt(fig["vector_sum"]["a_v"]), "vdv_total [m*s^-1.75]": fmt(fig["vector_sum"]["vdv"]),
                   "comfort": fig["vector_sum"]["comfort"] or "none"})
    if health:
        values.update({"health_axis": health["axis"], "health_k_a_w [m*s^-2]": fmt(health["k_a_w"]),
                       "health_k_vdv [m*s^-1.75]": fmt(health["k_vdv"]), "health_zone": health["zone"],
                       "health_comparable_axes": ",".join(health["comparable"]) or "none"})
        both = fig.get("vector_sum_health")
        if both:
            values.update({"health_vector_sum_a_v [m*s^-2]": fmt(both["a_v"]), "health_vector_sum_zone": both["zone"]})
    status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
    return status

