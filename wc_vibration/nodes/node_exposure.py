"""The vibration node's ISO 2631-1 exposure and diagnostics: ``~/exposure/<segment>`` and ``/diagnostics``."""

from __future__ import annotations

import time
from collections import Counter

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from std_msgs.msg import Float64

from ..core.daily import said_hours, times_to_values
from ..core.exposure import ExposureTracker
from ..core.model import UNITS
from ..core.stepper import NS_PER_S
from ..recordings import checks
from ..recordings.record import RecordError
from . import cushion_params as cp
from .node_inputs import STAMP_ZERO_HINT

#: Segments whose ISO 2631-1 exposure the node reports (seat surface, pelvis, head). Only the seat surface is a
#: support of the body, where ISO 2631-1 defines the comfort bands and the health guidance: the pelvis and the
#: head get their weighted figures, labelled so, with no band, zone or WARN.
EXPOSURE_SEGMENTS = ("seat", "lower_torso", "head_neck")
SUPPORTS = ("seat",)
#: The input is stale after this many expected intervals without a message, and at least STALE_MIN_S [s]
#: (measured on the steady clock, from the last message that arrived, accepted or not).
STALE_INTERVALS = 5
STALE_MIN_S = 0.5
#: With a recovered sample clock, a stamp up to this share of its period behind the last one is jitter (the
#: clock puts it at its place), not a repeated stamp.
JITTER_BEHIND = 0.5
_ZONE_LEVEL = {"below caution zone": DiagnosticStatus.OK, "caution zone": DiagnosticStatus.WARN,
               "above caution zone": DiagnosticStatus.WARN}



