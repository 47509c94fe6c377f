"""The day's exposure as Directive 2002/44/EC and ISO 2631-1 compute it: the daily action and limit values, and how
long an exposure at a record's level takes to reach each. numpy-free arithmetic on a record's figures.

A(8) = k a_w (T / 8 h)^1/2 of the assessed axis; the VDV over a day, k VDV (T_day / T_record)^1/4 for a steady
activity. The values themselves are config/iso2631.yaml's ``daily_exposure``, with their source.
"""

from __future__ import annotations

from .config import load_yaml

_DAILY = load_yaml("iso2631.yaml")["daily_exposure"]

#: Directive 2002/44/EC daily exposure action and limit values: A(8) [m/s²] and VDV [m/s^1.75]
#: (config/iso2631.yaml ``daily_exposure``).
A8_ACTION: float = float(_DAILY["a8_action_m_s2"])
A8_LIMIT: float = float(_DAILY["a8_limit_m_s2"])
VDV_ACTION: float = float(_DAILY["vdv_action_m_s175"])
VDV_LIMIT: float = float(_DAILY["vdv_limit_m_s175"])


def times_to_values(k_a_w: float, k_vdv: float, duration_s: float) -> dict[str, float]:
    """How long [h] an exposure at the level of this record takes to reach each daily value.

    A(8) grows with the square root of time, ``A(8) = k a_w (T / 8 h)^1/2``, so the A(8) value ``v`` is reached
    after ``8 h (v / k a_w)^2``; the VDV with the fourth root, ``k VDV (T / T_record)^1/4``, so after
    ``T_record (v / k VDV)^4``. ``inf`` for a level of 0.

    Parameters
    ----------
    k_a_w : float
        k times the weighted r.m.s. acceleration [m/s²] of the record (the assessed axis).
    k_vdv : float
        k times its vibration dose value [m/s^1.75].
    duration_s : float
        The record's span [s].

    Returns
    -------
    dict
        ``time_to_eav_h``, ``time_to_elv_h`` (A(8) action and limit values), ``time_to_vdv_eav_h``,
        ``time_to_vdv_elv_h`` (VDV action and limit values), in hours.
    """
    def rms(value: float) -> float:
        return 8.0 * (value / k_a_w) ** 2 if k_a_w > 0 else float("inf")

    def vdv(value: float) -> float:
        return duration_s / 3600.0 * (value / k_vdv) ** 4 if k_vdv > 0 else float("inf")

    return {"time_to_eav_h": rms(A8_ACTION), "time_to_elv_h": rms(A8_LIMIT),
            "time_to_vdv_eav_h": vdv(VDV_ACTION), "time_to_vdv_elv_h": vdv(VDV_LIMIT)}


#: Exposure points (HSE's whole-body vibration calculator): 100 at the A(8) action value, growing with
#: A(8)^2 (a 529-point limit value).
POINTS_AT_ACTION = 100.0


def said_hours(hours: float, precise: bool = False) -> str:
    """A time to a value as said: minutes under an hour, hours above (``precise``: one more digit), ``never`` for a
    level of 0 (an infinite time)."""
    if hours == float("inf"):
        return "never"
    if hours < 1:
        return f"{60 * hours:.{1 if precise else 0}f} min"
    return f"{hours:.{2 if precise else 1}f} h"


def exposure_points(a8: float) -> float:
    """Exposure points of a daily A(8) [m/s²]: ``100 (A(8) / 0.5)^2``."""
    return POINTS_AT_ACTION * (a8 / A8_ACTION) ** 2


def against_values(value: float, action: float, limit: float) -> str:
    """Where a daily figure stands: ``below the action value``, ``at or above the action value`` or ``at or above
    the limit value`` (the Directive's values are reached at equality)."""
    if value >= limit:
        return "at or above the limit value"
    return "at or above the action value" if value >= action else "below the action value"


