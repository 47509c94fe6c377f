"""Offline analysis of a record (``wc-vibration analyze``): the streaming integrator over a whole record.

The excitation is a :class:`~wc_vibration.recordings.Record` (a bag topic or a text file's columns, cleaned
as the live node cleans its input), integrated block-wise with the same first-order-hold discretisation
(runs of equal spacing vectorised, anything else sample by sample), and written per cushion as a bag with
the node's topic names and stamps, a CSV summary and plots.
"""

from __future__ import annotations

import csv
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from .. import bags
from ..bags import cdr
from ..core import cushions
from ..core.errors import WcVibrationError
from ..core.frequency import find_peak
from ..core.spectral import estimated_peak, h1_transmissibility
from ..core import inputs
from ..core.statespace import model_statespace
from ..core.stepper import StreamingIntegrator
from ..recordings import Record
from ..core.inputs import TOPIC_INPUTS as INPUTS

SEGMENT_TOPIC = "/wrc/segment"
#: Where the model may be driven (core/inputs.py, the rule the node follows too).
POINTS = inputs.POINTS
GROUND_FRAME_ID = inputs.GROUND_FRAME_ID


def default_point(exc: Record) -> tuple[str, str]:
    """Where ``exc`` acts when the user names no point, and why (:func:`wc_vibration.core.inputs.auto_point` on
    its input type and frame_id)."""
    return inputs.auto_point(exc.input_type, exc.frame_id)


def resolve_point(exc: Record, point: str | None) -> tuple[str, str]:
    """``point`` as given (reason: "as given"), or :func:`default_point` for ``auto`` / None."""
    try:
        return inputs.resolve_point(point, exc.input_type, exc.frame_id)
    except ValueError as err:
        raise WcVibrationError(str(err)) from None


def integrate(exc: Record, cushion: str | cushions.Cushion, point: str, input_type: str, max_gap_s: float = 0.1,
              chunk: int = 200_000, only: Sequence[str] | None = None,
              overrides: Mapping[str, float] | None = None) -> tuple[tuple[str, ...], np.ndarray, int]:
    """Absolute accelerations (N, segments) for ``cushion``; runs of equal spacing are vectorised.

    ``only`` names the segments wanted (default all; fewer cost proportionally less); ``overrides`` are
    Table 1 values to use instead (e.g. an occupant's, :meth:`~wc_vibration.core.occupants.Occupant.overrides`).
    Returns the segment names, the accelerations and the number of gap restarts.
    """
    params = cushions.resolve(cushion).parameters(overrides)
    kind = INPUTS[input_type][2]
    ss = model_statespace(params, point, kind)
    integrator = StreamingIntegrator(ss, max_gap_s=max_gap_s)
    free = tuple(s for s in ss.segments if only is None or s in only)
    rows = [ss.output_index("acceleration", s) for s in free]
    t, u = exc.stamps_ns, exc.values
    out = np.empty((u.size, len(rows)))
    d = np.diff(t)
    # Runs of equal intervals: the run ending at sample e covers samples (previous end + 1) .. e, so its
    # first sample follows the previous state by exactly the run's interval (the integrator's fast path).
    ends = np.concatenate([np.flatnonzero(d[1:] != d[:-1]) + 1, [u.size - 1]]) if d.size else np.array([0])
    out[0] = integrator.step(int(t[0]), float(u[0]))[rows]
    lo = 1
    for end in ends.tolist():
        while lo <= end:
            hi = min(end + 1, lo + chunk)
            if hi - lo == 1:
                out[lo] = integrator.step(int(t[lo]), float(u[lo]))[rows]
            else:
                out[lo:hi] = integrator.step_block(int(t[lo]), int(d[lo]), u[lo:hi], rows)
            lo = hi
    if point == "frame" and kind == "acceleration" and (only is None or "frame" in only):
        return ("frame",) + free, np.column_stack([u, out]), integrator.restarts
    return free, out, integrator.restarts


