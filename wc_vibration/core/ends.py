"""What a record's ends hold: the sensor placed or picked up, found by where the worst second falls.

A ride recorded on a phone or a logger starts and ends with the device in a hand: its worst second (the MTVV)
then lies within the first or last few seconds, and it decides the verdict of the whole record. This module
finds that and names the trim (``--start`` / ``--end``) that leaves it out; numpy only.
"""

from __future__ import annotations

import math

import numpy as np

from .exposure import RUNNING_TAU_S, running_rms

#: The worst second within this long [s] of either end is taken for handling ...
EDGE_S = 3.0
#: ... where it is this many times the worst second of the rest of the record (a steady ride's seconds are alike).
HANDLING_FACTOR = 1.5
#: A sensor turned by more than this [deg] within EDGE_S of an end, against its median orientation, was handled.
TURNED_DEG = 20.0


def handling(weighted: np.ndarray, fs_hz: float, what: str = "the record") -> list[str]:
    """Warnings for a worst second at an end of ``weighted`` (N,) or (N, channels) (k-weighted accelerations,
    the largest channel counting), each with the trim that leaves it out; [] where there is none.

    The worst second is the 1 s of the highest linear running r.m.s.: the window that ends at sample i spans
    [t_i - 1 s, t_i]. Within :data:`EDGE_S` of the start (the window's start) or of the end (its end), it is
    named with ``--start`` just after it or ``--end`` just before it (to 0.1 s), where it stands out: at least
    :data:`HANDLING_FACTOR` times the worst second away from the ends.
    """
    x = np.asarray(weighted, dtype=float)
    x = x[:, None] if x.ndim == 1 else x
    n = x.shape[0]
    span = (n - 1) / fs_hz
    if span < 4 * EDGE_S:  # a record this short is all ends
        return []
    level = np.max(np.column_stack([running_rms(x[:, j], fs_hz) for j in range(x.shape[1])]), axis=1)
    first = int(round(RUNNING_TAU_S * fs_hz))  # windows that lie whole in the record
    i = first + int(np.argmax(level[first:]))
    end_t = i / fs_hz
    begin_t = end_t - RUNNING_TAU_S
    t = np.arange(n) / fs_hz
    inner = (t - RUNNING_TAU_S >= EDGE_S) & (t <= span - EDGE_S)  # the windows away from both ends
    if not np.any(inner) or level[i] < HANDLING_FACTOR * float(np.max(level[inner])):
        return []
    out = []
    if begin_t < EDGE_S:
        out.append(f"{what}: the worst second ({begin_t:.1f}-{end_t:.1f} s, running r.m.s. {level[i]:.3g} m/s^2) "
                   f"lies within {EDGE_S:g} s of the start: the sensor being placed? --start "
                   f"{math.ceil(end_t * 10) / 10:g} leaves it out")
    elif end_t > span - EDGE_S:
        out.append(f"{what}: the worst second ({begin_t:.1f}-{end_t:.1f} s of {span:.1f} s, running r.m.s. "
                   f"{level[i]:.3g} m/s^2) lies within {EDGE_S:g} s of the end: the sensor picked up? --end "
                   f"{math.floor(begin_t * 10) / 10:g} leaves it out")
    return out


def turned(up: np.ndarray, up_rate_hz: float, what: str = "the record") -> list[str]:
    """Warnings for a sensor whose up direction ``up`` (M, 3), sampled at ``up_rate_hz``, turns by more than
    :data:`TURNED_DEG` within :data:`EDGE_S` of an end against the rest of the record (the phone picked up, a
    logger put down), each with the trim that leaves it out."""
    u = np.asarray(up, dtype=float)
    n = u.shape[0]
    edge = int(round(EDGE_S * up_rate_hz))
    if n < 4 * edge or edge < 1:
        return []
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    middle = np.median(u[edge:n - edge], axis=0)
    middle /= np.linalg.norm(middle)
    angle = np.degrees(np.arccos(np.clip(u @ middle, -1.0, 1.0)))
    span = (n - 1) / up_rate_hz
    out = []
    head = np.flatnonzero(angle[:edge] > TURNED_DEG)
    if head.size:
        last = (head[-1] + 1) / up_rate_hz
        out.append(f"{what}: the sensor is turned {angle[:edge].max():.0f} deg from its ride orientation in the first "
                   f"{last:.1f} s: being placed? --start {math.ceil(last * 10) / 10:g} leaves it out")
    tail = np.flatnonzero(angle[n - edge:] > TURNED_DEG)
    if tail.size:
        first = (n - edge + tail[0]) / up_rate_hz
        out.append(f"{what}: the sensor turns {angle[n - edge:].max():.0f} deg from its ride orientation at "
                   f"{first:.1f} s of {span:.1f} s: picked up? --end {math.floor(first * 10) / 10:g} leaves it out")
    return out