class ExposureMixin:
    """Exposure figures and the diagnostics of :class:`~.vibration_node.VibrationNode`."""

    def _stamped(self, statuses: list[DiagnosticStatus], t_ns: int | None = None) -> DiagnosticArray:
        """The statuses as a DiagnosticArray stamped ``t_ns`` (the input's clock) or now (the node's clock)."""
        array = DiagnosticArray(status=statuses)
        if t_ns is None:
            array.header.stamp = self.get_clock().now().to_msg()
        else:
            array.header.stamp.sec, array.header.stamp.nanosec = divmod(int(t_ns), NS_PER_S)
        array.header.frame_id = self.input_frame
        return array

    def _publish_exposure(self) -> None:
        """Flush the buffered samples into the exposure figures and publish ``~/exposure/*``, each a
        DiagnosticArray of one status stamped with the newest sample's stamp (the input's clock)."""
        self._flush_exposure()
        hours = self._p("exposure.daily_hours") or None  # 0: not given
        stamp = self.exposure.newest_stamp_ns
        for segment in EXPOSURE_SEGMENTS:
            figures = self.exposure.figures(segment, hours, at_support=segment in SUPPORTS)
            numbers = figure_numbers(figures, self.exposure.fs_hz, segment in SUPPORTS)
            status = exposure_status(self.status_prefix, segment, figures, self.exposure, self._cushion_label(),
                                     self.get_fully_qualified_name(), numbers)
            self.exposure_pubs[segment].publish(self._stamped([status], stamp))
            for name, publisher in self.figure_pubs[segment].items():  # each a number a plotting tool plots
                publisher.publish(Float64(data=numbers[name]))
        for name, live in self.triaxial.items():
            status = triaxial_status(self.status_prefix, name, live, hours, self.get_fully_qualified_name())
            self.triaxial_pubs[name].publish(self._stamped([status], stamp))

    def _publish_previous(self, tracker: ExposureTracker, reason: str, last_ns: int | None = None) -> str:
        """The final figures of a record that ended (``tracker`` a snapshot of it) on the latched
        ``~/exposure/previous/<segment>``, ``record_ended`` saying why, stamped with the record's last sample
        (``last_ns`` where the caller knows it); a summary for the log ('' if empty)."""
        hours = self._p("exposure.daily_hours") or None  # 0: not given
        stamp = tracker.newest_stamp_ns if last_ns is None else last_ns
        summary = ""
        for segment in EXPOSURE_SEGMENTS:
            figures = tracker.figures(segment, hours, at_support=segment in SUPPORTS)
            if not figures.get("samples"):
                continue
            status = exposure_status(self.status_prefix, segment, figures, tracker,
                                     tracker.cushion or self._cushion_label(), self.get_fully_qualified_name())
            status.name += " (previous record)"
            status.values.append(KeyValue(key="record_ended", value=reason))
            self.previous_pubs[segment].publish(self._stamped([status], stamp))
            if segment == "seat":
                summary = (f"; the previous record: {figures['duration_s']:.1f} s, seat a_w {figures['a_w']:.4g} "
                           "m/s^2 (on ~/exposure/previous/seat)")
        return summary

    def _end_exposure_record(self, reason: str, last_ns: int | None = None) -> str:
        """End the exposure record here (its last samples weighted) and publish its final figures (see
        :meth:`_publish_previous`); the summary for the log."""
        self.exposure.end_record()
        return self._publish_previous(self.exposure.snapshot(), reason, last_ns)

    def _publish_cushion(self, model: cp.Candidate) -> None:
        """The latched ``~/cushion``: the cushion and model in use, for a subscriber that joins at any time."""
        params, peak = model.params, model.peak
        status = DiagnosticStatus(name=f"{self.status_prefix}: cushion", level=DiagnosticStatus.OK,
                                  hardware_id=self.get_fully_qualified_name(),
                                  message=f"cushion {self._cushion_label()}: f_res {peak.f_res_hz:.2f} Hz, "
                                          f"T_peak {peak.t_peak:.3f}")
        values = {"cushion": self._p(cp.PRESET), "label": self._cushion_label(),
                  "model_f_res_hz": f"{peak.f_res_hz:.3f}", "model_t_peak": f"{peak.t_peak:.4f}",
                  "input_type": self.input_type, "input_point": self.point}
        for symbol in ("c4", "k4", "m4"):  # the cushion first, then the rest of Table 1
            values[f"{symbol} [{key_unit(UNITS[symbol[0]])}]"] = f"{params[symbol]:g}"
        values.update({f"{symbol} [{key_unit(UNITS[symbol[0]])}]": f"{value:g}"
                       for symbol, value in params.values.items() if symbol not in ("c4", "k4", "m4")})
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        self.cushion_pub.publish(self._stamped([status]))

    def _flush_exposure(self) -> None:
        """Weigh the buffered samples; when the input has been idle for as long as the weighting lags (2 s
        for the exact FIR), the record has ended and its last samples are weighted too."""
        lag_s = self.exposure.held / self.exposure.fs_hz if self.exposure.fs_hz else 0.0
        idle_s = (time.perf_counter_ns() - self._last_sample_ns) / NS_PER_S
        changes = self.exposure.rate_changes
        self.exposure.flush(end=self.exposure.held > 0 and idle_s >= lag_s)
        if self.exposure.rate_changes != changes and self.exposure.ended is not None:  # rare: say so
            reason, before = self.exposure.ended
            summary = self._publish_previous(before, reason)
            self.get_logger().warning(f"input rate changed ({self.exposure.rate_change}): the exposure figures "
                                      f"restart at the new rate{summary}")
        for live in self.triaxial.values():
            lag_s = live.held / live.fs_hz if live.fs_hz else 0.0
            live.flush(end=live.held > 0 and idle_s >= lag_s)

    def _reset_exposure(self) -> None:
        """``~/reset_exposure``: every exposure figure restarts (the model runs on); the figures so far go to
        ``~/exposure/previous/<segment>``."""
        self.exposure.flush()
        self._publish_previous(self.exposure.snapshot(), "~/reset_exposure")
        self.exposure.reset()
        for live in self.triaxial.values():
            live.reset()
        self._report_clear()  # ~/report covers the exposure record: it restarts with it

    def _publish_diagnostics(self) -> None:
        """The node's health on /diagnostics (one status: input, rejections, jumps, publishers, rate); the
        exposure verdict goes to ``~/exposure/*`` only, so an aggregator's device state is not the occupant's
        exposure zone."""
        now = time.monotonic()
        elapsed = max(now - self._last_diag, 1e-9)
        processed = self.processed - self._window_counts[0]
        busy = self._busy_ns - self._window_counts[1]
        self._window_counts, self._last_diag = (self.processed, self._busy_ns), now
        peak = self._model_peak
        window_s = self._p("diagnostics.window_s")
        recent = self._recent_rejections(now, window_s)
        status = DiagnosticStatus(name=f"{self.status_prefix}: model", hardware_id=self.get_fully_qualified_name())
        topic = self.subscription.topic_name
        publishers = self.get_publishers_info_by_topic(topic)
        names = sorted({_node_name(i.node_namespace, i.node_name) for i in publishers})
        problems = []
        if recent:
            problems.append(f"{sum(recent.values())} rejected in the last {window_s:g} s "
                            f"({', '.join(f'{reason} {n}' for reason, n in sorted(recent.items()))})")
        errors = []  # nothing can arrive: ERROR (diagnostic_updater's FrequencyStatus gives ERROR for no events)
        lost, total = self._recent_losses(now, window_s)
        if total and 100.0 * lost / total > self._p("diagnostics.lost_warn_percent"):
            problems.append(f"{lost} of {total} samples ({100.0 * lost / total:.2g} %) lost on the way in the last "
                            f"{window_s:g} s (more than diagnostics.lost_warn_percent "
                            f"{self._p('diagnostics.lost_warn_percent'):g} %)")
        if self._last_jump is not None and now - self._last_jump[0] <= window_s:
            problems.append(f"time jumped back ({self._last_jump[1]}): model and exposure restarted")
        frames = {raw.decode("utf-8", "replace"): n for raw, n in self.frames_seen.items()}
        self.frames_seen.clear()
        if len(frames) > 1:
            problems.append(f"{len(frames)} frame_ids on '{topic}' in the last {elapsed:.0f} s ("
                            + ", ".join(f"{name or '(empty)'} {n}" for name, n in sorted(frames.items()))
                            + "): two sensors on one topic are merged into one signal")
            self.get_logger().warning(problems[-1], throttle_duration_sec=30.0)
        if len(publishers) > 1:
            problems.append(f"{len(publishers)} publishers on '{topic}' ({', '.join(names)}): their samples "
                            "would be merged into one signal")
            self.get_logger().warning(problems[-1], throttle_duration_sec=30.0)
        if self.clock is not None and self.clock.period_ns:  # jitter behind the last stamp is the clock's to order
            self.gate.behind_ns = int(JITTER_BEHIND * self.clock.period_ns)
        idle_s = (time.perf_counter_ns() - self._last_sample_ns) / NS_PER_S
        if idle_s >= STALE_MIN_S:
            self._settle_gate()  # the stream went quiet holding samples off its line: decide them
        seen = self.processed or self.rejected
        expected_s = self._expected_interval_s()
        if seen and expected_s is not None and idle_s > max(STALE_INTERVALS * expected_s, STALE_MIN_S):
            problems.append(f"input stale: no sample for {idle_s:.1f} s (expected every {1000 * expected_s:.3g} ms)")
        waited = now - self._started
        qos = sum(self.incompatible_qos.values())
        qos_text = ", ".join(f"{k} {n}" for k, n in sorted(self.incompatible_qos.items()))
        if not seen and waited > self._p("diagnostics.no_input_after_s"):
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
        status.message = "; ".join([f"cushion {self._p(cp.PRESET)}; {self.processed} samples"] + errors + problems
                                   + ([] if seen or problems or errors else ["waiting for input"]))
        rate = self.exposure.fs_hz
        values = {
            "cushion": self._p(cp.PRESET),
            "model_f_res_hz": f"{peak.f_res_hz:.3f}", "model_t_peak": f"{peak.t_peak:.4f}",
            **self._estimate_values(),
            "samples_processed": str(self.processed),
            "samples_rejected": str(sum(self.rejected.values())),
            "samples_rejected_recent": str(sum(recent.values())),
            "rejected_per_s_recent": f"{sum(recent.values()) / window_s:.3g}",
            "recent_window_s": f"{window_s:g}",
            **self._clock_values(),
            "gap_restarts": str(self.integrator.restarts),
            "time_jumps": str(self.time_jumps),
            "last_time_jump": self._last_jump[1] if self._last_jump else "none",
            "input_idle_s": f"{idle_s:.2f}" if seen else "nan",
            "input_rate_hz": f"{processed / elapsed:.1f}",
            "stream_rate_hz": f"{rate:.4f}" if rate else "nan",
            "input_frame_id": self.input_frame if seen else "none",
            "input_frame_ids_recent": ",".join(sorted(frames)) or "none",
            "publishers": str(len(publishers)), "publisher_nodes": ",".join(names) or "none",
            "incompatible_qos_events": str(sum(self.incompatible_qos.values())),
            "processing_time_us_per_sample": f"{busy / max(processed, 1) / 1000:.2f}",
        }
        values.update({f"rejected_{reason}": str(n) for reason, n in sorted(self.rejected.items())})
        values.update({f"callback_errors_{where}": str(n) for where, n in sorted(self.callback_errors.items())})
        hints = []
        if recent.get("stamp_zero"):
            hints.append(STAMP_ZERO_HINT)
        low = low_rate_hint(rate, self.exposure.weighting) if rate else ""
        if low:
            hints.append(low)
            if not self._low_rate_said:
                self._low_rate_said = True
                self.get_logger().warning(low)
        if hints:
            values["hint"] = "; ".join(hints)
        measured = getattr(self, "measured", None)
        if self.measurement != "none":
            peak = (measured or {}).get("peak")
            deviation = (measured or {}).get("deviation_percent")
            values.update(measured_f_res_hz=f"{peak[0]:.3f}" if peak else "nan",
                          measured_t_peak=f"{peak[1]:.4f}" if peak else "nan",
                          measured_deviation_percent=f"{deviation:.3f}" if deviation is not None else "nan")
            if measured and measured.get("note"):
                values["measured_note"] = measured["note"]
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        self._publish_exposure()
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(array)

    def _clock_values(self) -> dict[str, str]:
        """Missed samples (counted against the recovered clock, or by the stamp intervals with input.clock
        stamps) and the clock's state."""
        clock = self.clock
        samples, times = self.lost
        missed = {"samples_missed": str(samples), "intervals_with_missed_samples": str(times)}
        if clock is None:
            return {**missed, "clock": "stamps"}
        return {**missed,
                "clock": "recovered" if clock.settled else "settling",
                "clock_rate_hz": f"{NS_PER_S / clock.period_ns:.4f}" if clock.period_ns else "nan",
                "clock_stamps": "timely" if clock.timely else "bursty or jittered",
                "clock_phase_steps": str(clock.phase_steps), "clock_rate_changes": str(clock.rate_changes),
                "clock_held_samples": str(clock.held), "clock_stalls": str(self.stalls)}

    def _recent_losses(self, now: float, window_s: float) -> tuple[int, int]:
        """(lost, lost + processed) within about the last ``window_s`` of the steady clock, as
        :meth:`_recent_rejections` counts."""
        lost = self.lost[0]
        history = self._loss_history
        history.append((now, lost, self.processed))
        while len(history) > 1 and history[1][0] <= now - window_s:
            history.popleft()
        _, lost0, processed0 = history[0]
        return lost - lost0, (lost - lost0) + (self.processed - processed0)

    def _recent_rejections(self, now: float, window_s: float) -> Counter:
        """Samples rejected (by reason) within about the last ``window_s`` of the steady clock: the counts now
        less those of the newest diagnostics tick at least ``window_s`` ago (or of the start)."""
        history = self._rejection_history
        history.append((now, Counter(self.rejected)))
        while len(history) > 1 and history[1][0] <= now - window_s:
            history.popleft()
        return self.rejected - history[0][1]

    def _expected_interval_s(self) -> float | None:
        """The interval between input messages the stream has shown [s]: one sample at the measured rate, or one
        block for accel_array; None before the rate is known."""
        if self.input_type == "accel_array":
            return self._block_s
        return 1.0 / self.exposure.fs_hz if self.exposure.fs_hz else None


