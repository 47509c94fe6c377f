"""The vibration node's input: the excitation and the measured seat as raw CDR, read at fixed offsets, stamped,
checked and counted (a rejected sample never touches the state), and integrated sample by sample or in blocks."""

from __future__ import annotations

import math
import time
from collections import Counter
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped, PointStamped
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import QoSPolicyKind, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import Imu
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from ..core import calibration as cal
from ..core.clock import SampleClock
from ..core.errors import InputError
from ..core.gravity import TrackingGravity, forward_vector, horizontal
from ..core.timeline import CONFIRM_S, GAP, JUMP, StampGate
from ..core.triaxial import LiveTriaxial
from ..core.stepper import NS_PER_S
from ..bags import cdr
from .node_parameters import GRAVITY

MSGTYPES = {"imu": "sensor_msgs/msg/Imu", "accel": "geometry_msgs/msg/AccelStamped",
            "displacement": "geometry_msgs/msg/PointStamped", "accel_array": "std_msgs/msg/Float64MultiArray"}
MESSAGES = {"imu": Imu, "accel": AccelStamped, "displacement": PointStamped, "accel_array": Float64MultiArray}
IMU_TYPE = MSGTYPES["imu"]
#: accel_array input faster than real time: weight the exposure every this many samples, not only at 1 Hz.
EXPOSURE_FLUSH_SAMPLES = 20_000
#: Intervals whose median is the stream's rate for counting missed samples until the exposure knows it.
FIRST_INTERVALS = 15
#: A rejected sample is logged at most this often [s] per reason.
REJECT_LOG_S = 5.0
STAMP_ZERO_HINT = ("header.stamp is 0: publish stamped messages, e.g. `header: auto`, or set "
                   "`input.stamp_source: receipt`")


