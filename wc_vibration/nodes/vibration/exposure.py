"""The vibration node's ISO 2631-1 exposure: the figures of the seat, pelvis and head (``~/exposure/<segment>``
and its numbers), of a measured channel on three axes (``~/exposure/measured_<input|seat>``), and of the record
that ended last (latched ``~/exposure/previous/<segment>``)."""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from std_msgs.msg import Float64

from ...core.exposure_live import ExposureTracker
from ...core.triaxial import LiveTriaxial
from ...core.units import NS_PER_S
from .declaration import Settings
from .model import Stream
from .parameters import GRAVITY
from .statuses import (EXPOSURE_SEGMENTS, FIGURE_UNITS, SUPPORTS, exposure_status, figure_numbers,
                       triaxial_status)
from .transmissibility import LATCHED, QUIET


class Exposure:
    """The exposure figures of a node's stream.

    ``tracker`` weighs the model's seat, pelvis and head accelerations; ``triaxial`` (Imu input with
    ``input.axis`` gravity) the measured channels on three axes: ``input`` (the frame IMU, as the seat base)
    and, with a measured seat IMU, ``measured_seat``. The input part pushes samples into both; this part flushes
    and publishes them.
    """

    def __init__(self, node: Node, settings: Settings, stream: Stream) -> None:
        self.node, self.settings, self.stream = node, settings, stream
        p = node.param
        self.tracker = ExposureTracker(EXPOSURE_SEGMENTS, p("exposure.weighting"), p("input.max_gap_s"))
        self.triaxial: dict[str, LiveTriaxial] = {}
        if settings.input_type == "imu" and p("input.axis") == GRAVITY:
            self.triaxial["input"] = LiveTriaxial("seat", p("input.max_gap_s"))
            if settings.measurement == "imu":
                self.triaxial["measured_seat"] = LiveTriaxial("seat", p("input.max_gap_s"))
        self.cushion = ""
        fqn = node.get_fully_qualified_name()
        self._fqn = fqn
        self.pubs = {s: node.create_publisher(DiagnosticArray, f"~/exposure/{s}", 10, event_callbacks=QUIET)
                     for s in EXPOSURE_SEGMENTS}
        self.figure_pubs = {s: {name: node.create_publisher(Float64, f"~/exposure/{s}/{name}", 10,
                                                            event_callbacks=QUIET) for name in FIGURE_UNITS}
                            for s in EXPOSURE_SEGMENTS}
        # The figures of the record that ended last (a jump back, ~/reset, ~/reset_exposure, a rate change), for
        # a listener that joins later.
        self.previous_pubs = {s: node.create_publisher(DiagnosticArray, f"~/exposure/previous/{s}", LATCHED,
                                                       event_callbacks=QUIET) for s in EXPOSURE_SEGMENTS}
        self.triaxial_pubs = {name: node.create_publisher(DiagnosticArray,
                                                          f"~/exposure/measured_{name.split('_')[-1]}", 10)
                              for name in self.triaxial}

    def set_cushion(self, label: str, reset: bool = False) -> None:
        """The cushion the figures from now on are of (``reset``: the figures restart with it)."""
        self.cushion = label
        self.tracker.set_cushion(label, reset=reset)

    def set_max_gap(self, max_gap_s: float) -> None:
        self.tracker.max_gap_ns = int(round(max_gap_s * NS_PER_S))

    def _stamped(self, statuses: list[DiagnosticStatus], t_ns: int | None = None) -> DiagnosticArray:
        """The statuses as a DiagnosticArray stamped ``t_ns`` (the input's clock) or now (the node's clock)."""
        array = DiagnosticArray(status=statuses)
        if t_ns is None:
            array.header.stamp = self.node.get_clock().now().to_msg()
        else:
            array.header.stamp.sec, array.header.stamp.nanosec = divmod(int(t_ns), NS_PER_S)
        array.header.frame_id = self.stream.frame_id
        return array

    def _hours(self) -> float | None:
        return self.node.param("exposure.daily_hours") or None  # 0: not given

    def publish(self) -> None:
        """Flush the buffered samples into the figures and publish ``~/exposure/*``, each a DiagnosticArray of one
        status stamped with the newest sample's stamp (the input's clock)."""
        self.flush()
        hours, tracker, prefix = self._hours(), self.tracker, self.settings.status_prefix
        stamp = tracker.newest_stamp_ns
        for segment in EXPOSURE_SEGMENTS:
            figures = tracker.figures(segment, hours, at_support=segment in SUPPORTS)
            numbers = figure_numbers(figures, tracker.fs_hz, segment in SUPPORTS)
            status = exposure_status(prefix, segment, figures, tracker, self.cushion, self._fqn, numbers)
            self.pubs[segment].publish(self._stamped([status], stamp))
            for name, publisher in self.figure_pubs[segment].items():  # each a number a plotting tool plots
                publisher.publish(Float64(data=numbers[name]))
        for name, live in self.triaxial.items():
            status = triaxial_status(prefix, name, live, hours, self._fqn)
            self.triaxial_pubs[name].publish(self._stamped([status], stamp))

    def publish_previous(self, tracker: ExposureTracker, reason: str, last_ns: int | None = None) -> str:
        """The final figures of a record that ended (``tracker`` a snapshot of it) on the latched
        ``~/exposure/previous/<segment>``, ``record_ended`` saying why, stamped with the record's last sample
        (``last_ns`` where the caller knows it); a summary for the log ('' if empty)."""
        hours = self._hours()
        stamp = tracker.newest_stamp_ns if last_ns is None else last_ns
        summary = ""
        for segment in EXPOSURE_SEGMENTS:
            figures = tracker.figures(segment, hours, at_support=segment in SUPPORTS)
            if not figures.get("samples"):
                continue
            status = exposure_status(self.settings.status_prefix, segment, figures, tracker,
                                     tracker.cushion or self.cushion, self._fqn)
            status.name += " (previous record)"
            status.values.append(KeyValue(key="record_ended", value=reason))
            self.previous_pubs[segment].publish(self._stamped([status], stamp))
            if segment == "seat":
                summary = (f"; the previous record: {figures['duration_s']:.1f} s, seat a_w {figures['a_w']:.4g} "
                           "m/s^2 (on ~/exposure/previous/seat)")
        return summary

    def end_record(self, reason: str, last_ns: int | None = None) -> str:
        """End the exposure record here (its last samples weighted) and publish its final figures (see
        :meth:`publish_previous`); the summary for the log."""
        self.tracker.end_record()
        return self.publish_previous(self.tracker.snapshot(), reason, last_ns)

    def flush(self) -> None:
        """Weigh the buffered samples; when the input has been idle for as long as the weighting lags (2 s
        for the exact FIR), the record has ended and its last samples are weighted too."""
        tracker = self.tracker
        lag_s = tracker.held / tracker.fs_hz if tracker.fs_hz else 0.0
        idle_s = self.stream.idle_s()
        changes = tracker.rate_changes
        tracker.flush(end=tracker.held > 0 and idle_s >= lag_s)
        if tracker.rate_changes != changes and tracker.ended is not None:  # rare: say so
            reason, before = tracker.ended
            summary = self.publish_previous(before, reason)
            self.node.get_logger().warning(f"input rate changed ({tracker.rate_change}): the exposure figures "
                                           f"restart at the new rate{summary}")
        for live in self.triaxial.values():
            lag_s = live.held / live.fs_hz if live.fs_hz else 0.0
            live.flush(end=live.held > 0 and idle_s >= lag_s)

    def reset(self) -> None:
        """``~/reset_exposure``: every figure restarts (the model runs on); the figures so far go to
        ``~/exposure/previous/<segment>``."""
        self.tracker.flush()
        self.publish_previous(self.tracker.snapshot(), "~/reset_exposure")
        self.tracker.reset()
        for live in self.triaxial.values():
            live.reset()

    def new_record(self) -> None:
        """The stream jumped to another timeline: every figure anew (the ended record's are published already)."""
        self.tracker.reset()
        for live in self.triaxial.values():
            live.new_record()

    def stop_record(self) -> None:
        """``~/reset``: the record ends here, its figures go on."""
        self.tracker.end_record()
        for live in self.triaxial.values():
            live.end_record()
