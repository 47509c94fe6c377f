"""Whether a record can carry the figures asked of it: each finding one line, a warning where the figure
still means something, a RecordError where it does not."""

from __future__ import annotations

import math

import numpy as np

from ..core import weighting as wt
from .errors import RecordError

#: ISO 2631-1's weightings reach 80 Hz; a digital record holds content to about 0.4 x its rate, so below
#: this rate part of the band is lost (say how much).
FULL_BAND_RATE_HZ = 200.0
#: Below this rate not even Wk's most sensitive band (4-8 Hz) is in the record: no figure means anything.
MIN_RATE_HZ = 16.0
#: The weighted band [Hz] whose loss is measured.
BAND_HZ = (0.5, 80.0)
#: A channel whose range is below this [m/s^2] holds no vibration (a constant or zero axis).
CONSTANT_STD = 1e-9
from ..core.units import G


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
        if lost < 0.0005:  # a phone's 199.8 Hz loses nothing worth a word
            return []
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


#: Samples at a channel's extreme value, and runs of two or more of them, from which it reads as clipped at
#: the sensor's range (a peak of a smooth signal may touch its maximum twice in a row once, not again and again).
CLIP_MIN_SAMPLES = 3
CLIP_MIN_RUNS = 2
#: Fraction of rows equal to the row before from which the record holds values (a logger repeating its last).
HELD_FRACTION = 0.01
#: Quantisation noise (step / sqrt 12) above this fraction of a channel's standard deviation is coarse.
COARSE_FRACTION = 0.05
#: Rows the quantisation step is looked for in.
QUANT_ROWS = 65_536


def recorded(readings: np.ndarray, scale: float, names: list[str], where: str) -> list[str]:
    """Warnings for what a sensor does to its readings (N, k) in the file's unit (``scale`` to m/s^2):
    clipping at its range, held values, coarse quantisation; each with what it does to the figures."""
    out = []
    n = readings.shape[0]
    for j, name in enumerate(names):
        c = readings[:, j]
        for side, value in (("maximum", float(c.max())), ("minimum", float(c.min()))):
            at = c == value
            count = int(np.count_nonzero(at))
            if count < CLIP_MIN_SAMPLES:
                continue
            pairs = at[1:] & at[:-1]  # a sample at the extreme right after another
            runs = int(np.count_nonzero(pairs[1:] & ~pairs[:-1])) + int(pairs[0])  # runs of two or more
            if runs >= CLIP_MIN_RUNS:
                out.append(f"{where}: {name} is clipped: {count} samples at its {side} {value:.6g} (the sensor's "
                           f"range?) in {runs} runs; peaks, MTVV and VDV are low there, a_w a little: record with a "
                           "wider range")
        head = c[:QUANT_ROWS]
        steps = np.abs(np.diff(head))
        steps = steps[steps > 0]
        std = float(np.std(head))
        if steps.size and std > 0:
            step = float(steps.min())
            on_grid = np.abs(head / step - np.round(head / step)) < 1e-3
            noise = step / math.sqrt(12.0)
            if on_grid.mean() > 0.99 and noise > COARSE_FRACTION * std:
                out.append(f"{where}: {name} is coarsely quantised: steps of {step * scale:.3g} m/s^2, quantisation "
                           f"noise {noise * scale:.3g} m/s^2 r.m.s. is {100 * noise / std:.0f} % of the channel's "
                           "variation and adds to every r.m.s. figure: record with a finer resolution")
    if n > 1:
        first = readings[:, 0]
        # a row equal to the one before repeats its first channel too: that count bounds the whole rows' count
        repeats = int(np.count_nonzero(first[1:] == first[:-1]))
        if repeats <= HELD_FRACTION * (n - 1):
            return out
        same = ~np.any(readings[1:] != readings[:-1], axis=1)
        fraction = float(np.count_nonzero(same)) / (n - 1)
        if fraction > HELD_FRACTION:
            out.append(f"{where}: {100 * fraction:.1f} % of the rows repeat the row before exactly (held values: a "
                       "logger or app repeating its last reading): the record's high frequencies read low there")
    return out


#: A rate that changes by more than this between parts of a record is worth a word (a phone's screen lock).
RATE_CHANGE = 0.2
#: Samples per part the rate is compared over.
RATE_PART_SAMPLES = 500


def rate_changes(stamps_ns: np.ndarray, rate_hz: float, where: str, intervals: np.ndarray | None = None) -> list[str]:
    """A warning where the median rate of parts of the record differs from the whole's by more than
    :data:`RATE_CHANGE` (gaps aside): their rate, their share of the record and where they begin."""
    d = np.diff(stamps_ns) if intervals is None else intervals
    parts = d.size // RATE_PART_SAMPLES
    if parts < 2 or d.min() == d.max():
        return []
    medians = np.median(d[:parts * RATE_PART_SAMPLES].reshape(parts, RATE_PART_SAMPLES), axis=1)
    rates = 1e9 / medians
    off = np.flatnonzero(np.abs(rates / rate_hz - 1.0) > RATE_CHANGE)
    if not off.size:
        return []
    k = int(off[0])
    return [f"{where}: the rate changes within the file: {float(np.median(rates[off])):.4g} Hz in {off.size} of "
            f"{parts} parts (from {(stamps_ns[k * RATE_PART_SAMPLES] - stamps_ns[0]) * 1e-9:.1f} s), {rate_hz:.4g} Hz "
            "elsewhere (phones slow down when the screen locks): the record is resampled at the median rate, and "
            "its slower parts hold content to 0.4 x their rate only"]