class InputMixin:
    """Subscriptions and the per-sample hot path of :class:`~.vibration_node.VibrationNode`."""

    def _setup_subscription(self) -> None:
        self.triaxial = {}  # the measured channels on three axes, with imu input and input.axis gravity
        self.gate = None  # stamped input: which samples continue the timeline (core/timeline.py)
        self.clock = None  # stamped input: the sensor's sample clock recovered from the stamps (core/clock.py)
        self.stalls = 0  # silences of the stamps beyond input.max_gap_s that the clock took for the host's stall
        self._first_intervals: list[int] = []
        self._reject_logged: dict[str, float] = {}  # reason -> when it was last logged (steady clock)
        self.frames_seen: Counter[bytes] = Counter()  # input frame_ids since the last diagnostics tick
        self.incompatible_qos: Counter[str] = Counter()  # {policy: events} of publishers the subscription refused
        events = SubscriptionEventCallbacks(incompatible_qos=self._on_incompatible_qos)
        if self._p("input.qos_reliability") == "reliable":
            qos = QoSProfile(depth=self._p("input.qos_depth"), reliability=ReliabilityPolicy.RELIABLE)
        else:
            qos = QoSProfile(depth=self._p("input.qos_depth"), reliability=qos_profile_sensor_data.reliability,
                             durability=qos_profile_sensor_data.durability)
        if self.input_type == "accel_array":
            self.subscription = self.create_subscription(Float64MultiArray, "excitation",
                                                         self._guarded("excitation", self._on_array), qos,
                                                         event_callbacks=events)
            return
        # Single samples arrive as raw CDR and are read at their fixed offsets (wc_vibration.bags.cdr): a typed
        # take of an Imu costs tens of microseconds, the read ~1 us.
        self._msgtype = MSGTYPES[self.input_type]
        axis = self._p("input.axis")
        self._field = {"imu": GRAVITY if axis == GRAVITY else f"linear_acceleration.{axis}",
                       "accel": "accel.linear.z", "displacement": "point.z"}[self.input_type]
        self._trackers = {"": TrackingGravity(), "measured_seat_": TrackingGravity()}
        self._forward = tuple(forward_vector(self._p("input.forward")))
        self._axes: dict[str, tuple[float, float, float]] = {}
        self._seat_last_ns = -1
        if self.input_type == "imu" and axis == GRAVITY:
            self.triaxial["input"] = LiveTriaxial("seat", self._p("input.max_gap_s"))
            if self.measurement == "imu":
                self.triaxial["measured_seat"] = LiveTriaxial("seat", self._p("input.max_gap_s"))
        self.triaxial_pubs = {name: self.create_publisher(DiagnosticArray, f"~/exposure/measured_{name.split('_')[-1]}",
                                                          10) for name in self.triaxial}
        self._gravity = self._p("input.gravity") if self._p("input.remove_gravity") else 0.0
        self._stamp_on_receipt = self._p("input.stamp_source") == "receipt"
        self.gate = StampGate(self.integrator.max_gap_ns, self._p("input.jump_confirm_samples"),
                              int(CONFIRM_S * NS_PER_S))
        if self._p("input.clock") == "recovered":
            self.clock = SampleClock(self._p("input.clock_settle_s"))
        self.subscription = self.create_subscription(MESSAGES[self.input_type], "excitation", self._on_raw, qos,
                                                     raw=True, event_callbacks=events)
        if self.measurement != "none":
            window = self._p("calibration.window_s")
            self.frame_window, self.seat_window = cal.SampleWindow(window), cal.SampleWindow(window)
            self._seat_type = MSGTYPES[self.measurement]
            self._seat_field = "accel.linear.z" if self.measurement == "accel" else self._field
            self.create_subscription(MESSAGES[self.measurement], "measured_seat",
                                     self._guarded("measured_seat", self._on_measured_seat), qos, raw=True)

    def _on_incompatible_qos(self, info: Any) -> None:
        """A publisher on the excitation topic whose QoS the subscription cannot match (counted for the model
        status, which names it after the start-up grace period)."""
        try:
            policy = QoSPolicyKind(info.last_policy_kind).name.lower()
        except ValueError:
            policy = str(info.last_policy_kind)
        self.incompatible_qos[policy] += 1
        self.get_logger().warning(f"a publisher on '{self.subscription.topic_name}' offers an incompatible QoS "
                                  f"({policy}): its samples never arrive; {sum(self.incompatible_qos.values())} "
                                  "such events", throttle_duration_sec=5.0)

    def _choose_estimate_channels(self) -> None:
        """Frame/seat acceleration when both exist, else displacement (frame-displacement input)."""
        if "frame" in self.ss.segments:
            self._est = ("out", self.ss.output_index("acceleration", "frame"),
                         self.ss.output_index("acceleration", "seat"))
        elif self.kind == "acceleration":
            self._est = ("input", None, self.ss.output_index("acceleration", "seat"))
        else:
            self._est = ("input", None, self.ss.output_index("displacement", "seat"))

    def _reject(self, reason: str, detail: str) -> None:
        """Count a refused sample; log it at most every REJECT_LOG_S per reason (rclpy throttles per call site,
        so one throttle for every reason would hide a rarer one behind a frequent one)."""
        self.rejected[reason] += 1
        now = time.monotonic()
        if now - self._reject_logged.get(reason, -REJECT_LOG_S) >= REJECT_LOG_S:
            self._reject_logged[reason] = now
            self.get_logger().warning(f"sample rejected ({reason}): {detail}; {self.rejected[reason]} for this "
                                      f"reason, {sum(self.rejected.values())} in all")

    def _on_raw(self, data: bytes) -> None:
        try:
            self._take_sample(data)
        except Exception as err:  # noqa: BLE001 - counted as rejected; the node goes on
            self._reject("internal_error", f"{type(err).__name__}: {err}")

    def _read_sample(self, data: bytes, msgtype: str, field: str, prefix: str = "") -> tuple[int, float] | None:
        """(stamp [ns], value) of one raw single-sample message, or None after counting why it was rejected."""
        if field == GRAVITY:
            return self._read_gravity_aligned(data, prefix)
        try:
            t_ns, u = cdr.read_float(data, msgtype, field)
            if msgtype == IMU_TYPE:
                if cdr.read_float(data, msgtype, "linear_acceleration_covariance[0]")[1] == -1.0:
                    self._reject(prefix + "no_linear_acceleration",
                                 "Imu.linear_acceleration_covariance[0] is -1 (no data)")
                    return None
                u -= self._gravity
        except cdr.CdrError as err:
            self._reject(prefix + "bad_message", str(err))
            return None
        t_ns = self._sample_stamp(t_ns, prefix)
        return None if t_ns is None else (t_ns, u)

    def _sample_stamp(self, t_ns: int, prefix: str) -> int | None:
        """The sample's time: its header stamp, or the node's clock (input.stamp_source receipt); None after
        counting a zero stamp."""
        if self._stamp_on_receipt:
            return self.get_clock().now().nanoseconds
        if t_ns == 0:
            self._reject(prefix + "stamp_zero", STAMP_ZERO_HINT)
            return None
        return t_ns

    def _read_gravity_aligned(self, data: bytes, prefix: str) -> tuple[int, float] | None:
        """(stamp, vertical) of an Imu reading along its orientation's up, or a tracked gravity estimate."""
        try:
            t_ns, (ax, ay, az, qx, qy, qz, qw, q_cov, a_cov) = cdr.read_imu(data)
        except cdr.CdrError as err:
            self._reject(prefix + "bad_message", str(err))
            return None
        if a_cov == -1.0:
            self._reject(prefix + "no_linear_acceleration", "Imu.linear_acceleration_covariance[0] is -1 (no data)")
            return None
        t_ns = self._sample_stamp(t_ns, prefix)
        if t_ns is None:
            return None
        if not (math.isfinite(ax) and math.isfinite(ay) and math.isfinite(az)):  # before it reaches the estimate
            self._reject(prefix + "non_finite", f"Imu linear_acceleration ({ax}, {ay}, {az}) at {t_ns} ns")
            return None
        norm2 = qx * qx + qy * qy + qz * qz + qw * qw
        if q_cov != -1.0 and 0.81 < norm2 < 1.21:  # an orientation (REP 145): up is the third row of R(q)
            ux, uy, uz = (2 * (qx * qz - qw * qy) / norm2, 2 * (qy * qz + qw * qx) / norm2,
                          1 - 2 * (qx * qx + qy * qy) / norm2)
            x, y = horizontal(ax, ay, az, ux, uy, uz, self._forward)
            z = ax * ux + ay * uy + az * uz - self._gravity
        else:
            x, y, z = self._trackers[prefix].axes(t_ns, ax, ay, az, self._forward)
        self._axes[prefix] = (x, y, z)  # pushed to the three-axis exposure once the sample is accepted
        return t_ns, z

    def _take_sample(self, data: bytes) -> None:
        start = self._last_sample_ns = time.perf_counter_ns()
        sample = self._read_sample(data, self._msgtype, self._field)
        if sample is None:
            return
        t_ns, u = sample
        if not math.isfinite(u):  # before the gate: a refused value must not move the timeline
            self._reject("non_finite", f"input sample {u} at {t_ns} ns")
            return
        frame = cdr.frame_id_bytes(data)
        self.frames_seen[frame] += 1
        if frame != self._frame_raw:
            self._frame_changed(frame)
        if self.gate.take_in_line(t_ns):  # nearly every sample
            clock = self.clock
            if clock is None:
                self._integrate(t_ns, u, self._axes.get(""))
            else:
                for t_ns, (u, axes) in clock.push(t_ns, (u, self._axes.get(""))):
                    self._integrate(t_ns, u, axes)
            self._busy_ns += time.perf_counter_ns() - start
            return
        last = self.gate.last_ns
        self._apply_verdict(self.gate.offer(t_ns, (u, self._axes.get("")), start), last, t_ns)
        self._busy_ns += time.perf_counter_ns() - start

    def _apply_verdict(self, verdict, last: int | None, offered: int | None = None) -> None:
        """What the stamp gate decided (core/timeline.py) on the sample stamped ``offered`` (None: the input went
        quiet): refusals counted, a jump ends the record, a gap keeps the clock's period and takes its phase
        anew; the samples it hands over are integrated."""
        for t_refused, _ in verdict.refused:
            self._reject(verdict.reason, self._off_line(t_refused, last, offered))
        if verdict.action == JUMP:
            confirmed = self.gate.last_ns
            if self.clock is not None:
                self._integrate_released(self.clock.restart())  # the old timeline's last sample first
            self._new_record(last, verdict.samples[0][0])
            self.gate.last_ns = confirmed  # the new timeline is the gate's own: the restart keeps it
        elif verdict.action == GAP and self.clock is not None and last is not None and \
                self.clock.is_stall(last, [t for t, _ in verdict.samples]):
            self.stalls += 1  # the host stalled, not the sensor: the clock goes on, the model is not restarted
        elif verdict.action == GAP and self.clock is not None:
            self._integrate_released(self.clock.resume())
        if self.clock is None:
            for t_ns, (u, axes) in verdict.samples:
                self._integrate(t_ns, u, axes)
            return
        for t_ns, payload in verdict.samples:
            self._integrate_released(self.clock.push(t_ns, payload))

    def _integrate_released(self, released: list) -> None:
        for t_ns, (u, axes) in released:
            self._integrate(t_ns, u, axes)

    def _settle_gate(self) -> None:
        """The input went quiet: the samples the gate holds decided (core/timeline.py StampGate.settle), then the
        ones the clock holds released at their places (core/clock.py SampleClock.flush)."""
        if self.gate is None:
            return
        if self.gate.held:
            last = self.gate.last_ns
            self._apply_verdict(self.gate.settle(), last)
        if self.clock is not None and self.clock.held:
            self._integrate_released(self.clock.flush())

    def _off_line(self, t_ns: int, last_ns: int | None, offered: int | None = None) -> str:
        """Why a sample's stamp was refused, with the numbers and what the stream did instead (``offered``: the
        stamp of the sample that decided it, None when the input went quiet)."""
        if last_ns is None:
            return f"stamp {t_ns / NS_PER_S:.6f} s"
        step = (t_ns - last_ns) / NS_PER_S
        if step <= 0 and t_ns >= last_ns - self.gate.max_gap_ns:
            return f"stamp {t_ns / NS_PER_S:.6f} s is not after the last one, {last_ns / NS_PER_S:.6f} s ({step:+.6f} s)"
        what = "after" if step > 0 else "before"
        held = (f"stamp {t_ns / NS_PER_S:.6f} s, {abs(step):.3f} s {what} the stream's last {last_ns / NS_PER_S:.6f} "
                f"s (beyond input.max_gap_s {self.gate.max_gap_ns / NS_PER_S:g} s: a pause, a jump or another "
                f"clock), was held and refused: ")
        rule = (f"{self.gate.confirm} samples in a row, each within input.max_gap_s of the one before and arriving "
                f"over {self.gate.confirm_ns / NS_PER_S:g} s, make a new timeline")
        if offered is None:
            return held + f"the input went quiet before that ({rule})"
        if last_ns < offered <= last_ns + self.gate.max_gap_ns:
            return held + (f"the next sample, {offered / NS_PER_S:.6f} s, went on from the stream's old timeline "
                           "(a lone glitch)")
        return held + (f"the next sample, {offered / NS_PER_S:.6f} s, is {(offered - t_ns) / NS_PER_S:+.3f} s from it, "
                       f"so the stream did not go on from it ({rule}); the samples from {offered / NS_PER_S:.6f} s "
                       "on are held in their turn")

    def _integrate(self, t_ns: int, u: float, axes: tuple[float, float, float] | None) -> None:
        """One accepted sample through the model, its outputs published and counted."""
        previous = self.integrator.last_stamp_ns
        try:
            out = self.integrator.step(t_ns, u)
        except InputError as err:
            self._reject("non_finite" if "finite" in str(err) else "stamp_not_increasing", str(err))
            return
        if self.clock is None and previous is not None and 0 < t_ns - previous <= self.integrator.max_gap_ns:
            self._count_missed(t_ns - previous)
        if self.triaxial and axes is not None:
            self.triaxial["input"].push(t_ns, *axes)
        if self.frame_window is not None:
            self.frame_window.push(t_ns, u)
        self._report_push(t_ns, u, axes)
        sec, nanosec = divmod(t_ns, NS_PER_S)
        for segment, encoder in self.accel_encoders.items():
            row = self._rows.get(segment)
            self.accel_pubs[segment].publish(encoder.encode(sec, nanosec, u if row is None else float(out[row])))
        if self.integrator.restarts != self._window_restarts:  # a gap: the window no longer is one record
            self._window_restarts = self.integrator.restarts
            self.window.reset()
        source, ref, resp = self._est
        self.window.push(t_ns, out[ref] if source == "out" else u, out[resp])
        r0, r1, r2 = self._exposure_rows
        self.exposure.push(t_ns, (out[r0], out[r1], out[r2]))
        self.processed += 1

    @property
    def lost(self) -> tuple[int, int]:
        """(samples lost on the way, times it happened): counted against the recovered clock, or by the stamp
        intervals with input.clock stamps."""
        if self.clock is not None:
            return self.clock.lost, self.clock.losses
        return self.missed_samples, self.missed_intervals

    def _count_missed(self, dt_ns: int) -> None:
        """Count an interval that spans whole sample intervals with no sample (lost on the way: best effort, a
        full queue): by the exposure's rate once known, before that by the median of the first intervals."""
        fs = self.exposure.fs_hz
        if not fs:
            first = self._first_intervals
            if len(first) < FIRST_INTERVALS:
                first.append(dt_ns)
                return
            fs = NS_PER_S / float(np.median(first))
        missing = round(dt_ns * fs / NS_PER_S) - 1
        if missing > 0:
            self.missed_intervals += 1
            self.missed_samples += missing

    def _frame_changed(self, frame: bytes) -> None:
        """The input's header.frame_id differs from the last sample's: the outputs follow it (unless
        output.frame_id names one); more than one in a diagnostics period is reported there."""
        self._frame_raw = frame
        self.input_frame = frame.decode("utf-8", "replace")
        self._set_output_frame()

    def _new_record(self, last_ns: int, t_ns: int) -> None:
        """The stream went on from a stamp earlier than the last one by more than ``input.max_gap_s``: another
        timeline (a bag replayed after live data, a looped replay, a restarted /clock). Like a tf buffer on a
        time jump, the node starts over: the model from rest, the exposure and transmissibility records anew.
        The ended record's figures go to the latched ``~/exposure/previous/<segment>``; the jump is logged
        (throttled) and reported in /diagnostics for ``diagnostics.window_s``."""
        jump = (f"stamp {t_ns / NS_PER_S:.3f} s after {last_ns / NS_PER_S:.3f} s "
                f"({(t_ns - last_ns) / NS_PER_S:+.3f} s)")
        summary = self._end_exposure_record(f"time jumped back: {jump}", last_ns)
        self.time_jumps += 1
        self._last_jump = (time.monotonic(), jump)
        self._restart_state()
        self.exposure.reset()
        for live in self.triaxial.values():
            live.new_record()
        self.get_logger().warning(f"time jumped back: {jump}; model state, exposure and transmissibility records "
                                  f"restarted{summary}; {self.time_jumps} so far", throttle_duration_sec=5.0)

    def _restart_state(self) -> None:
        """The model from rest and an empty transmissibility window; the next sample is taken whatever its
        stamp."""
        self.integrator.reset()
        if getattr(self, "gate", None) is not None:
            self.gate.reset()
        if getattr(self, "clock", None) is not None:
            self.clock.restart()
        self.window.reset()
        self._estimate_peak = None
        self._seat_last_ns = -1
        for window in (self.frame_window, self.seat_window):
            if window is not None:
                window.clear()
        self._report_clear()

    def _reset_model(self) -> None:
        """``~/reset``: the model state from rest; the exposure record ends there, its figures go on
        (``~/reset_exposure`` restarts those)."""
        self._end_exposure_record("~/reset")
        self._restart_state()
        self.exposure.end_record()
        for live in self.triaxial.values():
            live.end_record()

    def _on_array(self, msg: Float64MultiArray) -> None:
        start = self._last_sample_ns = time.perf_counter_ns()
        data = np.asarray(msg.data, dtype=float)
        if data.size == 0:
            self._reject("bad_shape", "empty Float64MultiArray")
            return
        if msg.layout.dim and msg.layout.dim[0].size not in (0, data.size):
            self._reject("bad_shape", f"layout says {msg.layout.dim[0].size} samples, data holds {data.size}")
            return
        dt_ns = int(round(NS_PER_S / self._p("input.sample_rate_hz")))
        self._block_s = data.size * dt_ns / NS_PER_S
        last = self.integrator.last_stamp_ns
        t0 = last + dt_ns if last is not None else self.get_clock().now().nanoseconds
        try:
            out = self.integrator.step_block(t0, dt_ns, data)
        except InputError as err:
            self._reject("non_finite", str(err))
            return
        rows = [self._rows[s] for s in self.ss.segments]
        acc = out[:, rows].T  # (segments, samples)
        reply = Float64MultiArray()
        reply.layout.dim = [MultiArrayDimension(label="segment:" + ",".join(self.ss.segments),
                                                size=len(rows), stride=acc.size),
                            MultiArrayDimension(label="sample", size=data.size, stride=data.size)]
        reply.data = acc.ravel().tolist()
        self.array_pub.publish(reply)
        if self.integrator.restarts != self._window_restarts:
            self._window_restarts = self.integrator.restarts
            self.window.reset()
        source, ref, resp = self._est
        stamps = t0 + dt_ns * np.arange(data.size, dtype=np.int64)
        self.window.push_block(stamps, out[:, ref] if source == "out" else data, out[:, resp])
        self.exposure.push_block(stamps, out[:, list(self._exposure_rows)])
        if self.exposure.buffered >= EXPOSURE_FLUSH_SAMPLES:  # faster than real time: bound the 1 Hz stall
            self._flush_exposure()
        self.processed += data.size
        self._busy_ns += time.perf_counter_ns() - start

    def _on_measured_seat(self, data: bytes) -> None:
        sample = self._read_sample(data, self._seat_type, self._seat_field, "measured_seat_")
        if sample is None:
            return
        t_ns, value = sample
        if not np.isfinite(value):
            self._reject("measured_seat_non_finite", f"seat sample at {t_ns} ns is {value}")
            return
        self.seat_window.push(t_ns, value)
        if "measured_seat" in self.triaxial and t_ns > self._seat_last_ns:
            self._seat_last_ns = t_ns
            self.triaxial["measured_seat"].push(t_ns, *self._axes["measured_seat_"])
