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
from collections import Counter, deque
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.clock import Clock, ClockType
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)
from rclpy.qos_overriding_options import InvalidQosOverridesError, QoSOverridingOptions
from std_msgs.msg import Float64, Float64MultiArray
from std_srvs.srv import Trigger

from ..core import cushions
from ..core.config import load_yaml
from ..core.errors import WcVibrationError
from ..core.exposure import ExposureTracker
from ..core.model import UNITS, bounds_from_config
from ..core.spectral import EstimatedPeak, StreamingH1
from ..core.stepper import NS_PER_S, StreamingIntegrator
from ..bags.cdr import AccelStampedEncoder
from . import cushion_params as cp
from . import live_calibration as lc
from . import node_parameters
from .node_calibration import CalibrationMixin
from .node_exposure import EXPOSURE_SEGMENTS, FIGURE_UNITS, ExposureMixin
from .node_inputs import InputMixin
from .node_report import ReportMixin
from .parameter_requests import GroupingParameterService, as_declared_types

def _descriptor(description: str, *, low: float | None = None, high: float | None = None,
                read_only: bool = False, choices: tuple[str, ...] = ()) -> ParameterDescriptor:
    """A parameter's descriptor: its description, range (which rclpy enforces) and, for a parameter with choices,
    ``additional_constraints`` naming them (what ``ros2 param describe`` prints under "Additional constraints")."""
    descriptor = ParameterDescriptor(description=description, read_only=read_only,
                                     additional_constraints=f"one of: {', '.join(choices)}" if choices else "")
    if isinstance(low, int) and isinstance(high, int):
        descriptor.integer_range = [IntegerRange(from_value=low, to_value=high, step=1)]
    elif low is not None and high is not None:
        descriptor.floating_point_range = [FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)]
    return descriptor


