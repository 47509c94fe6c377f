"""The vibration node's health on /diagnostics: one status of the input (rejections, losses, jumps, publishers,
frame_ids, QoS, rate, staleness), the model and the estimate. The exposure verdict goes to ``~/exposure/*``
only, so an aggregator's device state is not the occupant's exposure zone."""

from __future__ import annotations

import time
from collections import Counter, deque

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from ...core.units import NS_PER_S
from . import cushion_params as cp
from .calibration import LiveCalibration
from .declaration import Settings
from .exposure import Exposure
from .inputs import STAMP_ZERO_HINT, Inputs
from .model import LiveModel, Stream
from .statuses import low_rate_hint, node_name
from .transmissibility import QUIET, Transmissibility

#: The input is stale after this many expected intervals without a message, and at least STALE_MIN_S [s]
#: (measured on the steady clock, from the last message that arrived, accepted or not).
STALE_INTERVALS = 5
STALE_MIN_S = 0.5


class Diagnostics:
    """The ``<node>: model`` status on /diagnostics, from what the other parts count (read through the parts
    handed in, never written)."""

    def __init__(self, node: Node, settings: Settings, model: LiveModel, stream: Stream, inputs: Inputs,
                 exposure: Exposure, transmissibility: Transmissibility, calibration: LiveCalibration) -> None:
        self.node, self.settings, self.model, self.stream = node, settings, model, stream
        self.inputs, self.exposure, self.transmissibility, self.calibration = inputs, exposure, transmissibility, \
            calibration
        self.pub = node.create_publisher(DiagnosticArray, "/diagnostics", 10, event_callbacks=QUIET)
        self.time_jumps = 0
        self._last_jump: tuple[float, str] | None = None  # (steady time, what jumped)
        self._started = self._last_tick = time.monotonic()
        self._low_rate_said = False
        self._window_counts = (0, 0)  # processed, busy_ns at the last tick
        self._rejection_history: deque[tuple[float, Counter[str]]] = deque([(self._last_tick, Counter())])
        self._loss_history: deque[tuple[float, int, int]] = deque([(self._last_tick, 0, 0)])  # lost, processed

    def jumped(self, what: str) -> None:
        """The stream jumped back (``what``: the stamps); reported for ``diagnostics.window_s``."""
        self.time_jumps += 1
        self._last_jump = (time.monotonic(), what)

    def publish(self) -> None:
        """One status on /diagnostics."""
        node, p, inputs = self.node, self.node.param, self.inputs
        now = time.monotonic()
        elapsed = max(now - self._last_tick, 1e-9)
        processed = inputs.processed - self._window_counts[0]
        busy = inputs.busy_ns - self._window_counts[1]
        self._window_counts, self._last_tick = (inputs.processed, inputs.busy_ns), now
        peak = self.model.peak
        window_s = p("diagnostics.window_s")
        recent = self._recent_rejections(now, window_s)
        status = DiagnosticStatus(name=f"{self.settings.status_prefix}: model",
                                  hardware_id=node.get_fully_qualified_name())
        topic = inputs.subscription.topic_name
        publishers = node.get_publishers_info_by_topic(topic)
        names = sorted({node_name(i.node_namespace, i.node_name) for i in publishers})
        problems = []
        if recent:
            problems.append(f"{sum(recent.values())} rejected in the last {window_s:g} s "
                            f"({', '.join(f'{reason} {n}' for reason, n in sorted(recent.items()))})")
        errors = []  # nothing can arrive: ERROR (diagnostic_updater's FrequencyStatus gives ERROR for no events)
        lost, total = self._recent_losses(now, window_s)
        if total and 100.0 * lost / total > p("diagnostics.lost_warn_percent"):
            problems.append(f"{lost} of {total} samples ({100.0 * lost / total:.2g} %) lost on the way in the last "
                            f"{window_s:g} s (more than diagnostics.lost_warn_percent "
                            f"{p('diagnostics.lost_warn_percent'):g} %)")
        if self._last_jump is not None and now - self._last_jump[0] <= window_s:
            problems.append(f"time jumped back ({self._last_jump[1]}): model and exposure restarted")
        frames = {raw.decode("utf-8", "replace"): n for raw, n in inputs.frames_seen.items()}
        inputs.frames_seen.clear()
        log = node.get_logger()
        if len(frames) > 1:
            problems.append(f"{len(frames)} frame_ids on '{topic}' in the last {elapsed:.0f} s ("
                            + ", ".join(f"{name or '(empty)'} {n}" for name, n in sorted(frames.items()))
                            + "): two sensors on one topic are merged into one signal")
            log.warning(problems[-1], throttle_duration_sec=30.0)
        if len(publishers) > 1:
            problems.append(f"{len(publishers)} publishers on '{topic}' ({', '.join(names)}): their samples "
                            "would be merged into one signal")
            log.warning(problems[-1], throttle_duration_sec=30.0)
        idle_s = self.stream.idle_s()
        seen = inputs.processed or inputs.rejected
        expected_s = inputs.expected_interval_s()
        if seen and expected_s is not None and idle_s > max(STALE_INTERVALS * expected_s, STALE_MIN_S):
            problems.append(f"input stale: no sample for {idle_s:.1f} s (expected every {1000 * expected_s:.3g} ms)")
        waited = now - self._started
        qos = sum(inputs.incompatible_qos.values())
        qos_text = ", ".join(f"{k} {n}" for k, n in sorted(inputs.incompatible_qos.items()))
        if not seen and waited > p("diagnostics.no_input_after_s"):
            errors.append(f"no input on '{topic}' for {waited:.0f} s: {len(publishers)} publisher(s)"
                          + (f" ({', '.join(names)})" if names else "")
                          + (f", {qos} incompatible QoS event(s) ({qos_text}): their samples can never arrive"
                             if qos else ""))
        elif qos and not total and (not seen or idle_s > window_s):
            errors.append(f"a publisher on '{topic}' offers an incompatible QoS ({qos_text}) and no sample came in "
                          f"the last {window_s:g} s: nothing can arrive from it")
        elif qos:
            problems.append(f"{qos} incompatible QoS event(s) on '{topic}' ({qos_text}): that publisher's samples "
                            "never arrive")
        status.level = (DiagnosticStatus.ERROR if errors else DiagnosticStatus.WARN if problems
                        else DiagnosticStatus.OK)
        status.message = "; ".join([f"cushion {p(cp.PRESET)}; {inputs.processed} samples"] + errors + problems
                                   + ([] if seen or problems or errors else ["waiting for input"]))
        tracker = self.exposure.tracker
        rate = tracker.fs_hz
        values = {
            "cushion": p(cp.PRESET),
            "model_f_res_hz": f"{peak.f_res_hz:.3f}", "model_t_peak": f"{peak.t_peak:.4f}",
            **self.transmissibility.values(),
            "samples_processed": str(inputs.processed),
            "samples_rejected": str(sum(inputs.rejected.values())),
            "samples_rejected_recent": str(sum(recent.values())),
            "rejected_per_s_recent": f"{sum(recent.values()) / window_s:.3g}",
            "recent_window_s": f"{window_s:g}",
            **self._clock_values(),
            "gap_restarts": str(self.model.integrator.restarts),
            "time_jumps": str(self.time_jumps),
            "last_time_jump": self._last_jump[1] if self._last_jump else "none",
            "input_idle_s": f"{idle_s:.2f}" if seen else "nan",
            "input_rate_hz": f"{processed / elapsed:.1f}",
            "stream_rate_hz": f"{rate:.4f}" if rate else "nan",
            "input_frame_id": self.stream.frame_id if seen else "none",
            "input_frame_ids_recent": ",".join(sorted(frames)) or "none",
            "publishers": str(len(publishers)), "publisher_nodes": ",".join(names) or "none",
            "incompatible_qos_events": str(qos),
            "processing_time_us_per_sample": f"{busy / max(processed, 1) / 1000:.2f}",
        }
        values.update({f"rejected_{reason}": str(n) for reason, n in sorted(inputs.rejected.items())})
        values.update({f"callback_errors_{where}": str(n) for where, n in sorted(node.callback_errors.items())})
        hints = []
        if recent.get("stamp_zero"):
            hints.append(STAMP_ZERO_HINT)
        low = low_rate_hint(rate, tracker.weighting) if rate else ""
        if low:
            hints.append(low)
            if not self._low_rate_said:
                self._low_rate_said = True
                log.warning(low)
        if hints:
            values["hint"] = "; ".join(hints)
        values.update(self.calibration.values())
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = node.get_clock().now().to_msg()
        self.pub.publish(array)

    def _clock_values(self) -> dict[str, str]:
        """Missed samples (counted against the recovered clock, or by the stamp intervals with input.clock
        stamps) and the clock's state."""
        clock = self.inputs.clock
        samples, times = self.inputs.lost
        missed = {"samples_missed": str(samples), "intervals_with_missed_samples": str(times)}
        if clock is None:
            return {**missed, "clock": "stamps"}
        return {**missed,
                "clock": "recovered" if clock.settled else "settling",
                "clock_rate_hz": f"{NS_PER_S / clock.period_ns:.4f}" if clock.period_ns else "nan",
                "clock_stamps": "timely" if clock.timely else "bursty or jittered",
                "clock_phase_steps": str(clock.phase_steps), "clock_rate_changes": str(clock.rate_changes),
                "clock_held_samples": str(clock.held), "clock_stalls": str(self.inputs.stalls)}

    def _recent_losses(self, now: float, window_s: float) -> tuple[int, int]:
        """(lost, lost + processed) within about the last ``window_s`` of the steady clock, as
        :meth:`_recent_rejections` counts."""
        lost, processed = self.inputs.lost[0], self.inputs.processed
        history = self._loss_history
        history.append((now, lost, processed))
        while len(history) > 1 and history[1][0] <= now - window_s:
            history.popleft()
        _, lost0, processed0 = history[0]
        return lost - lost0, (lost - lost0) + (processed - processed0)

    def _recent_rejections(self, now: float, window_s: float) -> Counter:
        """Samples rejected (by reason) within about the last ``window_s`` of the steady clock: the counts now
        less those of the newest tick at least ``window_s`` ago (or of the start)."""
        rejected = self.inputs.rejected
        history = self._rejection_history
        history.append((now, Counter(rejected)))
        while len(history) > 1 and history[1][0] <= now - window_s:
            history.popleft()
        return rejected - history[0][1]
