"""``vibration_node``: integrates the 8-DOF model in real time from a base-excitation topic.

Subscribes ``excitation`` (type by ``input.type``), publishes ``~/accel/<segment>`` (geometry_msgs/AccelStamped),
``~/accel_array`` (for array input), ``~/transmissibility/*``, ``~/exposure/*``, ``~/cushion`` and
``/diagnostics``; cushion and model parameters change at run time (docs/node.md has every topic and parameter).

The node only wires parts it owns, each a class with its own state, in the order they need each other:
switching (the parameter callbacks), the model in use, transmissibility, exposure, calibration, report, inputs,
diagnostics. One 1 Hz housekeeping callback calls them in order; a jump of the stream's time and ``~/reset``
restart them through :meth:`VibrationNode.restart`.
"""

from __future__ import annotations

import gc
import sys
from collections import Counter
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos_overriding_options import InvalidQosOverridesError, QoSOverridingOptions
from std_srvs.srv import Trigger

from ...core.errors import WcVibrationError
from ...core.units import NS_PER_S
from ...exits import EXIT_USAGE
from ..parameter_requests import GroupingParameterService
from ..workers import Workers
from . import cushion_params as cp
from . import declaration
from .calibration import LiveCalibration
from .diagnostics import STALE_MIN_S, Diagnostics
from .exposure import Exposure
from .inputs import Inputs
from .model import LiveModel, Stream
from .report import Report
from .switching import Switching
from .transmissibility import Transmissibility