def low_rate_hint(rate_hz: float, weighting: str) -> str:
    """What a stream sampled below 200 Hz misses of ISO 2631-1's 0.5-80 Hz, in the offline reader's words
    (:func:`wc_vibration.recordings.checks.rate`); '' at a full-band rate."""
    try:
        notes = checks.rate(rate_hz, "input", weighting)
    except RecordError as err:
        return str(err)
    return notes[0] if notes else ""


def _node_name(namespace: str, name: str) -> str:
    return f"{namespace.rstrip('/')}/{name}"


def _fmt(value: float) -> str:
    """A figure as the text of a KeyValue: a number, ``nan`` where it does not exist (never other text)."""
    return f"{value:.4g}" if np.isfinite(value) else ("inf" if value == np.inf else "nan")


def key_unit(unit: str) -> str:
    """A unit for a KeyValue key without '/' (PlotJuggler turns every '/' of a name into a tree level):
    ``m/s^2`` -> ``m*s^-2``, ``N*s/m`` -> ``N*s*m^-1``."""
    numerator, _, denominator = unit.partition("/")
    if not denominator:
        return unit
    terms = []
    for term in denominator.split("*"):
        base, _, exponent = term.partition("^")
        terms.append(f"{base}^-{exponent or '1'}")
    return "*".join([numerator, *terms])


