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
