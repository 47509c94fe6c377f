"""``vibration_node``: integrates the 8-DOF model in real time from a base-excitation topic.

Subscribes ``excitation`` (type by ``input.type``), publishes ``~/accel/<segment>``
(geometry_msgs/AccelStamped), ``~/accel_array`` (for array input), ``~/transmissibility/model`` and
``~/transmissibility/estimate`` (std_msgs/Float64MultiArray) and ``/diagnostics``. Cushion and model
parameters change at run time; see the README for every topic and parameter.
"""

from __future__ import annotations

import gc
import sys
import time
from collections import Counter
from collections.abc import Callable
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import AccelStamped, PointStamped
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.task import Future
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)
from sensor_msgs.msg import Imu
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from std_srvs.srv import Trigger

from ..core import calibration as cal
from ..core import cushions
from ..core.config import load_yaml
from ..core.errors import InputError, WcVibrationError
from ..core.exposure import ExposureTracker
from ..core.gravity import TrackingGravity
from ..core import weighting as wt
from ..core.model import UNITS, bounds_from_config
from ..core.spectral import EstimatedPeak, StreamingH1, estimated_peak
from ..core.stepper import NS_PER_S, StreamingIntegrator
from ..bags import cdr
from ..bags.cdr import AccelStampedEncoder
from . import cushion_params as cp
from . import live_calibration as lc

#: input.axis: a sensor axis, or the vertical along gravity (core/gravity.py)
GRAVITY = "gravity"
AXES = ("x", "y", "z", GRAVITY)
INPUT_TYPES = {"imu": Imu, "accel": AccelStamped, "displacement": PointStamped, "accel_array": Float64MultiArray}
MSGTYPES = {"imu": "sensor_msgs/msg/Imu", "accel": "geometry_msgs/msg/AccelStamped",
            "displacement": "geometry_msgs/msg/PointStamped"}
IMU_TYPE = MSGTYPES["imu"]
G_STANDARD = 9.80665
#: Segments whose ISO 2631-1 exposure the node keeps (seat surface, pelvis, head).
EXPOSURE_SEGMENTS = ("seat", "lower_torso", "head_neck")
#: accel_array input faster than real time: weight the exposure every this many samples, not only at 1 Hz.
EXPOSURE_FLUSH_SAMPLES = 20_000
#: ``measurement.type`` values: no measured seat input, or its message type.
MEASUREMENT_TYPES = ("none", "imu", "accel")
#: ``input.stamp_source`` values: the message's header stamp, or the node's clock when the sample arrives.
STAMP_SOURCES = ("header", "receipt")
STAMP_ZERO_HINT = ("header.stamp is 0: publish stamped messages, e.g. `header: auto`, or set "
                   "`input.stamp_source: receipt`")
_ZONE_LEVEL = {"below caution zone": DiagnosticStatus.OK, "caution zone": DiagnosticStatus.WARN,
               "above caution zone": DiagnosticStatus.WARN}


def _descriptor(description: str, *, low: float | None = None, high: float | None = None,
                read_only: bool = False) -> ParameterDescriptor:
    descriptor = ParameterDescriptor(description=description, read_only=read_only)
    if isinstance(low, int) and isinstance(high, int):
        descriptor.integer_range = [IntegerRange(from_value=low, to_value=high, step=1)]
    elif low is not None and high is not None:
        descriptor.floating_point_range = [FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)]
    return descriptor


def _as_double(p: Parameter) -> Parameter:
    if p.type_ == Parameter.Type.INTEGER:
        return Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
    try:  # a STRING that is a number: YAML 1.1 (ros2 param set, -p) reads "2e8" without a dot as text
        return Parameter(p.name, Parameter.Type.DOUBLE, float(p.value.strip()))
    except ValueError:
        return p


def as_declared_types(parameters: list[Parameter], doubles: set[str]) -> list[Parameter]:
    """Numbers given as integers (``ros2 param set ... 50000`` sends an INTEGER) or as numeric text (``2e8``)
    for floating-point parameters, as doubles.

    Every other parameter is returned unchanged, so the descriptors still refuse a wrong type.
    """
    return [_as_double(p) if p.name in doubles and p.type_ in (Parameter.Type.INTEGER, Parameter.Type.STRING)
            else p for p in parameters]


def _array_message(rows: dict[str, np.ndarray], column_label: str) -> Float64MultiArray:
    """Float64MultiArray of equal rows; dim[0] is labelled with the row names (comma separated)."""
    names = list(rows)
    n = len(next(iter(rows.values())))
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=",".join(names), size=len(names), stride=len(names) * n),
                      MultiArrayDimension(label=column_label, size=n, stride=n)]
    msg.data = np.concatenate([np.asarray(rows[k], dtype=float) for k in names]).tolist()
    return msg


