"""``bag_replay``: replays a rosbag2 bag (read with rosbags) onto live topics, like ``ros2 bag play``.

Publishes the recorded raw CDR on the recorded topics (or their ``--remap`` names) at the recorded timing,
scaled by ``rate``; optionally ``/clock``. Services ``~/pause``, ``~/resume``, ``~/toggle_paused``,
``~/play_next`` (std_srvs/Trigger); parameter ``rate``; progress on the terminal and in ``/diagnostics``.

Threads: the player loop runs in the main thread and sleeps until each message is due; an executor thread
serves the services, the parameter, ``/clock`` and ``/diagnostics``. Both touch the player's state only
under one lock. See :mod:`wc_vibration.bags.replay` for the ROS-free parts.
"""

from __future__ import annotations

import gc
import importlib
import sys
import threading
import time
from collections import Counter
from collections.abc import Sequence

import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from ..core.errors import WcVibrationError
from ..exits import EXIT_USAGE, Parser
from ..bags.replay import CLOCK_TOPIC, BagSource, Options, PlayClock, Qos, ReadAhead
from ..bags.errors import ReplayError
from .replay_options import add_arguments, options_from
from .parameter_requests import as_declared_types

NAME = "bag_replay"
_REL = {"reliable": ReliabilityPolicy.RELIABLE, "best_effort": ReliabilityPolicy.BEST_EFFORT,
        "system_default": ReliabilityPolicy.SYSTEM_DEFAULT}
_DUR = {"volatile": DurabilityPolicy.VOLATILE, "transient_local": DurabilityPolicy.TRANSIENT_LOCAL,
        "system_default": DurabilityPolicy.SYSTEM_DEFAULT}
_HIST = {"keep_last": HistoryPolicy.KEEP_LAST, "keep_all": HistoryPolicy.KEEP_ALL,
         "system_default": HistoryPolicy.SYSTEM_DEFAULT}
_LIVE = {"automatic": LivelinessPolicy.AUTOMATIC, "manual_by_topic": LivelinessPolicy.MANUAL_BY_TOPIC,
         "system_default": LivelinessPolicy.SYSTEM_DEFAULT}


def rclpy_qos(qos: Qos) -> QoSProfile:
    """rclpy QoSProfile of a :class:`wc_vibration.bags.replay.Qos`."""
    profile = QoSProfile(history=_HIST[qos.history], depth=qos.depth, reliability=_REL[qos.reliability],
                         durability=_DUR[qos.durability], liveliness=_LIVE[qos.liveliness],
                         avoid_ros_namespace_conventions=qos.avoid_ros_namespace_conventions)
    for key in ("deadline", "lifespan", "liveliness_lease_duration"):
        ns = getattr(qos, f"{key}_ns")
        if ns:
            setattr(profile, key, Duration(nanoseconds=ns))
    return profile


def message_class(msgtype: str):
    """The rclpy message class of ``pkg/msg/Type``; None if this ROS installation lacks it."""
    pkg, _, name = msgtype.rpartition("/")
    try:
        return getattr(importlib.import_module(pkg.replace("/", ".")), name)
    except (ImportError, AttributeError, ValueError):
        return None


