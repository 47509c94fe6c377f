"""The vibration node's transmissibility topics (model and estimate) and its live calibration against a measured
seat pad (``~/calibrate``, automatic refits); the fitting runs in a worker process (live_calibration)."""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.parameter import Parameter
from rclpy.task import Future
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)
from std_msgs.msg import Float64, Float64MultiArray, MultiArrayDimension, MultiArrayLayout
from std_srvs.srv import Trigger

from ..core import calibration as cal
from ..core.spectral import estimated_peak
from . import cushion_params as cp
from . import live_calibration as lc
from .workers import spawn_pool


def array_message(rows: dict[str, np.ndarray], column_label: str) -> Float64MultiArray:
    """Float64MultiArray of equal rows; dim[0] is labelled with the row names (comma separated)."""
    names = list(rows)
    n = len(next(iter(rows.values())))
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=",".join(names), size=len(names), stride=len(names) * n),
                      MultiArrayDimension(label=column_label, size=n, stride=n)]
    msg.data = np.concatenate([np.asarray(rows[k], dtype=float) for k in names]).tolist()
    return msg


class CalibrationMixin:
    """Transmissibility and live calibration of :class:`~.vibration_node.VibrationNode`."""

    def _setup_calibration(self) -> None:
        """Measured T_seat every transmissibility.period_s and ~/calibrate, when there is a measured seat."""
        self.measured: dict | None = None  # latest measured curve's summary (peak, deviation), from the worker
        self.last_fit: cal.FitResult | None = None
        self._first_fit: dict[str, float] | None = None
        self._measuring = None
        if self.measurement == "none":
            return
        quiet = PublisherEventCallbacks(use_default_callbacks=False)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)
        self.measured_pub = self.create_publisher(Float64MultiArray, "~/transmissibility/measured", 10,
                                                  event_callbacks=quiet)
        self.calibration_pub = self.create_publisher(DiagnosticStatus, "~/calibration", latched, event_callbacks=quiet)
        # One worker process: Welch spectra and fits run neither on the executor thread nor under its GIL (a
        # fit in a thread of this process held the GIL long enough to drop samples at 1 kHz, measured), so
        # samples keep flowing. Spawned, not forked: this process runs DDS threads.
        self._worker = spawn_pool()
        self._worker.submit(lc.warm_up)
        self.create_timer(self._p("transmissibility.period_s"), self._guarded("measured", self._start_measurement),
                          clock=self.steady)
        # A group of its own: while the service's coroutine awaits the fit it holds its callback group, and in
        # the node's default (mutually exclusive) group that would stop every sample callback meanwhile.
        self.create_service(Trigger, "~/calibrate", self._calibrate_service,
                            callback_group=MutuallyExclusiveCallbackGroup())
        period = self._p("calibration.auto_period_s")
        if period > 0:
            self.create_timer(period, self._auto_calibrate)

    def _calibration_settings(self) -> lc.Settings:
        return lc.Settings(self._p("transmissibility.segment_s"), self._p("transmissibility.overlap"),
                           self._p("calibration.fmin_hz"), self._p("transmissibility.fmax_hz"),
                           self._p("calibration.min_coherence"), self._p("input.max_gap_s"))

    def _snapshot(self) -> lc.Snapshot:
        return lc.Snapshot(*self.frame_window.snapshot(), *self.seat_window.snapshot())

    def _start_measurement(self) -> None:
        if self._measuring is not None and not self._measuring.done():
            return  # the previous one is still running: skip a period rather than queue up
        self._measuring = self._worker.submit(lc.measure, self._snapshot(), self._calibration_settings(),
                                              self.params)
        self._measuring.add_done_callback(self._measured)

    def _measured(self, job) -> None:
        """(A thread of the worker pool) publish the measured curve; keep its summary for /diagnostics."""
        try:
            measured, summary = job.result()
        except cal.CalibrationError as err:
            self.measured = {"note": str(err)}
            return
        except Exception as err:  # noqa: BLE001 - counted; the worker goes on
            self.callback_failed("measured", err)
            return
        self.measured_pub.publish(array_message({"frequency_hz": measured.frequency_hz,
                                                  "magnitude": measured.magnitude,
                                                  "coherence": measured.coherence}, "frequency"))
        self.measured = summary

    def _submit_fit(self):
        names = lc.fit_names(self._p("calibration.fit"))
        return names, self._worker.submit(lc.fit, self._snapshot(), self._calibration_settings(), self.params,
                                          names, self.catalog)

    async def _calibrate_service(self, _request, response):
        """~/calibrate: fit on the worker thread while the executor goes on taking samples."""
        try:
            names, job = self._submit_fit()
            done = Future(executor=self.executor)
            done.add_done_callback(lambda _f: None)  # a done callback wakes the executor to resume this task
            job.add_done_callback(lambda j: done.set_result(j))
            await done
            result = job.result()
            applied = self._finish_fit(result)
        except cal.CalibrationError as err:
            response.success, response.message = False, f"not calibrated: {err}"
            return response
        except Exception as err:  # noqa: BLE001 - answered and counted; the node goes on
            self.callback_failed("calibrate", err)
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
            self.get_logger().warning(f"automatic calibration skipped: {err}", throttle_duration_sec=60.0)
            return
        job.add_done_callback(lambda j: self.executor.create_task(self._auto_done, j))

    def _auto_done(self, job) -> None:
        try:
            self._finish_fit(job.result())
        except cal.CalibrationError as err:
            self.get_logger().warning(f"automatic calibration failed: {err}", throttle_duration_sec=60.0)
        except Exception as err:  # noqa: BLE001
            self.callback_failed("auto_calibrate", err)

    def _finish_fit(self, result: cal.FitResult) -> str:
        """On the executor thread: apply (if asked), publish ~/calibration; returns what was applied."""
        self.last_fit = result
        if self._first_fit is None:
            self._first_fit = dict(result.fitted)
        applied = "not applied (calibration.apply is false)"
        if self._p("calibration.apply"):
            request = [Parameter(lc.parameter_name(k), value=float(v)) for k, v in result.fitted.items()]
            outcome = self.set_parameters_atomically(request)
            applied = ("applied as cushion.preset custom" if outcome.successful
                       else f"not applied: {outcome.reason}")
        self.calibration_pub.publish(self._calibration_status(result, applied))
        self.get_logger().info(f"calibration: {', '.join(f'{k} {v:.6g}' for k, v in result.fitted.items())}; "
                               f"Deviation {result.deviation_percent_after:.2f} %; {applied}")
        return applied

    def _calibration_status(self, result: cal.FitResult, applied: str) -> DiagnosticStatus:
        status = DiagnosticStatus(name=f"{self.status_prefix}: calibration",
                                  hardware_id=self.get_fully_qualified_name())
        limit = self._p("calibration.max_deviation_percent")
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

    def _model_grid(self) -> np.ndarray:
        return np.linspace(0.0, self._p("transmissibility.fmax_hz"), int(self._p("transmissibility.fmax_hz") / 0.05) + 1)

    def _publish_model_transmissibility(self, model: cp.Candidate) -> None:
        self.model_pub.publish(array_message({"frequency_hz": model.curve_hz, "magnitude": model.curve},
                                              f"frequency; cushion {self._cushion_label()}"))
        self._publish_curve(self.model_curve_pubs, {"frequency_hz": model.curve_hz, "magnitude": model.curve})
        self._publish_cushion(model)

    def _publish_estimate(self) -> None:
        est = self.window.estimate()
        if est is None:
            return
        self.estimate_pub.publish(array_message({"frequency_hz": est.frequency_hz, "magnitude": est.magnitude,
                                                  "coherence": est.coherence}, "frequency"))
        self._publish_curve(self.estimate_curve_pubs, {"frequency_hz": est.frequency_hz,
                                                       "magnitude": est.magnitude, "coherence": est.coherence})
        self._estimate_peak = estimated_peak(est)
        peak = self._estimate_peak
        for name, value in (("f_res_hz", peak.f_res_hz), ("t_peak", peak.t_peak)):
            self.estimate_peak_pubs[name].publish(Float64(data=float(value) if peak.valid else float("nan")))

    @staticmethod
    def _publish_curve(publishers: dict, columns: dict) -> None:
        """A curve as one array per quantity, all of one length (``.../frequency_hz`` the x of the others): a
        plotting tool draws ``magnitude.data[:]`` against ``frequency_hz.data[:]``."""
        for name, publisher in publishers.items():
            values = np.asarray(columns[name], dtype=float)
            publisher.publish(Float64MultiArray(
                layout=MultiArrayLayout(dim=[MultiArrayDimension(label=name, size=values.size, stride=values.size)]),
                data=values.tolist()))

    def _estimate_values(self) -> dict[str, str]:
        """/diagnostics keys of the estimated peak: reported only when the estimate is valid."""
        peak = self._estimate_peak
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
