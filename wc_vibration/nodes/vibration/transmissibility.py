"""The vibration node's seat transmissibility: the model's curve and the cushion in use (latched
``~/transmissibility/model``, ``~/cushion``), and the curve estimated from the stream (``~/transmissibility/
estimate`` every ``transmissibility.period_s``, H1 over a sliding Welch window)."""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64, Float64MultiArray, MultiArrayDimension, MultiArrayLayout

from ...core.model import UNITS
from ...core.spectral import EstimatedPeak, StreamingH1, estimated_peak
from . import cushion_params as cp
from .declaration import Settings
from .model import Stream
from .statuses import key_unit

#: Latched topics (the model, the cushion): a subscriber that joins later gets the last message.
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     history=HistoryPolicy.KEEP_LAST)
#: No QoS-event handlers on the node's publishers: rclpy adds every handler to the wait set of every executor
#: iteration, which is the node's dominant per-sample cost (about three quarters, profiled). The warning they
#: would log is for a subscriber asking for more than a publisher offers.
QUIET = PublisherEventCallbacks(use_default_callbacks=False)


def array_message(rows: dict[str, np.ndarray], column_label: str) -> Float64MultiArray:
    """Float64MultiArray of equal rows; dim[0] is labelled with the row names (comma separated)."""
    names = list(rows)
    n = len(next(iter(rows.values())))
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=",".join(names), size=len(names), stride=len(names) * n),
                      MultiArrayDimension(label=column_label, size=n, stride=n)]
    msg.data = np.concatenate([np.asarray(rows[k], dtype=float) for k in names]).tolist()
    return msg


def publish_curve(publishers: dict, columns: dict) -> None:
    """A curve as one array per quantity, all of one length (``.../frequency_hz`` the x of the others): a
    plotting tool draws ``magnitude.data[:]`` against ``frequency_hz.data[:]``."""
    for name, publisher in publishers.items():
        values = np.asarray(columns[name], dtype=float)
        publisher.publish(Float64MultiArray(
            layout=MultiArrayLayout(dim=[MultiArrayDimension(label=name, size=values.size, stride=values.size)]),
            data=values.tolist()))


class Transmissibility:
    """The model's and the stream's seat transmissibility of a node.

    ``window`` is the sliding Welch window the input part pushes (reference, response) pairs into; it is reset
    when the model switches or the stream restarts (:meth:`reset`).
    """

    def __init__(self, node: Node, settings: Settings, stream: Stream) -> None:
        self.node, self.settings, self.stream = node, settings, stream
        p = node.param
        self.window = StreamingH1(p("transmissibility.segment_s"), p("transmissibility.overlap"),
                                  max(p("transmissibility.window_s"), p("transmissibility.segment_s")),
                                  p("transmissibility.fmax_hz"))
        self.peak: EstimatedPeak | None = None  # of the last estimate
        self.model_pub = node.create_publisher(Float64MultiArray, "~/transmissibility/model", LATCHED,
                                               event_callbacks=QUIET)
        self.estimate_pub = node.create_publisher(Float64MultiArray, "~/transmissibility/estimate", 10,
                                                  event_callbacks=QUIET)
        # the same curves for plotting tools: one array per quantity, and the estimate's peak as numbers
        self.model_curve_pubs = {q: node.create_publisher(Float64MultiArray, f"~/transmissibility/model/{q}",
                                                          LATCHED, event_callbacks=QUIET)
                                 for q in ("frequency_hz", "magnitude")}
        self.estimate_curve_pubs = {q: node.create_publisher(Float64MultiArray, f"~/transmissibility/estimate/{q}",
                                                             10, event_callbacks=QUIET)
                                    for q in ("frequency_hz", "magnitude", "coherence")}
        self.estimate_peak_pubs = {q: node.create_publisher(Float64, f"~/transmissibility/estimate/{q}", 10,
                                                            event_callbacks=QUIET) for q in ("f_res_hz", "t_peak")}
        self.cushion_pub = node.create_publisher(DiagnosticArray, "~/cushion", LATCHED, event_callbacks=QUIET)

    def reset(self) -> None:
        """An empty window and no estimate (a new model, or the stream restarted)."""
        self.window.reset()
        self.peak = None

    def publish_model(self, model: cp.Candidate, label: str, status: DiagnosticStatus) -> None:
        """The model's curve and ``~/cushion`` (``status``, see :meth:`cushion_status`)."""
        self.model_pub.publish(array_message({"frequency_hz": model.curve_hz, "magnitude": model.curve},
                                             f"frequency; cushion {label}"))
        publish_curve(self.model_curve_pubs, {"frequency_hz": model.curve_hz, "magnitude": model.curve})
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.node.get_clock().now().to_msg()
        array.header.frame_id = self.stream.frame_id
        self.cushion_pub.publish(array)

    def cushion_status(self, model: cp.Candidate, label: str) -> DiagnosticStatus:
        """The latched ``~/cushion``: the cushion and model in use, for a subscriber that joins at any time."""
        params, peak = model.params, model.peak
        status = DiagnosticStatus(name=f"{self.settings.status_prefix}: cushion", level=DiagnosticStatus.OK,
                                  hardware_id=self.node.get_fully_qualified_name(),
                                  message=f"cushion {label}: f_res {peak.f_res_hz:.2f} Hz, T_peak {peak.t_peak:.3f}")
        values = {"cushion": self.node.param(cp.PRESET), "label": label,
                  "model_f_res_hz": f"{peak.f_res_hz:.3f}", "model_t_peak": f"{peak.t_peak:.4f}",
                  "input_type": self.settings.input_type, "input_point": self.settings.point}
        for symbol in ("c4", "k4", "m4"):  # the cushion first, then the rest of Table 1
            values[f"{symbol} [{key_unit(UNITS[symbol[0]])}]"] = f"{params[symbol]:g}"
        values.update({f"{symbol} [{key_unit(UNITS[symbol[0]])}]": f"{value:g}"
                       for symbol, value in params.values.items() if symbol not in ("c4", "k4", "m4")})
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        return status

    def publish_estimate(self) -> None:
        """The estimate from the window (nothing before a whole Welch segment) and its peak."""
        est = self.window.estimate()
        if est is None:
            return
        self.estimate_pub.publish(array_message({"frequency_hz": est.frequency_hz, "magnitude": est.magnitude,
                                                 "coherence": est.coherence}, "frequency"))
        publish_curve(self.estimate_curve_pubs, {"frequency_hz": est.frequency_hz,
                                                 "magnitude": est.magnitude, "coherence": est.coherence})
        self.peak = peak = estimated_peak(est)
        for name, value in (("f_res_hz", peak.f_res_hz), ("t_peak", peak.t_peak)):
            self.estimate_peak_pubs[name].publish(Float64(data=float(value) if peak.valid else float("nan")))

    def values(self) -> dict[str, str]:
        """/diagnostics keys of the estimated peak: reported only when the estimate is valid."""
        peak = self.peak
        if peak is None:
            return {"estimate_valid": "false", "estimate_f_res_hz": "nan", "estimate_t_peak": "nan",
                    "estimate_coherence": "nan", "estimate_note": "no complete Welch segment yet"}
        out = {"estimate_valid": str(peak.valid).lower(),
               "estimate_f_res_hz": f"{peak.f_res_hz:.3f}" if peak.valid else "nan",
               "estimate_t_peak": f"{peak.t_peak:.4f}" if peak.valid else "nan",
               "estimate_coherence": f"{peak.coherence:.3f}"}
        if not peak.valid:
            out["estimate_note"] = peak.reason
        return out