#: The live exposure figures published as numbers: ``~/exposure/<segment>/<name>`` (std_msgs/Float64) and the
#: status's ``<name> [<unit>]`` key; NaN where a figure does not exist yet (or at all for the segment).
FIGURE_UNITS: dict[str, str] = {
    "samples": "", "samples_missed": "", "duration_s": "s", "sample_rate_hz": "Hz", "a_w": "m/s^2",
    "running_a_w_1s": "m/s^2", "mtvv": "m/s^2", "vdv": "m/s^1.75", "crest_factor": "", "a8": "m/s^2",
    "daily_vdv": "m/s^1.75", "time_to_eav_h": "h", "time_to_elv_h": "h", "time_to_vdv_eav_h": "h",
    "time_to_vdv_elv_h": "h",
}


def figure_key(name: str) -> str:
    """The status key of a figure: its name and, where it has one, its unit (without '/')."""
    unit = FIGURE_UNITS[name]
    return f"{name} [{key_unit(unit)}]" if unit and not name.endswith(("_s", "_h", "_hz")) else name


def figure_numbers(figures: dict, rate_hz: float | None, at_support: bool) -> dict[str, float]:
    """Every figure of :data:`FIGURE_UNITS` as a float (NaN where there is none): the segment's ISO 2631-1
    figures so far, and at a support (the seat, vertical: k = 1) the daily figures and the times to the
    Directive's action and limit values at this level (:func:`~wc_vibration.core.daily.times_to_values`)."""
    nan = float("nan")
    out = {name: nan for name in FIGURE_UNITS}
    out["sample_rate_hz"] = float(rate_hz) if rate_hz else nan
    if not figures.get("samples"):
        out["samples"], out["samples_missed"] = 0.0, 0.0
        return out
    out.update(samples=float(figures["samples"]), samples_missed=float(figures["samples_missed"]),
               duration_s=float(figures["duration_s"]), a_w=float(figures["a_w"]),
               running_a_w_1s=float(figures["running_a_w"]), mtvv=float(figures["mtvv"]),
               vdv=float(figures["vdv"]), crest_factor=float(figures["crest_factor"]))
    zone = figures.get("health_zone")
    if zone:
        out.update(a8=float(zone["a8"]), daily_vdv=float(zone["daily_vdv"]))
    if at_support:
        out.update(times_to_values(out["a_w"], out["vdv"], out["duration_s"]))
    return out