class BagReplay(Node):
    """The replay node; :meth:`play` runs the player loop and returns the exit code."""

    def __init__(self, source: BagSource, options: Options) -> None:
        super().__init__(NAME)
        self.source, self.options = source, options
        self._lock = threading.Lock()
        # held at the start time until playback begins (waits and --delay do not advance /clock)
        self.clock = PlayClock(source.begin_ns, options.rate, paused=True)
        self.published: Counter = Counter()
        self.unheard: Counter = Counter()  # published before the topic had a subscriber
        self.heard: set[str] = set()
        self.loops = 0
        self.state = "starting"
        self._pending = None
        self._iter = iter(())  # a ReadAhead once play() starts
        self.publishers_: dict[str, object] = {}
        skipped = []
        for topic, plan in source.plans.items():
            cls = message_class(plan.msgtype)
            if cls is None:
                skipped.append(f"{topic} ({plan.msgtype})")
                continue
            if plan.warning:
                self.get_logger().warning(f"{topic}: {plan.warning}")
            self.publishers_[topic] = self.create_publisher(cls, plan.out_topic, rclpy_qos(plan.qos))
        for note in source.notes:
            self.get_logger().warning(note)
        if skipped:
            self.get_logger().warning("not replayed, message type not available here: " + ", ".join(skipped))
        if not self.publishers_:
            raise ReplayError(f"{source.path}: none of the selected topics has a message type available here "
                              f"({', '.join(skipped)})")
        self.total = sum(source.plans[t].count for t in self.publishers_)
        self.declare_parameter("rate", float(options.rate), ParameterDescriptor(
            description="playback speed factor (> 0); changes take effect immediately",
            floating_point_range=[FloatingPointRange(from_value=1e-3, to_value=1e3, step=0.0)]))
        # `ros2 param set /bag_replay rate 2` sends an INTEGER: taken as the double it means, as the node does
        self.add_pre_set_parameters_callback(lambda params: as_declared_types(params, {"rate"}))
        self.add_on_set_parameters_callback(self._on_set)
        for name, handler in (("pause", self._srv_pause), ("resume", self._srv_resume),
                              ("toggle_paused", self._srv_toggle), ("play_next", self._srv_play_next)):
            self.create_service(Trigger, f"~/{name}", handler)
        self.diagnostics = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_timer(1.0, self._publish_diagnostics)
        self.clock_pub = None
        if options.clock_hz:
            self.clock_pub = self.create_publisher(Clock, CLOCK_TOPIC, 10)
            self.create_timer(1.0 / options.clock_hz, self._publish_clock)
        self.bar = options.progress or (sys.stderr.isatty() and not options.quiet)
        if self.bar:
            self.create_timer(0.2, self._draw_progress)

    # -- parameter and services (executor thread) ------------------------------------------------------
    def _on_set(self, params: Sequence) -> SetParametersResult:
        for p in params:
            if p.name == "rate":
                value = p.value
                if not isinstance(value, float) or not (value > 0):
                    return SetParametersResult(successful=False, reason=f"rate {value!r} must be a number > 0")
                self.clock.set_rate(value)
        return SetParametersResult(successful=True)

    def _srv_pause(self, _req, resp):
        resp.success = self.clock.set_paused(True)
        resp.message = "paused" if resp.success else "already paused"
        return resp

    def _srv_resume(self, _req, resp):
        resp.success = self.clock.set_paused(False)
        resp.message = "resumed" if resp.success else "not paused"
        return resp

    def _srv_toggle(self, _req, resp):
        paused = not self.clock.paused
        self.clock.set_paused(paused)
        resp.success, resp.message = True, "paused" if paused else "resumed"
        return resp

    def _srv_play_next(self, _req, resp):
        with self._lock:
            if not self.clock.paused:
                resp.success, resp.message = False, "play_next works only while paused"
                return resp
            if self._pending is None:
                self._pending = next(self._iter, None)
            if self._pending is None:
                resp.success, resp.message = False, "no message left to play"
                return resp
            topic, stamp, _ = self._pending
            self._publish_pending()
            self.clock.jump(stamp)
        resp.success, resp.message = True, f"published {topic} at bag time {stamp / 1e9:.6f} s"
        return resp

    # -- periodic outputs (executor thread) --------------------------------------------------------------
    def _progress(self) -> tuple[float, float]:
        span = max(self.source.stop_ns - self.source.begin_ns, 1)
        played = min(max(self.clock.now_ns() - self.source.begin_ns, 0), span)
        if self.state == "finished":
            played = span
        elif self.state == "starting":
            played = 0
        return played / span, played / 1e9

    def _publish_clock(self) -> None:
        # never past the end of what is played: the wall clock runs on while the last messages go out
        now = min(self.clock.now_ns(), self.source.stop_ns)
        self.clock_pub.publish(Clock(clock=Time(sec=now // 1_000_000_000, nanosec=now % 1_000_000_000)))

    def _publish_diagnostics(self) -> None:
        frac, played_s = self._progress()
        # diagnostic_updater's default name, '<node name>: <task>' (the task: the bag's name)
        status = DiagnosticStatus(level=DiagnosticStatus.OK, name=f"{self.get_name()}: {self.source.path.name}",
                                  hardware_id=str(self.source.path),
                                  message="paused" if self.clock.paused and self.state == "playing" else self.state)
        values = {"progress_percent": f"{100 * frac:.1f}", "bag_time_s": f"{played_s:.3f}",
                  "span_s": f"{(self.source.stop_ns - self.source.begin_ns) / 1e9:.3f}",
                  "published": str(sum(self.published.values())), "messages_in_bag": str(self.total),
                  "published_before_subscriber": str(sum(self.unheard.values())),
                  "rate": f"{self.clock.rate:g}", "paused": str(self.clock.paused).lower(), "loops": str(self.loops)}
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics.publish(msg)

    def _draw_progress(self) -> None:
        frac, played_s = self._progress()
        span = (self.source.stop_ns - self.source.begin_ns) / 1e9
        state = "paused" if self.clock.paused else self.state
        sys.stderr.write(f"\r{NAME} [{'#' * int(30 * frac):<30}] {100 * frac:5.1f} %  {played_s:7.2f}/{span:.2f} s"
                         f"  x{self.clock.rate:g}  {state:<8}")
        sys.stderr.flush()

    # -- the player (main thread) ------------------------------------------------------------------------
    def _publish_pending(self) -> None:
        topic, _, data = self._pending
        self._publish(topic, data)
        self._pending = None

    def _publish(self, topic: str, data) -> None:
        """Publish one message, counting those that went out before the topic had any subscriber (lost to a
        subscriber that matches later, as with ``ros2 bag play``), until it has one."""
        publisher = self.publishers_[topic]
        if topic not in self.heard:
            if publisher.get_subscription_count() > 0:
                self.heard.add(topic)
            else:
                self.unheard[topic] += 1
        publisher.publish(data)
        self.published[topic] += 1

    def _wait_for_subscribers(self) -> None:
        deadline = time.monotonic() + self.options.wait_for_subscribers
        # a topic without messages in the bag (a recorder's /parameter_events) publishes nothing: no one to wait for
        waited = {t: p for t, p in self.publishers_.items() if self.source.plans[t].count > 0}
        while time.monotonic() < deadline and rclpy.ok(context=self.context):
            if all(p.get_subscription_count() > 0 for p in waited.values()):
                return
            time.sleep(0.02)
        missing = [self.source.plans[t].out_topic for t, p in waited.items() if p.get_subscription_count() == 0]
        if missing:
            self.get_logger().warning(f"no subscriber after {self.options.wait_for_subscribers:g} s on: "
                                      + ", ".join(missing) + "; playing anyway")

    def play(self) -> int:
        """Play the bag (looping if asked); returns when done or on shutdown."""
        ok = lambda: rclpy.ok(context=self.context)  # noqa: E731
        if self.options.wait_for_subscribers:
            self._wait_for_subscribers()
        if self.options.delay:
            time.sleep(self.options.delay)
        wanted = set(self.publishers_)
        for topic, _stamp, data in self.source.latched_before(self.source.begin_ns):
            if topic in wanted:
                self._publish(topic, data)
        self.clock.set_paused(self.options.start_paused)
        self.state = "playing"
        while ok():
            with self._lock:
                self._iter = ReadAhead(self.source, self.source.begin_ns, self.source.stop_ns, wanted)
                self._pending = None
                self.clock.jump(self.source.begin_ns)
            try:
                if not self._play_once(ok):
                    return 0
            finally:
                self._iter.close()
            if not self.options.loop:
                break
            self.loops += 1
        self.state = "finished"
        self._finish()
        return self._check_complete()

    def _play_once(self, ok) -> bool:
        """One pass over the selection; False if interrupted."""
        changed = self.clock.changed
        while ok():
            with self._lock:
                if self._pending is None:
                    self._pending = next(self._iter, None)
                    if self._pending is None:
                        return True
                stamp = self._pending[1]
            wait = self.clock.wait_s(stamp)
            if wait is None or wait > 0:
                if changed.wait(0.05 if wait is None else min(wait, 0.05)):
                    changed.clear()
                continue
            with self._lock:
                if self._pending is not None and self._pending[1] == stamp:
                    self._publish_pending()
        return False

    def _finish(self) -> None:
        for topic, pub in self.publishers_.items():
            if self.source.plans[topic].qos.reliability == "reliable":
                pub.wait_for_all_acked(Duration(seconds=5))
        if self.bar:
            self._draw_progress()
            sys.stderr.write("\n")

    def _check_complete(self) -> int:
        """Exit code: 2 if a whole-bag pass delivered fewer messages than the bag says it holds."""
        whole = (self.source.begin_ns == self.source.start_ns and self.source.stop_ns == self.source.end_ns)
        short = {t: (self.published[t], self.source.plans[t].count) for t in self.publishers_
                 if whole and self.published[t] < self.source.plans[t].count * (self.loops + 1)}
        unheard = {self.source.plans[t].out_topic: n for t, n in self.unheard.items()
                   if n and self.source.plans[t].qos.durability != "transient_local"}
        if unheard:
            text = ", ".join(f"{n} on {t}" for t, n in unheard.items())
            print(f"{NAME}: warning: {text} went out before the topic had any subscriber, so a subscriber that "
                  "matched later missed them (--wait-for-subscribers S waits for one)", file=sys.stderr)
        if short:
            text = ", ".join(f"{t} {got} of {want}" for t, (got, want) in short.items())
            print(f"{NAME}: error: {self.source.path}: fewer messages than the bag says it holds ({text}); "
                  "truncated or inconsistent bag", file=sys.stderr)
            return EXIT_USAGE
        if not self.options.quiet:
            print(f"{NAME}: published {sum(self.published.values())} messages on {len(self.publishers_)} topics "
                  f"from {self.source.path}")
        return 0


def run(options: Options, ros_args: Sequence[str] | None = None) -> int:
    """Replay with ``options``; returns the exit code (2 and one line on stderr for any bad input)."""
    try:
        source = BagSource(options)
    except WcVibrationError as err:
        print(f"{NAME}: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    # The read-ahead and executor threads hold the GIL for up to the switch interval (default 5 ms) when
    # the player's next message is due; 0.5 ms keeps that below the timing budget.
    sys.setswitchinterval(0.0005)
    rclpy.init(args=list(ros_args) if ros_args else [NAME])
    node = executor = spinner = None
    done = threading.Event()
    try:
        node = BagReplay(source, options)
        executor = SingleThreadedExecutor()
        executor.add_node(node)

        def spin() -> None:  # callback by callback until asked to stop: none is left half-run at the end
            try:
                while not done.is_set() and rclpy.ok(context=node.context):
                    executor.spin_once(timeout_sec=0.05)
            except (ExternalShutdownException, KeyboardInterrupt):
                pass

        spinner = threading.Thread(target=spin, name="bag_replay_executor", daemon=True)
        spinner.start()
        # Start-up objects live as long as the process: keep them out of the collector's full passes, and
        # collect the young generation less often (the player makes one tuple per message, no cycles).
        gc.collect()
        gc.freeze()
        gc.set_threshold(50_000, 20, 100)
        return node.play()
    except KeyboardInterrupt:
        return 0
    except WcVibrationError as err:
        print(f"{NAME}: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    finally:
        # The executor thread ends first (it finishes the callback it is in and takes no other), then the
        # executor, and only then the node: a diagnostics timer that fired while the node was being destroyed
        # published on a destroyed publisher (InvalidHandle); cancelling timers from here raced the thread.
        done.set()
        if spinner is not None:
            spinner.join(timeout=10.0)
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        source.close()


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run wc_vibration bag_replay BAG [options] [--ros-args ...]``."""
    argv = list(sys.argv if args is None else args)
    # Split off ``--ros-args ...`` by hand: rcl would also take our ``--remap OLD:=NEW`` values for (deprecated)
    # ROS remap rules, and rclpy's remove_ros_args would drop them.
    cut = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    ours, ros_args = argv[1:cut], argv[:1] + argv[cut:]
    parser = Parser(prog=NAME, description="Replay a rosbag2 bag (sqlite3 or mcap) onto live ROS 2 topics.")
    add_arguments(parser)
    parsed = parser.parse_args(ours)
    try:
        options = options_from(parsed)
    except WcVibrationError as err:
        print(f"{NAME}: error: {err}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE) from None
    raise SystemExit(run(options, ros_args))


if __name__ == "__main__":
    main()