def day(parts: list[dict], hours_source: str = "") -> dict:
    """The daily exposure of one or several activities, as the Directive and the HSE calculator combine them.

    Parameters
    ----------
    parts : list of dict
        One per activity: ``axes`` {axis: (k a_w [m/s²], k VDV [m/s^1.75])} with the health factors k applied,
        ``duration_s`` (the record's span [s]) and ``hours`` (its daily duration [h], or None: not given).
    hours_source : str
        Where the daily time came from, said with the figures.

    Returns
    -------
    dict
        Per axis ``a8`` (``sqrt(sum (k a_w)^2 T_i / 8 h)``, energy) and ``vdv_day``
        (``(sum (k VDV)^4 T_i / T_record,i)^1/4``, fourth power); the ``health_axis`` (ISO 2631-1 7.2.3: the
        highest A(8)) with its ``a8``, ``exposure_points`` and standing against the A(8) values; the ``vdv_axis``
        (the highest VDV) with its ``vdv_day`` and standing; and, per part, the times at its level to each value
        (:func:`times_to_values`). Where any part has no daily time, the daily figures are None (no daily verdict)
        and only the times are given.
    """
    given = all(p["hours"] is not None for p in parts)
    axes = list(parts[0]["axes"])
    per_axis: dict[str, dict] = {}
    for axis in axes:
        if given:
            a8 = (sum(p["axes"][axis][0] ** 2 * p["hours"] / 8.0 for p in parts)) ** 0.5
            vdv = (sum(p["axes"][axis][1] ** 4 * p["hours"] * 3600.0 / p["duration_s"] for p in parts)) ** 0.25
        else:
            a8 = vdv = None
        per_axis[axis] = {"a8": a8, "vdv_day": vdv}
    level = {a: max(p["axes"][a][0] for p in parts) for a in axes}  # without a day: the level picks the axis
    health_axis = max(axes, key=lambda a: per_axis[a]["a8"] if given else level[a])
    vdv_axis = max(axes, key=lambda a: per_axis[a]["vdv_day"] if given else max(p["axes"][a][1] for p in parts))
    a8, vdv = per_axis[health_axis]["a8"], per_axis[vdv_axis]["vdv_day"]
    out = {"daily_hours": sum(p["hours"] for p in parts) if given else None, "hours_source": hours_source,
           "health_axis": health_axis, "vdv_axis": vdv_axis, "per_axis": per_axis, "a8": a8, "vdv_day": vdv,
           "exposure_points": None if a8 is None else exposure_points(a8),
           "a8_standing": None if a8 is None else against_values(a8, A8_ACTION, A8_LIMIT),
           "vdv_standing": None if vdv is None else against_values(vdv, VDV_ACTION, VDV_LIMIT),
           "values": {"a8_action": A8_ACTION, "a8_limit": A8_LIMIT, "vdv_action": VDV_ACTION, "vdv_limit": VDV_LIMIT},
           "parts": [{"duration_s": p["duration_s"], "hours": p["hours"],
                      **times_to_values(p["axes"][health_axis][0], p["axes"][vdv_axis][1], p["duration_s"])}
                     for p in parts]}
    if len(parts) == 1:  # one record: its times at the top level too (exposure --json)
        out.update({k: v for k, v in out["parts"][0].items() if k.startswith("time_to_")})
    return out


def describe(day_figures: dict) -> list[str]:
    """Lines for a terminal or a page: the daily figures against the values, or, without a daily time, the
    times at this level to each value."""
    d = day_figures
    def fmt(hours: float) -> str:
        return said_hours(hours, precise=True)

    out = []
    if d["a8"] is None:
        out.append(f"no daily exposure time given ({d['hours_source'] or '--hours'}): no daily verdict; the "
                   "record's own figures only")
    else:
        out.append(f"daily exposure {d['daily_hours']:g} h ({d['hours_source']}): A(8) {d['a8']:.3f} m/s^2 on axis "
                   f"{d['health_axis']} ({d['a8_standing']}: {A8_ACTION:g} / {A8_LIMIT:g}), "
                   f"{d['exposure_points']:.0f} exposure points; VDV {d['vdv_day']:.2f} m/s^1.75 on axis "
                   f"{d['vdv_axis']} ({d['vdv_standing']}: {VDV_ACTION:g} / {VDV_LIMIT:g}) (Directive 2002/44/EC)")
    for i, part in enumerate(d["parts"]):
        lead = "at this level" if len(d["parts"]) == 1 else f"part {i + 1} at its level"
        out.append(f"{lead}, A(8) reaches the action value after {fmt(part['time_to_eav_h'])} and the limit value "
                   f"after {fmt(part['time_to_elv_h'])}; the VDV reaches the action value after "
                   f"{fmt(part['time_to_vdv_eav_h'])} and the limit value after {fmt(part['time_to_vdv_elv_h'])}")
    return out