class VibrationNode(Node):
    """The streaming 8-DOF model node (default name ``wc_vibration``): the parts below, wired."""

    def __init__(self, **kwargs: Any) -> None:
        kwargs["start_parameter_services"] = False  # GroupingParameterService below instead
        super().__init__("wc_vibration", **kwargs)
        self._own_topics = True  # from here on, topics take the standard QoS overrides (create_publisher)
        # Diagnostics, the estimate and the measured transmissibility run on the steady clock: with use_sim_time,
        # /clock stops when a replay ends, and timers on it would never flush and publish the last figures.
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.callback_errors: Counter[str] = Counter()
        self.workers = Workers()
        self.switching = Switching(self)  # its callbacks are registered before any parameter is declared
        self._parameter_service = GroupingParameterService(self, cp.CUSHION_GROUP, self.switching.take_note)
        settings, doubles, catalog = declaration.declare(self)
        self.settings = settings
        start = self.switching.start(catalog, doubles, settings)
        self.stream = Stream()
        self.model = LiveModel(start, self.param("input.max_gap_s"), settings.kind)
        self.transmissibility = Transmissibility(self, settings, self.stream)
        self.exposure = Exposure(self, settings, self.stream)
        self.exposure.set_cushion(self.switching.cushion_label())
        self.calibration = LiveCalibration(self, settings, self.model, self.switching, self.workers)
        self.report = Report(self, settings, self.switching, self.stream, self.workers,
                             three_axes=bool(self.exposure.triaxial), topic=self.resolve_topic_name("excitation"))
        self.inputs = Inputs(self, settings, self.model, self.stream, self.transmissibility.window, self.exposure,
                             self.calibration, self.report, on_jump=self._jumped)
        self.diagnostics = Diagnostics(self, settings, self.model, self.stream, self.inputs, self.exposure,
                                       self.transmissibility, self.calibration)
        self._trigger("reset_exposure", self.reset_exposure, "exposure figures reset")
        self._trigger("reset", self.reset_model, "model state reset: the next sample starts from rest, whatever its stamp")
        self._publish_model(start)
        self.create_timer(1.0, self.guarded("diagnostics", self.housekeeping), clock=self.steady)
        self.create_timer(self.param("transmissibility.period_s"),
                          self.guarded("estimate", self.transmissibility.publish_estimate), clock=self.steady)
        self.switching.on_switch, self.switching.on_applied = self._switched, self._applied
        self.switching.ready()
        peak = start.peak
        self.get_logger().info(
            f"{settings.input_type} input at the {settings.point} ({settings.point_reason}) on "
            f"'{self.inputs.subscription.topic_name}'; cushion {self.param(cp.PRESET)}: f_res {peak.f_res_hz:.2f} "
            f"Hz, T_peak {peak.t_peak:.3f}")

    # -- what every part uses ---------------------------------------------------------------------------------
    def param(self, name: str) -> Any:
        """The value of parameter ``name``."""
        return self.get_parameter(name).value

    def callback_failed(self, where: str, err: BaseException) -> None:
        """Count and log an exception a callback caught (callbacks never let one escape: whatever escapes
        ends the executor, and the node with it)."""
        self.callback_errors[where] += 1
        self.get_logger().error(f"{where} callback failed ({type(err).__name__}: {err}); "
                                f"{sum(self.callback_errors.values())} so far", throttle_duration_sec=5.0)

    def guarded(self, where: str, callback: Callable[..., Any]) -> Callable[..., None]:
        """``callback`` with its exceptions counted and logged (:meth:`callback_failed`)."""
        def run(*args: Any) -> None:
            try:
                callback(*args)
            except Exception as err:  # noqa: BLE001 - counted and logged; the node goes on
                self.callback_failed(where, err)
        return run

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

    # -- the wiring's callbacks -------------------------------------------------------------------------------
    def housekeeping(self) -> None:
        """Every second (steady clock): the stamp gate follows the clock and, when the input has gone quiet,
        decides what it holds; then the exposure figures and /diagnostics are published."""
        self.inputs.follow_clock()
        if self.stream.idle_s() >= STALE_MIN_S:
            self.inputs.settle()  # the stream went quiet holding samples off its line: decide them
        self.exposure.publish()
        self.diagnostics.publish()

    def _publish_model(self, model: cp.Candidate) -> None:
        label = self.switching.cushion_label()
        self.transmissibility.publish_model(model, label, self.transmissibility.cushion_status(model, label))

    def _switched(self, model: cp.Candidate) -> None:
        """A request was accepted with a new model: the parts switch to it."""
        self.model.use(model)
        self.transmissibility.reset()
        self.exposure.set_cushion(self.switching.cushion_label(), reset=self.param("exposure.reset_on_switch"))
        self._publish_model(model)

    def _applied(self, parameters: list[Parameter]) -> None:
        for p in parameters:
            if p.name == "input.max_gap_s":
                self.model.set_max_gap(p.value)
                self.exposure.set_max_gap(p.value)

    def restart(self) -> None:
        """The model from rest and every record of the stream empty; the next sample is taken whatever its
        stamp."""
        self.model.integrator.reset()
        self.inputs.restart()
        self.transmissibility.reset()
        self.calibration.clear()
        self.report.clear()

    def _jumped(self, last_ns: int, t_ns: int) -> None:
        """The stream went on from a stamp earlier than the last one by more than ``input.max_gap_s``: another
        timeline (a bag replayed after live data, a looped replay, a restarted /clock). Like a tf buffer on a
        time jump, the node starts over: the model from rest, the exposure and transmissibility records anew.
        The ended record's figures go to the latched ``~/exposure/previous/<segment>``; the jump is logged
        (throttled) and reported in /diagnostics for ``diagnostics.window_s``."""
        jump = f"stamp {t_ns / NS_PER_S:.3f} s after {last_ns / NS_PER_S:.3f} s ({(t_ns - last_ns) / NS_PER_S:+.3f} s)"
        summary = self.exposure.end_record(f"time jumped back: {jump}", last_ns)
        self.diagnostics.jumped(jump)
        self.restart()
        self.exposure.new_record()
        self.get_logger().warning(f"time jumped back: {jump}; model state, exposure and transmissibility records "
                                  f"restarted{summary}; {self.diagnostics.time_jumps} so far",
                                  throttle_duration_sec=5.0)

    def reset_model(self) -> None:
        """``~/reset``: the model state from rest; the exposure record ends there, its figures go on
        (``~/reset_exposure`` restarts those)."""
        self.exposure.end_record("~/reset")
        self.restart()
        self.exposure.stop_record()

    def reset_exposure(self) -> None:
        """``~/reset_exposure``: every exposure figure restarts (the model runs on); so does ~/report's record."""
        self.exposure.reset()
        self.report.clear()

    def shutdown(self) -> None:
        """End the worker processes (before :meth:`destroy_node`)."""
        self.workers.shutdown()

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
        raise SystemExit(EXIT_USAGE) from None
    finally:
        if node is not None:
            node.shutdown()
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
