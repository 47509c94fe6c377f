"""Whether a record can carry the figures asked of it: each finding one line, a warning where the figure
still means something, a RecordError where it does not."""

from __future__ import annotations

import numpy as np

from ..core import weighting as wt
from .record import RecordError

#: ISO 2631-1's weightings reach 80 Hz; a digital record holds content to about 0.4 x its rate, so below
#: this rate part of the band is lost (say how much).
FULL_BAND_RATE_HZ = 200.0
#: Below this rate not even Wk's most sensitive band (4-8 Hz) is in the record: no figure means anything.
MIN_RATE_HZ = 16.0
#: The weighted band [Hz] whose loss is measured.
BAND_HZ = (0.5, 80.0)
#: A channel whose range is below this [m/s^2] holds no vibration (a constant or zero axis).
CONSTANT_STD = 1e-9
G = 9.80665


def band_lost(rate_hz: float, weighting: str = "wk") -> tuple[float, float]:
    """(highest frequency kept [Hz], fraction of a broadband record's weighted r.m.s. lost) at ``rate_hz``.

    A broadband (white) acceleration's weighted mean square is the integral of |W(f)|^2 over the band; a
    record at ``rate_hz`` keeps it to 0.4 x the rate (what an anti-alias filter passes)."""
    top = min(BAND_HZ[1], 0.4 * rate_hz)
    f = np.linspace(BAND_HZ[0], BAND_HZ[1], 4001)
    w2 = np.abs(wt.analog_response(weighting, f)) ** 2
    total = np.trapezoid(w2, f)
    kept = np.trapezoid(np.where(f <= top, w2, 0.0), f)
    return top, float(1.0 - np.sqrt(kept / total))


def rate(rate_hz: float, where: str, weighting: str = "wk") -> list[str]:
    """Warnings (or a RecordError) for a record sampled at ``rate_hz``."""
    if rate_hz < MIN_RATE_HZ:
        raise RecordError(f"{where}: {rate_hz:.3g} Hz is too slow for any ISO 2631-1 figure (content to "
                          f"{0.4 * rate_hz:.2g} Hz; Wk peaks at 4-8 Hz): check the time unit")
    if rate_hz < FULL_BAND_RATE_HZ:
        top, lost = band_lost(rate_hz, weighting)
        return [f"{where}: {rate_hz:.4g} Hz keeps content to ~{top:.0f} Hz of the weighting's 0.5-80 Hz band: a "
                f"broadband record's {weighting.upper()}-weighted r.m.s. would be {100 * lost:.1f} % low "
                f"(record at >= {FULL_BAND_RATE_HZ:g} Hz for the full band)"]
    return []


#: Rows :func:`constant` looks at first (a minute at 1 kHz).
PROBE_ROWS = 65_536


def constant(values: np.ndarray, names: list[str], where: str, required: list[bool]) -> list[str]:
    """Warnings for constant channels ``values`` (N, k); RecordError for a constant one that is ``required``."""
    notes = []
    for j, name in enumerate(names):
        column = values[:, j]
        head = column[:PROBE_ROWS]  # a channel that varies in its first rows varies: no pass over the rest
        if float(head.max()) - float(head.min()) >= CONSTANT_STD:
            continue
        if float(column.max()) - float(column.min()) < CONSTANT_STD:
            what = "all zero" if not np.any(values[:, j]) else f"constant ({values[0, j]:.6g})"
            if required[j]:
                raise RecordError(f"{where}: {name} is {what} over all {values.shape[0]} samples: no vibration in it")
            notes.append(f"{where}: {name} is {what}: that axis holds no vibration (a one- or two-axis sensor?)")
    return notes


def single_channel_gravity(mean: float, others: dict[str, float], name: str, where: str) -> list[str]:
    """Warnings for one vertical channel [m/s^2] of mean ``mean``, given the means of the file's other
    acceleration columns ``others``: a channel tilted off the vertical, or gravity on another column."""
    g = abs(mean)
    if 0.2 * G < g < 0.95 * G:
        angle = float(np.degrees(np.arccos(g / G)))
        return [f"{where}: {name} reads {mean:.2f} m/s^2 at rest, g cos {angle:.0f} deg: it is ~{angle:.0f} deg "
                f"off the vertical, so its vibration is ~{100 * (1 - g / G):.0f} % low; give the three axes "
                "(--columns X,Y,Z) to align them to gravity"]
    if g < 0.2 * G:
        heavy = [k for k, v in others.items() if abs(v) > 0.5 * G]
        if heavy:
            return [f"{where}: {name} carries no gravity (mean {mean:.2f} m/s^2) but {', '.join(heavy)} does: "
                    "the vertical is another axis; give the three axes (--columns X,Y,Z)"]
    return []