class VibrationNode(Node):
    """The streaming 8-DOF model node (default name ``wc_vibration``)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("wc_vibration", **kwargs)
        self._ready = False
        self._pending: cp.Candidate | None = None  # the checked model of the request being set
        self._doubles: set[str] = set()
        self.rejected: Counter[str] = Counter()
        self.callback_errors: Counter[str] = Counter()
        self.add_pre_set_parameters_callback(self._pre_set)
        self.add_on_set_parameters_callback(self._on_set)
        self.add_post_set_parameters_callback(self._post_set)
        self._declare_parameters()

        self.processed = 0
        self._busy_ns = 0
        self._window_counts = (0, 0)  # processed, busy_ns at the last diagnostics tick
        self._last_diag = time.monotonic()
        self._estimate_peak: EstimatedPeak | None = None

        model = self._build_model()
        self.params, self.ss, self._model_peak = model.params, model.ss, model.peak
        self.integrator = StreamingIntegrator(self.ss, max_gap_s=self._p("input.max_gap_s"))
        self._rows = {s: self.ss.output_index("acceleration", s) for s in self.ss.segments}
        self._choose_estimate_channels()

        self.exposure = ExposureTracker(EXPOSURE_SEGMENTS, self._p("exposure.weighting"), self._p("input.max_gap_s"))
        self._last_sample_ns = time.perf_counter_ns()
        self.exposure.set_cushion(self._cushion_label())
        self._exposure_rows = tuple(self._rows[s] for s in EXPOSURE_SEGMENTS)
        self.frame_window = self.seat_window = None
        self._setup_publishers()
        self._setup_subscription()
        self._setup_calibration()
        self.create_service(Trigger, "~/reset_exposure", self._reset_exposure)
        self._publish_model_transmissibility(model)
        self.create_timer(1.0, self._guarded("diagnostics", self._publish_diagnostics))
        self.create_timer(self._p("transmissibility.period_s"), self._guarded("estimate", self._publish_estimate))
        self._ready = True
        peak = self._model_peak
        self.get_logger().info(
            f"{self.input_type} input at {self.point} on '{self.subscription.topic_name}'; cushion "
            f"{self._p(cp.PRESET)}: f_res {peak.f_res_hz:.2f} Hz, T_peak {peak.t_peak:.3f}")

    # -- parameters ------------------------------------------------------------------------
    def _p(self, name: str) -> Any:
        return self.get_parameter(name).value

    def _declare_double(self, name: str, default: float, descriptor: ParameterDescriptor) -> None:
        """Declare a floating-point parameter whose start-up override may be written as an integer."""
        self._doubles.add(name)
        overrides = getattr(self, "_parameter_overrides", None)  # rclpy keeps -p / params-file values here
        if isinstance(overrides, dict) and name in overrides:
            overrides[name] = as_declared_types([overrides[name]], {name})[0]
        self.declare_parameter(name, float(default), descriptor)

    def _declare_parameters(self) -> None:
        model = load_yaml("model.yaml")
        bounds = bounds_from_config()
        library = ParameterDescriptor(description="user cushion library file(s) (the form of config/cushions.yaml; "
                                      "a path or a list of paths): their cushions are cushion.preset names too",
                                      read_only=True, dynamic_typing=True)
        self.declare_parameter("cushion.library", "", library)
        self.catalog = cushions.catalog(self._library_paths())
        default = cushions.get(cushions.default_preset())
        self.declare_parameter(cp.PRESET, default.name, _descriptor(
            f"cushion preset ({', '.join(self.catalog)}) or 'custom'; a preset sets the three "
            "cushion values"))
        for name, key, symbol in (("cushion.damping", "damping", "c4"), ("cushion.stiffness", "stiffness", "k4"),
                                  ("cushion.mass", "mass", "m4")):
            low, high = bounds.for_symbol(symbol)
            self._declare_double(name, getattr(default, key), _descriptor(
                f"cushion {key} [{UNITS[symbol[0]]}] ({symbol}); setting it makes the preset 'custom'; "
                f"bounds from config/model.yaml", low=low, high=high))
        table1 = {**model["masses"], **model["damping"], **model["stiffness"]}
        for name, symbol in cp.MODEL_PARAMS.items():
            low, high = bounds.for_symbol(symbol)
            self._declare_double(name, table1[symbol], _descriptor(
                f"Table 1 value {symbol} [{UNITS[symbol[0]]}]; bounds from config/model.yaml", low=low, high=high))
        ro = {"read_only": True}
        self.declare_parameter("input.type", "imu", _descriptor(
            f"excitation message type: {', '.join(INPUT_TYPES)}", **ro))
        self.declare_parameter("input.point", "ground", _descriptor("where the excitation acts: ground | frame", **ro))
        self.declare_parameter("input.axis", "z", _descriptor(
            "imu: the vertical: a sensor axis (x, y, z; less input.gravity) or 'gravity' (the reading along the "
            "IMU's orientation when it carries one, else along a tracking gravity estimate; for tilted mounts "
            "and ramps)", **ro))
        self.declare_parameter("input.remove_gravity", True, _descriptor(
            "imu: subtract input.gravity from the vertical reading (an IMU at rest reads +g)", **ro))
        self._declare_double("input.gravity", G_STANDARD, _descriptor("gravity [m/s^2]", low=0.0, high=20.0, **ro))
        self._declare_double("input.sample_rate_hz", 1000.0, _descriptor(
            "accel_array: sample rate of the blocks [Hz]", low=1.0, high=1e6, **ro))
        self.declare_parameter("input.stamp_source", "header", _descriptor(
            "sample time: header (the message's header.stamp) | receipt (the node's clock on arrival, for "
            "sources that do not stamp)", **ro))
        self._declare_double("input.max_gap_s", 0.1, _descriptor(
            "an interval between samples longer than this [s] restarts the model from rest", low=1e-6, high=3600.0))
        self.declare_parameter("input.qos_reliability", "best_effort", _descriptor(
            "excitation QoS reliability: best_effort (sensor data) | reliable", **ro))
        self.declare_parameter("input.qos_depth", 100, _descriptor("excitation QoS history depth", low=1, high=100000,
                                                                   **ro))
        self.declare_parameter("output.qos_depth", 100, _descriptor(
            "history depth of the reliable ~/accel/* and ~/accel_array publishers: how many samples a"
            " subscriber may fall behind (or a lost packet wait for repair) before it misses one; deeper"
            " histories cost latency (1000 gave ~10 ms stalls every ~0.7 s at 1 kHz)", low=1, high=100000, **ro))
        self._declare_double("transmissibility.window_s", 30.0, _descriptor(
            "sliding window of the estimate [s]", low=1.0, high=600.0, **ro))
        self._declare_double("transmissibility.segment_s", 4.0, _descriptor(
            "Welch segment of the estimate [s] (resolution 1/segment_s Hz)", low=0.25, high=60.0, **ro))
        self._declare_double("transmissibility.overlap", 0.5, _descriptor(
            "Welch segment overlap [-]", low=0.0, high=0.95, **ro))
        self._declare_double("transmissibility.period_s", 1.0, _descriptor(
            "estimate publication period [s]", low=0.05, high=60.0, **ro))
        self._declare_double("transmissibility.fmax_hz", 20.0, _descriptor(
            "highest frequency of both transmissibility topics [Hz]", low=1.0, high=500.0, **ro))
        self.declare_parameter("exposure.weighting", "wk", _descriptor(
            f"ISO 2631-1 frequency weighting of the exposure figures: {', '.join(wt.WEIGHTINGS)}", **ro))
        self._declare_double("exposure.daily_hours", 8.0, _descriptor(
            "daily exposure duration [h] for the ISO 2631-1 Annex B health guidance zone", low=0.01, high=24.0))
        self.declare_parameter("exposure.reset_on_switch", False, _descriptor(
            "restart the cumulative exposure on a cushion switch (default: keep it; figures are also kept per "
            "cushion)"))
        self.declare_parameter("measurement.type", "none", _descriptor(
            "measured seat-pad input on 'measured_seat': none | imu | accel (needs input.point frame; the "
            "excitation is then the measured frame, as in ISO 10326-1)", **ro))
        self._declare_double("calibration.window_s", 60.0, _descriptor(
            "measured transmissibility and fits use the last this many seconds of both inputs [s]",
            low=1.0, high=3600.0, **ro))
        self.declare_parameter("calibration.fit", "damping,stiffness", _descriptor(
            "what ~/calibrate fits: comma-separated damping, stiffness, mass or Table 1 symbols (c5, k5, ...)"))
        self._declare_double("calibration.fmin_hz", cal.DEFAULT_BAND_HZ[0], _descriptor(
            "lower end of the calibration band [Hz] (the upper is transmissibility.fmax_hz)", low=0.0, high=100.0))
        self._declare_double("calibration.min_coherence", cal.DEFAULT_MIN_COHERENCE, _descriptor(
            "bins below this coherence get no weight in Deviation and fits [-]", low=0.0, high=1.0))
        self._declare_double("calibration.max_deviation_percent", 10.0, _descriptor(
            "~/calibration is WARN when the fitted Deviation exceeds this [%]", low=0.0, high=1000.0))
        self.declare_parameter("calibration.apply", False, _descriptor(
            "apply a successful fit as a custom cushion (through the same checks as ros2 param set)"))
        self._declare_double("calibration.auto_period_s", 0.0, _descriptor(
            "refit every this many seconds and report the drift against the first fit [s]; 0 = off",
            low=0.0, high=86400.0, **ro))
        self.input_type = self._p("input.type")
        self.point = self._p("input.point")
        if self.input_type not in INPUT_TYPES:
            raise WcVibrationError(f"input.type {self.input_type!r} unknown; valid: {', '.join(INPUT_TYPES)}")
        if self.point not in ("ground", "frame"):
            raise WcVibrationError(f"input.point {self.point!r} unknown; valid: ground, frame")
        if self._p("input.axis") not in AXES:
            raise WcVibrationError(f"input.axis {self._p('input.axis')!r} unknown; valid: {', '.join(AXES)}")
        wt.get(self._p("exposure.weighting"))
        if self._p("input.stamp_source") not in STAMP_SOURCES:
            raise WcVibrationError(f"input.stamp_source {self._p('input.stamp_source')!r} unknown; "
                                   f"valid: {', '.join(STAMP_SOURCES)}")
        if self._p("input.qos_reliability") not in ("best_effort", "reliable"):
            raise WcVibrationError(f"input.qos_reliability {self._p('input.qos_reliability')!r} unknown; "
                                   "valid: best_effort, reliable")
        self.kind = "displacement" if self.input_type == "displacement" else "acceleration"
        self.measurement = self._p("measurement.type")
        if self.measurement not in MEASUREMENT_TYPES:
            raise WcVibrationError(f"measurement.type {self.measurement!r} unknown; valid: {', '.join(MEASUREMENT_TYPES)}")
        if self.measurement != "none" and (self.point != "frame" or self.input_type not in ("imu", "accel")):
            raise WcVibrationError(
                f"measurement.type {self.measurement} needs input.point frame and input.type imu or accel (got "
                f"{self.point}, {self.input_type}): the measured transmissibility is seat over frame, so the "
                "excitation must be the measured frame acceleration")
        lc.fit_names(self._p("calibration.fit"))

    def _library_paths(self) -> list[str]:
        value = self._p("cushion.library")
        paths = [value] if isinstance(value, str) else list(value or [])
        if not all(isinstance(p, str) for p in paths):
            raise WcVibrationError(f"cushion.library {value!r} must be a path or a list of paths")
        return [p for p in paths if p]

    def _owned_values(self) -> dict[str, Any]:
        return {name: self._p(name) for name in cp.OWNED}

    def _build_model(self) -> cp.Candidate:
        values = self._owned_values()
        if values[cp.PRESET] != cp.CUSTOM:
            preset = cushions.get(values[cp.PRESET], self.catalog)
            for name, key in (("cushion.damping", "damping"), ("cushion.stiffness", "stiffness"),
                              ("cushion.mass", "mass")):
                if values[name] != getattr(preset, key):
                    self.set_parameters([Parameter(name, value=float(getattr(preset, key)))])
            values = self._owned_values()
        return cp.build_candidate(values, {}, self.point, self.kind, self._model_grid(), self.catalog)

    # Every parameter callback refuses or logs instead of raising: rclpy does not catch what a post-set
    # callback raises, and whatever escapes a callback would end the executor and the node with it.
    def callback_failed(self, where: str, err: BaseException) -> None:
        self.callback_errors[where] += 1
        self.get_logger().error(f"{where} callback failed ({type(err).__name__}: {err}); "
                                f"{sum(self.callback_errors.values())} so far", throttle_duration_sec=5.0)

    def _guarded(self, where: str, callback: Callable[..., Any]) -> Callable[..., None]:
        def run(*args: Any) -> None:
            try:
                callback(*args)
            except Exception as err:  # noqa: BLE001 - counted and logged; the node goes on
                self.callback_failed(where, err)
        return run

    def _pre_set(self, parameters: list[Parameter]) -> list[Parameter]:
        try:
            parameters = as_declared_types(parameters, self._doubles)
            if not self._ready:
                return parameters
            changes = {p.name: p.value for p in parameters}
            expanded = cp.expand_changes(changes, self.catalog)
            extra = [Parameter(name, value=value) for name, value in expanded.items() if name not in changes]
            return parameters + extra
        except Exception as err:  # noqa: BLE001 - the request goes on unexpanded and is judged by _on_set
            self.callback_failed("pre_set", err)
            return parameters

    def _on_set(self, parameters: list[Parameter]) -> SetParametersResult:
        if not self._ready:  # declaration: ranges are checked by the descriptors, the model by _build_model
            return SetParametersResult(successful=True)
        self._pending = None
        try:
            for p in parameters:
                if p.name == "calibration.fit":
                    lc.fit_names(p.value)  # CalibrationError lists the valid names
            changes = {p.name: p.value for p in parameters if p.name in cp.OWNED}
            if not changes:
                return SetParametersResult(successful=True)
            # Everything the switch needs (state space, poles, peak, curve) is built and checked here, so
            # that the post-set callback only assigns.
            self._pending = cp.build_candidate(self._owned_values(), changes, self.point, self.kind,
                                               self._model_grid(), self.catalog)
        except WcVibrationError as err:
            return SetParametersResult(successful=False, reason=str(err))
        except Exception as err:  # noqa: BLE001 - an unexpected failure refuses the request
            self.callback_failed("on_set", err)
            return SetParametersResult(successful=False, reason=f"refused: {type(err).__name__}: {err}")
        return SetParametersResult(successful=True)

    def _post_set(self, parameters: list[Parameter]) -> None:
        if not self._ready:
            return
        try:
            self._apply(parameters)
        except Exception as err:  # noqa: BLE001 - rclpy would let this end the process
            self.callback_failed("post_set", err)

    def _apply(self, parameters: list[Parameter]) -> None:
        if self._pending is not None:
            model, self._pending = self._pending, None
            self.params, self.ss, self._model_peak = model.params, model.ss, model.peak
            self.integrator.set_model(model.ss)
            self.window.reset()
            self._estimate_peak = None
            self.exposure.set_cushion(self._cushion_label(), reset=self._p("exposure.reset_on_switch"))
            self._publish_model_transmissibility(model)
            params = model.params
            self.get_logger().info(f"model switched: cushion {self._p(cp.PRESET)} "
                                   f"(c4 {params['c4']:g} N*s/m, k4 {params['k4']:g} N/m, m4 {params['m4']:g} kg)")
        for p in parameters:
            if p.name == "input.max_gap_s":
                self.integrator.max_gap_ns = self.exposure.max_gap_ns = int(round(p.value * NS_PER_S))

    def _cushion_label(self) -> str:
        preset = self._p(cp.PRESET)
        if preset != cp.CUSTOM:
            return preset
        return (f"custom(c4={self._p('cushion.damping'):g},k4={self._p('cushion.stiffness'):g},"
                f"m4={self._p('cushion.mass'):g})")

    # -- exposure --------------------------------------------------------------------------
    def _exposure_statuses(self) -> list[DiagnosticStatus]:
        """Flush the buffered samples into the exposure figures; publish ``~/exposure/*``; statuses for
        /diagnostics."""
        self._flush_exposure()
        hours = self._p("exposure.daily_hours")
        statuses = []
        for segment in EXPOSURE_SEGMENTS:
            status = exposure_status(self.get_name(), segment, self.exposure.figures(segment, hours), self.exposure,
                                     self._cushion_label())
            self.exposure_pubs[segment].publish(status)
            statuses.append(status)
        return statuses

    def _flush_exposure(self) -> None:
        """Weigh the buffered samples; when the input has been idle for as long as the weighting lags (2 s
        for the exact FIR), the record has ended and its last samples are weighted too."""
        lag_s = self.exposure.held / self.exposure.fs_hz if self.exposure.fs_hz else 0.0
        idle_s = (time.perf_counter_ns() - self._last_sample_ns) / NS_PER_S
        self.exposure.flush(end=self.exposure.held > 0 and idle_s >= lag_s)

    def _reset_exposure(self, _request, response):
        try:
            self.exposure.flush()
            self.exposure.reset()
        except Exception as err:  # noqa: BLE001 - answered, counted; the node goes on
            self.callback_failed("reset_exposure", err)
            response.success, response.message = False, f"reset failed: {err}"
            return response
        response.success, response.message = True, "exposure figures reset"
        self.get_logger().info("exposure figures reset")
        return response

    # -- wiring ----------------------------------------------------------------------------
    def _setup_publishers(self) -> None:
        depth = self._p("output.qos_depth")
        self.accel_pubs = {}
        self.accel_encoders = {}
        published = list(self.ss.segments)
        if self.point == "frame" and self.kind == "acceleration":
            published = ["frame"] + published  # the frame acceleration is the input itself
        # No QoS-event handlers on the node's publishers: rclpy adds every handler to the wait set of every
        # executor iteration, which is the node's dominant per-sample cost (about three quarters, profiled).
        # The warning they would log is for a subscriber asking for more than a publisher offers.
        quiet = PublisherEventCallbacks(use_default_callbacks=False)
        for segment in published:
            self.accel_pubs[segment] = self.create_publisher(AccelStamped, f"~/accel/{segment}", depth,
                                                             event_callbacks=quiet)
            self.accel_encoders[segment] = AccelStampedEncoder(segment)  # raw CDR: a third of a typed publish
        self.array_pub = (self.create_publisher(Float64MultiArray, "~/accel_array", depth, event_callbacks=quiet)
                          if self.input_type == "accel_array" else None)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)
        self.model_pub = self.create_publisher(Float64MultiArray, "~/transmissibility/model", latched,
                                               event_callbacks=quiet)
        self.estimate_pub = self.create_publisher(Float64MultiArray, "~/transmissibility/estimate", 10,
                                                  event_callbacks=quiet)
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10, event_callbacks=quiet)
        self.exposure_pubs = {s: self.create_publisher(DiagnosticStatus, f"~/exposure/{s}", 10, event_callbacks=quiet)
                              for s in EXPOSURE_SEGMENTS}
        self.window = StreamingH1(self._p("transmissibility.segment_s"), self._p("transmissibility.overlap"),
                                  max(self._p("transmissibility.window_s"), self._p("transmissibility.segment_s")),
                                  self._p("transmissibility.fmax_hz"))
        self._window_restarts = 0

    def _setup_subscription(self) -> None:
        if self._p("input.qos_reliability") == "reliable":
            qos = QoSProfile(depth=self._p("input.qos_depth"), reliability=ReliabilityPolicy.RELIABLE)
        else:
            qos = QoSProfile(depth=self._p("input.qos_depth"), reliability=qos_profile_sensor_data.reliability,
                             durability=qos_profile_sensor_data.durability)
        if self.input_type == "accel_array":
            self.subscription = self.create_subscription(Float64MultiArray, "excitation",
                                                         self._guarded("excitation", self._on_array), qos)
            return
        # Single samples arrive as raw CDR and are read at their fixed offsets (wc_vibration.bags.cdr): a typed
        # take of an Imu costs tens of microseconds, the read ~1 us.
        self._msgtype = MSGTYPES[self.input_type]
        axis = self._p("input.axis")
        self._field = {"imu": GRAVITY if axis == GRAVITY else f"linear_acceleration.{axis}",
                       "accel": "accel.linear.z", "displacement": "point.z"}[self.input_type]
        self._trackers = {"": TrackingGravity(), "measured_seat_": TrackingGravity()}
        self._gravity = self._p("input.gravity") if self._p("input.remove_gravity") else 0.0
        self._stamp_on_receipt = self._p("input.stamp_source") == "receipt"
        self.subscription = self.create_subscription(INPUT_TYPES[self.input_type], "excitation", self._on_raw, qos,
                                                     raw=True)
        if self.measurement != "none":
            window = self._p("calibration.window_s")
            self.frame_window, self.seat_window = cal.SampleWindow(window), cal.SampleWindow(window)
            self._seat_type = MSGTYPES[self.measurement]
            self._seat_field = "accel.linear.z" if self.measurement == "accel" else self._field
            self.create_subscription(INPUT_TYPES[self.measurement], "measured_seat",
                                     self._guarded("measured_seat", self._on_measured_seat), qos, raw=True)

    # -- measured transmissibility and calibration -----------------------------------------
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
        self._worker = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"),
                                           initializer=lc.worker_init)
        self._worker.submit(lc.warm_up)
        self.create_timer(self._p("transmissibility.period_s"), self._guarded("measured", self._start_measurement))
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
        self.measured_pub.publish(_array_message({"frequency_hz": measured.frequency_hz,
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
        status = DiagnosticStatus(name=f"{self.get_name()}: calibration", hardware_id=self.get_fully_qualified_name())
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

    def _on_measured_seat(self, data: bytes) -> None:
        sample = self._read_sample(data, self._seat_type, self._seat_field, "measured_seat_")
        if sample is None:
            return
        t_ns, value = sample
        if not np.isfinite(value):
            self._reject("measured_seat_non_finite", f"seat sample at {t_ns} ns is {value}")
            return
        self.seat_window.push(t_ns, value)

    def _choose_estimate_channels(self) -> None:
        """Frame/seat acceleration when both exist, else displacement (frame-displacement input)."""
        if "frame" in self.ss.segments:
            self._est = ("out", self.ss.output_index("acceleration", "frame"),
                         self.ss.output_index("acceleration", "seat"))
        elif self.kind == "acceleration":
            self._est = ("input", None, self.ss.output_index("acceleration", "seat"))
        else:
            self._est = ("input", None, self.ss.output_index("displacement", "seat"))

    # -- hot path --------------------------------------------------------------------------
    def _reject(self, reason: str, detail: str) -> None:
        self.rejected[reason] += 1
        self.get_logger().warning(f"sample rejected ({reason}): {detail}; {sum(self.rejected.values())} so far",
                                  throttle_duration_sec=5.0)

    def _on_raw(self, data: bytes) -> None:
        try:
            self._take_sample(data)
        except Exception as err:  # noqa: BLE001 - counted as rejected; the node goes on
            self._reject("internal_error", f"{type(err).__name__}: {err}")

    def _read_sample(self, data: bytes, msgtype: str, field: str, prefix: str = "") -> tuple[int, float] | None:
        """(stamp [ns], value) of one raw single-sample message, or None after counting why it was rejected."""
        try:
            if field == GRAVITY:
                return self._read_gravity_aligned(data, prefix)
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
        if self._stamp_on_receipt:
            t_ns = self.get_clock().now().nanoseconds
        elif t_ns == 0:
            self._reject(prefix + "stamp_zero", STAMP_ZERO_HINT)
            return None
        return t_ns, u

    def _read_gravity_aligned(self, data: bytes, prefix: str) -> tuple[int, float] | None:
        """(stamp, vertical) of an Imu reading along its orientation's up, or a tracked gravity estimate."""
        t_ns, (ax, ay, az, qx, qy, qz, qw, q_cov, a_cov) = cdr.read_imu(data)
        if a_cov == -1.0:
            self._reject(prefix + "no_linear_acceleration", "Imu.linear_acceleration_covariance[0] is -1 (no data)")
            return None
        if self._stamp_on_receipt:
            t_ns = self.get_clock().now().nanoseconds
        elif t_ns == 0:
            self._reject(prefix + "stamp_zero", STAMP_ZERO_HINT)
            return None
        norm2 = qx * qx + qy * qy + qz * qz + qw * qw
        if q_cov != -1.0 and 0.81 < norm2 < 1.21:  # an orientation (REP 145): up is the third row of R(q)
            ux, uy, uz = (2 * (qx * qz - qw * qy) / norm2, 2 * (qy * qz + qw * qx) / norm2,
                          1 - 2 * (qx * qx + qy * qy) / norm2)
            return t_ns, ax * ux + ay * uy + az * uz - self._gravity
        return t_ns, self._trackers[prefix].vertical(t_ns, ax, ay, az)

    def _take_sample(self, data: bytes) -> None:
        start = self._last_sample_ns = time.perf_counter_ns()
        sample = self._read_sample(data, self._msgtype, self._field)
        if sample is None:
            return
        t_ns, u = sample
        try:
            out = self.integrator.step(t_ns, u)
        except InputError as err:
            self._reject("non_finite" if "finite" in str(err) else "stamp_not_increasing", str(err))
            return
        if self.frame_window is not None:
            self.frame_window.push(t_ns, u)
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
        self._busy_ns += time.perf_counter_ns() - start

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

    # -- slow paths ------------------------------------------------------------------------
    def _model_grid(self) -> np.ndarray:
        return np.linspace(0.0, self._p("transmissibility.fmax_hz"), int(self._p("transmissibility.fmax_hz") / 0.05) + 1)

    def _publish_model_transmissibility(self, model: cp.Candidate) -> None:
        self.model_pub.publish(_array_message({"frequency_hz": model.curve_hz, "magnitude": model.curve},
                                              "frequency"))

    def _publish_estimate(self) -> None:
        est = self.window.estimate()
        if est is None:
            return
        self.estimate_pub.publish(_array_message({"frequency_hz": est.frequency_hz, "magnitude": est.magnitude,
                                                  "coherence": est.coherence}, "frequency"))
        self._estimate_peak = estimated_peak(est)

    def _estimate_values(self) -> dict[str, str]:
        """/diagnostics keys of the estimated peak: reported only when the estimate is valid."""
        peak = self._estimate_peak
        if peak is None:
            return {"estimate_valid": "false", "estimate_f_res_hz": "n/a", "estimate_t_peak": "n/a",
                    "estimate_coherence": "n/a", "estimate_note": "no complete Welch segment yet"}
        out = {"estimate_valid": str(peak.valid).lower(),
               "estimate_f_res_hz": f"{peak.f_res_hz:.3f}" if peak.valid else "n/a",
               "estimate_t_peak": f"{peak.t_peak:.4f}" if peak.valid else "n/a",
               "estimate_coherence": f"{peak.coherence:.3f}"}
        if not peak.valid:
            out["estimate_note"] = peak.reason
        return out

    def _publish_diagnostics(self) -> None:
        now = time.monotonic()
        elapsed = max(now - self._last_diag, 1e-9)
        processed = self.processed - self._window_counts[0]
        busy = self._busy_ns - self._window_counts[1]
        self._window_counts, self._last_diag = (self.processed, self._busy_ns), now
        peak = self._model_peak
        status = DiagnosticStatus(name=f"{self.get_name()}: model", hardware_id=self.get_fully_qualified_name())
        status.level = DiagnosticStatus.WARN if self.rejected else DiagnosticStatus.OK
        status.message = (f"cushion {self._p(cp.PRESET)}; {self.processed} samples, "
                          f"{sum(self.rejected.values())} rejected")
        values = {
            "cushion": self._p(cp.PRESET),
            "model_f_res_hz": f"{peak.f_res_hz:.3f}", "model_t_peak": f"{peak.t_peak:.4f}",
            **self._estimate_values(),
            "samples_processed": str(self.processed),
            "samples_rejected": str(sum(self.rejected.values())),
            "gap_restarts": str(self.integrator.restarts),
            "input_rate_hz": f"{processed / elapsed:.1f}",
            "processing_time_us_per_sample": f"{busy / max(processed, 1) / 1000:.2f}",
        }
        values.update({f"rejected_{reason}": str(n) for reason, n in sorted(self.rejected.items())})
        values.update({f"callback_errors_{where}": str(n) for where, n in sorted(self.callback_errors.items())})
        if self.rejected.get("stamp_zero"):
            values["hint"] = STAMP_ZERO_HINT
        measured = getattr(self, "measured", None)
        if self.measurement != "none":
            peak = (measured or {}).get("peak")
            deviation = (measured or {}).get("deviation_percent")
            values.update(measured_f_res_hz=f"{peak[0]:.3f}" if peak else "n/a",
                          measured_t_peak=f"{peak[1]:.4f}" if peak else "n/a",
                          measured_deviation_percent=f"{deviation:.3f}" if deviation is not None else "n/a")
            if measured and measured.get("note"):
                values["measured_note"] = measured["note"]
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        array = DiagnosticArray(status=[status] + self._exposure_statuses())
        array.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(array)


def _fmt(value: float) -> str:
    return f"{value:.4g}" if np.isfinite(value) else "n/a"


def exposure_status(name: str, segment: str, figures: dict, tracker: ExposureTracker, cushion: str) -> DiagnosticStatus:
    """The ``~/exposure/<segment>`` message: ISO 2631-1 figures as a diagnostic_msgs/DiagnosticStatus.

    ``message`` is the comfort band (or "no samples yet"); ``level`` OK below the health guidance caution
    zone, WARN inside or above it; ``values`` hold the figures as text with units in the keys.
    """
    status = DiagnosticStatus(name=f"{name}: exposure {segment}", hardware_id=segment)
    if not figures.get("samples"):
        status.level, status.message = DiagnosticStatus.OK, "no samples yet"
        return status
    zone = figures["health_zone"]
    status.level = _ZONE_LEVEL[zone["zone"]]
    status.message = f"{figures['comfort']}; health guidance: {zone['zone']}"
    values = {
        "weighting": tracker.weighting, "cushion": cushion, "samples": str(figures["samples"]),
        "duration_s": f"{figures['duration_s']:.1f}", "sample_rate_hz": f"{tracker.fs_hz:.1f}",
        "running_a_w_1s [m/s^2]": _fmt(figures["running_a_w"]), "a_w [m/s^2]": _fmt(figures["a_w"]),
        "mtvv [m/s^2]": _fmt(figures["mtvv"]), "vdv [m/s^1.75]": _fmt(figures["vdv"]),
        "crest_factor": _fmt(figures["crest_factor"]), "comfort": figures["comfort"],
        "health_zone": zone["zone"], "health_zone_rms_rule": zone["rms_rule"],
        "health_zone_vdv_rule": zone["vdv_rule"], "daily_vdv [m/s^1.75]": _fmt(zone["daily_vdv"]),
        "a8 [m/s^2]": _fmt(zone["a8"]),
        "weighting_method": ("exact FIR of the analog response (figures lag 2 s)" if tracker.method == "exact"
                             else "second-order sections"),
        "weighting_max_error_percent": _fmt(100 * tracker.weighting_error),
        "rate_changes": str(tracker.rate_changes),
    }
    for other, fig in figures["per_cushion"].items():
        values[f"a_w [m/s^2] {other}"] = _fmt(fig["a_w"])
        values[f"vdv [m/s^1.75] {other}"] = _fmt(fig["vdv"])
        values[f"duration_s {other}"] = f"{fig['duration_s']:.6f}"
    status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
    return status


def spin_resilient(node: Node, on_error: Callable[[str, BaseException], None]) -> None:
    """Spin ``node`` until shutdown; an exception escaping any callback (the node's own are guarded, but
    rclpy's parameter services raise on a malformed request, e.g. an unknown parameter type) is reported
    to ``on_error`` and spinning goes on."""
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok():
            try:
                executor.spin()
            except (KeyboardInterrupt, ExternalShutdownException):
                raise
            except Exception as err:  # noqa: BLE001 - see the docstring
                on_error("executor", err)
    finally:
        executor.shutdown()


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run wc_vibration vibration_node``."""
    rclpy.init(args=args)
    node = None
    try:
        node = VibrationNode()
        # Everything allocated so far (rclpy, numpy, scipy, the model) lives as long as the node; moving it
        # out of the collector's reach keeps the periodic full collections, which stalled the stream for
        # ~10 ms every ~0.7 s at 1 kHz, down to the few objects the hot path makes.
        gc.collect()
        gc.freeze()
        spin_resilient(node, node.callback_failed)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (WcVibrationError, ParameterException) as err:
        print(f"vibration_node: error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    finally:
        if node is not None:
            worker = getattr(node, "_worker", None)
            if worker is not None:
                worker.shutdown(wait=True, cancel_futures=True)
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
