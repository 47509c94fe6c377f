"""What the vibration node's parts share: the model in use (:class:`LiveModel`) and the stream's recent facts
(:class:`Stream`). rclpy-free; each part is handed these by the node rather than reaching into another part."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from ...core.stepper import StreamingIntegrator
from ...core.units import NS_PER_S
from .cushion_params import Candidate


class LiveModel:
    """The model the node integrates: its parameters, state space and peak, and the integrator that carries its
    state. The output rows of every segment are fixed for the node's life (the input point and kind are
    read-only), so a switch (:meth:`use`) changes the matrices, never the rows.

    Parameters
    ----------
    start : Candidate
        The checked start-up model (cushion_params.build_candidate).
    max_gap_s : float
        ``input.max_gap_s`` [s]: a longer interval restarts the model from rest.
    kind : str
        ``acceleration`` or ``displacement``: what the input is.
    """

    def __init__(self, start: Candidate, max_gap_s: float, kind: str) -> None:
        self.params, self.ss, self.peak = start.params, start.ss, start.peak
        self.kind = kind
        self.integrator = StreamingIntegrator(start.ss, max_gap_s=max_gap_s)
        self.rows = {s: start.ss.output_index("acceleration", s) for s in start.ss.segments}
        #: the transmissibility estimate's channels: (source "out" | "input", reference row, response row);
        #: frame/seat acceleration when both exist, else the input against the seat
        if "frame" in start.ss.segments:
            self.estimate_channels = ("out", start.ss.output_index("acceleration", "frame"),
                                      start.ss.output_index("acceleration", "seat"))
        elif kind == "acceleration":
            self.estimate_channels = ("input", None, start.ss.output_index("acceleration", "seat"))
        else:
            self.estimate_channels = ("input", None, start.ss.output_index("displacement", "seat"))

    def use(self, model: Candidate) -> None:
        """Switch to ``model``; the integrator keeps its state."""
        self.params, self.ss, self.peak = model.params, model.ss, model.peak
        self.integrator.set_model(model.ss)

    def set_max_gap(self, max_gap_s: float) -> None:
        self.integrator.max_gap_ns = int(round(max_gap_s * NS_PER_S))


@dataclass
class Stream:
    """The input stream's recent facts, written by the input part on every message and read by the others:
    the header.frame_id of the last sample, and when the last message arrived (perf_counter ns, accepted or
    not)."""

    frame_id: str = ""
    last_message_ns: int = field(default_factory=time.perf_counter_ns)

    def idle_s(self) -> float:
        """Seconds since the last message arrived."""
        return (time.perf_counter_ns() - self.last_message_ns) / NS_PER_S