def exposure_status(name: str, segment: str, figures: dict, tracker: ExposureTracker, cushion: str,
                    hardware: str, numbers: dict[str, float] | None = None) -> DiagnosticStatus:
    """The ``~/exposure/<segment>`` message: ISO 2631-1 figures as a diagnostic_msgs/DiagnosticStatus.

    ``name`` is the node's status prefix (its name, or with ``diagnostics.use_fqn`` its fully qualified name);
    ``hardware`` its fully qualified name: two chairs on one graph (``/chair1/wc_vibration``,
    ``/chair2/wc_vibration``) publish statuses with hardware_ids of their own.

    ``message`` is the comfort band and the health guidance zone, or why there are none yet (a record under a
    minute: the 60 s rule of every command) or at all (a segment that is no support of the body); ``level``
    WARN inside or above the caution zone, OK otherwise; ``values`` hold every figure of :data:`FIGURE_UNITS`
    as a number (``nan`` where there is none yet), units in the keys without '/', then the texts.
    """
    status = DiagnosticStatus(name=f"{name}: exposure {segment}", hardware_id=f"{hardware}/{segment}")
    at_support = segment in SUPPORTS
    numbers = numbers if numbers is not None else figure_numbers(figures, tracker.fs_hz, at_support)
    values = {figure_key(k): (f"{v:.0f}" if k in ("samples", "samples_missed") else f"{v:.6f}" if k in
                              ("duration_s", "sample_rate_hz") and np.isfinite(v) else _fmt(v))
              for k, v in numbers.items()}
    if not figures.get("samples"):
        status.level, status.message = DiagnosticStatus.OK, "no samples yet"
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        return status
    zone = figures.get("health_zone")
    status.level = _ZONE_LEVEL[zone["zone"]] if zone else DiagnosticStatus.OK
    if zone:
        status.message = f"{figures['comfort']}; health guidance: {zone['zone']}"
    elif figures["note"]:
        status.message = f"a_w {_fmt(figures['a_w'])} m/s^2 ({tracker.weighting.upper()}); {figures['note']}"
    else:  # assessed, with no daily time: the times at this level instead of a verdict
        status.message = (f"{figures['comfort']}; no daily time given (exposure.daily_hours): at this level the VDV "
                          f"action value is reached in {said_hours(numbers['time_to_vdv_eav_h'])}, the A(8) action "
                          f"value in {said_hours(numbers['time_to_eav_h'])}")
    none = "none"
    values.update({
        "weighting": tracker.weighting, "cushion": cushion, "comfort": figures["comfort"] or none,
        "health_zone": zone["zone"] if zone else none, "health_zone_rms_rule": zone["rms_rule"] if zone else none,
        "health_zone_vdv_rule": zone["vdv_rule"] if zone else none, "assessment_note": figures["note"] or none,
        "weighting_method": ("exact FIR of the analog response (figures lag 2 s)" if tracker.method == "exact"
                             else "second-order sections"),
        "weighting_max_error_percent": _fmt(100 * tracker.weighting_error),
        "rate_changes": str(tracker.rate_changes), "last_rate_change": tracker.rate_change or none,
    })
    unit_a, unit_v = key_unit("m/s^2"), key_unit("m/s^1.75")
    for other, fig in figures["per_cushion"].items():
        values[f"a_w [{unit_a}] {other}"] = _fmt(fig["a_w"])
        values[f"vdv [{unit_v}] {other}"] = _fmt(fig["vdv"])
        values[f"duration_s {other}"] = f"{fig['duration_s']:.6f}"
    status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
    return status


