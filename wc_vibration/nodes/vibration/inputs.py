"""The vibration node's input and its per-sample path: the excitation and the measured seat as raw CDR, read at
fixed offsets, stamped, checked and counted (a rejected sample never touches the state), passed through the stamp
gate and the recovered sample clock, integrated sample by sample or in blocks, and published
(``~/accel/<segment>``, ``~/accel_array``).

One class of ~430 lines, kept whole: it is the node's hot path, where every sample goes from the bytes to the
published outputs, and the stamp gate's verdicts only make sense beside the reads that offer them."""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Callable
from typing import Any

import numpy as np
from geometry_msgs.msg import AccelStamped, PointStamped
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import QoSPolicyKind, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import Imu
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from ...bags import cdr
from ...bags.cdr import AccelStampedEncoder
from ...core import inputs
from ...core.clock import SampleClock
from ...core.errors import InputError
from ...core.gravity import TrackingGravity, forward_vector, horizontal
from ...core.timeline import CONFIRM_S, GAP, JUMP, StampGate, refusal
from ...core.units import NS_PER_S
from .calibration import LiveCalibration
from .declaration import Settings
from .exposure import Exposure
from .model import LiveModel, Stream
from .parameters import GRAVITY
from .report import Report
from .transmissibility import QUIET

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
#: With a recovered sample clock, a stamp up to this share of its period behind the last one is jitter (the
#: clock puts it at its place), not a repeated stamp.
JITTER_BEHIND = 0.5
NO_LINEAR_ACCELERATION = "Imu.linear_acceleration_covariance[0] is -1 (no data)"
STAMP_ZERO_HINT = ("header.stamp is 0: publish stamped messages, e.g. `header: auto`, or set "
                   "`input.stamp_source: receipt`")


