"""The vibration node's live calibration against a measured seat pad: the measured T_seat every
``transmissibility.period_s`` (``~/transmissibility/measured``), ``~/calibrate`` and automatic refits
(``~/calibration``). Spectra and fits run in a worker process (:mod:`.live_calibration` holds what they do)."""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from ...core import calibration as cal
from ..workers import Workers, result_of
from . import live_calibration as lc
from .declaration import Settings
from .model import LiveModel
from .switching import Switching
from .transmissibility import LATCHED, QUIET, array_message


class LiveCalibration:
    """Measured transmissibility and fits of a node with ``measurement.type`` imu or accel.

    ``frame_window`` and ``seat_window`` hold the measured frame and seat samples of the last
    ``calibration.window_s`` (the input part pushes them); None without a measured seat, when nothing else of
    this part exists either.
    """

    def __init__(self, node: Node, settings: Settings, model: LiveModel, switching: Switching,
                 workers: Workers) -> None:
        self.node, self.model, self.switching, self.workers = node, model, switching, workers
        self.measured: dict | None = None  # latest measured curve's summary (peak, deviation), from the worker
        self.last_fit: cal.FitResult | None = None
        self.frame_window = self.seat_window = None
        self._first_fit: dict[str, float] | None = None
        self._measuring = None
        self._status_name = f"{settings.status_prefix}: calibration"
        if settings.measurement == "none":
            return
        p = node.param
        self.frame_window, self.seat_window = cal.SampleWindow(p("calibration.window_s")), \
            cal.SampleWindow(p("calibration.window_s"))
        self.measured_pub = node.create_publisher(Float64MultiArray, "~/transmissibility/measured", 10,
                                                  event_callbacks=QUIET)
        self.calibration_pub = node.create_publisher(DiagnosticStatus, "~/calibration", LATCHED,
                                                     event_callbacks=QUIET)
        # One worker process: Welch spectra and fits run neither on the executor thread nor under its GIL (a
        # fit in a thread of this process held the GIL long enough to drop samples at 1 kHz, measured), so
        # samples keep flowing.
        workers.pool("calibration").submit(lc.warm_up)
        node.create_timer(p("transmissibility.period_s"), node.guarded("measured", self._start_measurement),
                          clock=node.steady)
        # A group of its own: while the service's coroutine awaits the fit it holds its callback group, and in
        # the node's default (mutually exclusive) group that would stop every sample callback meanwhile.
        node.create_service(Trigger, "~/calibrate", self._calibrate_service,
                            callback_group=MutuallyExclusiveCallbackGroup())
        if p("calibration.auto_period_s") > 0:
            node.create_timer(p("calibration.auto_period_s"), self._auto_calibrate)

    def clear(self) -> None:
        """Forget the measured samples (the stream restarted)."""
        for window in (self.frame_window, self.seat_window):
            if window is not None:
                window.clear()

    def _settings(self) -> lc.Settings:
        p = self.node.param
        return lc.Settings(p("transmissibility.segment_s"), p("transmissibility.overlap"), p("calibration.fmin_hz"),
                           p("transmissibility.fmax_hz"), p("calibration.min_coherence"), p("input.max_gap_s"))

    def _snapshot(self) -> lc.Snapshot:
        return lc.Snapshot(*self.frame_window.snapshot(), *self.seat_window.snapshot())

    def _start_measurement(self) -> None:
        if self._measuring is not None and not self._measuring.done():
            return  # the previous one is still running: skip a period rather than queue up
        self._measuring = self.workers.pool("calibration").submit(lc.measure, self._snapshot(), self._settings(),
                                                                  self.model.params)
        self._measuring.add_done_callback(self._measured)

    def _measured(self, job) -> None:
        """(A thread of the worker pool) publish the measured curve; keep its summary for /diagnostics."""
        try:
            measured, summary = job.result()
        except cal.CalibrationError as err:
            self.measured = {"note": str(err)}
            return
        except Exception as err:  # noqa: BLE001 - counted; the worker goes on
            self.node.callback_failed("measured", err)
            return
        self.measured_pub.publish(array_message({"frequency_hz": measured.frequency_hz,
                                                 "magnitude": measured.magnitude,
                                                 "coherence": measured.coherence}, "frequency"))
        self.measured = summary

    def _submit_fit(self):
        names = lc.fit_names(self.node.param("calibration.fit"))
        return names, self.workers.pool("calibration").submit(lc.fit, self._snapshot(), self._settings(),
                                                              self.model.params, names, self.switching.catalog)

    async def _calibrate_service(self, _request, response):
        """~/calibrate: fit in the worker while the executor goes on taking samples."""
        try:
            _, job = self._submit_fit()
            result = await result_of(job, self.node.executor)
            applied = self._finish_fit(result)
        except cal.CalibrationError as err:
            response.success, response.message = False, f"not calibrated: {err}"
            return response
        except Exception as err:  # noqa: BLE001 - answered and counted; the node goes on
            self.node.callback_failed("calibrate", err)
            response.success, response.message = False, f"not calibrated: {type(err).__name__}: {err}"
            return response
        fitted = ", ".join(f"{k} {v:.6g} {cal.unit(k)}" for k, v in result.fitted.items())
        response.success = True
        response.message = (f"fitted {fitted}; Deviation {result.deviation_percent_before:.2f} % -> "
                            f"{result.deviation_percent_after:.2f} %; {applied}")
        return response

    def _auto_calibrate(self) -> None:
        try:
            _, job = self._submit_fit()
        except cal.CalibrationError as err:
            self.node.get_logger().warning(f"automatic calibration skipped: {err}", throttle_duration_sec=60.0)
            return
        job.add_done_callback(lambda j: self.node.executor.create_task(self._auto_done, j))

    def _auto_done(self, job) -> None:
        try:
            self._finish_fit(job.result())
        except cal.CalibrationError as err:
            self.node.get_logger().warning(f"automatic calibration failed: {err}", throttle_duration_sec=60.0)
        except Exception as err:  # noqa: BLE001
            self.node.callback_failed("auto_calibrate", err)

    def _finish_fit(self, result: cal.FitResult) -> str:
        """On the executor thread: apply (if asked), publish ~/calibration; returns what was applied."""
        self.last_fit = result
        if self._first_fit is None:
            self._first_fit = dict(result.fitted)
        applied = "not applied (calibration.apply is false)"
        if self.node.param("calibration.apply"):
            request = [Parameter(lc.parameter_name(k), value=float(v)) for k, v in result.fitted.items()]
            outcome = self.node.set_parameters_atomically(request)
            applied = ("applied as cushion.preset custom" if outcome.successful
                       else f"not applied: {outcome.reason}")
        self.calibration_pub.publish(self._status(result, applied))
        self.node.get_logger().info(f"calibration: {', '.join(f'{k} {v:.6g}' for k, v in result.fitted.items())}; "
                                    f"Deviation {result.deviation_percent_after:.2f} %; {applied}")
        return applied

    def _status(self, result: cal.FitResult, applied: str) -> DiagnosticStatus:
        status = DiagnosticStatus(name=self._status_name, hardware_id=self.node.get_fully_qualified_name())
        limit = self.node.param("calibration.max_deviation_percent")
        problems = [f"{k} not identifiable ({result.notes[k]})" for k, ok in result.identifiable.items() if not ok]
        if result.deviation_percent_after > limit:
            problems.append(f"Deviation {result.deviation_percent_after:.2f} % above {limit:g} %")
        status.level = DiagnosticStatus.WARN if problems else DiagnosticStatus.OK
        status.message = "; ".join(problems) if problems else f"fitted; {applied}"
        values = {"applied": applied, "bins": str(result.bins),
                  "band_hz": f"{result.band_hz[0]:g}-{result.band_hz[1]:g}",
                  "deviation_percent_before": f"{result.deviation_percent_before:.4f}",
                  "deviation_percent_after": f"{result.deviation_percent_after:.4f}",
                  "model_f_res_hz": f"{result.f_res_hz:.4f}", "model_t_peak": f"{result.t_peak:.4f}"}
        if result.measured_peak is not None:
            values.update(measured_f_res_hz=f"{result.measured_peak[0]:.4f}",
                          measured_t_peak=f"{result.measured_peak[1]:.4f}")
        for name, value in result.fitted.items():
            unit = cal.unit(name)
            low, high = result.ci95[name]
            values[f"{name} [{unit}]"] = repr(float(value))  # exactly the value applied
            values[f"{name}_ci95_low [{unit}]"] = f"{low:.6g}"
            values[f"{name}_ci95_high [{unit}]"] = f"{high:.6g}"
            values[f"{name}_identifiable"] = str(result.identifiable[name]).lower()
        for name, drift in lc.drift_percent(self._first_fit or {}, result.fitted).items():
            values[f"{name}_drift_percent"] = f"{drift:+.3f}"
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        return status

    def values(self) -> dict[str, str]:
        """/diagnostics keys of the last measured curve (with a measured seat; {} without)."""
        if self.frame_window is None:
            return {}
        measured = self.measured or {}
        peak, deviation = measured.get("peak"), measured.get("deviation_percent")
        out = {"measured_f_res_hz": f"{peak[0]:.3f}" if peak else "nan",
               "measured_t_peak": f"{peak[1]:.4f}" if peak else "nan",
               "measured_deviation_percent": f"{deviation:.3f}" if deviation is not None else "nan"}
        if measured.get("note"):
            out["measured_note"] = measured["note"]
        return out