def triaxial_status(node: str, name: str, live, daily_hours: float, hardware: str) -> DiagnosticStatus:
    """``~/exposure/measured_<input|seat>``: a measured channel's ISO 2631-1 figures on three axes (seat surface:
    Wd, Wd, Wk; x fore-aft, y lateral, z vertical after the gravity alignment), its totals and the health
    assessment on the dominant axis; ``level`` WARN in or above the caution zone."""
    seat_base = name == "input"
    what = "the seat base (frame IMU, weighted as the seat for SEAT %)" if seat_base else "the measured seat pad"
    status = DiagnosticStatus(name=f"{node}: exposure {name.replace('_', ' ')} (3 axes)",
                              hardware_id=f"{hardware}/{name}")
    fig = live.figures(daily_hours, at_support=not seat_base)
    if fig is None:
        status.level, status.message = DiagnosticStatus.OK, "no samples yet"
        return status
    health = fig.get("health")
    status.level = _ZONE_LEVEL[health["zone"]] if health else DiagnosticStatus.OK
    status.message = (f"{what}: a_v {fig['vector_sum']['a_v']:.3f} m/s^2, {fig['note'] or fig['vector_sum']['comfort']}"
                      + (f"; health guidance on axis {health['axis']}: {health['zone']}" if health else ""))
    values = {"position": "seat base" if seat_base else fig["position"], "duration_s": f"{fig['duration_s']:.1f}",
              "assessment_note": fig["note"] or "none"}
    for axis, a in fig["axes"].items():
        values.update({f"a_w_{axis} [m*s^-2]": _fmt(a["a_w"]), f"vdv_{axis} [m*s^-1.75]": _fmt(a["vdv"]),
                       f"mtvv_{axis} [m*s^-2]": _fmt(a["mtvv"]), f"crest_factor_{axis}": _fmt(a["crest_factor"]),
                       f"weighting_{axis}": a["weighting"]})
    values.update({"a_v [m*s^-2]": _fmt(fig["vector_sum"]["a_v"]), "vdv_total [m*s^-1.75]": _fmt(fig["vector_sum"]["vdv"]),
                   "comfort": fig["vector_sum"]["comfort"] or "none"})
    if health:
        values.update({"health_axis": health["axis"], "health_k_a_w [m*s^-2]": _fmt(health["k_a_w"]),
                       "health_k_vdv [m*s^-1.75]": _fmt(health["k_vdv"]), "health_zone": health["zone"],
                       "health_comparable_axes": ",".join(health["comparable"]) or "none"})
        both = fig.get("vector_sum_health")
        if both:
            values.update({"health_vector_sum_a_v [m*s^-2]": _fmt(both["a_v"]), "health_vector_sum_zone": both["zone"]})
    status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
    return status