class Inputs:
    """The excitation (``excitation``) and measured seat (``measured_seat``) subscriptions of a node, and
    everything a sample goes through until it is published.

    The parts a sample feeds are handed in: the model, the transmissibility window, the exposure, the
    calibration's windows and the report; ``on_jump(last_ns, t_ns)`` is called when the stream jumps to
    another timeline (the node restarts every part).
    """

    def __init__(self, node: Node, settings: Settings, model: LiveModel, stream: Stream, window: Any,
                 exposure: Exposure, calibration: LiveCalibration, report: Report,
                 on_jump: Callable[[int, int], None]) -> None:
        self.node, self.settings, self.model, self.stream = node, settings, model, stream
        self.window, self.exposure, self.report, self.on_jump = window, exposure, report, on_jump
        self.frame_window, self.seat_window = calibration.frame_window, calibration.seat_window
        self.triaxial = exposure.triaxial
        p = node.param
        self.rejected: Counter[str] = Counter()
        self.processed = 0
        self.missed_intervals = self.missed_samples = 0  # intervals of the stream with samples missing
        self.busy_ns = 0
        self.block_s: float | None = None  # duration of the last accel_array block [s]
        self.gate: StampGate | None = None  # stamped input: which samples continue the timeline (core/timeline.py)
        self.clock: SampleClock | None = None  # stamped input: the sensor's clock recovered from the stamps
        self.stalls = 0  # silences of the stamps beyond input.max_gap_s that the clock took for the host's stall
        self.frames_seen: Counter[bytes] = Counter()  # input frame_ids since the last diagnostics tick
        self.incompatible_qos: Counter[str] = Counter()  # {policy: events} of publishers the subscription refused
        self._first_intervals: list[int] = []
        self._reject_logged: dict[str, float] = {}  # reason -> when it was last logged (steady clock)
        self._window_restarts = 0
        self._setup_outputs()
        events = SubscriptionEventCallbacks(incompatible_qos=self._on_incompatible_qos)
        if p("input.qos_reliability") == "reliable":
            qos = QoSProfile(depth=p("input.qos_depth"), reliability=ReliabilityPolicy.RELIABLE)
        else:
            qos = QoSProfile(depth=p("input.qos_depth"), reliability=qos_profile_sensor_data.reliability,
                             durability=qos_profile_sensor_data.durability)
        if settings.input_type == "accel_array":
            self.subscription = node.create_subscription(Float64MultiArray, "excitation",
                                                         node.guarded("excitation", self._on_array), qos,
                                                         event_callbacks=events)
            return
        # Single samples arrive as raw CDR and are read at their fixed offsets (wc_vibration.bags.cdr): a typed
        # take of an Imu costs tens of microseconds, the read ~1 us.
        self._msgtype = MSGTYPES[settings.input_type]
        axis = p("input.axis")
        self._field = {"imu": GRAVITY if axis == GRAVITY else f"linear_acceleration.{axis}",
                       "accel": "accel.linear.z", "displacement": "point.z"}[settings.input_type]
        self._trackers = {"": TrackingGravity(), "measured_seat_": TrackingGravity()}
        self._forward = tuple(forward_vector(p("input.forward")))
        self._axes: dict[str, tuple[float, float, float]] = {}
        self._seat_last_ns = -1
        self._gravity = p("input.gravity") if p("input.remove_gravity") else 0.0
        self._stamp_on_receipt = p("input.stamp_source") == "receipt"
        self.gate = StampGate(model.integrator.max_gap_ns, p("input.jump_confirm_samples"), int(CONFIRM_S * NS_PER_S),
                              monotonic=self._stamp_on_receipt)
        if p("input.clock") == "recovered":
            self.clock = SampleClock(p("input.clock_settle_s"))
        self.subscription = node.create_subscription(MESSAGES[settings.input_type], "excitation", self._on_raw, qos,
                                                     raw=True, event_callbacks=events)
        if settings.measurement != "none":
            self._seat_type = MSGTYPES[settings.measurement]
            self._seat_field = "accel.linear.z" if settings.measurement == "accel" else self._field
            node.create_subscription(MESSAGES[settings.measurement], "measured_seat",
                                     node.guarded("measured_seat", self._on_measured_seat), qos, raw=True)

    # -- the outputs ------------------------------------------------------------------------------------------
    def _setup_outputs(self) -> None:
        depth = self.node.param("output.qos_depth")
        published = list(self.model.ss.segments)
        if self.settings.point == "frame" and self.settings.kind == "acceleration":
            published = ["frame"] + published  # the frame acceleration is the input itself
        self.accel_pubs = {segment: self.node.create_publisher(AccelStamped, f"~/accel/{segment}", depth,
                                                               event_callbacks=QUIET) for segment in published}
        self._frame_raw: bytes | None = None
        self._set_output_frame()
        self.array_pub = (self.node.create_publisher(Float64MultiArray, "~/accel_array", depth, event_callbacks=QUIET)
                          if self.settings.input_type == "accel_array" else None)
        self._exposure_rows = tuple(self.model.rows[s] for s in self.exposure.tracker.segments)

    def _set_output_frame(self) -> None:
        """The ~/accel/* encoders in ``output.frame_id``, or the input's frame_id when that is empty (raw CDR: a
        third of a typed publish)."""
        p = self.node.param
        frame = p("output.frame_id")
        if not frame and p("input.axis") == GRAVITY and self.settings.input_type == "imu":
            frame = p("output.gravity_frame_id") or f"{self.stream.frame_id}_gravity".lstrip("_")  # z along gravity
        frame = frame or self.stream.frame_id
        self.accel_encoders = {segment: AccelStampedEncoder(frame) for segment in self.accel_pubs}

    def _frame_changed(self, frame: bytes) -> None:
        """The input's header.frame_id differs from the last sample's: the outputs follow it (unless
        output.frame_id names one); more than one in a diagnostics period is reported there."""
        self._frame_raw = frame
        self.stream.frame_id = frame.decode("utf-8", "replace")
        self._set_output_frame()

    # -- what is refused ----------------------------------------------------------------------------------------
    def _on_incompatible_qos(self, info: Any) -> None:
        """A publisher on the excitation topic whose QoS the subscription cannot match (counted for the model
        status, which names it after the start-up grace period)."""
        try:
            policy = QoSPolicyKind(info.last_policy_kind).name.lower()
        except ValueError:
            policy = str(info.last_policy_kind)
        self.incompatible_qos[policy] += 1
        self.node.get_logger().warning(
            f"a publisher on '{self.subscription.topic_name}' offers an incompatible QoS ({policy}): its samples "
            f"never arrive; {sum(self.incompatible_qos.values())} such events", throttle_duration_sec=5.0)

    def reject(self, reason: str, detail: str) -> None:
        """Count a refused sample; log it at most every REJECT_LOG_S per reason (rclpy throttles per call site,
        so one throttle for every reason would hide a rarer one behind a frequent one)."""
        self.rejected[reason] += 1
        now = time.monotonic()
        if now - self._reject_logged.get(reason, -REJECT_LOG_S) >= REJECT_LOG_S:
            self._reject_logged[reason] = now
            self.node.get_logger().warning(f"sample rejected ({reason}): {detail}; {self.rejected[reason]} for this "
                                           f"reason, {sum(self.rejected.values())} in all")

    # -- reading a message ----------------------------------------------------------------------------------
    def _on_raw(self, data: bytes) -> None:
        try:
            self._take_sample(data)
        except Exception as err:  # noqa: BLE001 - counted as rejected; the node goes on
            self.reject("internal_error", f"{type(err).__name__}: {err}")

    def _read_sample(self, data: bytes, msgtype: str, field: str, prefix: str = "") -> tuple[int, float] | None:
        """(stamp [ns], value) of one raw single-sample message, or None after counting why it was rejected."""
        if field == GRAVITY:
            return self._read_gravity_aligned(data, prefix)
        try:
            t_ns, u = cdr.read_float(data, msgtype, field)
            if msgtype == IMU_TYPE:
                if cdr.read_float(data, msgtype, "linear_acceleration_covariance[0]")[1] == inputs.NOT_GIVEN:
                    self.reject(prefix + "no_linear_acceleration", NO_LINEAR_ACCELERATION)
                    return None
                u -= self._gravity
        except cdr.CdrError as err:
            self.reject(prefix + "bad_message", str(err))
            return None
        t_ns = self._sample_stamp(t_ns, prefix)
        return None if t_ns is None else (t_ns, u)

    def _sample_stamp(self, t_ns: int, prefix: str) -> int | None:
        """The sample's time: its header stamp, or the node's clock (input.stamp_source receipt); None after
        counting a zero stamp."""
        if self._stamp_on_receipt:
            return self.node.get_clock().now().nanoseconds
        if t_ns == 0:
            self.reject(prefix + "stamp_zero", STAMP_ZERO_HINT)
            return None
        return t_ns

    def _read_gravity_aligned(self, data: bytes, prefix: str) -> tuple[int, float] | None:
        """(stamp, vertical) of an Imu reading along its orientation's up, or a tracked gravity estimate."""
        try:
            t_ns, (ax, ay, az, qx, qy, qz, qw, q_cov, a_cov) = cdr.read_imu(data)
        except cdr.CdrError as err:
            self.reject(prefix + "bad_message", str(err))
            return None
        if a_cov == inputs.NOT_GIVEN:
            self.reject(prefix + "no_linear_acceleration", NO_LINEAR_ACCELERATION)
            return None
        t_ns = self._sample_stamp(t_ns, prefix)
        if t_ns is None:
            return None
        if not (math.isfinite(ax) and math.isfinite(ay) and math.isfinite(az)):  # before it reaches the estimate
            self.reject(prefix + "non_finite", f"Imu linear_acceleration ({ax}, {ay}, {az}) at {t_ns} ns")
            return None
        if inputs.has_orientation(q_cov, qx * qx + qy * qy + qz * qz + qw * qw):  # up: the third row of R(q)
            ux, uy, uz = inputs.up_of(qx, qy, qz, qw)
            x, y = horizontal(ax, ay, az, ux, uy, uz, self._forward)
            z = ax * ux + ay * uy + az * uz - self._gravity
        else:
            x, y, z = self._trackers[prefix].axes(t_ns, ax, ay, az, self._forward)
        self._axes[prefix] = (x, y, z)  # pushed to the three-axis exposure once the sample is accepted
        return t_ns, z

    # -- the timeline: the stamp gate and the recovered clock -------------------------------------------------
    def _take_sample(self, data: bytes) -> None:
        start = self.stream.last_message_ns = time.perf_counter_ns()
        sample = self._read_sample(data, self._msgtype, self._field)
        if sample is None:
            return
        t_ns, u = sample
        if not math.isfinite(u):  # before the gate: a refused value must not move the timeline
            self.reject("non_finite", f"input sample {u} at {t_ns} ns")
            return
        frame = cdr.frame_id_bytes(data)
        self.frames_seen[frame] += 1
        if frame != self._frame_raw:
            self._frame_changed(frame)
        if self.gate.take_in_line(t_ns):  # nearly every sample
            if self.clock is None:
                self._integrate(t_ns, u, self._axes.get(""))
            else:
                self._integrate_released(self.clock.push(t_ns, (u, self._axes.get(""))))
        else:
            last = self.gate.last_ns
            self._apply_verdict(self.gate.offer(t_ns, (u, self._axes.get("")), start), last, t_ns)
        self.busy_ns += time.perf_counter_ns() - start

    def _apply_verdict(self, verdict, last: int | None, offered: int | None = None) -> None:
        """What the stamp gate decided (core/timeline.py) on the sample stamped ``offered`` (None: the input went
        quiet): refusals counted, a jump ends the record, a gap keeps the clock's period and takes its phase
        anew; the samples it hands over are integrated."""
        for t_refused, _ in verdict.refused:
            self.reject(verdict.reason, self._off_line(t_refused, last, offered))
        clock = self.clock
        if verdict.action == JUMP:
            confirmed = self.gate.last_ns
            if clock is not None:
                self._integrate_released(clock.restart())  # the old timeline's last sample first
            self.on_jump(last, verdict.samples[0][0])
            self.gate.last_ns = confirmed  # the new timeline is the gate's own: the restart keeps it
        elif verdict.action == GAP and clock is not None and last is not None and \
                clock.is_stall(last, [t for t, _ in verdict.samples]):
            self.stalls += 1  # the host stalled, not the sensor: the clock goes on, the model is not restarted
        elif verdict.action == GAP and clock is not None:
            self._integrate_released(clock.resume())
        if clock is None:
            self._integrate_released(verdict.samples)
            return
        for t_ns, payload in verdict.samples:
            self._integrate_released(clock.push(t_ns, payload))

    def _integrate_released(self, released: list) -> None:
        for t_ns, (u, axes) in released:
            self._integrate(t_ns, u, axes)

    def settle(self) -> None:
        """The input went quiet: the samples the gate holds decided (core/timeline.py StampGate.settle), then the
        ones the clock holds released at their places (core/clock.py SampleClock.flush). With a recovered clock,
        jitter behind the last stamp is the clock's to order (JITTER_BEHIND)."""
        if self.gate is None:
            return
        if self.gate.held:
            last = self.gate.last_ns
            self._apply_verdict(self.gate.settle(), last)
        if self.clock is not None and self.clock.held:
            self._integrate_released(self.clock.flush())

    def follow_clock(self) -> None:
        """Let the gate take jitter behind the last stamp once the recovered clock knows its period."""
        if self.clock is not None and self.clock.period_ns:
            self.gate.behind_ns = int(JITTER_BEHIND * self.clock.period_ns)

    def restart(self) -> None:
        """The next sample is taken whatever its stamp (the stream starts over)."""
        if self.gate is not None:
            self.gate.reset()
        if self.clock is not None:
            self.clock.restart()
        self._seat_last_ns = -1

    def _off_line(self, t_ns: int, last_ns: int | None, offered: int | None = None) -> str:
        """Why a sample's stamp was refused, with the numbers and what the stream did instead (``offered``: the
        stamp of the sample that decided it, None when the input went quiet)."""
        return refusal(self.gate, t_ns, last_ns, offered)

    # -- through the model --------------------------------------------------------------------------------------
    def _window_follows_gaps(self) -> None:
        """A gap restarted the model: the transmissibility window no longer is one record."""
        if self.model.integrator.restarts != self._window_restarts:
            self._window_restarts = self.model.integrator.restarts
            self.window.reset()

    def _integrate(self, t_ns: int, u: float, axes: tuple[float, float, float] | None) -> None:
        """One accepted sample through the model, its outputs published and counted."""
        integrator = self.model.integrator
        previous = integrator.last_stamp_ns
        try:
            out = integrator.step(t_ns, u)
        except InputError as err:
            self.reject("non_finite" if "finite" in str(err) else "stamp_not_increasing", str(err))
            return
        if self.clock is None and previous is not None and 0 < t_ns - previous <= integrator.max_gap_ns:
            self._count_missed(t_ns - previous)
        if self.triaxial and axes is not None:
            self.triaxial["input"].push(t_ns, *axes)
        if self.frame_window is not None:
            self.frame_window.push(t_ns, u)
        self.report.push(t_ns, u, axes)
        sec, nanosec = divmod(t_ns, NS_PER_S)
        rows = self.model.rows
        for segment, encoder in self.accel_encoders.items():
            row = rows.get(segment)
            self.accel_pubs[segment].publish(encoder.encode(sec, nanosec, u if row is None else float(out[row])))
        self._window_follows_gaps()
        source, ref, resp = self.model.estimate_channels
        self.window.push(t_ns, out[ref] if source == "out" else u, out[resp])
        r0, r1, r2 = self._exposure_rows
        self.exposure.tracker.push(t_ns, (out[r0], out[r1], out[r2]))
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
        fs = self.exposure.tracker.fs_hz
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

    def expected_interval_s(self) -> float | None:
        """The interval between input messages the stream has shown [s]: one sample at the measured rate, or one
        block for accel_array; None before the rate is known."""
        if self.settings.input_type == "accel_array":
            return self.block_s
        fs = self.exposure.tracker.fs_hz
        return 1.0 / fs if fs else None

    def _on_array(self, msg: Float64MultiArray) -> None:
        start = self.stream.last_message_ns = time.perf_counter_ns()
        data = np.asarray(msg.data, dtype=float)
        if data.size == 0:
            self.reject("bad_shape", "empty Float64MultiArray")
            return
        if msg.layout.dim and msg.layout.dim[0].size not in (0, data.size):
            self.reject("bad_shape", f"layout says {msg.layout.dim[0].size} samples, data holds {data.size}")
            return
        dt_ns = int(round(NS_PER_S / self.node.param("input.sample_rate_hz")))
        self.block_s = data.size * dt_ns / NS_PER_S
        integrator, segments = self.model.integrator, self.model.ss.segments
        last = integrator.last_stamp_ns
        t0 = last + dt_ns if last is not None else self.node.get_clock().now().nanoseconds
        try:
            out = integrator.step_block(t0, dt_ns, data)
        except InputError as err:
            self.reject("non_finite", str(err))
            return
        rows = [self.model.rows[s] for s in segments]
        acc = out[:, rows].T  # (segments, samples)
        reply = Float64MultiArray()
        reply.layout.dim = [MultiArrayDimension(label="segment:" + ",".join(segments), size=len(rows),
                                                stride=acc.size),
                            MultiArrayDimension(label="sample", size=data.size, stride=data.size)]
        reply.data = acc.ravel().tolist()
        self.array_pub.publish(reply)
        self._window_follows_gaps()
        source, ref, resp = self.model.estimate_channels
        stamps = t0 + dt_ns * np.arange(data.size, dtype=np.int64)
        self.window.push_block(stamps, out[:, ref] if source == "out" else data, out[:, resp])
        self.exposure.tracker.push_block(stamps, out[:, list(self._exposure_rows)])
        if self.exposure.tracker.buffered >= EXPOSURE_FLUSH_SAMPLES:  # faster than real time: bound the 1 Hz stall
            self.exposure.flush()
        self.processed += data.size
        self.busy_ns += time.perf_counter_ns() - start

    def _on_measured_seat(self, data: bytes) -> None:
        sample = self._read_sample(data, self._seat_type, self._seat_field, "measured_seat_")
        if sample is None:
            return
        t_ns, value = sample
        if not np.isfinite(value):
            self.reject("measured_seat_non_finite", f"seat sample at {t_ns} ns is {value}")
            return
        self.seat_window.push(t_ns, value)
        if "measured_seat" in self.triaxial and t_ns > self._seat_last_ns:
            self._seat_last_ns = t_ns
            self.triaxial["measured_seat"].push(t_ns, *self._axes["measured_seat_"])