class VibrationNode(InputMixin, ExposureMixin, CalibrationMixin, ReportMixin, Node):
    """The streaming 8-DOF model node (default name ``wc_vibration``): parameters and wiring here; the
    input path (:mod:`.node_inputs`), exposure and diagnostics (:mod:`.node_exposure`), transmissibility
    and live calibration (:mod:`.node_calibration`) and the ride report (:mod:`.node_report`) in their own
    modules."""

    def __init__(self, **kwargs: Any) -> None:
        kwargs["start_parameter_services"] = False  # GroupingParameterService below instead
        super().__init__("wc_vibration", **kwargs)
        self._own_topics = True  # from here on, topics take the standard QoS overrides (create_publisher)
        # Diagnostics, the estimate and the measured transmissibility run on the steady clock: with use_sim_time,
        # /clock stops when a replay ends, and timers on it would never flush and publish the last figures.
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._ready = False
        self._pending: cp.Candidate | None = None  # the checked model of the request being set
        self._pending_catalog: dict[str, cushions.Cushion] | None = None  # a new cushion.library's cushions
        self._notes: dict[str, str] = {}  # {parameter: reason} of the values the preset overrode (take_note)
        self._request_catalog: tuple[Any, dict[str, cushions.Cushion]] | None = None  # (cushion.library, its cushions)
        self._doubles: set[str] = set()
        self.rejected: Counter[str] = Counter()
        self.callback_errors: Counter[str] = Counter()
        self.add_pre_set_parameters_callback(self._pre_set)
        self.add_on_set_parameters_callback(self._on_set)
        self.add_post_set_parameters_callback(self._post_set)
        self._parameter_service = GroupingParameterService(self)
        self._declare_parameters()

        self.processed = 0
        self.missed_intervals = self.missed_samples = 0  # intervals of the stream with samples missing
        self._started = time.monotonic()
        self._low_rate_said = False
        self._busy_ns = 0
        self._window_counts = (0, 0)  # processed, busy_ns at the last diagnostics tick
        self._last_diag = time.monotonic()
        self._rejection_history: deque[tuple[float, Counter[str]]] = deque([(self._last_diag, Counter())])
        self._loss_history: deque[tuple[float, int, int]] = deque([(self._last_diag, 0, 0)])  # lost, processed
        self.time_jumps = 0
        self._last_jump: tuple[float, str] | None = None  # (steady time, what jumped)
        self._block_s: float | None = None  # duration of the last accel_array block [s]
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
        self._setup_report()
        self._trigger("reset_exposure", self._reset_exposure, "exposure figures reset")
        self._trigger("reset", self._reset_model,
                      "model state reset: the next sample starts from rest, whatever its stamp")
        self._publish_model_transmissibility(model)
        self.create_timer(1.0, self._guarded("diagnostics", self._publish_diagnostics), clock=self.steady)
        self.create_timer(self._p("transmissibility.period_s"), self._guarded("estimate", self._publish_estimate),
                          clock=self.steady)
        self._ready = True
        peak = self._model_peak
        self.get_logger().info(
            f"{self.input_type} input at the {self.point} ({self.point_reason}) on "
            f"'{self.subscription.topic_name}'; cushion "
            f"{self._p(cp.PRESET)}: f_res {peak.f_res_hz:.2f} Hz, T_peak {peak.t_peak:.3f}")

    def _trigger(self, name: str, action: Callable[[], None], done: str) -> None:
        """A std_srvs/Trigger service ``~/<name>`` that runs ``action``; answered and logged either way."""
        def handle(_request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
            try:
                action()
            except Exception as err:  # noqa: BLE001 - answered, counted; the node goes on
                self.callback_failed(name, err)
                response.success, response.message = False, f"{name} failed: {err}"
                return response
            response.success, response.message = True, done
            self.get_logger().info(done)
            return response
        self.create_service(Trigger, f"~/{name}", handle)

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
                                      "a path or a list of paths): their cushions are cushion.preset names too; "
                                      "setting it at run time reads the files again", dynamic_typing=True)
        self.declare_parameter(cp.LIBRARY, "", library)
        self.declare_parameter(cp.SET, cushions.DEFAULT_SET, _descriptor(
            "the presets' parameter set: simulation (Table 2, the paper's model as published) or measured (the c4/k4 "
            "that reproduce Table 4's measured f_res and T_peak; docs/calibration.md); setting it at run time gives "
            "the preset in use that set's values", choices=tuple(cushions.SETS)))
        self.catalog = cushions.catalog(cp.library_paths(self._p(cp.LIBRARY)), self._p(cp.SET))
        default = cushions.get(cushions.default_preset())
        self.declare_parameter(cp.PRESET, default.name, _descriptor(
            f"cushion preset ({', '.join(self.catalog)}) or 'custom'; a preset sets the three "
            "cushion values", choices=(*self.catalog, cp.CUSTOM)))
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
        for param in node_parameters.PARAMETERS:  # the table: descriptors with the unit, choices and range
            descriptor = _descriptor(param.text(), low=param.low, high=param.high, read_only=param.read_only,
                                     choices=param.choices)
            if isinstance(param.default, float):
                self._declare_double(param.name, param.default, descriptor)
            else:
                self.declare_parameter(param.name, param.default, descriptor)
        #: status names as diagnostic_updater makes them: '<node>: <task>', or with use_fqn '/<ns>/<node>: <task>'
        self.status_prefix = self.get_fully_qualified_name() if self._p("diagnostics.use_fqn") else self.get_name()
        self.input_type = self._p("input.type")
        self.point = self._p("input.point")
        for name in ("input.type", "input.point", "input.axis", "input.forward", "input.stamp_source",
                     "input.clock", "input.qos_reliability", "measurement.type", "exposure.weighting"):
            choices = node_parameters.get(name).choices
            if self._p(name) not in choices:
                raise WcVibrationError(f"{name} {self._p(name)!r} unknown; valid: {', '.join(choices)}")
        self.kind = "displacement" if self.input_type == "displacement" else "acceleration"
        self.point, self.point_reason = node_parameters.input_point(self.point, self.input_type)
        self.measurement = self._p("measurement.type")
        if self.measurement != "none" and (self.point != "frame" or self.input_type not in ("imu", "accel")):
            raise WcVibrationError(
                f"measurement.type {self.measurement} needs input.point frame and input.type imu or accel (got "
                f"{self.point}, {self.input_type}): the measured transmissibility is seat over frame, so the "
                "excitation must be the measured frame acceleration")
        lc.fit_names(self._p("calibration.fit"))

    def _owned_values(self) -> dict[str, Any]:
        return {name: self._p(name) for name in cp.OWNED}

    def _build_model(self) -> cp.Candidate:
        """The start-up model, by the rule a request at run time follows (cushion_params.resolve)."""
        values = self._owned_values()
        overrides = getattr(self, "_parameter_overrides", None) or {}  # what -p and params files gave
        given = {name: values[name] for name in cp.CUSHION_FIELDS if name in overrides}
        resolved, ignored = cp.resolve({cp.PRESET: values[cp.PRESET], **given}, values, self.catalog)
        if values[cp.PRESET] != cp.CUSTOM:
            cushions.get(values[cp.PRESET], self.catalog)  # an unknown name: the error lists the valid ones
            for name in cp.CUSHION_FIELDS:
                if values[name] != resolved[name]:
                    self.set_parameters([Parameter(name, value=float(resolved[name]))])
            if ignored:
                self.get_logger().warning(cp.preset_note(values[cp.PRESET], ignored))
            values = self._owned_values()
        return cp.build_candidate(values, {}, self.point, self.kind, self._model_grid(), self.catalog)

    def take_note(self) -> dict[str, str]:
        """``{parameter name: reason}`` for the values the last request's preset overrode, then forgotten."""
        notes, self._notes = self._notes, {}
        return notes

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
            self._notes = {}
            self._request_catalog = None
            requested = {p.name: p for p in parameters}  # the last of a name wins, as rclpy sets them in order
            table = self.catalog
            if cp.LIBRARY in requested or cp.SET in requested:
                key = self._catalog_key(requested)
                try:
                    table = cushions.catalog(cp.library_paths(key[0]), key[1])
                except WcVibrationError:
                    return parameters  # refused with the reason by _on_set
                self._request_catalog = (key, table)  # read once per request: _on_set takes it from here
                if cp.PRESET not in requested:  # the cushion in use, as the files now define it
                    requested[cp.PRESET] = Parameter(cp.PRESET, value=self._p(cp.PRESET))
            given = {name: p.value for name, p in requested.items() if name in cp.CUSHION_GROUP}
            resolved, ignored = cp.resolve(given, self._owned_values(), table)
            for name, value in resolved.items():
                if name not in given or given[name] is not value:
                    requested[name] = Parameter(name, value=float(value) if name in cp.CUSHION_FIELDS else value)
            if ignored:  # logged once the request is accepted (_apply), and answered by the service (take_note)
                note = cp.preset_note(given[cp.PRESET], ignored)
                self._notes = {name.split()[0]: note for name in ignored}
            return list(requested.values())
        except Exception as err:  # noqa: BLE001 - the request goes on unexpanded and is judged by _on_set
            self.callback_failed("pre_set", err)
            return parameters

    def _catalog_key(self, requested: dict[str, Parameter]) -> tuple[Any, str]:
        """(cushion.library, cushion.set) after a request: the requested values, else those in use."""
        library = requested[cp.LIBRARY].value if cp.LIBRARY in requested else self._p(cp.LIBRARY)
        return library, requested[cp.SET].value if cp.SET in requested else self._p(cp.SET)

    def _on_set(self, parameters: list[Parameter]) -> SetParametersResult:
        if not self._ready:  # declaration: ranges are checked by the descriptors, the model by _build_model
            return SetParametersResult(successful=True)
        self._pending = self._pending_catalog = None
        try:
            table = self.catalog
            for p in parameters:
                if p.name == "calibration.fit":
                    lc.fit_names(p.value)  # CalibrationError lists the valid names
            if any(p.name in (cp.LIBRARY, cp.SET) for p in parameters):
                key = self._catalog_key({p.name: p for p in parameters})
                read = self._request_catalog
                # what pre_set could not read (a file, a set) is read again here: its error is the reason
                table = read[1] if read is not None and read[0] == key else \
                    cushions.catalog(cp.library_paths(key[0]), cushions.check_set(key[1]))
                self._pending_catalog = table
            changes = {p.name: p.value for p in parameters if p.name in cp.OWNED and p.value != self._p(p.name)}
            preset = next((p.value for p in parameters if p.name == cp.PRESET), self._p(cp.PRESET))
            if self._pending_catalog is not None and preset != cp.CUSTOM and preset not in table:
                raise WcVibrationError(
                    f"{cp.LIBRARY}: the cushion in use, {preset!r}, is not a preset nor in the new files; set "
                    f"{cp.PRESET} with it (valid: {', '.join(table)})")
            if not changes:  # nothing owned changes (or only to the values it has): no new model
                return SetParametersResult(successful=True)
            # Everything the switch needs (state space, poles, peak, curve) is built and checked here, so
            # that the post-set callback only assigns.
            self._pending = cp.build_candidate(self._owned_values(), changes, self.point, self.kind,
                                               self._model_grid(), table)
        except WcVibrationError as err:
            self._pending = self._pending_catalog = None
            self._notes = {}
            return SetParametersResult(successful=False, reason=str(err))
        except Exception as err:  # noqa: BLE001 - an unexpected failure refuses the request
            self._pending = self._pending_catalog = None
            self._notes = {}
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
        for note in dict.fromkeys(self._notes.values()):
            self.get_logger().warning(note)
        if self._pending_catalog is not None:
            changed = self._pending_catalog != self.catalog
            self.catalog, self._pending_catalog = self._pending_catalog, None
            if changed:
                self.get_logger().info(f"cushions ({self._p(cp.SET)} set) read: {len(self.catalog)} cushions "
                                       f"({', '.join(self.catalog)})")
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
                                   f"(c4 {params['c4']:g} N*s/m, k4 {params['k4']:g} N/m, m4 {params['m4']:g} kg): "
                                   f"f_res {model.peak.f_res_hz:.2f} Hz, T_peak {model.peak.t_peak:.3f}")
        for p in parameters:
            if p.name == "input.max_gap_s":
                self.integrator.max_gap_ns = self.exposure.max_gap_ns = int(round(p.value * NS_PER_S))

    def _set_output_frame(self) -> None:
        """The ~/accel/* encoders in ``output.frame_id``, or the input's frame_id when that is empty (raw CDR: a
        third of a typed publish)."""
        frame = self._p("output.frame_id")
        if not frame and self._p("input.axis") == node_parameters.GRAVITY and self.input_type == "imu":
            frame = self._p("output.gravity_frame_id") or f"{self.input_frame}_gravity".lstrip("_")  # z along gravity
        frame = frame or self.input_frame
        self.accel_encoders = {segment: AccelStampedEncoder(frame) for segment in self.accel_pubs}

    def _cushion_label(self) -> str:
        preset = self._p(cp.PRESET)
        if preset != cp.CUSTOM:
            return preset
        return (f"custom(c4={self._p('cushion.damping'):g},k4={self._p('cushion.stiffness'):g},"
                f"m4={self._p('cushion.mass'):g})")

    # Every topic of the node but /diagnostics takes the standard QoS overrides (history, depth, reliability:
    # ``qos_overrides./excitation.subscription.reliability:=reliable``); they win over the node's own
    # input.qos_* and output.qos_depth, which only set the defaults.
    # (rclpy's own topics, /parameter_events and /rosout, are made before, by Node.__init__, and keep theirs.)
    def create_publisher(self, msg_type, topic: str, qos_profile, **kwargs):  # noqa: D102 - rclpy's, see above
        if topic != "/diagnostics" and getattr(self, "_own_topics", False):
            kwargs.setdefault("qos_overriding_options", QoSOverridingOptions.with_default_policies())
        return self._with_overrides(super().create_publisher, topic, msg_type, topic, qos_profile, **kwargs)

    def create_subscription(self, msg_type, topic: str, callback, qos_profile, **kwargs):  # noqa: D102
        if getattr(self, "_own_topics", False):
            kwargs.setdefault("qos_overriding_options", QoSOverridingOptions.with_default_policies())
        return self._with_overrides(super().create_subscription, topic, msg_type, topic, callback, qos_profile,
                                    **kwargs)

    @staticmethod
    def _with_overrides(create: Callable[..., Any], topic: str, *args: Any, **kwargs: Any) -> Any:
        try:
            return create(*args, **kwargs)
        except (InvalidQosOverridesError, RuntimeError, TypeError, ValueError) as err:
            raise WcVibrationError(f"qos_overrides of {topic!r}: {err}") from None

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
        self.input_frame, self._frame_raw = "", None
        self._set_output_frame()
        self.array_pub = (self.create_publisher(Float64MultiArray, "~/accel_array", depth, event_callbacks=quiet)
                          if self.input_type == "accel_array" else None)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)
        self.model_pub = self.create_publisher(Float64MultiArray, "~/transmissibility/model", latched,
                                               event_callbacks=quiet)
        self.estimate_pub = self.create_publisher(Float64MultiArray, "~/transmissibility/estimate", 10,
                                                  event_callbacks=quiet)
        # the same curves for plotting tools: one array per quantity, and the estimate's peak as numbers
        self.model_curve_pubs = {q: self.create_publisher(Float64MultiArray, f"~/transmissibility/model/{q}",
                                                          latched, event_callbacks=quiet)
                                 for q in ("frequency_hz", "magnitude")}
        self.estimate_curve_pubs = {q: self.create_publisher(Float64MultiArray, f"~/transmissibility/estimate/{q}",
                                                             10, event_callbacks=quiet)
                                    for q in ("frequency_hz", "magnitude", "coherence")}
        self.estimate_peak_pubs = {q: self.create_publisher(Float64, f"~/transmissibility/estimate/{q}", 10,
                                                            event_callbacks=quiet) for q in ("f_res_hz", "t_peak")}
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10, event_callbacks=quiet)
        self.exposure_pubs = {s: self.create_publisher(DiagnosticArray, f"~/exposure/{s}", 10, event_callbacks=quiet)
                              for s in EXPOSURE_SEGMENTS}
        self.figure_pubs = {s: {name: self.create_publisher(Float64, f"~/exposure/{s}/{name}", 10,
                                                            event_callbacks=quiet) for name in FIGURE_UNITS}
                            for s in EXPOSURE_SEGMENTS}
        # The figures of the record that ended last (a jump back, ~/reset, ~/reset_exposure, a rate change), for
        # a listener that joins later; and the cushion and model in use.
        self.previous_pubs = {s: self.create_publisher(DiagnosticArray, f"~/exposure/previous/{s}", latched,
                                                       event_callbacks=quiet) for s in EXPOSURE_SEGMENTS}
        self.cushion_pub = self.create_publisher(DiagnosticArray, "~/cushion", latched, event_callbacks=quiet)
        self.window = StreamingH1(self._p("transmissibility.segment_s"), self._p("transmissibility.overlap"),
                                  max(self._p("transmissibility.window_s"), self._p("transmissibility.segment_s")),
                                  self._p("transmissibility.fmax_hz"))
        self._window_restarts = 0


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
            node._report_shutdown()
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