def summarize(cushion: str | cushions.Cushion, segments: tuple[str, ...], stamps: np.ndarray, accel: np.ndarray) -> dict:
    """r.m.s. and peak of seat and head acceleration, estimated and model f_res / T_peak."""
    seat, head = accel[:, segments.index("seat")], accel[:, segments.index("head_neck")]
    cushion = cushions.resolve(cushion)
    summary = {"cushion": cushion.name, "samples": int(stamps.size),
               "seat_rms": float(np.sqrt(np.mean(seat ** 2))), "seat_peak": float(np.max(np.abs(seat))),
               "head_rms": float(np.sqrt(np.mean(head ** 2))), "head_peak": float(np.max(np.abs(head)))}
    peak = find_peak(cushion.parameters())
    summary.update(model_f_res_hz=peak.f_res_hz, model_t_peak=peak.t_peak, est_f_res_hz=None, est_t_peak=None)
    if "frame" in segments and stamps.size > 16:
        fs = 1e9 / float(np.median(np.diff(stamps)))
        try:
            est = h1_transmissibility(accel[:, segments.index("frame")], seat, fs, 4.0, 0.5, 20.0)
            peak = estimated_peak(est)
            summary.update(est_f_res_hz=peak.f_res_hz, est_t_peak=peak.t_peak, est_valid=peak.valid,
                           est_coherence=peak.coherence)
            summary["estimate"] = est
        except WcVibrationError:
            pass
    return summary


def write_outputs_bag(path: Path, segments: tuple[str, ...], stamps: np.ndarray, accel: np.ndarray,
                      storage: str = "mcap", progress=None) -> None:
    """The node's per-sample topics (``/wc_vibration/accel/<segment>``) for one cushion."""
    writer = bags.BagWriter(path, storage)
    try:
        encoders = []
        for s in segments:
            writer.add(f"/wc_vibration/accel/{s}", "geometry_msgs/msg/AccelStamped")
            encoders.append((f"/wc_vibration/accel/{s}", cdr.AccelStampedEncoder(s)))
        window = 200_000  # samples per block: bounded memory, chunks of every topic close together in time
        for lo in range(0, stamps.size, window):
            hi = min(lo + window, stamps.size)
            for j, (topic, enc) in enumerate(encoders):
                writer.write_block(topic, stamps[lo:hi], enc.encode_block(stamps[lo:hi],
                                                                          {"accel.linear.z": accel[lo:hi, j]}))
            if progress:
                progress(hi)
        writer.close()
    except BaseException:
        writer.abort()
        raise


class Progress:
    """A one-line progress bar on stderr (only when stderr is a terminal or ``force``)."""

    def __init__(self, total: int, label: str, force: bool = False) -> None:
        self.total, self.label = max(int(total), 1), label
        self.enabled = force or sys.stderr.isatty()

    def __call__(self, done: int) -> None:
        if not self.enabled:
            return
        frac = min(done / self.total, 1.0)
        bar = "#" * int(30 * frac)
        sys.stderr.write(f"\r{self.label} [{bar:<30}] {100 * frac:5.1f} %")
        if frac >= 1.0:
            sys.stderr.write("\n")
        sys.stderr.flush()


def write_csv(path: Path, rows: list[dict]) -> None:
    keys = ["cushion", "samples", "seat_rms", "seat_peak", "head_rms", "head_peak", "model_f_res_hz",
            "model_t_peak", "est_f_res_hz", "est_t_peak", "seat_a_w", "seat_mtvv", "seat_vdv", "seat_crest_factor",
            "head_a_w", "head_vdv", "seat_comfort", "health_zone", "seat_vdv_low", "seat_vdv_high", "rank_group",
            "outside_validated_band", "cushion_set"]
    rows = [{**r, "seat_vdv_low": (r.get("seat_vdv_ci") or [None])[0], "seat_vdv_high": (r.get("seat_vdv_ci") or
                                                                                         [None, None])[1]} for r in rows]
    with open(path, "w", newline="", encoding="utf-8") as stream:
        writer = csv.DictWriter(stream, keys, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: ("" if row.get(k) is None else row[k]) for k in keys})
